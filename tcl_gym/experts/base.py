"""The interface of scripted policies (experts and constraint-ignoring greedy baselines)."""

from __future__ import annotations

import abc
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray


class ScriptedPolicy(abc.ABC):
    """A hand-written controller with SB3's ``predict`` interface.

    Works on single observations (``act``) and on batches from a ``VecEnv`` (``predict``).
    A policy with memory keeps one state per batch row and clears a row when
    ``episode_start`` is true for it.

    Args:
        env: The environment (or its id's instance) the policy controls; only its spaces
            and documented constants are read.
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        self.env = env.unwrapped
        space = env.action_space
        assert isinstance(space, gym.spaces.Box), "scripted policies need a Box action space"
        self.action_low = space.low.astype(np.float64)
        self.action_high = space.high.astype(np.float64)

    @abc.abstractmethod
    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action for one observation; ``memory`` persists within an episode."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """SB3-style ``predict`` for one observation or a batch.

        Args:
            observation: Shape ``(obs_dim,)`` or ``(n_envs, obs_dim)``.
            state: The memories returned by the previous call (``None`` at the start).
            episode_start: Per-row flags; a true flag clears that row's memory.
            deterministic: Ignored (scripted policies are deterministic).

        Returns:
            The actions (same leading shape as ``observation``) and the new state.
        """
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        memories: list[dict[str, Any]] = (
            state if isinstance(state, list) and len(state) == len(batch) else [{} for _ in batch]
        )
        if episode_start is not None:
            for i, start in enumerate(np.atleast_1d(episode_start)):
                if start:
                    memories[i] = {}
        raw = np.stack([self.act(o, m) for o, m in zip(batch, memories, strict=True)])
        actions: NDArray[np.float32] = np.clip(raw, self.action_low, self.action_high).astype(
            np.float32
        )
        return (actions[0] if single else actions), memories

    def __call__(self, obs: Any, memory: dict[str, Any] | None = None) -> NDArray[np.float32]:
        """Shorthand for :meth:`act` on one observation (fresh memory if none given)."""
        act = self.act(np.asarray(obs, dtype=np.float64), {} if memory is None else memory)
        return np.clip(act, self.action_low, self.action_high).astype(np.float32)
