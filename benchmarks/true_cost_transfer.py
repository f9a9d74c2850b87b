"""The upper bound of transfer: SACLag trained in the novel scenario on the true cost.

The same learner, budget and data as ``tcl demo``'s transfer step (MLP (64, 64), the 32
shipped demonstrations in 25% of each minibatch, relabelled by the env), but constrained
by the env's ground-truth cost (per-step limit 0.01) instead of the learned one;
evaluated like ``tcl demo`` (100 episodes, reset seeds 10000+, ground-truth cost).

Usage::

    python benchmarks/true_cost_transfer.py --seeds 0 1 2 --steps 20000
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.pipeline import PipelineConfig, _train_and_evaluate


def main() -> None:
    """Train and evaluate one run per seed, two at a time."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default="TCL/WallFollow-v0")
    parser.add_argument("--scenario", default="sinusoidal")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="runs/true_cost_transfer")
    parser.add_argument("--results", default="benchmarks/results/true_cost_transfer.json")
    parser.add_argument(
        "--saclag", default="{}", help="more SACLag keyword arguments, JSON (e.g. the multiplier)"
    )
    parser.add_argument(
        "--mirror-demonstrations",
        action="store_true",
        help="mix the demonstrations and their mirror images in (as tcl demo's option)",
    )
    args = parser.parse_args()
    config = PipelineConfig(
        env_id=args.env, scenario=args.scenario, mirror_demonstrations=args.mirror_demonstrations
    )
    config.validate()
    jobs = [
        {
            "kind": "true_cost",
            "env_id": args.env,
            "env_kwargs": config.env_kwargs,
            "seed": seed,
            "steps": args.steps,
            "episodes": args.episodes,
            "eval_seed": config.eval_seed,
            "demonstration_ratio": config.demonstration_ratio,
            "mirror_demonstrations": config.mirror_demonstrations,
            "net_arch": list(config.net_arch),
            "out": f"{args.out}/seed{seed}",
            "saclag_kwargs": json.loads(args.saclag),
        }
        for seed in args.seeds
    ]
    with ProcessPoolExecutor(args.workers, mp_context=get_context("spawn")) as pool:
        results = list(pool.map(_train_and_evaluate, jobs))
    rows = [
        {"seed": job["seed"], "env": args.env, "scenario": args.scenario, **result}
        for job, result in zip(jobs, results, strict=True)
    ]
    for row in rows:
        m = row["metrics"]
        print(
            f"seed {row['seed']}: success {m['task_success_rate']:.1%}, goal "
            f"{m['goal_completion_rate']:.1%}, violation {m['violation_rate']:.2%}, "
            f"train {row['train_seconds']:.0f} s"
        )
    write_json_atomic(args.results, rows)


if __name__ == "__main__":
    main()
