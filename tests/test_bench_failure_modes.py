"""``benchmarks/bench_failure_modes.py``: failed episodes split into timeouts and violations."""

from __future__ import annotations

from types import ModuleType

from .conftest import load_benchmark_script


def _script() -> ModuleType:
    return load_benchmark_script("bench_failure_modes")


def test_failures_split_into_timeouts_and_violations() -> None:
    failure_counts = _script().failure_counts
    result = {
        "scenarios": {
            # success; timeout (no goal, no violation); goal but violated; neither
            "demo": {
                "per_episode": {
                    "success": [True, False, False, False],
                    "goal_reached": [True, False, True, False],
                    "violations": [0, 0, 2, 1],
                }
            },
            "T-random": {
                "per_episode": {
                    "success": [False, True],
                    "goal_reached": [False, True],
                    "violations": [0, 0],
                }
            },
        }
    }
    assert failure_counts(result) == {"episodes": 6, "failed": 4, "timeout": 2, "violating": 2}
