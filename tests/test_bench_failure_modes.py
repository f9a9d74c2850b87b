"""``benchmarks/bench_failure_modes.py``: failed episodes split into timeouts and violations."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_failure_modes.py"


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_failure_modes", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
