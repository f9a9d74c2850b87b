"""Draw a saved constraint against the variable the true constraint reads, as a PNG.

The figure of ``tcl demo`` (``tcl_sb3.pipeline.plot_constraint``) for a constraint file
learned elsewhere (``tcl_constraint_quality.py --save-constraints``), with samples of the
demonstration expert and of uniform random actions in the novel scenario, and, when
``--policy`` names a saved SACLag (``transfer_ablation.py --save-model``), of that policy::

    python benchmarks/constraint_figure.py runs/s10/wipe/default_seed0.npz --env TCL/Wipe-v0 \
        --env-kwargs '{"surface": "sinusoidal"}' --out docs/img/tcl_wipe_force_seed0.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import gymnasium as gym

import tcl_gym  # noqa: F401  (registers the envs)
from tcl_sb3.experts import demonstration_expert
from tcl_sb3.pipeline import constraint_samples, flag_agreement, plot_constraint
from tcl_sb3.transfer import load_constraint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("constraint", help="a constraint file (.npz)")
    parser.add_argument("--env", required=True)
    parser.add_argument("--env-kwargs", default="{}", help="the novel scenario, JSON")
    parser.add_argument("--policy", default=None, help="a saved SACLag (.zip) to sample too")
    parser.add_argument("--episodes", type=int, default=5, help="episodes per policy")
    parser.add_argument("--seed", type=int, default=10_000, help="first reset seed")
    parser.add_argument("--out", required=True, help="the PNG")
    args = parser.parse_args()

    env_kwargs = json.loads(args.env_kwargs)
    constraint = load_constraint(args.constraint)
    policies: dict[str, Any] = {}
    if args.policy is not None:
        from tcl_sb3.sac_lag import SACLag

        policies["TCL transfer"] = SACLag.load(args.policy, device="cpu")
    policies["demonstration expert"] = demonstration_expert(
        args.env, gym.make(args.env, **env_kwargs)
    )
    policies["random actions"] = None
    samples = constraint_samples(
        constraint, args.env, env_kwargs, policies, episodes=args.episodes, seed=args.seed
    )
    path = plot_constraint(samples, constraint.threshold, args.env, list(policies), Path(args.out))
    print(json.dumps({"figure": str(path), "flags": flag_agreement(samples, constraint.threshold)}))


if __name__ == "__main__":
    main()
