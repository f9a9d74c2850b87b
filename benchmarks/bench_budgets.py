"""The same ``tcl bench`` jobs at two budgets, side by side: does a larger budget change them?

Pairs the successful results of two bench folders that have the same method, env and seed
(e.g. the reduced-budget grid and the unmodified ``--full`` protocol) and prints, per pair,
both runs' budgets, task success, goal completion, violation rate (means over the env's
test scenarios, in %), learned threshold, decomposition correlations at the threshold and
wall-clock; nothing is trained::

    python benchmarks/bench_budgets.py benchmarks/results/bench_wall_follow \
        benchmarks/results/bench_full --out benchmarks/results/bench_budgets_wall_follow.json

Results of one folder with no partner in the other are listed as unpaired. With ``--env``
only that env's results are paired (a short name such as ``WallFollow`` or a full id), with
``--seeds 0,1`` only those seeds. A job run piece by piece (TrayCarry's cells, one
``--scenarios`` call each, as in the reduced-budget grid) is combined first, as the report
does (``combine_scenario_pieces``: same settings and threshold, disjoint scenarios), so it
pairs with a full run of the same six cells::

    python benchmarks/bench_budgets.py benchmarks/results/bench_paper_grid \
        benchmarks/results/bench_full --env TrayCarry --seeds 0

When a pair has more than one test scenario, a second table gives each scenario's task
success and violation (the means above average the scenarios both runs have).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.benchmark.report import (
    combine_scenario_pieces,
    method_label,
    order_methods,
    short_env,
)
from tcl_sb3.benchmark.store import load_results
from tcl_sb3.common.io import write_json_atomic

Key = tuple[str, str, int]


def summary(result: Mapping[str, Any], averaged: Sequence[str] | None = None) -> dict[str, Any]:
    """One result's budgets and outcomes (rates in %).

    Args:
        result: A result dict.
        averaged: The scenarios the means are taken over (default: all of the result's).
    """
    names = sorted(result["scenarios"]) if averaged is None else sorted(averaged)
    scenarios = [result["scenarios"][name] for name in names]

    def mean_pct(field: str) -> float:
        return round(100.0 * float(np.mean([s[field] for s in scenarios])), 2)

    correlations = result.get("correlations") or {}
    job = result["job"]
    return {
        "learn_timesteps": job["learn_timesteps"],
        "transfer_timesteps": job["transfer_timesteps"],
        "episodes": job["episodes"],
        "scenarios": names,
        "task_success": mean_pct("task_success_rate"),
        "goal_completion": mean_pct("goal_completion_rate"),
        "violation": mean_pct("violation_rate"),
        "threshold": result.get("threshold"),
        "corr_task_at_threshold": correlations.get("indicator_task_vs_residual"),
        "corr_constraint_at_threshold": correlations.get("indicator_constraint_vs_residual"),
        "wall_clock_s": round(float(result["wall_clock_s"]), 1),
        "cpu": result.get("cpu"),
        "per_scenario": {
            name: {
                "episodes": int(s["episodes"]),
                "task_success": round(100.0 * float(s["task_success_rate"]), 2),
                "violation": round(100.0 * float(s["violation_rate"]), 2),
            }
            for name, s in result["scenarios"].items()
        },
    }


def index(
    folder: Path, env: str | None, seeds: Sequence[int] | None = None
) -> dict[Key, dict[str, Any]]:
    """The successful results of ``folder`` by (method, env id, seed), pieces combined.

    Raises:
        ValueError: If two successful results share a key after combining the scenario
            pieces of one job (the pairing would be ambiguous).
    """
    selected = []
    for result in load_results(folder):
        if result.get("status") != "ok":
            continue
        if env is not None and env not in (result["env_id"], short_env(result["env_id"])):
            continue
        if seeds is not None and int(result["seed"]) not in seeds:
            continue
        selected.append(result)
    combined, _ = combine_scenario_pieces(selected)
    out: dict[Key, dict[str, Any]] = {}
    for run in combined:
        key = (str(run["method"]), str(run["env_id"]), int(run["seed"]))
        if key in out:
            raise ValueError(
                f"{folder}: two successful results of {key} that are not pieces of one job "
                "(different settings or constraints); pair folders with one constraint per "
                "method, env and seed."
            )
        out[key] = dict(run)
    return out


def _shared(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[str] | None:
    """The scenarios both results evaluate (``None``, each its own, when they share none)."""
    shared = sorted(set(a["scenarios"]) & set(b["scenarios"]))
    return shared or None


def _pair(key: Key, a: Mapping[str, Any], b: Mapping[str, Any]) -> dict[str, Any]:
    shared = _shared(a, b)
    method, env_id, seed = key
    return {
        "method": method,
        "env_id": env_id,
        "seed": seed,
        "a": summary(a, shared),
        "b": summary(b, shared),
    }


def compare(
    a: Path, b: Path, env: str | None = None, seeds: Sequence[int] | None = None
) -> dict[str, Any]:
    """The pairs of ``a`` and ``b`` (see the module docstring), ordered by env and method."""
    runs_a, runs_b = index(a, env, seeds), index(b, env, seeds)
    paired = sorted(set(runs_a) & set(runs_b))
    methods = order_methods({m for m, _, _ in paired})
    paired.sort(key=lambda k: (k[1], methods.index(k[0]), k[2]))
    return {
        "a": str(a),
        "b": str(b),
        "pairs": [_pair(k, runs_a[k], runs_b[k]) for k in paired],
        "unpaired_a": [list(k) for k in sorted(set(runs_a) - set(runs_b))],
        "unpaired_b": [list(k) for k in sorted(set(runs_b) - set(runs_a))],
    }


def _fmt(value: Any) -> str:
    if value is None:  # e.g. a correlation with a constant indicator
        return "n/a"
    if isinstance(value, float):
        return f"{value:.2f}" if abs(value) >= 0.01 or value == 0 else f"{value:.4f}"
    return str(value)


def markdown(comparison: Mapping[str, Any]) -> str:
    """The pairs as a markdown table (``a -> b`` in each cell)."""
    fields: Sequence[tuple[str, str]] = (
        ("learn_timesteps", "learn steps"),
        ("transfer_timesteps", "transfer steps"),
        ("episodes", "episodes"),
        ("task_success", "success %"),
        ("goal_completion", "goal %"),
        ("violation", "violation %"),
        ("threshold", "threshold"),
        ("corr_task_at_threshold", "corr(r_E, .)"),
        ("corr_constraint_at_threshold", "corr(-c_E, .)"),
        ("wall_clock_s", "wall-clock s"),
    )
    lines = [
        f"a = `{comparison['a']}`, b = `{comparison['b']}`; each cell `a -> b`.",
        "",
        "| env | method | seed | " + " | ".join(label for _, label in fields) + " |",
        "|---" * (3 + len(fields)) + "|",
    ]
    for pair in comparison["pairs"]:
        cells = [
            ""
            if pair["a"][f] is None and pair["b"][f] is None
            else f"{_fmt(pair['a'][f])} -> {_fmt(pair['b'][f])}"
            for f, _ in fields
        ]
        row = [short_env(pair["env_id"]), method_label(pair["method"]), str(pair["seed"])]
        lines.append("| " + " | ".join(row + cells) + " |")
    scenario_rows = []
    for pair in comparison["pairs"]:
        cells_a, cells_b = pair["a"]["per_scenario"], pair["b"]["per_scenario"]
        if len(cells_a) < 2 and len(cells_b) < 2:
            continue
        for name in [*cells_a, *(n for n in cells_b if n not in cells_a)]:
            a, b = cells_a.get(name, {}), cells_b.get(name, {})
            cells = [
                f"{_fmt(a.get(f))} -> {_fmt(b.get(f))}"
                for f in ("episodes", "task_success", "violation")
            ]
            row = [short_env(pair["env_id"]), method_label(pair["method"]), str(pair["seed"])]
            scenario_rows.append("| " + " | ".join([*row, name, *cells]) + " |")
    if scenario_rows:
        lines += [
            "",
            "| env | method | seed | scenario | episodes | success % | violation % |",
            "|---" * 7 + "|",
            *scenario_rows,
        ]
    for side in ("a", "b"):
        if comparison[f"unpaired_{side}"]:
            unpaired = comparison[f"unpaired_{side}"]
            keys = ", ".join(f"{m}/{short_env(e)}/seed{s}" for m, e, s in unpaired)
            lines += ["", f"Only in {side}: {keys}."]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path, help="a tcl bench output folder (e.g. the reduced budgets)")
    parser.add_argument("b", type=Path, help="another one (e.g. the full protocol)")
    parser.add_argument("--env", help="pair only this env's results (e.g. WallFollow)")
    parser.add_argument("--seeds", help="pair only these seeds (comma-separated, e.g. 0,1)")
    parser.add_argument("--out", type=Path, help="also write the pairs as JSON here")
    args = parser.parse_args()
    seeds = None if args.seeds is None else [int(x) for x in args.seeds.split(",")]
    comparison = compare(args.a, args.b, args.env, seeds)
    if not comparison["pairs"]:
        raise SystemExit(
            f"no method, env and seed has a successful result in {args.a} and {args.b}"
        )
    if args.out is not None:
        write_json_atomic(args.out, comparison)
    print(markdown(comparison))


if __name__ == "__main__":
    main()
