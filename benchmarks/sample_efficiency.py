r"""Sample efficiency: task success and violating steps against env steps, per learner.

Each constrained learner (``--learners``: SACLag, TQCLag, CrossQLag) trains on the env's
**true** cost (``info["cost"]``, the upper bound of any learned constraint) in every test
scenario of each env (the env class's ``test_scenarios``: TrayCarry's six object x
start-goal cells, WallFollow's random sinusoidal walls, Wipe's random sinusoidal surfaces),
with the settings of ``tcl bench``'s true-cost reference: [64, 64] networks, batch 256,
per-step cost limit 0 with transfer's PID multiplier
(:data:`tcl_sb3.transfer.TRANSFER_MULTIPLIER`), and the env's shipped demonstrations mixed
into a quarter of each minibatch (relabelled by the env). Every ``--eval-every`` env steps
the policy is evaluated (deterministic actions) on ``--episodes`` episodes of the same
scenario, episode ``k`` reset with seed ``10000 + k`` (``tcl bench``'s test set).

One job per (learner, env, scenario, seed), run by ``--workers`` processes (one torch
thread each); finished jobs are appended to ``OUT/curves.jsonl`` and skipped when the
command is run again. ``--report`` only reads ``OUT/curves.jsonl`` and prints, per env and
learner, the mean and the per-seed range of task success and violating steps at each
checkpoint (the mean over the env's scenarios first), and the first checkpoint where the
mean reaches >= 95% success with <= 0.5% violating steps; ``--figure PNG`` draws success
and violating steps against env steps (one line per learner, the band is the range over
seeds).

Usage::

    python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency \
        --learners SACLag --seeds 0 1 2 --steps 50000 --eval-every 5000 --episodes 100
    python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency \
        --report --figure docs/img/sample_efficiency.png
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tcl_sb3.benchmark.jsonl_jobs import (
    add_job_arguments,
    read_jsonl,
    run_jobs,
    run_or_report,
    write_record,
)

#: The learners on offer (module, class): the constrained off-policy learners of tcl_sb3.
#: ``SACLag-SB3`` is SACLag with SB3's own modules (actor, critics, Adam), the same functions
#: as SACLag's lean defaults; ``SACLag-PID10`` and ``CrossQLag-PID10`` use 10x the
#: transfer's PID gains (:data:`LEARNER_KWARGS`).
LEARNERS = {
    "SACLag": ("tcl_sb3.sac_lag", "SACLag"),
    "SACLag-SB3": ("tcl_sb3.sac_lag", "SACLag"),
    "SACLag-PID10": ("tcl_sb3.sac_lag", "SACLag"),
    "SACLag-UTD2": ("tcl_sb3.sac_lag", "SACLag"),
    "TQCLag": ("tcl_sb3.tqc_lag", "TQCLag"),
    "CrossQLag": ("tcl_sb3.crossq_lag", "CrossQLag"),
    "CrossQLag-PID10": ("tcl_sb3.crossq_lag", "CrossQLag"),
}


#: The transfer's PID rule (``tcl_sb3.transfer.TRANSFER_MULTIPLIER``) at 10x its gains.
PID10: dict[str, Any] = {"lagrange_update": "pid", "pid_kp": 10.0, "pid_ki": 1e-3}

#: Arguments a learner variant sets over the transfer's (its multiplier's included).
LEARNER_KWARGS: dict[str, dict[str, Any]] = {
    "SACLag-PID10": PID10,
    "CrossQLag-PID10": PID10,
    # Two gradient steps per env step (update-to-data ratio 2), the transfer's multiplier
    "SACLag-UTD2": {"gradient_steps": 2},
}


def sb3_modules() -> dict[str, Any]:
    """The policy arguments of ``SACLag-SB3``: SB3's SAC actor, critics and Adam."""
    import torch as th
    from stable_baselines3.common.policies import ContinuousCritic
    from stable_baselines3.sac.policies import Actor

    return {
        "actor_class": Actor,
        "critic_class": ContinuousCritic,
        "optimizer_class": th.optim.Adam,
        "optimizer_kwargs": {"fused": True},
    }


ENVS = ("TCL/TrayCarry-v0", "TCL/WallFollow-v0", "TCL/Wipe-v0")
EVAL_SEED = 10_000
SUCCESS_TARGET, VIOLATION_TARGET = 0.95, 0.005


def job_key(job: dict[str, Any]) -> str:
    return f"{job['learner']}|{job['env_id']}|{job['scenario']}|{job['seed']}"


def run_job(job: dict[str, Any]) -> dict[str, Any]:
    """Train one learner on one scenario's true cost and evaluate it along the way."""
    import importlib

    import gymnasium as gym
    import numpy as np
    import torch as th
    from stable_baselines3.common.callbacks import BaseCallback

    import tcl_gym
    from tcl_sb3.benchmark.jobs import scenario_kwargs
    from tcl_sb3.benchmark.protocol import FULL
    from tcl_sb3.demonstrations import load_demonstrations, shipped_env_ids
    from tcl_sb3.evaluation import evaluate
    from tcl_sb3.transfer import with_transfer_multiplier

    del tcl_gym  # registers the ids
    th.set_num_threads(1)
    th.manual_seed(job["seed"])
    np.random.seed(job["seed"])  # noqa: NPY002
    module, name = LEARNERS[job["learner"]]
    learner_class = getattr(importlib.import_module(module), name)
    env_kwargs = scenario_kwargs(job["env_id"], [job["scenario"]])[job["scenario"]]
    curve: list[dict[str, float]] = []

    class EvalCurve(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % job["eval_every"] == 0:
                metrics = evaluate(
                    self.model,
                    job["env_id"],
                    env_kwargs=env_kwargs,
                    n_episodes=job["episodes"],
                    seed=EVAL_SEED,
                )
                curve.append(
                    {
                        "steps": self.num_timesteps,
                        "task_success_rate": metrics.task_success_rate,
                        "violation_rate": metrics.violation_rate,
                        "goal_completion_rate": metrics.goal_completion_rate,
                        # The multiplier and the training rollouts' violating-step rate it
                        # is updated from (its measurement window)
                        "lagrange_multiplier": float(self.model.lagrange_multiplier),
                        "training_violation_rate": self.model.measured_cost(),
                        "wall_s": time.perf_counter() - start,
                    }
                )
            return True

    demos = list(load_demonstrations(job["env_id"])) if job["env_id"] in shipped_env_ids() else None
    kwargs = with_transfer_multiplier(
        {
            **json.loads(json.dumps(FULL.saclag_kwargs)),  # a deep copy: SB3 edits it
            "cost_limit": FULL.true_cost_limit,
            "cost_limit_type": "per_step",
        }
    )
    if demos is not None:
        kwargs["demonstration_ratio"] = FULL.transfer_demonstration_ratio
    kwargs.update(LEARNER_KWARGS.get(job["learner"], {}))
    if job["learner"] == "SACLag-SB3":
        kwargs["policy_kwargs"] = {**kwargs.get("policy_kwargs", {}), **sb3_modules()}
    start = time.perf_counter()
    model = learner_class(
        "MlpPolicy",
        gym.make(job["env_id"], **env_kwargs),
        demonstrations=demos,
        seed=job["seed"],
        **kwargs,
    )
    model.learn(job["steps"], callback=EvalCurve())
    return {**job, "curve": curve, "wall_s": time.perf_counter() - start}


def run(args: argparse.Namespace) -> None:
    import tcl_gym
    from tcl_sb3.benchmark.protocol import EnvProtocol

    del tcl_gym
    known = {name for env_id in args.envs for name in EnvProtocol.of(env_id, 1).scenarios}
    unknown = sorted(set(args.scenarios or ()) - known)
    if unknown:
        sys.exit(
            f"error: {unknown} are not test scenarios of {args.envs}; choose from {sorted(known)}"
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_record(out / "record.json", "python benchmarks/sample_efficiency.py", sys.argv[1:])
    results = out / "curves.jsonl"
    done = {job_key(r) for r in read_jsonl(results)}
    jobs = [
        {
            "learner": learner,
            "env_id": env_id,
            "scenario": scenario,
            "seed": seed,
            "steps": args.steps,
            "eval_every": args.eval_every,
            "episodes": args.episodes,
        }
        for env_id in args.envs
        for scenario in EnvProtocol.of(env_id, 1).scenarios
        if args.scenarios is None or scenario in args.scenarios
        for seed in args.seeds
        for learner in args.learners
    ]
    jobs = [job for job in jobs if job_key(job) not in done]
    print(f"{len(jobs)} jobs to run ({len(done)} done) with {args.workers} workers", flush=True)
    for result in run_jobs(run_job, jobs, results, args.workers):
        last = result["curve"][-1] if result["curve"] else {}
        print(
            f"{job_key(result)}: success {last.get('task_success_rate')}, "
            f"violating steps {last.get('violation_rate')}, {result['wall_s']:.0f} s",
            flush=True,
        )


def report(args: argparse.Namespace) -> None:
    from tcl_sb3.benchmark.learning_curves import (
        first_checkpoint_reaching,
        label_scenario_subsets,
        summarise_curves,
    )

    summary = summarise_curves(label_scenario_subsets(read_jsonl(Path(args.out) / "curves.jsonl")))
    if not summary:
        sys.exit(f"error: no results in {args.out}/curves.jsonl")
    print(
        "| env | learner | seeds | steps | success % (min-max over seeds) | "
        "violating steps % (min-max) |"
    )
    print("|---|---|---|---|---|---|")
    for (env_id, learner), points in summary.items():
        for p in points:
            print(
                f"| {env_id} | {learner} | {p.seeds} | {p.steps} "
                f"| {100 * p.success:.1f} ({100 * p.success_range[0]:.1f}-"
                f"{100 * p.success_range[1]:.1f}) "
                f"| {100 * p.violation:.2f} ({100 * p.violation_range[0]:.2f}-"
                f"{100 * p.violation_range[1]:.2f}) |"
            )
    print("\nFirst checkpoint at >= 95% success and <= 0.5% violating steps (mean over seeds):")
    for (env_id, learner), points in summary.items():
        first = first_checkpoint_reaching(points, SUCCESS_TARGET, VIOLATION_TARGET)
        print(f"- {env_id} {learner}: {first.steps if first is not None else 'not reached'}")
    if args.figure:
        figure(summary, Path(args.figure))


def figure(summary: dict[tuple[str, str], list[Any]], path: Path) -> None:
    """Success (top) and violating steps (bottom) against env steps, one panel per env."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = sorted({env_id for env_id, _ in summary})
    fig, axes = plt.subplots(2, len(envs), figsize=(4.2 * len(envs), 6), squeeze=False)
    # One colour per learner across the panels (an env's panel may miss some learners)
    colors = {learner: f"C{i}" for i, learner in enumerate(sorted({name for _, name in summary}))}
    for col, env_id in enumerate(envs):
        for (env, learner), points in summary.items():
            if env != env_id:
                continue
            steps = [p.steps / 1000 for p in points]
            for row, (mean, ranges) in enumerate(
                (
                    ([p.success for p in points], [p.success_range for p in points]),
                    ([p.violation for p in points], [p.violation_range for p in points]),
                )
            ):
                ax = axes[row][col]
                (line,) = ax.plot(
                    steps,
                    [100 * m for m in mean],
                    marker="o",
                    ms=3,
                    color=colors[learner],
                    label=learner,
                )
                ax.fill_between(
                    steps,
                    [100 * low for low, _ in ranges],
                    [100 * high for _, high in ranges],
                    color=line.get_color(),
                    alpha=0.2,
                )
        axes[0][col].set_title(env_id.removeprefix("TCL/"))
        axes[0][col].axhline(100 * SUCCESS_TARGET, color="gray", ls=":", lw=1)
        axes[1][col].axhline(100 * VIOLATION_TARGET, color="gray", ls=":", lw=1)
        axes[0][col].set_ylim(0, 101)
        axes[1][col].set_xlabel("env steps (thousands)")
    axes[0][0].set_ylabel("task success (%)")
    axes[1][0].set_ylabel("violating steps (%)")
    handles = [
        matplotlib.lines.Line2D([], [], color=color, marker="o", ms=3, label=learner)
        for learner, color in colors.items()
    ]
    ncol = min(len(handles), 4)
    rows = -(-len(handles) // ncol)  # the legend's rows under the panels
    fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False)
    fig.tight_layout(rect=(0, 0.035 * rows + 0.02, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="results folder (curves.jsonl)")
    parser.add_argument("--learners", nargs="+", default=["SACLag"], choices=sorted(LEARNERS))
    parser.add_argument("--envs", nargs="+", default=list(ENVS))
    parser.add_argument(
        "--scenarios", nargs="+", help="only these test scenarios (default: every one)"
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--eval-every", type=int, default=5_000)
    parser.add_argument("--episodes", type=int, default=100)
    add_job_arguments(parser, "curves.jsonl")
    parser.add_argument("--figure", help="with --report: write the figure to this PNG")
    return run_or_report(parser.parse_args(argv), run, report)


if __name__ == "__main__":
    raise SystemExit(main())
