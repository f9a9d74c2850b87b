"""The ``tcl`` command line: every user error of every subcommand is one line, ``error: ...``,
with exit status 2, found before any work starts (no recording, training or benchmark job).
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import pytest

from tcl_sb3.cli import main

ROOT = Path(__file__).resolve().parents[1]
REGISTRY = ["--registry", "tests.test_benchmark:REGISTRY"]


def assert_usage_error(code: int, err: str, *fragments: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for fragment in fragments:
        assert fragment in lines[0], err


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any training, recording or benchmark run fails the test: errors come first."""
    from tcl_sb3 import demonstrations, pipeline
    from tcl_sb3.benchmark import runner

    def forbidden(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("work started before the options were checked")

    monkeypatch.setattr(pipeline, "run_pipeline", forbidden)
    monkeypatch.setattr(demonstrations, "collect_demonstrations", forbidden)
    monkeypatch.setattr(runner, "run_benchmark", forbidden)


def bad_outs(tmp_path: Path) -> list[tuple[str, str]]:
    """(--out value, expected fragment): a file, a folder under a file, an unwritable path."""
    a_file = tmp_path / "notes.txt"
    a_file.write_text("keep me")
    cases = [(str(a_file), "is not a folder"), (str(a_file / "sub"), "is a file")]
    if sys.platform.startswith("linux"):
        cases.append(("/proc/tcl-cli-test/out", "cannot be written"))  # even for root
    if hasattr(os, "geteuid") and os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        cases.append((str(locked / "out"), "cannot be written"))
    return cases


@pytest.mark.parametrize("command", ["demo", "demos", "bench"])
def test_an_output_folder_that_cannot_be_written_is_a_usage_error(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], no_work: None
) -> None:
    extra = REGISTRY if command == "bench" else []
    for out, fragment in bad_outs(tmp_path):
        code = main([command, *extra, "--out", out])
        assert_usage_error(code, capsys.readouterr().err, "--out", fragment)
    assert (tmp_path / "notes.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) in (["notes.txt"], ["locked", "notes.txt"])


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["demo", "--seed", "-1"], "seed must be in [0, 2**32 - 1], got -1"),
        (["demo", "--seed", str(2**32)], "seed must be in [0, 2**32 - 1]"),
        (["demo", "--seed", "x"], "argument --seed: invalid int value: 'x'"),
        (["demo", "--episodes", "0"], "episodes must be >= 1"),
        (["demo", "--workers", "0"], "workers must be >= 1"),
        (["demo", "--transfer-steps", "-5"], "transfer_steps must be >= 1"),
        (["demo", "--env", "TCL/Nope-v0"], "unknown env 'TCL/Nope-v0'"),
        (["demo", "--scenario", "moon"], "unknown scenario 'moon'"),
        (["demo", "--cost-mode", "soft"], "cost_mode must be one of"),
        (["demo", "--demo-ratio", "1.5"], "demonstration_ratio must be in [0, 1)"),
        (["demo", "--bogus"], "unrecognized arguments: --bogus"),
        (["demos", "--seed", "-1"], "--seed must be in [0, 2**32 - 1], got -1"),
        (["demos", "--n", "0"], "--n must be >= 1, got 0"),
        (["demos", "--n", "two"], "argument --n: invalid int value"),
        (["demos", "--env", "TCL/Nope-v0"], "unknown --env 'TCL/Nope-v0'"),
        (["demos", "--scenario", "moon"], "unknown --scenario 'moon'"),
        (["demos", "--expert", "missing.zip"], "neither 'scripted' nor an existing model"),
        (["bench", *REGISTRY, "--seeds", "-1"], "--seeds must be in [0, 2**32 - 1]"),
        (["bench", *REGISTRY, "--seeds", "0,0"], "--seeds must list distinct integers"),
        (["bench", *REGISTRY, "--episodes", "0"], "--episodes must be >= 1"),
        (["bench", *REGISTRY, "--learn-timesteps", "0"], "--learn-timesteps must be >= 1"),
        (["bench", *REGISTRY, "--workers", "-2"], "--workers must be >= 1"),
        (["bench", *REGISTRY, "--methods", "nope"], "Unknown method 'nope'"),
        (["bench", *REGISTRY, "--envs", "Moon"], "unknown env 'Moon'"),
        (["bench", *REGISTRY, "--backend", "spark"], "Unknown backend 'spark'"),
        (["bench", "--registry", "nope_module:X"], "cannot import"),
        (["bench", *REGISTRY, "--episodes", "many"], "argument --episodes: invalid int value"),
        (["bench", *REGISTRY, "--backend", "ray", "--ray-address", "auto", "--workers", "2"],
         "--workers sets the CPUs of a local Ray"),
    ],
)  # fmt: skip
def test_user_errors_are_one_line_with_status_2(
    argv: list[str],
    fragment: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    no_work: None,
) -> None:
    code = main([*argv, "--out", str(tmp_path / "out")])
    assert_usage_error(code, capsys.readouterr().err, fragment)
    assert not (tmp_path / "out").exists()  # nothing was created


@pytest.mark.parametrize(
    ("env_id", "scenario"),
    [
        ("TCL/WallFollow-v0", "sinusoidal"),
        ("TCL/TrayCarry-v0", "T-random"),
        ("TCL/Wipe-v0", "sinusoidal"),
        ("TCL/PandaTrayCarry-v0", "T-random"),
    ],
)
def test_demo_defaults_to_the_envs_declared_novel_scenario(
    env_id: str, scenario: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tcl_sb3 import pipeline

    seen: list[Any] = []

    def record(config: Any, *args: Any) -> Any:
        seen.append(config)
        raise SystemExit(0)

    monkeypatch.setattr(pipeline, "run_pipeline", record)
    with pytest.raises(SystemExit):
        main(["demo", "--env", env_id, "--out", str(tmp_path / "out")])
    assert [c.scenario for c in seen] == [scenario]


def test_demo_without_a_declared_scenario_asks_for_one(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    no_work: None,
) -> None:
    from tcl_gym.envs.wall_follow import WallFollowEnv

    monkeypatch.setattr(WallFollowEnv, "trajectory_scenario", None)
    code = main(["demo", "--out", str(tmp_path / "out")])
    assert_usage_error(code, capsys.readouterr().err, "declares no default novel scenario")


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [([], "the following arguments are required: command"), (["train"], "invalid choice")],
)
def test_a_missing_or_unknown_subcommand_is_one_line(
    argv: list[str], fragment: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert_usage_error(main(argv), capsys.readouterr().err, fragment)


def test_demos_errors_come_before_recording(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_work: None
) -> None:
    # A model file that does not load
    broken = tmp_path / "model.zip"
    with zipfile.ZipFile(broken, "w") as archive:
        archive.writestr("data", "not json")
    code = main(["demos", "--expert", str(broken), "--out", str(tmp_path / "out")])
    assert_usage_error(code, capsys.readouterr().err, "could not be loaded as a SACLag or SAC")
    # A folder where the dataset would go that is not a dataset: refused, left as it is
    thesis = tmp_path / "out" / "trajectories"
    thesis.mkdir(parents=True)
    (thesis / "thesis.tex").write_text("\\section{}")
    code = main(["demos", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert_usage_error(code, err, "not a demonstrations dataset")
    assert "--overwrite" in err and "overwrite=True" not in err  # the CLI's spelling
    assert [p.name for p in thesis.iterdir()] == ["thesis.tex"]


def test_demos_overwrite_replaces_a_directory_that_is_not_a_dataset(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "out" / "trajectories"
    target.mkdir(parents=True)
    (target / "notes.txt").write_text("scratch")
    code = main(["demos", "--n", "1", "--overwrite", "--out", str(tmp_path / "out")])
    assert code == 0, capsys.readouterr().err
    from tcl_sb3.demonstrations import load

    assert len(load(target)) == 1
    assert not (target / "notes.txt").exists()


def test_a_library_error_from_user_input_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from tcl_sb3 import demonstrations

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise ValueError("The expert is not a constraint-respecting expert:\n2 of 2 violated.")

    monkeypatch.setattr(demonstrations, "collect_demonstrations", refuse)
    code = main(["demos", "--n", "2", "--out", str(tmp_path)])
    assert_usage_error(code, capsys.readouterr().err, "constraint-respecting expert: 2 of 2")


def test_demos_help_says_a_model_file_can_run_code(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demos", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "can run code" in text and "files you trust" in text


@pytest.mark.parametrize(
    "argv",
    [
        ["tcl", "demo", "--seed", "-1"],  # the console script
        [sys.executable, "-m", "tcl_sb3.cli", "bench", "--workers", "0"],  # python -m
    ],
)
def test_user_errors_from_a_shell(argv: list[str], tmp_path: Path) -> None:
    if argv[0] == "tcl":
        argv = [str(Path(sys.executable).parent / "tcl"), *argv[1:]]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [*argv, "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        cwd=tmp_path,
    )
    assert_usage_error(proc.returncode, proc.stderr)
    assert not (tmp_path / "out").exists()
