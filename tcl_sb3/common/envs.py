"""A small constrained toy environment and a wrapper that adds a cost to any env.

Like SB3's identity envs, :class:`ActionThresholdEnv` exists to test constrained RL
algorithms in seconds: its reward pulls the action up, its cost forbids the upper range,
so an algorithm that ignores the cost violates on almost every step and one that honours
a per-step limit must hold its action below the threshold. :func:`env_id_of` reads the
registered id of an env the learners are given.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from tcl_sb3.common.costs import COST_KEY


class ActionThresholdEnv(gym.Env[np.ndarray, np.ndarray]):
    """A contextual bandit whose reward grows with the action and whose cost caps it.

    ## Description
    Each step the agent sees a random context and picks an action ``a``. The reward is the
    first action component; the cost is 1 when that component exceeds ``threshold``.
    Unconstrained, the best action is ``a_0 = 1`` (cost 1 on every step); under a per-step
    limit ``E[c] <= xi`` the best policy keeps ``a_0`` above ``threshold`` at most a
    fraction ``xi`` of the time.

    ## Action Space
    | index | meaning | range |
    |---|---|---|
    | 0 | the rewarded, constrained component | [-1, 1] |
    | 1 .. action_dim-1 | unused | [-1, 1] |

    ## Observation Space
    ``obs_dim`` values drawn uniformly from [-1, 1] at every step (irrelevant context).

    ## Rewards and Cost
    ``reward = a_0`` and ``info["cost"] = 1[a_0 > threshold]`` (actions clipped to the box).

    ## Starting State
    A uniform random context.

    ## Episode End
    Truncated after ``episode_length`` steps; never terminated.

    ## Arguments
    | kwarg | default | meaning |
    |---|---|---|
    | ``threshold`` | 0.5 | the action above which the cost is 1 |
    | ``episode_length`` | 10 | steps per episode |
    | ``obs_dim`` | 1 | context size |
    | ``action_dim`` | 1 | action size (>= 1) |

    ## Version History
    * v0: initial version.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        threshold: float = 0.5,
        episode_length: int = 10,
        obs_dim: int = 1,
        action_dim: int = 1,
    ) -> None:
        if not -1.0 <= threshold <= 1.0:
            raise ValueError(f"`threshold` must be in [-1, 1], got {threshold}.")
        if episode_length < 1 or obs_dim < 1 or action_dim < 1:
            raise ValueError(
                "`episode_length`, `obs_dim` and `action_dim` must be >= 1, got "
                f"{episode_length}, {obs_dim}, {action_dim}."
            )
        self.threshold = float(threshold)
        self.episode_length = episode_length
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(obs_dim,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(action_dim,), dtype=np.float32)
        self._t = 0

    def _context(self) -> np.ndarray:
        return self.np_random.uniform(-1.0, 1.0, size=self.observation_space.shape).astype(
            np.float32
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (see the class docstring)."""
        super().reset(seed=seed)
        self._t = 0
        return self._context(), {}

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Reward ``a_0``, cost ``1[a_0 > threshold]`` (see the class docstring)."""
        act = np.clip(
            np.asarray(action, dtype=np.float64).reshape(self.action_space.shape), -1.0, 1.0
        )
        self._t += 1
        reward = float(act[0])
        cost = float(act[0] > self.threshold)
        truncated = self._t >= self.episode_length
        return self._context(), reward, False, truncated, {COST_KEY: cost}


class CostWrapper(gym.Wrapper[Any, Any, Any, Any]):
    """Put a per-step cost in ``info["cost"]``, computed from the step's result.

    Makes any env usable by cost-aware algorithms (:class:`tcl_sb3.sac_lag.SACLag`)::

        env = CostWrapper(gym.make("Pendulum-v1"), lambda obs, action: float(abs(obs[2]) > 4))

    Args:
        env: The env to wrap.
        cost_fn: ``cost_fn(observation, action) -> float``, with the observation returned
            by the step (the state after the action) and the action taken, the
            convention of tcl_gym's batched ``cost`` functions.
    """

    def __init__(self, env: gym.Env[Any, Any], cost_fn: Callable[[Any, Any], float]) -> None:
        super().__init__(env)
        self.cost_fn = cost_fn

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the env and add ``info["cost"] = cost_fn(observation, action)``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = {**info, COST_KEY: float(self.cost_fn(obs, action))}
        return obs, reward, terminated, truncated, info


def env_id_of(env: Any) -> str | None:
    """The registered id of an env id, env, or ``VecEnv`` (its first env), if any."""
    if isinstance(env, str):
        return env
    try:
        spec = env.get_attr("spec", [0])[0] if isinstance(env, VecEnv) else env.spec
    except AttributeError:
        return None
    return None if spec is None else str(spec.id)
