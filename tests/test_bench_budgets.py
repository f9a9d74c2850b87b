"""``benchmarks/bench_budgets.py``: pairing two bench folders, scenario pieces combined."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from tcl_sb3.benchmark.store import RESULT_FORMAT

from .conftest import load_benchmark_script


def _script() -> ModuleType:
    return load_benchmark_script("bench_budgets")


def _cell(success: float, violation: float, episodes: int) -> dict[str, Any]:
    return {
        "episodes": episodes,
        "task_success_rate": success,
        "goal_completion_rate": 1.0,
        "violation_rate": violation,
    }


def _result(
    key: str, learn: int, scenarios: dict[str, dict[str, Any]], threshold: float = 0.5
) -> dict[str, Any]:
    return {
        "format": RESULT_FORMAT,
        "key": key,
        "name": f"tcl-TrayCarry-v0-seed0-{key}",
        "method": "tcl",
        "env_id": "TCL/TrayCarry-v0",
        "seed": 0,
        "status": "ok",
        "threshold": threshold,
        "correlations": {
            "indicator_task_vs_residual": 0.0,
            "indicator_constraint_vs_residual": 0.9,
        },
        "job": {"learn_timesteps": learn, "transfer_timesteps": 10, "episodes": 4},
        "scenarios": scenarios,
        "wall_clock_s": 1.0,
        "finished_at": f"2026-12-18T00:00:0{len(key)}",
    }


def _write(folder: Path, *results: dict[str, Any]) -> Path:
    (folder / "results").mkdir(parents=True)
    for r in results:
        (folder / "results" / f"{r['key']}.json").write_text(json.dumps(r))
    return folder


def test_pieces_combine_and_pair_per_scenario(tmp_path: Path) -> None:
    bench_budgets = _script()
    reduced = _write(
        tmp_path / "reduced",
        _result("a", 10, {"demo": _cell(1.0, 0.0, 4)}),
        _result("bb", 10, {"T-random": _cell(0.5, 0.02, 4)}),
    )
    full = _write(
        tmp_path / "full",
        _result(
            "c",
            50,
            {
                "demo": _cell(0.75, 0.01, 8),
                "T-random": _cell(1.0, 0.0, 8),
                "L-random": _cell(0.0, 0.5, 8),
            },
        ),
    )
    comparison = bench_budgets.compare(reduced, full, env="TrayCarry")
    (pair,) = comparison["pairs"]
    # The two pieces of the reduced run are one result; the means cover the shared cells.
    assert pair["a"]["scenarios"] == pair["b"]["scenarios"] == ["T-random", "demo"]
    assert pair["a"]["task_success"] == pytest.approx(75.0)
    assert pair["b"]["task_success"] == pytest.approx(87.5)
    assert pair["b"]["violation"] == pytest.approx(0.5)
    assert set(pair["a"]["per_scenario"]) == {"demo", "T-random"}
    assert pair["b"]["per_scenario"]["L-random"] == {
        "episodes": 8,
        "task_success": 0.0,
        "violation": 50.0,
    }
    table = bench_budgets.markdown(comparison)
    assert "| TrayCarry | TCL | 0 | demo | 4 -> 8 | 100.00 -> 75.00 | 0.00 -> 1.00 |" in table
    assert "| TrayCarry | TCL | 0 | L-random | n/a -> 8 | n/a -> 0.00 | n/a -> 50.00 |" in table


def test_two_constraints_of_one_seed_are_ambiguous(tmp_path: Path) -> None:
    bench_budgets = _script()
    folder = _write(
        tmp_path / "two",
        _result("a", 10, {"demo": _cell(1.0, 0.0, 4)}, threshold=0.1),
        _result("bb", 10, {"T-random": _cell(0.5, 0.0, 4)}, threshold=0.2),
    )
    with pytest.raises(ValueError, match="two successful results"):
        bench_budgets.index(folder, env=None)
