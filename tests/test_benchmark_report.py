"""The report's margin of TCL over the next best learned method (paper Fig. eval)."""

from __future__ import annotations

from typing import Any

import pytest

from tcl_sb3.benchmark.protocol import TRUE_COST
from tcl_sb3.benchmark.report import Results, margin_over_next_best, markdown_report
from tcl_sb3.benchmark.store import RESULT_FORMAT

TRAY = "TCL/TrayCarry-v0"


def _result(method: str, seed: int, success: dict[str, float]) -> dict[str, Any]:
    return {
        "format": RESULT_FORMAT,
        "key": f"{method}{seed}",
        "name": f"{method}-TrayCarry-v0-seed{seed}",
        "method": method,
        "env_id": TRAY,
        "seed": seed,
        "status": "ok",
        "kind": "reference" if method == TRUE_COST else "learned",
        "threshold": 0.5,
        "job": {"scenarios": list(success), "learn_timesteps": 10, "episodes": 4},
        "scenarios": {
            name: {
                "episodes": 4,
                "task_success_rate": rate,
                "goal_completion_rate": 1.0,
                "violation_rate": 0.0,
                "episode_violation_rate": 0.0,
                "mean_return": 0.0,
                "kwargs": {"object": name.split("-")[0], "start_goal": name.split("-")[1]},
            }
            for name, rate in success.items()
        },
        "finished_at": f"2026-12-18T00:00:0{seed}",
    }


def test_margin_is_over_the_best_baseline_not_the_references() -> None:
    results = Results(
        [
            _result("tcl", 0, {"T-random": 0.9, "L-random": 0.5}),
            _result("tcl", 1, {"T-random": 0.7, "L-random": 0.5}),
            _result("gc", 0, {"T-random": 0.2, "L-random": 0.8}),
            _result("fc", 0, {"T-random": 0.6, "L-random": 0.1}),
            _result("fc", 1, {"T-random": 0.4, "L-random": 0.1}),
            # The reference beats everyone but is not a rival.
            _result(TRUE_COST, 0, {"T-random": 1.0, "L-random": 1.0}),
        ]
    )
    t_margin, t_best = margin_over_next_best(results, TRAY, "T-random")  # type: ignore[misc]
    assert t_best == ("fc",) and t_margin == pytest.approx(0.8 - 0.5)
    l_margin, l_best = margin_over_next_best(results, TRAY, "L-random")  # type: ignore[misc]
    assert l_best == ("gc",) and l_margin == pytest.approx(0.5 - 0.8)
    text = markdown_report(results)
    assert "| TCL - next best | +30.0 (FC) | -30.0 (GC) |" in text
    assert "compared with GC, FC)" in text


def test_methods_tied_at_the_best_are_all_named() -> None:
    results = Results(
        [
            _result("tcl", 0, {"T-demo": 1.0}),
            _result("gc", 0, {"T-demo": 0.5}),
            _result("fc", 0, {"T-demo": 1.0}),
            _result("ac", 0, {"T-demo": 1.0}),
        ]
    )
    assert margin_over_next_best(results, TRAY, "T-demo") == (0.0, ("ac", "fc"))
    assert "| TCL - next best | +0.0 (AC, FC) |" in markdown_report(results)


def test_no_margin_without_tcl_or_without_a_rival() -> None:
    alone = Results([_result("tcl", 0, {"T-random": 0.9}), _result(TRUE_COST, 0, {"T-random": 1})])
    assert margin_over_next_best(alone, TRAY, "T-random") is None
    assert "next best" not in markdown_report(alone)
    no_tcl = Results([_result("gc", 0, {"T-random": 0.9})])
    assert margin_over_next_best(no_tcl, TRAY, "T-random") is None
    assert margin_over_next_best(no_tcl, TRAY, "L-random") is None
