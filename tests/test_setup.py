"""The two setup commands of the README: `make demo` and `make test`, and CI calling them."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_install_script_parses() -> None:
    subprocess.run(["bash", "-n", str(ROOT / "scripts" / "install.sh")], check=True)


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
@pytest.mark.parametrize(("target", "command"), [("test", "pytest -n 2"), ("demo", "tcl demo")])
def test_make_targets_install_then_run(target: str, command: str) -> None:
    # Under `make test` this runs in a sub-make: keep the outer make's state out of it.
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MAKELEVEL", "MFLAGS")}
    out = subprocess.run(
        ["make", "--no-print-directory", "-n", target],
        cwd=ROOT,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    lines = out.splitlines()
    assert lines[0] == "scripts/install.sh .venv"
    assert lines[-1].endswith(command + " ")


def test_ci_runs_the_readme_test_command() -> None:
    ci = (ROOT / ".ci" / "run").read_text()
    readme = (ROOT / "README.md").read_text()
    assert "make test" in readme
    assert "\nmake test\n" in ci
    assert "\nmake install\n" in ci


@pytest.mark.skipif(
    not (pathlib.Path(sys.prefix) / ".tcl-installed").is_file(),
    reason="tests are not running in a venv made by scripts/install.sh",
)
def test_install_script_is_idempotent() -> None:
    # A second run on an installed, unchanged venv reuses it (it would otherwise reinstall).
    env = dict(os.environ, PYTHON=sys.executable)
    done = subprocess.run(
        [str(ROOT / "scripts" / "install.sh"), sys.prefix],
        cwd=ROOT,
        env=env,
        check=True,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert "is up to date" in done.stdout
