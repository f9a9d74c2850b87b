r"""Baselines restricted to the env's constraint features, for ``tcl bench --registry``.

TCL's ``r_c`` and FC read the env's declared ``constraint_feature_indices`` (WallFollow:
``d_wall``) by default, GC, AC, ICL-Soft and ICRL the whole observation. This registry
gives them the same input, to separate the method from its input::

    PYTHONPATH=benchmarks tcl bench --full --envs WallFollow --seeds 0 \
        --registry registry_constraint_features:REGISTRY --methods gc_features \
        --learn-timesteps 10000 --transfer-timesteps 60000 --episodes 100 \
        --out runs/bench_wall
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

import tcl_gym  # noqa: F401  (registers the TCL/ ids)
from tcl_sb3.baselines import registry
from tcl_sb3.baselines.feature_constraint.feature_constraint import default_feature_indices
from tcl_sb3.benchmark.protocol import FULL


def _feature_indices(env: Any) -> list[int]:
    # the same components FC reads (its default), so the variants share FC's input
    env_obj = gym.make(env) if isinstance(env, str) else env
    return default_feature_indices(env_obj, int(env_obj.observation_space.shape[0]))


def _with_protocol_kwargs(method: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    # the protocol's method_kwargs are keyed by name: give the variant the original's nets
    return {**FULL.method_kwargs.get(method, {}), **kwargs}


def learn_gc_features(env: Any, demonstrations: Any = None, **kwargs: Any) -> Any:
    """GC whose discriminator reads ``(s'[features], a)``."""
    kwargs = _with_protocol_kwargs("gc", kwargs)
    return registry.learn_gc(
        env, demonstrations, reward_obs_indices=_feature_indices(env), **kwargs
    )


def learn_ac_features(env: Any, demonstrations: Any = None, **kwargs: Any) -> Any:
    """AC whose ``g_theta`` reads ``s'[features]``."""
    kwargs = _with_protocol_kwargs("ac", kwargs)
    return registry.learn_ac(
        env, demonstrations, reward_obs_indices=_feature_indices(env), **kwargs
    )


def learn_icl_soft_features(env: Any, demonstrations: Any = None, **kwargs: Any) -> Any:
    """ICL-Soft whose constraint net reads ``(s'[features], a)``."""
    kwargs = _with_protocol_kwargs("icl_soft", kwargs)
    return registry.learn_icl_soft(
        env, demonstrations, constraint_obs_indices=_feature_indices(env), **kwargs
    )


def learn_icrl_features(env: Any, demonstrations: Any = None, **kwargs: Any) -> Any:
    """ICRL whose feasibility net reads ``(s'[features], a)``."""
    kwargs = _with_protocol_kwargs("icrl", kwargs)
    return registry.learn_icrl(
        env, demonstrations, constraint_obs_indices=_feature_indices(env), **kwargs
    )


REGISTRY = {
    "gc_features": learn_gc_features,
    "ac_features": learn_ac_features,
    "icl_soft_features": learn_icl_soft_features,
    "icrl_features": learn_icrl_features,
}
