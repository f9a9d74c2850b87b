"""Scripted expert vs constraint-ignoring greedy policy, on every env and scenario.

Shows that each constraint matters: the expert succeeds without violating, the greedy
policy (straight at the goal, as fast as allowed) violates. For each env id and each of its
named scenarios (``EnvClass.scenarios``), runs ``--episodes`` episodes (seeds
``0..episodes-1``) of both policies and prints a markdown table of task success,
goal completion, violation rate (violating steps / steps, the paper's definition) and the
share of episodes with any violation.

Usage::

    python benchmarks/env_experts.py                  # 200 episodes per cell
    python benchmarks/env_experts.py --env TCL/Wipe-v0 --episodes 50 --json wipe.json
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym

import tcl_gym
from tcl_gym import env_class
from tcl_gym.experts import make_expert, make_greedy
from tcl_sb3.evaluation import evaluate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--env", action="append", help="env id (repeatable); default all 2D")
    parser.add_argument("--json", default=None, help="also write the results here")
    args = parser.parse_args()

    results = []
    print(
        "| env | scenario | policy | success | goal reached | violation rate | "
        "episodes with violation |"
    )
    print("|---|---|---|---|---|---|---|")
    for env_id in args.env or tcl_gym.ENV_IDS_2D:
        for scenario, kwargs in env_class(env_id).scenarios.items():
            probe = gym.make(env_id, **kwargs)
            for label, maker in (("expert", make_expert), ("greedy", make_greedy)):
                start = time.perf_counter()
                m = evaluate(maker(probe), env_id, env_kwargs=kwargs, n_episodes=args.episodes)
                results.append(
                    {
                        "env": env_id,
                        "scenario": scenario,
                        "policy": label,
                        "seconds": time.perf_counter() - start,
                        **m.as_dict(),
                    }
                )
                print(
                    f"| {env_id} | {scenario} | {label} | {m.task_success_rate:.1%} | "
                    f"{m.goal_completion_rate:.1%} | {m.violation_rate:.2%} | "
                    f"{m.episode_violation_rate:.1%} |",
                    flush=True,
                )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
