"""The example runs end to end on every 2D env (tiny budgets)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).parent.parent / "examples" / "learn_transfer_evaluate.py"
ENVS = ["tray_carry", "wall_follow", "wipe"]


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(EXAMPLE), *args],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


@pytest.mark.parametrize("env", ENVS)
def test_example_runs(env: str, tmp_path: Path) -> None:
    out = _run(
        "--env",
        env,
        "--tcl-steps",
        "300",
        "--transfer-steps",
        "200",
        "--episodes",
        "2",
        "--out",
        str(tmp_path),
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "threshold xi" in out.stdout and "violation" in out.stdout
    assert (tmp_path / "constraint.npz").exists()


def test_there_is_an_example_per_2d_env() -> None:
    out = _run("--help")
    assert out.returncode == 0, out.stderr[-2000:]
    assert all(env in out.stdout for env in ENVS)
