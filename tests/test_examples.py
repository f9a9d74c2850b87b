"""The examples run end to end (tiny budgets)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path) -> None:
    out = subprocess.run(
        [
            sys.executable,
            str(script),
            "--tcl-steps",
            "300",
            "--transfer-steps",
            "200",
            "--episodes",
            "2",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "threshold xi" in out.stdout and "violation" in out.stdout
    assert (tmp_path / "constraint.npz").exists()


def test_there_is_an_example_per_2d_env() -> None:
    assert {p.stem for p in EXAMPLES} >= {"tray_carry", "wall_follow", "wipe"}
