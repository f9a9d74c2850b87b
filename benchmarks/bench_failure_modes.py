"""How the episodes of a ``tcl bench`` folder fail: by running out of time, or by violating.

A bench result keeps each evaluation episode's success, goal flag and number of violating
steps (``per_episode``), so the failed episodes (no task success) split, without replaying
anything, into

* *timeouts*: the goal was never reached and no step violated (a policy that stalls or
  wanders; the transfer found no way to the goal),
* *violating*: at least one step violated the true constraint (with or without the goal).

::

    python benchmarks/bench_failure_modes.py benchmarks/results/bench_full \
        --out benchmarks/results/bench_failure_modes_full.json

Writes the counts per env and method (all seeds and scenarios pooled, and per seed) and
prints them as a markdown table.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.benchmark.report import method_label, order_methods
from tcl_sb3.benchmark.store import load_results
from tcl_sb3.common.io import write_json_atomic


def failure_counts(result: dict[str, Any]) -> dict[str, int]:
    """Episodes, failures, timeouts and violating failures of one result, all scenarios."""
    counts = {"episodes": 0, "failed": 0, "timeout": 0, "violating": 0}
    for scenario in result["scenarios"].values():
        episodes = scenario["per_episode"]
        success = np.asarray(episodes["success"], dtype=bool)
        goal = np.asarray(episodes["goal_reached"], dtype=bool)
        violations = np.asarray(episodes["violations"])
        failed = ~success
        counts["episodes"] += int(success.size)
        counts["failed"] += int(failed.sum())
        counts["timeout"] += int((failed & ~goal & (violations == 0)).sum())
        counts["violating"] += int((failed & (violations > 0)).sum())
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a tcl bench output folder")
    parser.add_argument("--out", type=Path, required=True, help="result JSON")
    args = parser.parse_args()

    pooled: dict[tuple[str, str], dict[str, int]] = defaultdict(lambda: defaultdict(int))
    per_seed: dict[str, dict[str, dict[str, dict[str, int]]]] = defaultdict(
        lambda: defaultdict(dict)
    )
    for result in load_results(args.folder):
        if result.get("status") != "ok" or not result.get("scenarios"):
            continue
        counts = failure_counts(result)
        env, method = result["env_id"], result["method"]
        per_seed[env][method][str(result["seed"])] = counts
        for key, value in counts.items():
            pooled[(env, method)][key] += value

    rows = []
    print("| env | method | seeds | episodes | failed | timeouts | violating |")
    print("|---|---|---|---|---|---|---|")
    for env in sorted(per_seed):
        for method in order_methods(per_seed[env]):
            c = pooled[(env, method)]
            timeout_share = c["timeout"] / c["failed"] if c["failed"] else None
            violating_share = c["violating"] / c["failed"] if c["failed"] else None
            rows.append(
                {
                    "env_id": env,
                    "method": method,
                    "seeds": sorted(per_seed[env][method], key=int),
                    **c,
                    "timeout_share": timeout_share,
                    "violating_share": violating_share,
                    "per_seed": per_seed[env][method],
                }
            )
            share = (
                "- | -"
                if timeout_share is None or violating_share is None
                else f"{100 * timeout_share:.0f}% | {100 * violating_share:.0f}%"
            )
            print(
                f"| {env.removeprefix('TCL/')} | {method_label(method)} | "
                f"{len(per_seed[env][method])} | {c['episodes']} | {c['failed']} | {share} |"
            )
    write_json_atomic(args.out, {"folder": str(args.folder), "rows": rows})


if __name__ == "__main__":
    main()
