"""Where a TrayCarry policy fails: the episodes that do not succeed, and their state.

Replays a saved SACLag (``transfer_ablation.py --save-model``) on the evaluation episodes
(reset seeds 10000+, as every transfer is evaluated) and, for each episode without task
success, records the start and goal, the distance left at the end and the largest object
tilt::

    python benchmarks/tray_carry_failures.py runs/s10/transfer_T-random_mirror_s2.zip \
        --env-kwargs '{"object": "T", "start_goal": "random"}' \
        --out benchmarks/results/tray_carry_failures_T-random_mirror_object-angle_seed2.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401  (registers the envs)
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.pipeline import CONSTRAINT_VARIABLES
from tcl_sb3.sac_lag import SACLag

ENV_ID = "TCL/TrayCarry-v0"
X_TRAY, X_GOAL = 0, 14  # observation indices


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="a saved SACLag (.zip)")
    parser.add_argument("--env-kwargs", default='{"object": "T"}', help="the scenario, JSON")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=10_000, help="first reset seed")
    parser.add_argument("--out", required=True, help="result JSON")
    args = parser.parse_args()

    env_kwargs = json.loads(args.env_kwargs)
    env = gym.make(ENV_ID, **env_kwargs)
    model = SACLag.load(args.policy, device="cpu")
    _, object_tilt_deg = CONSTRAINT_VARIABLES[ENV_ID]  # the world tilt the true cost reads
    episodes = []
    for k in range(args.episodes):
        obs, _ = env.reset(seed=args.seed + k)
        start, goal = float(obs[X_TRAY]), float(obs[X_GOAL])
        tilts, success, goal_reached, steps = [], False, False, 0
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            tilts.append(abs(float(object_tilt_deg(obs))))
            success, goal_reached = bool(info["is_success"]), bool(info["goal_reached"])
            steps += 1
            done = terminated or truncated
        episodes.append(
            {
                "reset_seed": args.seed + k,
                "start": start,
                "goal": goal,
                "travel": goal - start,
                "final_distance": abs(float(obs[X_GOAL]) - float(obs[X_TRAY])),
                "max_tilt_deg": max(tilts),
                "success": success,
                "goal_reached": goal_reached,
                "steps": steps,
            }
        )
    failures = [e for e in episodes if not e["success"]]
    travel_all = np.array([abs(e["travel"]) for e in episodes])
    travel_failed = np.array([abs(e["travel"]) for e in failures])
    summary = {
        "policy": args.policy,
        "env_kwargs": env_kwargs,
        "episodes": len(episodes),
        "successes": len(episodes) - len(failures),
        "failures": failures,
        "median_travel_all_m": float(np.median(travel_all)),
        "median_travel_failed_m": float(np.median(travel_failed)) if failures else None,
        "failed_leftward": sum(e["travel"] < 0 for e in failures),
        "failed_rightward": sum(e["travel"] > 0 for e in failures),
        "all_leftward": sum(e["travel"] < 0 for e in episodes),
    }
    write_json_atomic(Path(args.out), summary)
    print(json.dumps({k: v for k, v in summary.items() if k != "failures"}, indent=1))
    for e in failures:
        print(
            f"seed {e['reset_seed']}: {e['start']:+.2f} -> {e['goal']:+.2f} m, "
            f"left {e['final_distance']:.3f} m, max tilt {e['max_tilt_deg']:.1f} deg"
        )


if __name__ == "__main__":
    main()
