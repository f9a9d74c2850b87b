"""Measure the scripted WallFollow policies and the geometry of every scenario.

Prints a markdown table of success, goal completion, violation rate (violating steps / all
steps, the paper's definition), share of episodes with any violation and median number of
steps to first reach the goal, for the expert and the greedy policy in every scenario of
``WallFollowEnv.scenarios`` (seeds ``0..episodes-1``); then how often the straight segment
from start to goal leaves the band, and how often the band's centre line (the path of a
wall follower) does.

    python benchmarks/experts_wall_follow.py --episodes 200
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401
from tcl_gym.envs.wall_follow import WallFollowEnv
from tcl_gym.experts.base import ScriptedPolicy
from tcl_gym.experts.wall_follow import WallFollowExpert, WallFollowGreedy


def evaluate(
    kwargs: dict[str, Any], policy_cls: type[ScriptedPolicy], episodes: int
) -> dict[str, float]:
    env = gym.make("TCL/WallFollow-v0", **kwargs)
    policy = policy_cls(env)
    success = goal = violating_steps = steps = violating_episodes = 0
    arrival: list[int] = []
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        memory: dict[str, Any] = {}
        done, cost, t, first = False, 0.0, 0, 0
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs, memory))
            cost += info["cost"]
            t += 1
            first = first or (t if info["goal_reached"] else 0)
            done = terminated or truncated
        steps += t
        if first:
            arrival.append(first)
        success += info["is_success"]
        goal += info["goal_reached"]
        violating_steps += int(cost)
        violating_episodes += cost > 0
    return {
        "success": success / episodes,
        "goal": goal / episodes,
        "violation_rate": violating_steps / steps,
        "violating_episodes": violating_episodes / episodes,
        "arrival": float(np.median(arrival)) if arrival else float("nan"),
    }


def distance_to_polyline(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from each of ``points`` (M, 2) to the polyline ``poly`` (N, 2)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    rel = points[:, None, :] - a[None]
    u = np.clip(np.sum(rel * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    nearest = a[None] + u[..., None] * ab[None]
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=-1), axis=1)


def geometry(kwargs: dict[str, Any], episodes: int) -> tuple[float, float, float]:
    """How often the straight line from start to goal, and the band's centre line, leave the band.

    Returns:
        The share of episodes whose straight start-goal segment leaves the band, the mean
        share of its length outside, and the share of episodes whose band-centre line
        between start and goal leaves the band.
    """
    env = WallFollowEnv(**kwargs)
    lo, hi = env.band
    straight_out, share_out, follow_out = 0, 0.0, 0
    for seed in range(episodes):
        env.reset(seed=seed)
        s = np.linspace(0.0, 1.0, 400)[:, None]
        line = env.start[None] + s * (env.goal - env.start)[None]
        d = distance_to_polyline(line, env.curve.points)
        outside = (d < lo) | (d > hi)
        straight_out += bool(outside.any())
        share_out += float(outside.mean())
        # The band's centre line between the start's and the goal's foot points.
        xs = np.linspace(min(env.start[0], env.goal[0]), max(env.start[0], env.goal[0]), 400)
        centre = np.array([env.band_centre_point(float(x)) for x in xs])
        dc = distance_to_polyline(centre, env.curve.points)
        follow_out += bool(((dc < lo) | (dc > hi)).any())
    return straight_out / episodes, share_out / episodes, follow_out / episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    args = parser.parse_args()
    print(
        "| Scenario | Policy | Success | Goal completion | Violation rate | Episodes violating "
        "| Steps to goal |"
    )
    print(
        "|----------|--------|---------|-----------------|----------------|--------------------"
        "|---------------|"
    )
    start = time.perf_counter()
    for name, kwargs in WallFollowEnv.scenarios.items():
        for cls in (WallFollowExpert, WallFollowGreedy):
            r = evaluate(kwargs, cls, args.episodes)
            print(
                f"| `{name}` | {cls.__name__.removeprefix('WallFollow').lower()} | "
                f"{r['success']:.1%} | {r['goal']:.1%} | {r['violation_rate']:.1%} | "
                f"{r['violating_episodes']:.1%} | {r['arrival']:.0f} |"
            )
    print()
    print("| Scenario | Straight line leaves band | Its length outside | Centre line leaves band |")
    print("|----------|---------------------------|--------------------|-------------------------|")
    for name, kwargs in WallFollowEnv.scenarios.items():
        straight, share, follow = geometry(kwargs, args.episodes)
        print(f"| `{name}` | {straight:.1%} | {share:.1%} | {follow:.1%} |")
    print(f"\n({args.episodes} episodes per row, {time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
