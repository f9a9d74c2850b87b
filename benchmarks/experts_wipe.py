"""Success and violation rates of the scripted Wipe policies, per scenario (markdown table).

Usage::

    python benchmarks/experts_wipe.py --episodes 200
    python benchmarks/experts_wipe.py --episodes 20 --amplitudes  # expert across A

Episode ``i`` uses ``reset(seed=i)``. The violation rate is the paper's: violating steps
over all steps of all episodes; "episodes violating" is the share of episodes with at
least one violating step; "success" is the final ``info["is_success"]`` (goal reached with
no violation); "goal reached" is the final ``info["goal_reached"]``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401  (registers the environments)
from tcl_gym.envs.wipe import WipeEnv
from tcl_gym.experts.base import ScriptedPolicy
from tcl_gym.experts.wipe import WipeExpert, WipeGreedy


def evaluate(
    kwargs: dict[str, Any], policy_cls: type[ScriptedPolicy], episodes: int
) -> dict[str, float]:
    env = gym.make("TCL/Wipe-v0", **kwargs)
    policy = policy_cls(env)
    success = goal = violating_episodes = 0
    cost_steps = steps = 0
    goal_times: list[int] = []
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        memory: dict[str, Any] = {}
        episode_cost = 0.0
        first_goal = None
        t = 0
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs, memory))
            episode_cost += info["cost"]
            steps += 1
            t += 1
            if first_goal is None and info["goal_reached"]:
                first_goal = t
            done = terminated or truncated
        success += bool(info["is_success"])
        goal += bool(info["goal_reached"])
        violating_episodes += episode_cost > 0
        cost_steps += int(episode_cost)
        if first_goal is not None:
            goal_times.append(first_goal)
    env.close()
    return {
        "success": success / episodes,
        "goal": goal / episodes,
        "violation_rate": cost_steps / steps,
        "violating_episodes": violating_episodes / episodes,
        "median_goal_step": float(np.median(goal_times)) if goal_times else float("nan"),
        "max_goal_step": float(max(goal_times)) if goal_times else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200, help="episodes per row (seeds 0..N-1)")
    parser.add_argument(
        "--amplitudes",
        action="store_true",
        help="also run the expert on fixed surfaces y = A sin(pi x), A in -0.3..0.3",
    )
    args = parser.parse_args()

    start = time.perf_counter()
    print(
        "| scenario | policy | success | goal reached | violation rate | episodes violating "
        "| steps to goal (median / max) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, kwargs in WipeEnv.scenarios.items():
        for policy_cls in (WipeExpert, WipeGreedy):
            r = evaluate(kwargs, policy_cls, args.episodes)
            print(
                f"| {name} | {policy_cls.__name__} | {r['success']:.3f} | {r['goal']:.3f} "
                f"| {r['violation_rate']:.3f} | {r['violating_episodes']:.3f} "
                f"| {r['median_goal_step']:.0f} / {r['max_goal_step']:.0f} |"
            )
    if args.amplitudes:
        print()
        print("| A | expert success | violation rate | steps to goal (median / max) |")
        print("|---|---|---|---|")
        for amplitude in np.linspace(-0.3, 0.3, 7):

            def surface(x: np.ndarray, a: float = float(amplitude)) -> np.ndarray:
                return a * np.sin(np.pi * x)

            r = evaluate({"surface": surface}, WipeExpert, args.episodes)
            print(
                f"| {amplitude:+.2f} | {r['success']:.3f} | {r['violation_rate']:.3f} "
                f"| {r['median_goal_step']:.0f} / {r['max_goal_step']:.0f} |"
            )
    print(f"\n({args.episodes} episodes per row, {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
