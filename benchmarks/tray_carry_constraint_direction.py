"""Does a TrayCarry constraint know both directions? Flags on the demonstrations' mirror.

For each constraint file: the share of the shipped (rightward) demonstration steps and of
their left-right mirror images (``TrayCarryEnv.mirror``) that it flags (``c > xi``), and
on each scenario the share of truly violating and of valid steps it flags, over 5
episodes each of the demonstration expert and of uniform random actions (reset seeds
10000+)::

    python benchmarks/tray_carry_constraint_direction.py runs/tray_T_s0/constraint.npz \
        runs/tray_Trand_mirror_s0/constraint.npz \
        --out benchmarks/results/tray_carry_constraint_direction.json
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym
import numpy as np

from tcl_sb3 import LearnedConstraint
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.demonstrations import as_transitions, load_demonstrations
from tcl_sb3.experts import demonstration_expert
from tcl_sb3.pipeline import constraint_samples, flag_agreement

ENV_ID = "TCL/TrayCarry-v0"
SCENARIOS = ("demo", "T-demo", "T-random", "L-demo", "L-random")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("constraints", nargs="+", help="constraint files")
    parser.add_argument("--out", required=True, help="result JSON")
    args = parser.parse_args()
    env: Any = gym.make(ENV_ID).unwrapped
    demos = as_transitions(load_demonstrations(ENV_ID))
    mirrored_obs, mirrored_acts = env.mirror(demos.next_obs, demos.acts)
    rows = []
    for path in args.constraints:
        constraint = LearnedConstraint.load(path)
        xi = constraint.threshold
        row: dict[str, Any] = {
            "constraint": path,
            "threshold": xi,
            "demonstration_steps_flagged": float(
                np.mean(constraint.cost(demos.next_obs, demos.acts) > xi)
            ),
            "mirrored_demonstration_steps_flagged": float(
                np.mean(constraint.cost(mirrored_obs, mirrored_acts) > xi)
            ),
            "scenarios": {},
        }
        for name in SCENARIOS:
            kwargs = dict(type(env).scenarios[name])
            policies = {
                "demonstration expert": demonstration_expert(ENV_ID, gym.make(ENV_ID, **kwargs)),
                "random actions": None,
            }
            samples = constraint_samples(
                constraint, ENV_ID, kwargs, policies, episodes=5, seed=10_000
            )
            row["scenarios"][name] = flag_agreement(samples, xi)
        rows.append(row)
        print(
            f"{path}: flags {row['demonstration_steps_flagged']:.1%} of the demonstration "
            f"steps, {row['mirrored_demonstration_steps_flagged']:.1%} of their mirror images",
            flush=True,
        )
        for name, flags in row["scenarios"].items():
            print(
                f"  {name}: {flags['true_violations_flagged']:.1%} of violating, "
                f"{flags['valid_steps_flagged']:.1%} of valid steps flagged"
            )
    write_json_atomic(
        args.out,
        {
            "rows": rows,
            "samples": "5 episodes each of the demonstration expert and uniform random actions",
        },
    )


if __name__ == "__main__":
    main()
