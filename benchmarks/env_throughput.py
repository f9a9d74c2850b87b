"""Environment throughput: steps/s of each 2D env, and the share of time in pymunk.

Measures, for each registered 2D env on its demonstration scenario:

* steps/s of the bare env (``env.unwrapped.step``) and through ``gym.make``'s wrappers,
  with pre-sampled uniform random actions, resetting on episode end;
* the share of the bare step time spent inside pymunk's ``Space.step`` (from cProfile's
  cumulative time of ``pymunk.Space.step`` over the profiled run);
* total env steps/s of ``gym.make_vec(id, num_envs=2)`` in ``sync`` and ``async`` modes.

Usage::

    python benchmarks/env_throughput.py            # 20000 steps per measurement
    python benchmarks/env_throughput.py --steps 5000 --json out.json
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import time
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym


def run(env: Any, actions: np.ndarray, reset_every: int = 100) -> float:
    """Seconds to step ``env`` through ``actions``, resetting every episode."""
    env.reset(seed=0)
    start = time.perf_counter()
    t = 0
    for act in actions:
        _, _, term, trunc, _ = env.step(act)
        t += 1
        if term or trunc or t >= reset_every:
            env.reset()
            t = 0
    return time.perf_counter() - start


def physics_share(env: Any, actions: np.ndarray) -> float:
    """Fraction of the profiled bare-step time spent inside ``pymunk.Space.step``."""
    profiler = cProfile.Profile()
    env.reset(seed=0)
    profiler.enable()
    run(env, actions)
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = 0.0
    physics = 0.0
    for (filename, _, funcname), (_, _, _, cumtime, _) in stats.stats.items():  # type: ignore[attr-defined]
        if funcname == "run" and filename == __file__:
            total = cumtime
        if funcname == "step" and filename.replace("\\", "/").endswith("pymunk/space.py"):
            physics += cumtime
    return physics / total if total else float("nan")


def vec_steps_per_second(env_id: str, mode: str, steps: int) -> float:
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(steps // 2, 2, 2)).astype(np.float32)
    start = time.perf_counter()
    for act in actions:
        envs.step(act)  # autoreset handles episode ends
    elapsed = time.perf_counter() - start
    envs.close()
    return steps / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--json", type=str, default=None, help="also write results here")
    args = parser.parse_args()

    rows: list[dict[str, Any]] = []
    for env_id in tcl_gym.ENV_IDS_2D:
        env = gym.make(env_id)
        space = env.action_space
        rng = np.random.default_rng(0)
        actions = rng.uniform(space.low, space.high, size=(args.steps, *space.shape)).astype(
            np.float32
        )
        bare = args.steps / run(env.unwrapped, actions)
        wrapped = args.steps / run(env, actions)
        share = physics_share(env.unwrapped, actions[: max(2000, args.steps // 4)])
        row = {
            "env": env_id,
            "bare_steps_per_s": bare,
            "make_steps_per_s": wrapped,
            "physics_share": share,
            "vec2_sync_steps_per_s": vec_steps_per_second(env_id, "sync", args.steps),
            "vec2_async_steps_per_s": vec_steps_per_second(env_id, "async", args.steps),
        }
        rows.append(row)

    print(
        "| env | bare steps/s | gym.make steps/s | time in Space.step | make_vec(2) sync | "
        "make_vec(2) async |"
    )
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['env']} | {r['bare_steps_per_s']:.0f} | {r['make_steps_per_s']:.0f} | "
            f"{100 * r['physics_share']:.0f}% | {r['vec2_sync_steps_per_s']:.0f} | "
            f"{r['vec2_async_steps_per_s']:.0f} |"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
