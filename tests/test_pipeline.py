"""The main job (``tcl demo`` / :func:`tcl_sb3.pipeline.run_pipeline`) on tiny budgets."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tcl_sb3.cli import main
from tcl_sb3.common.constraint import LearnedConstraint
from tcl_sb3.pipeline import PipelineConfig, constraint_samples, run_pipeline


def test_pipeline_end_to_end(tmp_path: Path) -> None:
    config = PipelineConfig(
        tcl_steps=150,
        transfer_steps=150,
        episodes=3,
        workers=1,
        out=tmp_path,
        progress=False,
    )
    summary = run_pipeline(config)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["policies"].keys() == summary["policies"].keys()
    assert set(summary["policies"]) == {
        "TCL transfer (SACLag + learned constraint)",
        "demonstration expert (unchanged)",
        "SAC (no constraint)",
    }
    for metrics in summary["policies"].values():
        assert metrics["episodes"] == 3 and 0.0 <= metrics["violation_rate"] <= 1.0
    # The shipped demonstrator reaches the goal on the novel walls (measured: 100% of 100)
    assert summary["policies"]["demonstration expert (unchanged)"]["goal_completion_rate"] == 1.0
    constraint = LearnedConstraint.load(tmp_path / "constraint.npz")
    assert constraint.threshold == pytest.approx(summary["constraint"]["threshold"])
    assert (tmp_path / "constraint.png").stat().st_size > 10_000
    assert (tmp_path / "transfer_policy.zip").exists() and (tmp_path / "sac_policy.zip").exists()
    assert summary["config"]["cost_mode"] == "indicator"  # the default transfer cost
    assert set(summary["correlations"]) >= {
        "corr(r_E, r_c)",
        "corr(-c_E, r_c)",
        "corr(r_E, -1[c > xi])",
        "corr(-c_E, -1[c > xi])",
    }


def test_constraint_samples_carry_the_true_cost(tmp_path: Path) -> None:
    class Up:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):  # type: ignore[no-untyped-def]
            return np.array([0.0, 1.0], dtype=np.float32), state

    class Zero:
        threshold = 0.0

        def cost(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
            return np.zeros(len(obs))

    samples = constraint_samples(Zero(), "TCL/WallFollow-v0", {}, {"up": Up()}, episodes=1)
    # Moving straight up leaves the band above the wall: d_wall grows past 0.15
    d_wall = samples["obs"][:, 2]
    np.testing.assert_array_equal(samples["true_cost"], ((d_wall < 0.1) | (d_wall > 0.15)) * 1.0)
    # (the workspace stops the agent at its top edge)
    assert np.all(np.diff(d_wall) >= 0) and samples["true_cost"][-1] == 1.0
    assert len(d_wall) == 100 and np.all(samples["source"] == 0)


def test_cli_demo_rejects_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--env", "TCL/Nope-v0", "--out", str(tmp_path)]) == 2
    assert "unknown env" in capsys.readouterr().err
    assert main(["demo", "--scenario", "moon", "--out", str(tmp_path)]) == 2
    assert "choose one of" in capsys.readouterr().err
    assert main(["demo", "--tcl-steps", "0", "--out", str(tmp_path)]) == 2
    assert "tcl_steps must be >= 1" in capsys.readouterr().err
    assert main(["demo", "--demo-ratio", "1.5", "--out", str(tmp_path)]) == 2
    assert main(["demo", "--cost-mode", "soft", "--out", str(tmp_path)]) == 2
    assert "cost_mode must be one of" in capsys.readouterr().err
    assert main(["demo", "--mirror-demonstrations", "--out", str(tmp_path)]) == 2
    assert "declares no mirror symmetry" in capsys.readouterr().err


def test_mirrored_demonstrations_reach_the_transfer_learners(tmp_path: Path) -> None:
    from tcl_sb3.pipeline import _train_and_evaluate

    job = {
        "kind": "sac",
        "env_id": "TCL/TrayCarry-v0",
        "env_kwargs": {"object": "T", "start_goal": "random"},
        "seed": 0,
        "steps": 5,
        "episodes": 1,
        "eval_seed": 10_000,
        "demonstration_ratio": 0.25,
        "net_arch": [8],
        "out": str(tmp_path),
    }
    from tcl_sb3.sac_lag import SACLag

    # (both save to the same path: load each before the next run)
    plain = SACLag.load(_train_and_evaluate(job)["model"])
    mirrored = SACLag.load(_train_and_evaluate({**job, "mirror_demonstrations": True})["model"])
    assert plain._demo_obs is not None and mirrored._demo_obs is not None
    assert len(mirrored._demo_obs) == 2 * len(plain._demo_obs) == 2 * 3200


def test_an_env_without_the_declarations_is_a_value_error() -> None:
    import gymnasium as gym

    from tcl_gym.experts import make_expert
    from tcl_sb3.benchmark.protocol import EnvProtocol
    from tcl_sb3.pipeline import constraint_variable

    env_id = "Test/Undeclared-v0"
    gym.register(env_id, entry_point="tcl_sb3.common.envs:ActionThresholdEnv")
    try:
        with pytest.raises(ValueError, match="constraint_variable_name"):
            constraint_variable(env_id)
        with pytest.raises(ValueError, match="test_scenarios"):
            EnvProtocol.of(env_id, episodes=1)
        with pytest.raises(ValueError, match="scripted_expert"):
            make_expert(gym.make(env_id))
    finally:
        gym.registry.pop(env_id)
    # The paper's envs declare all three
    name, variable = constraint_variable("TCL/TrayCarry-v0")
    obs = np.zeros((2, 15))
    obs[:, 10], obs[:, 11] = np.sin(np.radians(20.0)), np.cos(np.radians(20.0))
    assert name == "object tilt (deg)" and np.allclose(variable(obs), 20.0)
    assert EnvProtocol.of("TCL/WallFollow-v0", episodes=1).scenarios == ("sinusoidal",)


@pytest.mark.parametrize("scenario", ["T-random", "L-random"])
def test_the_panda_tray_carry_pipeline_is_configured(scenario: str) -> None:
    pytest.importorskip("mujoco")
    pytest.importorskip("gymnasium_robotics")
    import gymnasium as gym

    from tcl_sb3.experts import demonstration_expert
    from tcl_sb3.pipeline import PipelineConfig, constraint_variable

    config = PipelineConfig(env_id="TCL/PandaTrayCarry-v0", scenario=scenario)
    config.validate()  # shipped demonstrations, the figure's variable, the scenario
    assert constraint_variable(config.env_id)[0] == "object tilt (deg)"
    env = gym.make(config.env_id, **config.env_kwargs)
    assert env.unwrapped.object_shape.name == scenario.split("-")[0]
    # The reference that recorded the demonstrations is the scripted Panda expert
    expert = demonstration_expert(config.env_id, env)
    assert type(expert).__name__ == "PandaTrayCarryExpert"
