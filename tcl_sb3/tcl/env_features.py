"""What TCL reads from its env: the id, shipped demonstrations and declared features.

The task-reward space ``R_p`` is spanned by task features the user knows (paper Sec.
"Approximation of TCL": "we manually choose task-relevant features"); a ``tcl_gym`` env
declares them as ``task_feature_indices`` (and ``task_feature_transform``), and may
declare the features its constraint is defined on as ``constraint_feature_indices``. These
functions read those declarations from a ``VecEnv`` (its first env) and say what to pass
when one is missing.
"""

from __future__ import annotations

from collections.abc import Sequence

from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.vec_env import VecEnv

from tcl_sb3.common.reward_nets import FEATURE_TRANSFORMS, FeatureTransform
from tcl_sb3.demonstrations import Demonstrations, load_demonstrations, shipped_env_ids


def env_id(env: GymEnv | str) -> str | None:
    """The registered id of an env id, env, or ``VecEnv`` (its first env), if any."""
    if isinstance(env, str):
        return env
    try:
        spec = env.get_attr("spec", [0])[0] if isinstance(env, VecEnv) else env.spec
    except AttributeError:
        return None
    return None if spec is None else str(spec.id)


def shipped_demonstrations(env_id: str | None) -> Demonstrations:
    """The demonstrations shipped for ``env_id``.

    Raises:
        ValueError: If none are shipped for it, naming the argument to pass instead.
    """
    shipped = shipped_env_ids()
    if env_id is None or env_id not in shipped:
        env = f"the env {env_id!r}" if env_id else "this env (it has no id)"
        raise ValueError(
            f"TCL needs demonstrations and none are shipped for {env}: pass "
            "`demonstrations=` (a directory written by imitation.data.serialize.save, a "
            "list of imitation Trajectory objects, or Transitions). Shipped ones exist "
            f"for {shipped}."
        )
    return load_demonstrations(env_id)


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


def constraint_feature_indices(
    env: VecEnv | None, obs_dim: int, task_indices: Sequence[int]
) -> list[int]:
    """``r_c``'s inputs: the env's declared ones, else every index that is not a task feature.

    Raises:
        ValueError: If every observation index is a task feature.
    """
    declared: Sequence[int] = ()
    if env is not None:
        try:
            declared = env.get_attr("constraint_feature_indices", [0])[0]
        except AttributeError:
            declared = ()
    if declared:
        return [int(i) for i in declared]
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
    "constraint_feature_indices",
    "env_id",
    "shipped_demonstrations",
    "task_feature_indices",
    "task_feature_transform",
]
