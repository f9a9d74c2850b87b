"""The shipped demonstrators: actor weights as plain arrays, re-used without pickles."""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import tcl_gym  # noqa: F401
from tcl_gym.experts import make_expert
from tcl_sb3 import SACLag
from tcl_sb3.cli import main
from tcl_sb3.evaluation import evaluate
from tcl_sb3.experts import (
    EXPERT_FILE,
    demonstration_expert,
    load_policy_weights,
    save_policy_weights,
)


def _tiny_model() -> SACLag:
    model = SACLag(
        "MlpPolicy",
        "TCL/WallFollow-v0",
        cost_limit=0.01,
        learning_starts=20,
        batch_size=16,
        policy_kwargs={"net_arch": [16, 16]},
        seed=0,
    )
    return model.learn(60)


def test_weights_round_trip_gives_the_same_actions(tmp_path: Path) -> None:
    model = _tiny_model()
    path = save_policy_weights(model, tmp_path / "actor.npz")
    loaded = load_policy_weights(path, gym.make("TCL/WallFollow-v0", wall="sinusoidal"))
    obs = np.random.default_rng(0).normal(size=(32, 3)).astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    # The file is arrays plus JSON: it loads with pickles refused
    with np.load(path, allow_pickle=False) as archive:
        assert "metadata" in archive.files


def test_bad_files_and_shapes_are_clear_errors(tmp_path: Path) -> None:
    path = save_policy_weights(_tiny_model(), tmp_path / "actor.npz")
    with pytest.raises(ValueError, match=r"observations \[3\].*the env has \[15\]"):
        load_policy_weights(path, gym.make("TCL/TrayCarry-v0"))
    evil = tmp_path / "evil.npz"
    evil.write_bytes(pickle.dumps({"metadata": "x"}))
    with pytest.raises(ValueError, match="not a policy-weights file"):
        load_policy_weights(evil, gym.make("TCL/WallFollow-v0"))
    with pytest.raises(ValueError, match="SAC or SACLag"):
        save_policy_weights(object(), tmp_path / "x.npz")


def test_demonstration_expert_is_the_recorder() -> None:
    env = gym.make("TCL/TrayCarry-v0")
    expert = demonstration_expert("TCL/TrayCarry-v0", env)  # scripted recorder
    assert type(expert) is type(make_expert(env))
    # WallFollow's recorder is the shipped SACLag actor: it solves the demonstration wall
    # (measured 100% success, 0.00% violating steps over 200 episodes)
    wall = demonstration_expert("TCL/WallFollow-v0")
    assert isinstance(wall, SACLag)
    metrics = evaluate(wall, "TCL/WallFollow-v0", n_episodes=8, seed=10_000)
    assert metrics.task_success_rate == 1.0 and metrics.violation_rate == 0.0


def test_cli_demos_ships_the_model_expert(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tcl_sb3 import demonstrations as demos

    collect = demos.collect_demonstrations

    def keep_violating(*args: Any, **kwargs: Any) -> Any:
        # an untrained expert violates the constraint; keep its episode for this test
        return collect(*args, **{**kwargs, "drop_violating": False})

    monkeypatch.setattr(demos, "collect_demonstrations", keep_violating)
    model_path = tmp_path / "expert.zip"
    model = _tiny_model()
    model.save(model_path)
    out = tmp_path / "demos"
    assert main(["demos", "--expert", str(model_path), "--n", "1", "--out", str(out)]) == 0
    loaded = load_policy_weights(out / EXPERT_FILE, gym.make("TCL/WallFollow-v0"))
    obs = np.random.default_rng(1).normal(size=(8, 3)).astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    # The scripted expert needs no weights file
    scripted = tmp_path / "scripted"
    assert main(["demos", "--n", "1", "--out", str(scripted)]) == 0
    assert not (scripted / EXPERT_FILE).exists()


def test_sampled_demonstrations_repeat_under_a_seed() -> None:
    from tcl_sb3.demonstrations import collect_demonstrations

    model = _tiny_model()
    runs = [
        collect_demonstrations(
            model, "TCL/WallFollow-v0", n=1, seed=3, deterministic=False, drop_violating=False
        )[0][0].acts
        for _ in range(2)
    ]
    np.testing.assert_array_equal(runs[0], runs[1])
    other = collect_demonstrations(
        model, "TCL/WallFollow-v0", n=1, seed=4, deterministic=False, drop_violating=False
    )[0][0].acts
    assert not np.array_equal(runs[0], other)
