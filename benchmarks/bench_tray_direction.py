"""TrayCarry ``tcl bench`` results split by carrying direction: rightward as demonstrated, or not.

The shipped demonstrations always carry the bar rightward, so with random start and goal
about half of the test episodes ask for a direction the data never showed. A bench result
keeps each episode's success (``per_episode``) and its first reset seed (``job.eval_seed``;
episode ``k`` is reset with ``eval_seed + k``), so resetting the same scenario with the same
seeds recovers each episode's start and goal: nothing is trained or replayed::

    python benchmarks/bench_tray_direction.py benchmarks/results/bench_tray_carry_TL-random \
        --out benchmarks/results/bench_tray_direction_TL-random.json

Writes, per method, scenario and direction, the number of episodes, the task-success and
goal-completion rates and what the failed episodes look like (how many ran out of time with no
violating step; their mean goal x and start-goal distance next to the successful episodes'),
and prints the rates as a markdown table.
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


def start_goal_x(kwargs: dict[str, Any], first_seed: int, episodes: int) -> np.ndarray:
    """Each evaluation episode's start and goal x (m), shape ``(episodes, 2)``."""
    env = gym.make(ENV_ID, **kwargs)
    out = []
    for k in range(episodes):
        obs, _ = env.reset(seed=first_seed + k)
        out.append((float(obs[X_TRAY]), float(obs[X_GOAL])))
    env.close()
    return np.array(out, dtype=np.float64)


def mean_or_none(values: np.ndarray) -> float | None:
    """The mean, rounded to the observation's precision, or ``None`` for no values."""
    return round(float(values.mean()), 4) if values.size else None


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
    max_steps = gym.spec(ENV_ID).max_episode_steps
    rows: list[dict[str, Any]] = []
    for method in order_methods(r["method"] for r in results):
        for result in (r for r in results if r["method"] == method):
            for name, scenario in result["scenarios"].items():
                kwargs = dict(scenario["kwargs"])
                per_episode = scenario["per_episode"]
                n, first = len(per_episode["success"]), int(result["job"]["eval_seed"])
                key = (repr(sorted(kwargs.items())), first, n)
                if key not in directions:
                    directions[key] = start_goal_x(kwargs, first, n)
                start_x, goal_x = directions[key].T
                right, distance = goal_x > start_x, np.abs(goal_x - start_x)
                success = np.array(per_episode["success"], dtype=bool)
                goal = np.array(per_episode["goal_reached"], dtype=bool)
                safe = np.array(per_episode["violations"]) == 0
                full_length = np.array(per_episode["length"]) == max_steps
                for label, mask in (("rightward", right), ("leftward", ~right)):
                    failed, succeeded = mask & ~success, mask & success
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
                            # Why the episodes fail: out of time without a violating step
                            # (the policy stops short), or with violations; and whether the
                            # failed episodes' goals and distances differ from the others'.
                            "failures": int(failed.sum()),
                            "failures_full_length_no_violation": int(
                                (failed & full_length & safe).sum()
                            ),
                            "goal_x_failed_mean": mean_or_none(goal_x[failed]),
                            "goal_x_succeeded_mean": mean_or_none(goal_x[succeeded]),
                            "distance_failed_mean": mean_or_none(distance[failed]),
                            "distance_succeeded_mean": mean_or_none(distance[succeeded]),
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
