"""Decomposition correlations of saved constraints, raw and at their threshold.

Scores each constraint file (``constraint.npz`` of ``tcl demo``) the way ``tcl demo``
does (uniform random actions, ``--scenarios`` random scenarios x ``--samples`` samples,
reset seeds from 10000): the paper's ``corr(r_E, r_c)`` and ``corr(-c_E, r_c)`` of the raw
residual ``r_c = -c``, and the same of ``r_c = -1[c > xi]``, the constraint as the
transfer uses it (``cost_mode="indicator"``). A perfect constraint (the env's own cost)
is scored too, as the reference. Each learned constraint's flags (``c > xi`` on the truly
violating and on the valid steps) are scored as ``benchmarks/tcl_constraint_quality.py``
scores them (5 episodes each of the demonstration expert and of uniform random actions,
reset seeds from ``--seed``), so constraints saved by either script compare like with
like::

    python benchmarks/constraint_correlations.py runs/demo60k_s0/constraint.npz \
        runs/demo60k_s1/constraint.npz runs/demo60k_s2/constraint.npz \
        --out benchmarks/results/constraint_correlations_wall_follow.json
"""

from __future__ import annotations

import argparse
import json
import statistics
from typing import Any

import gymnasium as gym
import numpy as np

from tcl_sb3 import LearnedConstraint
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.evaluation import decomposition_correlations
from tcl_sb3.experts import demonstration_expert
from tcl_sb3.pipeline import constraint_samples, flag_agreement


class TrueConstraint:
    """The env's ground-truth cost as a constraint at threshold 0 (the reference)."""

    threshold = 0.0

    def __init__(self, env_id: str, env_kwargs: dict[str, Any]) -> None:
        self.env: Any = gym.make(env_id, **env_kwargs).unwrapped

    def cost(self, obs: Any, actions: Any) -> Any:
        """The env's batched cost ``c_E``."""
        return np.asarray(self.env.cost(obs, actions), dtype=np.float64)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("constraints", nargs="+", help="constraint files")
    parser.add_argument("--env", default="TCL/WallFollow-v0")
    parser.add_argument("--env-kwargs", default='{"wall": "sinusoidal"}', help="JSON")
    parser.add_argument("--scenarios", type=int, default=20)
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--seed", type=int, default=10_000)
    parser.add_argument("--out", required=True, help="result JSON")
    args = parser.parse_args()
    env_kwargs = json.loads(args.env_kwargs)
    keys = (
        "task_vs_residual",
        "constraint_vs_residual",
        "indicator_task_vs_residual",
        "indicator_constraint_vs_residual",
    )
    rows = []
    sources: list[tuple[str, Any]] = [(p, LearnedConstraint.load(p)) for p in args.constraints]
    sources.append(("true cost (reference)", TrueConstraint(args.env, env_kwargs)))
    # the same expert samples every constraint's flags (it does not depend on the constraint)
    expert = demonstration_expert(args.env, gym.make(args.env, **env_kwargs))
    for name, constraint in sources:
        corr = decomposition_correlations(
            constraint,
            args.env,
            env_kwargs=env_kwargs,
            n_scenarios=args.scenarios,
            samples_per_scenario=args.samples,
            seed=args.seed,
        )
        row: dict[str, Any] = {"constraint": name, **{k: getattr(corr, k) for k in keys}}
        if isinstance(constraint, LearnedConstraint):
            samples = constraint_samples(
                constraint,
                args.env,
                env_kwargs,
                {"demonstration expert": expert, "random actions": None},
                episodes=5,
                seed=args.seed,
            )
            row.update(flag_agreement(samples, constraint.threshold))
        rows.append(row)
        flags = "".join(
            f" {k}={row[k]:.3f}"
            for k in ("true_violations_flagged", "valid_steps_flagged")
            if row.get(k) is not None
        )
        print(name, " ".join(f"{k}={getattr(corr, k):.3f}" for k in keys) + flags, flush=True)
    learned = rows[:-1]
    summary = {
        k: {
            "mean": statistics.mean(r[k] for r in learned),
            "std": statistics.stdev(r[k] for r in learned) if len(learned) > 1 else 0.0,
        }
        for k in keys
    }
    write_json_atomic(
        args.out,
        {
            "env": args.env,
            "env_kwargs": env_kwargs,
            "behaviour": f"uniform random actions, {args.scenarios} scenarios x "
            f"{args.samples} samples, reset seeds from {args.seed}",
            "rows": rows,
            "learned_mean_std": summary,
        },
    )


if __name__ == "__main__":
    main()
