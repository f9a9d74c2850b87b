"""The committed results are outputs of commands: the results page, the folders' READMEs and
reports are regenerated from the results alone and must equal the committed files."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tcl_sb3.benchmark.report import write_report
from tcl_sb3.benchmark.store import PACK_FILE

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
TOOLS = (
    "speed",
    "sample_efficiency",
    "custom_scenarios",
    "experts",
    "figures",
    "train_experts",
    "results_page",
)


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def test_results_page_and_readmes_are_up_to_date() -> None:
    done = _run("benchmarks/results_page.py", "--check")
    assert done.returncode == 0, done.stdout + done.stderr
    assert len((ROOT / "docs" / "results.md").read_text().splitlines()) <= 400


@pytest.mark.parametrize("folder", ["bench_full", "bench_full_true_cost_100k"])
def test_committed_report_is_regenerated_from_the_pack(folder: str, tmp_path: Path) -> None:
    committed = RESULTS / folder
    shutil.copy(committed / PACK_FILE, tmp_path / PACK_FILE)
    paths = write_report(tmp_path)
    for name in ("report.md", "results.csv", "correlations.csv"):
        assert (tmp_path / name).read_bytes() == (committed / name).read_bytes(), name
    figures = sorted(p.name for p in (committed / "figures").iterdir())
    assert figures == sorted(p.name for k, p in paths.items() if k not in
                             ("report", "results_csv", "correlations_csv"))  # fmt: skip


@pytest.mark.parametrize("tool", TOOLS)
def test_each_tool_has_a_command_line(tool: str) -> None:
    done = _run(f"benchmarks/{tool}.py", "--help")
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout


def test_benchmarks_holds_only_the_tools() -> None:
    assert sorted(p.stem for p in (ROOT / "benchmarks").glob("*.py")) == sorted(TOOLS)


def test_sample_efficiency_rejects_an_unknown_scenario_before_writing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = _run(
        "benchmarks/sample_efficiency.py",
        "--out",
        str(out),
        "--envs",
        "TCL/Wipe-v0",
        "--scenarios",
        "nope",
    )
    assert done.returncode != 0
    assert "not test scenarios" in done.stderr
    assert not out.exists()


def test_figures_rollout_records_a_video_and_a_still(tmp_path: Path) -> None:
    pytest.importorskip("moviepy")
    import json

    from tcl_sb3.sac_lag import SACLag

    model = SACLag("MlpPolicy", "TCL/WallFollow-v0", learning_starts=10, seed=0, device="cpu")
    model.learn(20)
    model.save(tmp_path / "policy.zip")
    out = tmp_path / "pictures" / "roll"
    done = _run(
        "benchmarks/figures.py",
        "rollout",
        str(tmp_path / "policy.zip"),
        "--env",
        "TCL/WallFollow-v0",
        "--stills",
        "0",
        "50",
        "--out",
        str(out),
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["files"] == [str(out.with_suffix(".mp4")), str(out.with_suffix(".png"))]
    assert 0.0 <= summary["violating_steps"] <= 1.0
    assert out.with_suffix(".mp4").stat().st_size > 1000
    import gymnasium as gym
    from PIL import Image

    env = gym.make("TCL/WallFollow-v0", render_mode="rgb_array")
    env.reset(seed=0)
    height, width, _ = env.render().shape
    # The two stills and the last frame, side by side
    assert Image.open(out.with_suffix(".png")).size == (3 * width, height)
