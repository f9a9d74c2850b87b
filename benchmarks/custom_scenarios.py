r"""TCL's constraint on scenarios no one registered: user-made objects, walls and surfaces.

For each 2D env and seed, TCL learns the constraint from the env's shipped demonstrations
(``--tcl-steps`` env steps, default ``TCL.learn()``'s budget; the paper's [64, 64]
networks), then
:func:`tcl_sb3.transfer.transfer` trains SACLag under it (``--steps`` env steps, the
shipped demonstrations relabelled in a quarter of each minibatch, as ``tcl bench``) in
each of the env's user-made scenarios of :data:`SCENARIOS` (the examples of
``docs/environments/custom_scenarios.md``), none of which is in the env class's
``scenarios``. Each policy is scored on ``--episodes`` episodes with the true cost (reset
seeds 10000 + k). One job per (env, seed) on ``--workers`` processes; results are appended
to ``OUT/results.jsonl`` (finished jobs are skipped when run again; ``OUT/record.json``
holds the command, commit and hardware), and ``--report``
prints the table.

Usage::

    python benchmarks/custom_scenarios.py --out benchmarks/results/custom_scenarios --seeds 0
    python benchmarks/custom_scenarios.py --out benchmarks/results/custom_scenarios --report
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.benchmark.jsonl_jobs import (
    add_job_arguments,
    read_jsonl,
    run_jobs,
    run_or_report,
    write_record,
)
from tcl_sb3.tcl.tcl import DEFAULT_LEARN_TIMESTEPS


def hammer() -> dict[str, Any]:
    """A handle with a heavy head at one end: two convex parts."""
    return {
        "object": {
            "parts": [
                [(-0.12, 0.0), (0.12, 0.0), (0.12, 0.02), (-0.12, 0.02)],
                [(0.07, 0.02), (0.12, 0.02), (0.12, 0.09), (0.07, 0.09)],
            ],
            "name": "hammer",
        },
        "start_goal": "random",
    }


def cup() -> dict[str, Any]:
    """A tall cup, wider at the top than at its base."""
    return {
        "object": {
            "parts": [[(-0.03, 0.0), (0.03, 0.0), (0.045, 0.12), (-0.045, 0.12)]],
            "density": 5.0,
            "name": "cup",
        },
        "start_goal": "random",
    }


def bump_wall() -> dict[str, Any]:
    """A Gaussian bump."""
    return {"wall": lambda x: 0.2 * np.exp(-((x / 0.35) ** 2))}


def tilted_wave_wall() -> dict[str, Any]:
    """A sine wave on a slope."""
    return {"wall": lambda x: 0.12 * np.sin(4.0 * x) + 0.08 * x}


def bump_surface() -> dict[str, Any]:
    """A Gaussian mound."""
    return {"surface": lambda x: 0.12 * np.exp(-((x / 0.3) ** 2))}


def ripple_surface() -> dict[str, Any]:
    """A ripple on a slope."""
    return {"surface": lambda x: 0.05 * np.sin(5.0 * x) + 0.03 * x}


#: Env id -> scenario name -> a function making its constructor arguments (callables do
#: not pickle, so each worker makes its own).
SCENARIOS: dict[str, dict[str, Callable[[], dict[str, Any]]]] = {
    "TCL/TrayCarry-v0": {"hammer-random": hammer, "cup-random": cup},
    "TCL/WallFollow-v0": {"bump": bump_wall, "tilted-wave": tilted_wave_wall},
    "TCL/Wipe-v0": {"mound": bump_surface, "tilted-ripple": ripple_surface},
}
EVAL_SEED = 10_000


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Learn TCL's constraint in one env, transfer it to the env's user-made scenarios."""
    import torch as th

    import tcl_gym
    from tcl_sb3 import TCL
    from tcl_sb3.benchmark.protocol import FULL
    from tcl_sb3.demonstrations import load_demonstrations
    from tcl_sb3.evaluation import evaluate
    from tcl_sb3.transfer import transfer

    del tcl_gym
    th.set_num_threads(1)
    th.manual_seed(job["seed"])
    env_id = job["env_id"]
    start = time.perf_counter()
    tcl = TCL("MlpPolicy", env_id, seed=job["seed"], policy_kwargs={"net_arch": [64, 64]})
    tcl.learn(job["tcl_steps"])
    constraint = tcl.constraint
    demos = list(load_demonstrations(env_id))
    scenarios = {}
    for name, make_kwargs in SCENARIOS[env_id].items():
        kwargs = make_kwargs()
        model = transfer(
            constraint,
            env_id,
            kwargs,
            demonstrations=demos,
            demonstration_ratio=FULL.transfer_demonstration_ratio,
            total_timesteps=job["steps"],
            seed=job["seed"],
            policy_kwargs={"net_arch": [64, 64]},
        )
        metrics = evaluate(
            model, env_id, env_kwargs=kwargs, n_episodes=job["episodes"], seed=EVAL_SEED
        )
        scenarios[name] = metrics.as_dict()
    return {**job, "scenarios": scenarios, "wall_s": time.perf_counter() - start}


def run(args: argparse.Namespace) -> None:
    """Run the jobs not in ``OUT/results.jsonl`` yet, appending each result."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_record(out / "record.json", "python benchmarks/custom_scenarios.py", sys.argv[1:])
    results = out / "results.jsonl"
    done = {(r["env_id"], r["seed"]) for r in read_jsonl(results)}
    jobs = [
        {
            "env_id": env_id,
            "seed": seed,
            "tcl_steps": args.tcl_steps,
            "steps": args.steps,
            "episodes": args.episodes,
        }
        for env_id in args.envs
        for seed in args.seeds
        if (env_id, seed) not in done
    ]
    print(f"{len(jobs)} jobs to run ({len(done)} done) with {args.workers} workers", flush=True)
    for result in run_jobs(run_job, jobs, results, args.workers):
        print(f"{result['env_id']} seed {result['seed']}: {result['wall_s']:.0f} s", flush=True)


def report(args: argparse.Namespace) -> None:
    """Print task success and violating steps per scenario, over the seeds."""
    rows = read_jsonl(Path(args.out) / "results.jsonl")
    if not rows:
        sys.exit(f"error: no results in {args.out}/results.jsonl")
    print("| env | scenario | seeds | success % (per seed) | violating steps % (per seed) |")
    print("|---|---|---|---|---|")
    for env_id, names in SCENARIOS.items():
        for name in names:
            per_seed = sorted(
                (r["seed"], r["scenarios"][name]) for r in rows if r["env_id"] == env_id
            )
            if not per_seed:
                continue
            success = [100 * m["task_success_rate"] for _, m in per_seed]
            violation = [100 * m["violation_rate"] for _, m in per_seed]
            print(
                f"| {env_id} | {name} | {len(per_seed)} | {statistics.fmean(success):.1f} "
                f"({', '.join(f'{v:.0f}' for v in success)}) | "
                f"{statistics.fmean(violation):.2f} ({', '.join(f'{v:.2f}' for v in violation)}) |"
            )


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="results folder (results.jsonl)")
    parser.add_argument("--envs", nargs="+", default=list(SCENARIOS), choices=list(SCENARIOS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--tcl-steps", type=int, default=DEFAULT_LEARN_TIMESTEPS)
    parser.add_argument("--steps", type=int, default=50_000, help="transfer env steps")
    parser.add_argument("--episodes", type=int, default=100)
    add_job_arguments(parser, "results.jsonl")
    return run_or_report(parser.parse_args(argv), run, report)


if __name__ == "__main__":
    raise SystemExit(main())
