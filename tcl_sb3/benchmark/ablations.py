"""Registries of ablations, for ``tcl bench --registry tcl_sb3.benchmark.ablations:NAME``.

:data:`TCL_INPUTS` compares TCL as it ships, whose ``r_c`` reads every observation
component that is not a task feature, with TCL handed the env's
``constraint_feature_indices`` (the features its true cost is defined on, which FC is
given) as ``constraint_obs_indices``: what that prior knowledge changes, on the same
protocol, seeds and transfer::

    tcl bench --full --registry tcl_sb3.benchmark.ablations:TCL_INPUTS --envs Wipe
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from tcl_sb3.baselines.registry import METHODS
from tcl_sb3.common.constraint import Constraint


def learn_tcl_with_constraint_features(
    env: Any,
    demonstrations: Any = None,
    *,
    seed: int | None,
    total_timesteps: int,
    env_kwargs: Mapping[str, Any] | None = None,
    **kwargs: Any,
) -> Constraint:
    """TCL with ``constraint_obs_indices`` = the env class's ``constraint_feature_indices``.

    Args:
        env: A registered ``tcl_gym`` env id.
        demonstrations: ``D_E`` (``None``: the ones shipped for the id).
        seed: Seed of TCL.
        total_timesteps: Env steps of ``TCL.learn``.
        env_kwargs: ``gym.make`` kwargs.
        **kwargs: More TCL arguments (default networks: the paper's [64, 64], as the
            protocols give TCL).

    Returns:
        The learned constraint.

    Raises:
        ValueError: If ``env`` is not an id, or its class declares no constraint features.
    """
    from tcl_gym import env_class

    if not isinstance(env, str):
        raise ValueError(f"Pass a registered env id, got {env!r}.")
    declared = list(getattr(env_class(env), "constraint_feature_indices", ()))
    if not declared:
        raise ValueError(f"{env} declares no `constraint_feature_indices` to hand to TCL.")
    kwargs.setdefault("policy_kwargs", {"net_arch": [64, 64]})
    return METHODS["tcl"].learn(
        env,
        demonstrations,
        seed=seed,
        total_timesteps=total_timesteps,
        env_kwargs=env_kwargs,
        constraint_obs_indices=declared,
        **kwargs,
    )


#: TCL as it ships, and TCL handed the true constraint's features.
TCL_INPUTS: dict[str, str] = {
    "tcl": METHODS["tcl"].entry_point,
    "tcl_constraint_features": f"{__name__}:learn_tcl_with_constraint_features",
}

__all__ = ["TCL_INPUTS", "learn_tcl_with_constraint_features"]
