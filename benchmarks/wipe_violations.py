"""Where and why the transferred Wipe policy violates the force constraint.

For each ``tcl demo --env TCL/Wipe-v0 --scenario sinusoidal`` output folder, the saved
transfer policy (deterministic) is rolled out on the evaluation surfaces (reset seeds
10000+, as ``tcl demo`` evaluates) and every step with the true cost
``1[f_normal < 0.8 N]`` is described: its step index, the contact force, whether the bar
was in the air (``f_normal = 0``), whether it was over a crest of the surface (``y'' < 0``
at the bar's x: the bar's inertia carries it off the ground there) and whether the learned
constraint flagged it (``c > xi`` on the observation after the step, as the transfer's
wrapper computes it); per episode, the step of its first violation (steps count from 1,
so 1 is the first action after the reset, which starts from the bar's weight alone) with
the bar's distance to the goal, its speed, the action and the force there::

    python benchmarks/wipe_violations.py runs/wipe_s0 runs/wipe_s1 runs/wipe_s2 \
        --out benchmarks/results/wipe_violations.json
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import tcl_gym  # noqa: F401  (registers the envs)
from tcl_sb3.common.constraint import LearnedConstraint
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.sac_lag import SACLag

ENV_ID = "TCL/Wipe-v0"


def _curvature(curve: Any, x: float, h: float = 1e-3) -> float:
    """Second derivative of the surface height at ``x`` (central difference)."""
    y = curve.y(np.array([x - h, x, x + h]))
    return float((y[0] - 2.0 * y[1] + y[2]) / h**2)


def describe(run: Path, episodes: int, eval_seed: int) -> dict[str, Any]:
    """Roll out one run's transfer policy and describe its violating steps."""
    model = SACLag.load(run / "transfer_policy.zip", device="cpu")
    constraint = LearnedConstraint.load(run / "constraint.npz")
    env = gym.make(ENV_ID, surface="sinusoidal")
    base: Any = env.unwrapped  # WipeEnv: its curve and bar body
    steps = 0
    per_episode: list[int] = []
    first_violations: list[dict[str, Any]] = []  # per violating episode: its first one
    rows: list[dict[str, float]] = []
    for k in range(episodes):
        obs, _ = env.reset(seed=eval_seed + k)
        count, t, done = 0, 0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            t += 1
            done = terminated or truncated
            if info["cost"] > 0.0:
                if count == 0:
                    first_violations.append(
                        {
                            "episode": k,
                            "step": t,
                            "x_rel": float(obs[0]),
                            "x_dot": float(obs[2]),
                            "action": [float(a) for a in action],
                            "f_normal": float(info["f_normal"]),
                        }
                    )
                count += 1
                x = float(base._body.position.x)  # the bar's world x (private: no public accessor)
                rows.append(
                    {
                        "step": t,
                        "f_normal": float(info["f_normal"]),
                        "airborne": float(info["f_normal"] == 0.0),
                        "over_crest": float(_curvature(base.curve, x) < 0.0),
                        "flagged": float(
                            constraint.cost(obs[None], action[None])[0] > constraint.threshold
                        ),
                    }
                )
        steps += t
        per_episode.append(count)
        if count:
            first_violations[-1]["violating_steps"] = count
    env.close()
    counts = np.array(per_episode)
    first_steps = [v["step"] for v in first_violations]
    result: dict[str, Any] = {
        "run": str(run),
        "episodes": episodes,
        "steps": steps,
        "violating_steps": len(rows),
        "episodes_with_violation": float(np.mean(counts > 0)),
        "violating_steps_per_violating_episode": float(counts[counts > 0].mean())
        if np.any(counts > 0)
        else 0.0,
        "episodes_violating_at_step_1": sum(v["step"] == 1 for v in first_violations),
        "episodes_violating_only_at_step_1": sum(
            v["step"] == 1 and v["violating_steps"] == 1 for v in first_violations
        ),
        "first_violation_step_counts": {
            str(s): first_steps.count(s) for s in sorted(set(first_steps))
        },
        "first_violations": first_violations,
    }
    if rows:
        table = {key: np.array([r[key] for r in rows]) for key in rows[0]}
        result.update(
            {
                "step_quantiles_0_25_50_75_100": np.quantile(
                    table["step"], [0, 0.25, 0.5, 0.75, 1]
                ).tolist(),
                "f_normal_quantiles_0_25_50_75_100": np.quantile(
                    table["f_normal"], [0, 0.25, 0.5, 0.75, 1]
                ).tolist(),
                "airborne": float(table["airborne"].mean()),
                "over_crest": float(table["over_crest"].mean()),
                "flagged_by_learned_constraint": float(table["flagged"].mean()),
            }
        )
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="tcl demo output folders (Wipe, sinusoidal)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--eval-seed", type=int, default=10_000)
    parser.add_argument("--out", required=True, help="result JSON")
    args = parser.parse_args()
    torch.set_num_threads(1)
    results = []
    for run in args.runs:
        result = describe(Path(run), args.episodes, args.eval_seed)
        results.append(result)
        print(
            f"{run}: {result['violating_steps']} violating steps in {result['steps']}, "
            f"{result['episodes_with_violation']:.0%} of episodes; "
            f"airborne {result.get('airborne', 0):.0%}, over a crest "
            f"{result.get('over_crest', 0):.0%}, flagged "
            f"{result.get('flagged_by_learned_constraint', 0):.0%}; steps "
            f"{result.get('step_quantiles_0_25_50_75_100')}, force "
            f"{np.round(result.get('f_normal_quantiles_0_25_50_75_100', []), 3).tolist()}; "
            f"episodes violating at step 1: {result['episodes_violating_at_step_1']} "
            f"({result['episodes_violating_only_at_step_1']} only there); first violating "
            f"step per episode: {result['first_violation_step_counts']}",
            flush=True,
        )
    write_json_atomic(args.out, results)


if __name__ == "__main__":
    main()
