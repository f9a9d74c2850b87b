"""What TCL reads from its env: the features it declares.

The task-reward space ``R_p`` is spanned by task features the user knows (paper Sec.
"Approximation of TCL": "we manually choose task-relevant features"); a ``tcl_gym`` env
declares them as ``task_feature_indices`` (and ``task_feature_transform``). These functions
read those declarations from a ``VecEnv`` (its first env) and say what to pass when one is
missing. Nothing about the constraint is read: an env's ``constraint_feature_indices``
(the features its true cost is defined on) is FC's input, never TCL's, unless a user passes
it as ``constraint_obs_indices``.
"""

from __future__ import annotations

from collections.abc import Sequence

from stable_baselines3.common.vec_env import VecEnv

from tcl_sb3.common.reward_nets import FEATURE_TRANSFORMS, FeatureTransform


def task_feature_indices(env: VecEnv | None) -> list[int]:
    """The env's declared ``task_feature_indices``.

    Raises:
        ValueError: If there is no env, it declares none, or they are empty.
    """
    message = (
        "TCL needs the task features that span the task-reward space R_p: pass "
        "`task_feature_indices=[...]` (the observation indices r_p may read, e.g. the "
        "displacement from the goal)"
    )
    if env is None:
        raise ValueError(f"{message}; there is no env to read them from.")
    try:
        indices = env.get_attr("task_feature_indices", [0])[0]
    except AttributeError:
        raise ValueError(f"{message}; the env declares no `task_feature_indices`.") from None
    if not indices:
        raise ValueError(f"{message}; the env's `task_feature_indices` is empty.")
    return [int(i) for i in indices]


def constraint_inputs(obs_dim: int, task_indices: Sequence[int]) -> list[int]:
    """``r_c``'s default inputs: every observation index that is not a task feature.

    Args:
        obs_dim: Size of an observation.
        task_indices: The task features' indices (the inputs of ``r_p``).

    Returns:
        The other indices, in order.

    Raises:
        ValueError: If every observation index is a task feature.
    """
    task = set(task_indices)
    rest = [i for i in range(obs_dim) if i not in task]
    if not rest:
        raise ValueError(
            "The additive reward structure needs inputs for r_c: every observation index "
            "is a task feature. Pass `constraint_obs_indices=[...]` or use "
            "`reward_learning=RewardLearningConfig(structure='residual')`."
        )
    return rest


def task_feature_transform(env: VecEnv | None) -> FeatureTransform:
    """The env's declared transform of its task features (``"none"`` if it has none).

    Raises:
        ValueError: If the env declares an unknown transform.
    """
    if env is None:
        return "none"
    try:
        transform = env.get_attr("task_feature_transform", [0])[0]
    except AttributeError:
        return "none"
    if transform not in FEATURE_TRANSFORMS:
        raise ValueError(
            f"The env declares task_feature_transform={transform!r}; valid ones are "
            f"{FEATURE_TRANSFORMS}. Pass `RewardLearningConfig(task_feature_transform=...)`."
        )
    return transform


__all__ = [
    "constraint_inputs",
    "task_feature_indices",
    "task_feature_transform",
]
