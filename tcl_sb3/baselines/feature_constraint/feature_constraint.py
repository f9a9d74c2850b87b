"""Feature-Constraint (FC): the feature-range conjunction of CBN-IRL (Park et al. 2020).

Park, D., Noseworthy, M., Paul, R., Roy, S. and Roy, N. "Inferring Task Goals and
Constraints using Bayesian Nonparametric Inverse Reinforcement Learning", CoRL 2019 /
PMLR 100, 2020. CBN-IRL constrains each sub-task by a conjunction of feature-wise
constraints that keep the current features inside the range observed in the
demonstrations; the TCL paper (Sec. "Baseline Methods") uses that distribution-based
learner as the FC baseline:

    l_k = min_{s' in D_E} f_k(s'),   u_k = max_{s' in D_E} f_k(s')
    c(s', a) = 1[ exists k : f_k(s') < l_k or f_k(s') > u_k ]       (the conjunction's violation)

with ``xi = 0`` (every demonstrated step has ``c = 0``). There is nothing to optimise and
no env interaction: the constraint is read off the demonstrations. It needs no task reward.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from tcl_sb3.baselines.common.demonstrations import (
    DemonstrationArrays,
    demonstration_arrays,
)
from tcl_sb3.common.checks import check_int_sequence, check_non_negative
from tcl_sb3.common.envs import env_id_of
from tcl_sb3.common.feature_constraint import FeatureConstraint, check_feature_indices
from tcl_sb3.demonstrations import Demonstrations, resolve_demonstrations


def demonstrated_ranges(
    demonstrations: Demonstrations | DemonstrationArrays,
    observation_space: spaces.Box,
    action_space: spaces.Box,
    *,
    obs_indices: Sequence[int],
    action_indices: Sequence[int] = (),
    margin: float = 0.0,
    description: str = "",
) -> FeatureConstraint:
    """The ranges observed in the demonstrations (CBN-IRL's feature constraints).

    ``[l_k, u_k]`` is the min and max of feature ``k`` over the demonstrations'
    next observations (and actions), widened by ``margin * (u_k - l_k)`` on each side.

    Args:
        demonstrations: ``D_E`` (any form :func:`tcl_sb3.demonstrations.as_transitions`
            reads, or arrays already checked).
        observation_space: The env's observation space.
        action_space: The env's action space.
        obs_indices: The constrained observation components.
        action_indices: The constrained action components.
        margin: Relative widening of each range (``>= 0``; 0 keeps the observed one).
        description: Free text stored with the file.

    Returns:
        The constraint.

    Raises:
        ValueError: On a negative or non-finite margin, or bad indices (and see
            :class:`~tcl_sb3.common.feature_constraint.FeatureConstraint`).
    """
    check_non_negative(margin=margin)
    demos = (
        demonstrations
        if isinstance(demonstrations, DemonstrationArrays)
        else demonstration_arrays(demonstrations, observation_space, action_space)
    )
    obs_dim = int(observation_space.shape[0])
    obs_idx = check_feature_indices(obs_indices, obs_dim, "obs_indices")
    act_idx = check_feature_indices(action_indices, int(action_space.shape[0]), "action_indices")
    features = np.concatenate([demos.next_obs[:, obs_idx], demos.acts[:, act_idx]], axis=1).astype(
        np.float64
    )
    low, high = features.min(axis=0), features.max(axis=0)
    width = high - low
    return FeatureConstraint(
        obs_idx,
        low - margin * width,
        high + margin * width,
        observation_dim=obs_dim,
        action_low=action_space.low,
        action_high=action_space.high,
        action_indices=act_idx,
        description=description,
    )


def default_feature_indices(env: Any, observation_dim: int) -> list[int]:
    """The constraint-relevant observation components of an env.

    The env's ``constraint_feature_indices`` if it declares them; otherwise every
    component that is not a task feature (``task_feature_indices``, what spans the task
    reward ``R_p``); otherwise the whole observation.

    Args:
        env: The env (or ``VecEnv``), or ``None``.
        observation_dim: Size of an observation.

    Returns:
        The indices.
    """
    for name in ("constraint_feature_indices", "task_feature_indices"):
        indices = _env_attr(env, name)
        if indices is None or len(indices) == 0:
            continue
        if name == "constraint_feature_indices":
            return [int(i) for i in indices]
        task = {int(i) for i in indices}
        rest = [i for i in range(observation_dim) if i not in task]
        if rest:
            return rest
    return list(range(observation_dim))


def _env_attr(env: Any, name: str) -> Any:
    if env is None:
        return None
    try:
        if hasattr(env, "get_attr"):  # a VecEnv
            return env.get_attr(name, [0])[0]
        return getattr(env.unwrapped, name)
    except AttributeError:
        return None


def learn_feature_constraint(
    env: Any,
    demonstrations: Demonstrations | None = None,
    *,
    obs_indices: Sequence[int] | None = None,
    action_indices: Sequence[int] = (),
    margin: float = 0.0,
) -> FeatureConstraint:
    """FC from an env (or its id) and demonstrations (``None``: the shipped ones).

    Args:
        env: The demonstrations' env, or its id.
        demonstrations: ``D_E``; ``None``: the demonstrations shipped for the env's id.
        obs_indices: The constrained observation components; ``None``:
            :func:`default_feature_indices` (for ``TCL/WallFollow-v0``: ``d_wall``).
        action_indices: The constrained action components (default none).
        margin: Relative widening of each observed range.

    Returns:
        The constraint.
    """
    import gymnasium as gym

    # checked before an env is made or demonstrations are read
    check_non_negative(margin=margin)
    if obs_indices is not None:
        obs_indices = check_int_sequence("obs_indices", obs_indices, minimum=0)
    action_indices = check_int_sequence("action_indices", action_indices, minimum=0)
    env_obj = gym.make(env) if isinstance(env, str) else env
    observation_space, action_space = env_obj.observation_space, env_obj.action_space
    if not isinstance(observation_space, spaces.Box) or not isinstance(action_space, spaces.Box):
        raise ValueError(
            f"FC needs Box observation and action spaces, got {observation_space} and "
            f"{action_space}."
        )
    demos = resolve_demonstrations(demonstrations, env_id_of(env_obj), "FC")
    indices = (
        default_feature_indices(env_obj, int(observation_space.shape[0]))
        if obs_indices is None
        else list(obs_indices)
    )
    env_id = env_id_of(env_obj)
    constraint = demonstrated_ranges(
        demos,
        observation_space,
        action_space,
        obs_indices=indices,
        action_indices=action_indices,
        margin=margin,
        description=(
            f"FC (CBN-IRL feature ranges) on {env_id or 'an env'}: observation features "
            f"{indices}, action features {list(action_indices)}, margin {margin}"
        ),
    )
    if isinstance(env, str):
        env_obj.close()
    return constraint


__all__ = [
    "FeatureConstraint",
    "default_feature_indices",
    "demonstrated_ranges",
    "learn_feature_constraint",
]
