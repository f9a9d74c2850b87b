"""Measure the scripted TrayCarry policies on every scenario and print a markdown table.

Success is the last ``info["is_success"]`` of an episode, goal completion the last
``info["goal_reached"]``, the violation rate the paper's (violating steps / all steps) and
"any violation" the share of episodes with at least one violating step, "to goal"
the mean first step at which the goal was reached (over the episodes that reached it).

    python benchmarks/experts_tray_carry.py --episodes 200
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401  (registers the ids)
from tcl_gym.envs.tray_carry import TrayCarryEnv
from tcl_gym.experts.base import ScriptedPolicy
from tcl_gym.experts.tray_carry import TrayCarryExpert, TrayCarryGreedy

POLICIES: dict[str, Callable[[gym.Env[Any, Any]], ScriptedPolicy]] = {
    "expert (bar)": TrayCarryExpert,
    "expert (for_object)": TrayCarryExpert.for_object,
    "greedy": TrayCarryGreedy,
}


def evaluate(
    scenario: str, make_policy: Callable[[gym.Env[Any, Any]], ScriptedPolicy], episodes: int
) -> dict[str, float]:
    env = gym.make("TCL/TrayCarry-v0", **TrayCarryEnv.scenarios[scenario])
    policy = make_policy(env)
    success = goal = violating_episodes = 0
    steps = violations = 0
    steps_to_goal: list[int] = []
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        memory: dict[str, Any] = {}
        any_violation = False
        done = False
        t = 0
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs, memory))
            steps += 1
            t += 1
            if info["goal_reached"] and len(steps_to_goal) < goal + 1:
                steps_to_goal.append(t)
            violations += int(info["cost"] > 0)
            any_violation = any_violation or info["cost"] > 0
            done = terminated or truncated
        success += int(info["is_success"])
        goal += int(info["goal_reached"])
        violating_episodes += int(any_violation)
    env.close()
    return {
        "success": success / episodes,
        "goal": goal / episodes,
        "violation_rate": violations / steps,
        "violating_episodes": violating_episodes / episodes,
        "steps_to_goal": float(np.mean(steps_to_goal)) if steps_to_goal else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--episodes", type=int, default=200, help="episodes per scenario (seeds 0..N-1)"
    )
    parser.add_argument("--scenarios", nargs="*", default=list(TrayCarryEnv.scenarios))
    parser.add_argument("--policies", nargs="*", default=list(POLICIES))
    args = parser.parse_args()
    start = time.perf_counter()
    print(
        "| scenario | policy | success | goal completion | violation rate "
        "| any violation | to goal |"
    )
    print("|---|---|---|---|---|---|---|")
    for scenario in args.scenarios:
        for name in args.policies:
            r = evaluate(scenario, POLICIES[name], args.episodes)
            print(
                f"| {scenario} | {name} | {r['success']:.1%} | {r['goal']:.1%} | "
                f"{r['violation_rate']:.1%} | {r['violating_episodes']:.1%} | "
                f"{'-' if np.isnan(r['steps_to_goal']) else round(r['steps_to_goal'])} |",
                flush=True,
            )
    print(f"\n{args.episodes} episodes per row, {time.perf_counter() - start:.0f} s.")


if __name__ == "__main__":
    main()
