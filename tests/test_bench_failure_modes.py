"""The report's split of failed episodes into timeouts and violations."""

from __future__ import annotations

from typing import Any

from tcl_sb3.benchmark.report import Results, failure_table, markdown_report
from tcl_sb3.benchmark.stats import FailureCounts, failure_counts, failure_split
from tcl_sb3.benchmark.store import RESULT_FORMAT


def _result(seed: int, scenarios: dict[str, dict[str, Any]]) -> dict[str, Any]:
    return {
        "format": RESULT_FORMAT,
        "key": f"k{seed}",
        "name": f"tcl-TrayCarry-v0-seed{seed}",
        "method": "tcl",
        "env_id": "TCL/TrayCarry-v0",
        "seed": seed,
        "status": "ok",
        "job": {"scenarios": list(scenarios)},
        "scenarios": {
            name: {
                "episodes": len(p["success"]),
                "task_success_rate": sum(p["success"]) / len(p["success"]),
                "goal_completion_rate": sum(p["goal_reached"]) / len(p["success"]),
                "violation_rate": 0.0,
                "episode_violation_rate": 0.0,
                "per_episode": p,
            }
            for name, p in scenarios.items()
        },
    }


SEED0: dict[str, dict[str, Any]] = {
    # success; timeout (no goal, no violation); goal but violated; neither
    "demo": {
        "success": [True, False, False, False],
        "goal_reached": [True, False, True, False],
        "violations": [0, 0, 2, 1],
    },
    "T-random": {"success": [False, True], "goal_reached": [False, True], "violations": [0, 0]},
}


def test_failures_split_into_timeouts_and_violations() -> None:
    assert failure_counts(_result(0, SEED0)) == FailureCounts((0,), 6, 4, 2, 2)


def test_split_pools_seeds_and_needs_per_episode_arrays() -> None:
    seed1: dict[str, dict[str, Any]] = {
        "demo": {"success": [False], "goal_reached": [False], "violations": [0]}
    }
    results = Results([_result(0, SEED0), _result(1, seed1)])
    pooled = failure_split(results, "tcl", "TCL/TrayCarry-v0")
    assert pooled == FailureCounts((0, 1), 7, 5, 3, 2)
    assert pooled is not None and pooled.share(pooled.timeouts) == 3 / 5
    assert failure_table(results)[2] == "| TrayCarry | TCL | 2 | 7 | 5 | 3 (60%) | 2 (40%) |"
    assert "## How the failed episodes failed" in markdown_report(results)
    # results written without per-episode arrays leave the section out
    bare = _result(0, SEED0)
    for scenario in bare["scenarios"].values():
        del scenario["per_episode"]
    assert failure_counts(bare) is None
    assert failure_table(Results([bare])) == []
    assert "How the failed episodes failed" not in markdown_report(Results([bare]))
