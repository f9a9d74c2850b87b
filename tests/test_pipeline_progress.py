"""Progress of ``tcl demo``: every phase reports, also from the worker processes."""

from __future__ import annotations

import io
from collections import defaultdict
from pathlib import Path

import pytest
from rich.console import Console

from tcl_sb3.cli import main
from tcl_sb3.common.progress import ProgressBars, ProgressCallback
from tcl_sb3.pipeline import PipelineConfig, run_pipeline

TRAININGS = ("TCL", "SACLag transfer", "SAC reference")
EVALUATIONS = (
    "SACLag transfer: evaluation",
    "SAC reference: evaluation",
    "expert: evaluation",
)


class Recorder:
    """A progress hook that keeps every report."""

    def __init__(self) -> None:
        self.reports: dict[str, list[tuple[int, int, str]]] = defaultdict(list)

    def __call__(self, task: str, done: int, total: int, unit: str) -> None:
        self.reports[task].append((done, total, unit))


def test_every_phase_reports_also_from_the_workers(tmp_path: Path) -> None:
    config = PipelineConfig(
        tcl_steps=150, transfer_steps=300, episodes=3, workers=2, out=tmp_path, progress=False
    )
    recorder = Recorder()
    run_pipeline(config, recorder)
    assert set(recorder.reports) == {*TRAININGS, *EVALUATIONS}
    budgets = {"TCL": (150, "steps"), "SACLag transfer": (300, "steps")}
    budgets |= {"SAC reference": (300, "steps")} | {task: (3, "episodes") for task in EVALUATIONS}
    for task, reports in recorder.reports.items():
        done = [d for d, _, _ in reports]
        assert {(total, unit) for _, total, unit in reports} == {budgets[task]}, task
        assert done[0] == 0 and done[-1] == budgets[task][0], task
        assert done == sorted(done), task
    # the trainings in the workers report along the way, not only at their ends (1% steps)
    for task in ("SACLag transfer", "SAC reference"):
        assert len(recorder.reports[task]) > 10, recorder.reports[task]


def test_progress_callback_reports_this_learn_calls_budget() -> None:
    from stable_baselines3 import SAC

    recorder = Recorder()
    model = SAC("MlpPolicy", "Pendulum-v1", learning_starts=10, policy_kwargs={"net_arch": [8]})
    model.learn(40, callback=ProgressCallback(recorder, "run", min_fraction=0.25))
    model.learn(20, reset_num_timesteps=False, callback=ProgressCallback(recorder, "more"))
    assert [d for d, _, _ in recorder.reports["run"]] == [0, 10, 20, 30, 40, 40]
    assert recorder.reports["more"][0] == (0, 20, "steps")
    assert recorder.reports["more"][-1] == (20, 20, "steps")
    with pytest.raises(ValueError, match="min_fraction"):
        ProgressCallback(recorder, "run", min_fraction=0.0)


def test_bars_draw_only_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("FORCE_COLOR", "TTY_COMPATIBLE"):
        monkeypatch.delenv(name, raising=False)
    out = io.StringIO()  # not a terminal
    with ProgressBars(console=Console(file=out)) as bars:
        bars("TCL", 5, 10, "steps")
    assert not bars.enabled and out.getvalue() == ""
    terminal = io.StringIO()
    with ProgressBars(console=Console(file=terminal, force_terminal=True, width=120)) as bars:
        bars("TCL", 5, 10, "steps")
        bars("SAC reference", 10, 10, "steps")
    assert "TCL" in terminal.getvalue() and "10/10" in terminal.getvalue()


@pytest.mark.parametrize("no_progress", [False, True])
def test_cli_demo_draws_bars_unless_no_progress(
    no_progress: bool,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capfd: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setenv("FORCE_COLOR", "1")  # stderr counts as a terminal
    argv = ["demo", "--tcl-steps", "150", "--transfer-steps", "150", "--episodes", "2"]
    argv += ["--workers", "1", "--out", str(tmp_path)]
    assert main(argv + (["--no-progress"] if no_progress else [])) == 0
    captured = capfd.readouterr()
    if no_progress:
        assert "━" not in captured.err + captured.out and "150/150" not in captured.err
    else:  # the bars go to stderr, the table to stdout
        for task in (*TRAININGS, *EVALUATIONS):
            assert f"{task} " in captured.err, task
        assert "150/150 steps" in captured.err and "2/2 episodes" in captured.err
    assert "SAC (no constraint)" in captured.out  # the table prints either way


def test_an_error_in_a_worker_still_propagates(tmp_path: Path) -> None:
    (tmp_path / "transfer_policy.zip").mkdir()  # the transfer worker cannot save its policy
    config = PipelineConfig(
        tcl_steps=150, transfer_steps=150, episodes=2, workers=2, out=tmp_path, progress=False
    )
    recorder = Recorder()
    with pytest.raises(ValueError, match="it is a folder"):
        run_pipeline(config, recorder)
    assert recorder.reports["SACLag transfer"][-1] == (150, 150, "steps")  # trained, then failed
