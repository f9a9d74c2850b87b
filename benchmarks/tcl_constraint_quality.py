"""How well TCL's learned constraint matches the true one on novel scenarios, per variant.

No transfer: TCL learns on the shipped demonstrations, then its constraint is scored on the
novel scenario (the same measures as ``tcl demo``): the share of truly violating and of
valid steps it flags (``c > xi``; 5 episodes each of the demonstration expert and of
uniform random actions) and the decomposition correlations (20 scenarios x 500 uniform
random samples). Used to choose TCL's reward structure and constraint inputs::

    python benchmarks/tcl_constraint_quality.py --seeds 0 1 2 \
        --variant additive-state '{"reward_structure": "additive", "reward_inputs": "state"}' \
        --variant additive-state-action '{"reward_inputs": "state_action"}' \
        --variant residual-state-action \
            '{"reward_structure": "residual", "reward_inputs": "state_action"}' \
        --out benchmarks/results/tcl_constraint_quality.json

``--save-constraints DIR`` keeps each run's constraint (``DIR/NAME_seedS.npz``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.evaluation import decomposition_correlations
from tcl_sb3.experts import demonstration_expert
from tcl_sb3.pipeline import constraint_samples, env_class, flag_agreement
from tcl_sb3.tcl import TCL


def score(
    env_id: str,
    scenario: str,
    kwargs: dict[str, Any],
    seed: int,
    steps: int,
    save_as: Path | None = None,
) -> dict:
    env_kwargs = dict(env_class(env_id).scenarios[scenario])
    start = time.perf_counter()
    tcl = TCL(
        "MlpPolicy",
        env_id,
        seed=seed,
        device="cpu",
        policy_kwargs={"net_arch": [64, 64]},
        **kwargs,
    )
    tcl.learn(steps)
    seconds = time.perf_counter() - start
    constraint = tcl.constraint
    if save_as is not None:  # for constraint_correlations.py and transfer_ablation.py
        constraint.save(save_as)
    expert = demonstration_expert(env_id, gym.make(env_id, **env_kwargs))
    samples = constraint_samples(
        constraint,
        env_id,
        env_kwargs,
        {"demonstration expert": expert, "random actions": None},
        episodes=5,
        seed=10_000,
    )
    corr = decomposition_correlations(
        constraint,
        env_id,
        env_kwargs=env_kwargs,
        n_scenarios=20,
        samples_per_scenario=500,
        seed=10_000,
    )
    return {
        "seed": seed,
        "train_seconds": seconds,
        "threshold": constraint.threshold,
        **flag_agreement(samples, constraint.threshold),
        "corr(r_E, r_c)": float(corr.task_vs_residual),
        "corr(-c_E, r_c)": float(corr.constraint_vs_residual),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="TCL/WallFollow-v0")
    parser.add_argument("--scenario", default="sinusoidal")
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--variant", nargs=2, action="append", metavar=("NAME", "TCL_KWARGS"))
    parser.add_argument("--out", required=True)
    parser.add_argument(
        "--save-constraints", help="folder for each run's NAME_seedS.npz constraint"
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    results: dict[str, Any] = {"args": vars(args), "variants": {}}
    for name, kwargs in args.variant or [("default", "{}")]:
        runs = [
            score(
                args.env,
                args.scenario,
                json.loads(kwargs),
                s,
                args.steps,
                None
                if args.save_constraints is None
                else Path(args.save_constraints, f"{name}_seed{s}.npz"),
            )
            for s in args.seeds
        ]
        keys = (
            "true_violations_flagged",
            "valid_steps_flagged",
            "corr(r_E, r_c)",
            "corr(-c_E, r_c)",
        )
        summary = {
            k: [float(np.mean([r[k] for r in runs])), float(np.std([r[k] for r in runs], ddof=1))]
            if len(runs) > 1
            else [runs[0][k], None]
            for k in keys
        }
        results["variants"][name] = {
            "kwargs": json.loads(kwargs),
            "runs": runs,
            "mean_std": summary,
        }
        write_json_atomic(Path(args.out), results)
        print(
            name,
            {k: [round(x, 3) if x is not None else None for x in v] for k, v in summary.items()},
        )


if __name__ == "__main__":
    main()
