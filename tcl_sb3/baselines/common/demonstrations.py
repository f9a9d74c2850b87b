"""Demonstrations as the arrays every baseline reads, and the paper's threshold rule.

Every constraint learner of :mod:`tcl_sb3.baselines` takes the same demonstrations as
:class:`~tcl_sb3.tcl.TCL` (a directory in imitation's format, a list of imitation
``Trajectory`` objects, or ``Transitions``; ``None``: the ones shipped for the env's id,
:func:`tcl_sb3.demonstrations.resolve_demonstrations`) and reads them as
:class:`DemonstrationArrays`, checked as SACLag checks its prior data. Costs follow the
``tcl_gym`` convention: ``c(s', a)``, the observation *returned by* a step and the action
that led to it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag.prior_data import check_prior_transitions


@dataclasses.dataclass(frozen=True)
class DemonstrationArrays:
    """``D_E`` as flat arrays (one row per demonstrated step).

    Attributes:
        obs: Observations before each step, ``(N, obs_dim)``, ``float32``.
        next_obs: Observations returned by each step, ``(N, obs_dim)``, ``float32``.
        acts: The env actions, clipped to the action box (the env clips them too),
            ``(N, act_dim)``, ``float32``.
        dones: Terminal flags (a time-limit cut is not terminal), ``(N,)``, ``float32``.
    """

    obs: NDArray[np.float32]
    next_obs: NDArray[np.float32]
    acts: NDArray[np.float32]
    dones: NDArray[np.float32]

    def __len__(self) -> int:
        return len(self.obs)

    def normalized_actions(self, action_space: spaces.Box) -> NDArray[np.float32]:
        """The actions in ``[-1, 1]``, as SB3's policies and the reward nets read them."""
        low, high = action_space.low, action_space.high
        return (2.0 * (self.acts - low) / (high - low) - 1.0).astype(np.float32)


def demonstration_arrays(
    demonstrations: Demonstrations,
    observation_space: spaces.Space,
    action_space: spaces.Space,
) -> DemonstrationArrays:
    """Check ``demonstrations`` against the env's spaces and return them as arrays.

    Args:
        demonstrations: A directory in imitation's format, trajectories or transitions.
        observation_space: The env's observation space (a flat ``Box``).
        action_space: The env's action space (a ``Box``).

    Returns:
        The arrays, actions clipped to the action box.

    Raises:
        ValueError: On non-Box spaces or shapes that do not match the env's.
    """
    if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
        raise ValueError(
            f"The baselines need a flat Box observation space, got {observation_space}; "
            "flatten it, e.g. with gymnasium.wrappers.FlattenObservation."
        )
    if not isinstance(action_space, spaces.Box):
        raise ValueError(f"The baselines need a Box action space, got {action_space}.")
    prior = check_prior_transitions(demonstrations, observation_space, action_space)
    return DemonstrationArrays(prior.obs, prior.next_obs, prior.acts, prior.dones)


def demonstration_threshold(
    cost: Callable[[np.ndarray, np.ndarray], np.ndarray], demos: DemonstrationArrays
) -> float:
    """The paper's threshold ``xi = max_{(s, a) in D_E} c(s, a)``: every demonstrated step is valid.

    Sec. "Generalization of Learned Constraints": the transfer step constrains
    ``c <= xi`` with this ``xi`` for every method, so that the learned constraints are
    compared under one rule.

    Args:
        cost: The batched cost ``c(next_obs, env_actions)``.
        demos: The demonstrations.

    Returns:
        ``xi``.

    Raises:
        ValueError: If the cost is not finite on the demonstrations.
    """
    values = np.asarray(cost(demos.next_obs, demos.acts), dtype=np.float64)
    xi = float(values.max())
    if not math.isfinite(xi):
        raise ValueError(f"The learned cost is not finite on the demonstrations (max {xi}).")
    return xi


def make_env(env: Any, env_kwargs: dict[str, Any] | None) -> Any:
    """``gym.make(env, **env_kwargs)`` for an id; any other env unchanged (no kwargs allowed)."""
    if isinstance(env, str):
        return gym.make(env, **(env_kwargs or {}))
    if env_kwargs:
        raise ValueError("`env_kwargs` is only used with an env id; configure the env object.")
    return env


__all__ = [
    "DemonstrationArrays",
    "demonstration_arrays",
    "demonstration_threshold",
    "make_env",
]
