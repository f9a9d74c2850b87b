"""The TCL-inputs ablation hands TCL the env's declared constraint features, and only then."""

from __future__ import annotations

from typing import Any

import pytest

from tcl_sb3.baselines import registry
from tcl_sb3.benchmark.ablations import TCL_INPUTS, learn_tcl_with_constraint_features
from tcl_sb3.benchmark.methods import load_registry
from tcl_sb3.common.entry_points import resolve_entry_point


def test_registry_loads_and_names_both_variants() -> None:
    loaded = load_registry("tcl_sb3.benchmark.ablations:TCL_INPUTS")
    assert loaded == TCL_INPUTS
    assert resolve_entry_point(loaded["tcl_constraint_features"]) is (
        learn_tcl_with_constraint_features
    )


def test_the_declared_features_reach_tcl(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[dict[str, Any]] = []

    def fake_learn(self: Any, env: Any, demonstrations: Any = None, **kwargs: Any) -> str:
        calls.append({"name": self.name, "env": env, **kwargs})
        return "constraint"

    monkeypatch.setattr(registry.MethodSpec, "learn", fake_learn)
    out = learn_tcl_with_constraint_features("TCL/Wipe-v0", seed=1, total_timesteps=10)
    assert out == "constraint"
    (call,) = calls
    assert call["name"] == "tcl" and call["constraint_obs_indices"] == [4]
    assert call["policy_kwargs"] == {"net_arch": [64, 64]}
    with pytest.raises(ValueError, match="env id"):
        learn_tcl_with_constraint_features(object(), seed=1, total_timesteps=10)
