"""TrayCarry ``tcl bench`` results split by carrying direction: rightward as demonstrated, or not.

The shipped demonstrations always carry the bar rightward, so with random start and goal
about half of the test episodes ask for a direction the data never showed. A bench result
keeps each episode's success (``per_episode``) and its first reset seed (``job.eval_seed``;
episode ``k`` is reset with ``eval_seed + k``), so resetting the same scenario with the same
seeds recovers each episode's start and goal: nothing is trained or replayed::

    python benchmarks/bench_tray_direction.py benchmarks/results/bench_tray_carry_TL-random \
        --out benchmarks/results/bench_tray_direction_TL-random.json

Writes, per method, scenario and direction, the number of episodes and the task-success and
goal-completion rates, and prints them as a markdown table.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401  (registers the envs)
from tcl_sb3.benchmark.report import method_label, order_methods
from tcl_sb3.benchmark.store import load_results
from tcl_sb3.common.io import write_json_atomic

ENV_ID = "TCL/TrayCarry-v0"
X_TRAY, X_GOAL = 0, 14  # observation indices (as in tray_carry_failures.py)


def rightward(kwargs: dict[str, Any], first_seed: int, episodes: int) -> np.ndarray:
    """Whether each evaluation episode's goal lies right of its start."""
    env = gym.make(ENV_ID, **kwargs)
    out = []
    for k in range(episodes):
        obs, _ = env.reset(seed=first_seed + k)
        out.append(float(obs[X_GOAL]) > float(obs[X_TRAY]))
    env.close()
    return np.array(out, dtype=bool)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a tcl bench output folder")
    parser.add_argument("--out", type=Path, required=True, help="result JSON")
    args = parser.parse_args()

    results = [
        r for r in load_results(args.folder) if r["env_id"] == ENV_ID and r.get("status") == "ok"
    ]
    if not results:
        raise SystemExit(f"no successful {ENV_ID} results in {args.folder}/results")
    directions: dict[tuple[str, int, int], np.ndarray] = {}
    rows: list[dict[str, Any]] = []
    for method in order_methods(r["method"] for r in results):
        for result in (r for r in results if r["method"] == method):
            for name, scenario in result["scenarios"].items():
                kwargs = dict(scenario["kwargs"])
                per_episode = scenario["per_episode"]
                n, first = len(per_episode["success"]), int(result["job"]["eval_seed"])
                key = (repr(sorted(kwargs.items())), first, n)
                if key not in directions:
                    directions[key] = rightward(kwargs, first, n)
                right = directions[key]
                success = np.array(per_episode["success"], dtype=bool)
                goal = np.array(per_episode["goal_reached"], dtype=bool)
                for label, mask in (("rightward", right), ("leftward", ~right)):
                    rows.append(
                        {
                            "method": method,
                            "seed": int(result["seed"]),
                            "scenario": name,
                            "direction": label,
                            "episodes": int(mask.sum()),
                            "task_success_rate": float(success[mask].mean())
                            if mask.any()
                            else None,
                            "goal_completion_rate": float(goal[mask].mean())
                            if mask.any()
                            else None,
                        }
                    )
    write_json_atomic(args.out, {"folder": str(args.folder), "rows": rows})

    def cell(row: dict[str, Any]) -> str:
        rate = row["task_success_rate"]
        return "-" if rate is None else f"{100 * rate:.0f}% of {row['episodes']}"

    columns = sorted(
        {(r["scenario"], r["direction"]) for r in rows}, key=lambda c: (c[0], c[1] != "rightward")
    )
    print("| method | seed | " + " | ".join(f"{s} {d}" for s, d in columns) + " |")
    print("|---|---|" + "---|" * len(columns))
    for method, seed in dict.fromkeys((r["method"], r["seed"]) for r in rows):
        by = {
            (r["scenario"], r["direction"]): r
            for r in rows
            if (r["method"], r["seed"]) == (method, seed)
        }
        cells = [cell(by[c]) if c in by else "" for c in columns]
        print(f"| {method_label(method)} | {seed} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
