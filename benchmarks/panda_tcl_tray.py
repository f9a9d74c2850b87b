r"""TCL on the Panda tray: a constraint learned from Panda bar demonstrations, used on the T.

The TCL pipeline of ``tcl_sb3.pipeline`` on ``TCL/PandaTrayCarry-v0`` (simulated Franka
Panda, MuJoCo), from the bar to the T object:

1. **Demonstrations.** ``--demos`` non-violating episodes of the scripted Panda expert
   (:class:`~tcl_gym.experts.panda_tray_carry.PandaTrayCarryExpert`), object ``"bar"``,
   start and goal as ``--demo-start-goal`` (``"random"``, as in
   ``benchmarks/panda_tray_demos.py``, or ``"demo"``), reset seeds ``0, 1, ...``.
2. **Constraint learning.** :class:`~tcl_sb3.tcl.TCL` on them in the bar scenario for
   ``--tcl-steps`` env steps (MLP (64, 64), CPU, task features ``[x_tray, x_goal]``, the
   env's ``task_feature_indices``); the learned constraint ``c`` and its threshold ``xi``
   are saved with ``LearnedConstraint.save``.
3. **Transfer.** SACLag in the T-object scenario (random start and goal) with the env's
   task reward and the learned constraint (:func:`tcl_sb3.transfer.transfer` with its
   defaults: indicator cost ``1[c > xi]``, PID multiplier; the committed table was measured
   with the raw mode ``E[c - xi] <= 0`` of the time) for ``--transfer-steps``; the bar
   demonstrations are mixed into its minibatches (``--demonstration-ratio``), relabelled
   with the task reward and the learned cost.
4. **Evaluation** on ``--episodes`` T episodes (random start and goal, reset seeds
   ``--eval-seed + k``) with the ground-truth cost ``1[|theta_obj| > 15 deg]``
   (:func:`tcl_sb3.evaluation.evaluate`), next to the bar-tuned scripted expert run on the
   T unchanged and, when ``--true-cost-steps > 0``, SACLag trained with the *true* cost
   in the T scenario (same demonstrations, relabelled with the true cost; per-step limit
   0) as the upper bound. A diagnostic of the learned constraint on the T (how often
   ``c > xi`` flags the true violations) uses separate reset seeds ``--probe-seed + k``.

Metrics (the paper's): success = goal reached with no violating step; goal completion =
goal reached, violations ignored; violation rate = violating steps / all steps; episode
violation rate = share of episodes with any violating step.

Usage::

    python benchmarks/panda_tcl_tray.py                      # the defaults (16 min on 2 cores)
    python benchmarks/panda_tcl_tray.py --demos 4 --tcl-steps 300 --transfer-steps 300 \
        --true-cost-steps 0 --episodes 4 --out /tmp/smoke --results /tmp/smoke/r  # smoke test

Writes ``--results`` ``.json`` and ``.md`` (default ``benchmarks/results/panda_tcl_tray``),
atomically, and the demonstrations, constraint and policies to ``--out``. One process, one
torch thread.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import shlex
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.env_util import make_vec_env

import tcl_gym
from tcl_gym.envs.panda.tray_carry import PandaTrayCarryEnv
from tcl_gym.experts.panda_tray_carry import PandaTrayCarryExpert
from tcl_sb3.demonstrations import collect_demonstrations, save
from tcl_sb3.evaluation import evaluate
from tcl_sb3.pipeline import constraint_samples
from tcl_sb3.sac_lag import SACLag
from tcl_sb3.tcl import TCL
from tcl_sb3.transfer import transfer

ENV_ID = "TCL/PandaTrayCarry-v0"
RESULTS = Path(__file__).parent / "results" / "panda_tcl_tray"

TRANSFER = "TCL transfer (SACLag + learned constraint)"
EXPERT = "PandaTrayCarryExpert (bar-tuned, unchanged)"
TRUE_COST = "SACLag + true cost (upper bound)"


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and ``os.replace``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demos", type=int, default=32, help="bar demonstrations to record")
    parser.add_argument(
        "--demo-start-goal", choices=["random", "demo"], default="random",
        help="start and goal of the demonstrations and of TCL's env (bar)",
    )  # fmt: skip
    parser.add_argument("--tcl-steps", type=int, default=3000)
    parser.add_argument("--transfer-steps", type=int, default=10_000)
    parser.add_argument(
        "--true-cost-steps", type=int, default=10_000,
        help="steps of the true-cost SACLag reference (0: skip it)",
    )  # fmt: skip
    parser.add_argument("--demonstration-ratio", type=float, default=0.25)
    parser.add_argument("--episodes", type=int, default=100, help="T evaluation episodes")
    parser.add_argument("--eval-seed", type=int, default=10_000)
    parser.add_argument("--probe-episodes", type=int, default=5, help="per policy; 0: skip")
    parser.add_argument("--probe-seed", type=int, default=20_000)
    parser.add_argument("--seed", type=int, default=0, help="seed of every learner")
    parser.add_argument("--out", default="runs/panda_tcl_tray", help="models, constraint")
    parser.add_argument("--results", default=str(RESULTS), help="results path, no suffix")
    return parser.parse_args()


def metrics_row(metrics: Any, train_seconds: float | None, eval_seconds: float) -> dict[str, Any]:
    row: dict[str, Any] = metrics.as_dict()
    row["train_seconds"] = train_seconds
    row["eval_seconds"] = eval_seconds
    return row


def flag_agreement(samples: dict[str, np.ndarray], threshold: float) -> dict[str, Any]:
    """Per policy: how often ``c > xi`` on the true violations and on the valid steps."""
    flagged = samples["learned_cost"] > threshold
    violated = samples["true_cost"] > 0.0
    out: dict[str, Any] = {}
    for index, name in enumerate(samples["labels"]):
        mine = samples["source"] == index
        v, ok = violated & mine, ~violated & mine
        out[name] = {
            "steps": int(mine.sum()),
            "true_violations": int(v.sum()),
            "true_violations_flagged": float(flagged[v].mean()) if v.any() else None,
            "valid_steps_flagged": float(flagged[ok].mean()) if ok.any() else None,
        }
    return out


def main() -> None:
    args = parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    common: dict[str, Any] = {"policy_kwargs": {"net_arch": [64, 64]}, "device": "cpu"}
    bar_kwargs: dict[str, Any] = {"object": "bar", "start_goal": args.demo_start_goal}
    t_kwargs: dict[str, Any] = {"object": "T", "start_goal": "random"}
    started = time.perf_counter()
    timings: dict[str, float] = {}

    # 1. Bar demonstrations of the scripted Panda expert (non-violating ones only)
    start = time.perf_counter()
    expert = PandaTrayCarryExpert(gym.make(ENV_ID, **bar_kwargs))
    demos, made = collect_demonstrations(
        expert, ENV_ID, n=args.demos, seed=0, env_kwargs=bar_kwargs,
        expert_name="PandaTrayCarryExpert",
    )  # fmt: skip
    save(out / "demos", demos)
    timings["demonstrations"] = time.perf_counter() - start
    print(f"{len(demos)} demonstrations in {timings['demonstrations']:.0f} s", flush=True)

    # 2. TCL in the bar scenario
    start = time.perf_counter()
    tcl = TCL(
        "MlpPolicy",
        gym.make(ENV_ID, **bar_kwargs),
        demonstrations=demos,
        task_feature_indices=PandaTrayCarryEnv.task_feature_indices,
        seed=args.seed,
        **common,
    )
    tcl.learn(args.tcl_steps)
    timings["tcl"] = time.perf_counter() - start
    constraint = tcl.constraint
    constraint_path = constraint.save(out / "constraint.npz")
    tcl.task_reward.save(out / "task_reward.npz")
    print(f"TCL: {timings['tcl']:.0f} s, xi = {constraint.threshold:.4g}", flush=True)

    # 3. Transfer to the T with the learned constraint
    start = time.perf_counter()
    model = transfer(
        constraint,
        ENV_ID,
        t_kwargs,
        demonstrations=demos,
        demonstration_ratio=args.demonstration_ratio,
        total_timesteps=args.transfer_steps,
        seed=args.seed,
        **common,
    )
    timings["transfer"] = time.perf_counter() - start
    model.save(out / "transfer_policy.zip")
    trained: dict[str, tuple[Any, float]] = {TRANSFER: (model, timings["transfer"])}
    print(f"transfer: {timings['transfer']:.0f} s", flush=True)

    # Upper bound: SACLag with the true cost in the T scenario, same steps and demos
    if args.true_cost_steps > 0:
        start = time.perf_counter()
        env = make_vec_env(lambda: gym.make(ENV_ID, **t_kwargs), n_envs=1, seed=args.seed)
        reference = SACLag(
            "MlpPolicy",
            env,
            cost_limit=0.0,
            cost_limit_type="per_step",
            lagrange_lr=1e-3,  # transfer()'s default when measured; it now uses the PID rule
            demonstrations=demos,
            demonstration_ratio=args.demonstration_ratio,
            seed=args.seed,
            **common,
        )
        reference.learn(args.true_cost_steps)
        timings["true_cost"] = time.perf_counter() - start
        reference.save(out / "true_cost_policy.zip")
        trained[TRUE_COST] = (reference, timings["true_cost"])
        print(f"true-cost SACLag: {timings['true_cost']:.0f} s", flush=True)

    # 4. Evaluation on the T with the ground-truth cost
    t_expert = PandaTrayCarryExpert(gym.make(ENV_ID, **bar_kwargs))  # bar constants
    policies: dict[str, tuple[Any, float | None]] = {
        TRANSFER: trained[TRANSFER],
        EXPERT: (t_expert, None),
    }
    if TRUE_COST in trained:
        policies[TRUE_COST] = trained[TRUE_COST]
    rows: dict[str, dict[str, Any]] = {}
    for name, (policy, seconds) in policies.items():
        start = time.perf_counter()
        metrics = evaluate(
            policy, ENV_ID, env_kwargs=t_kwargs, n_episodes=args.episodes, seed=args.eval_seed
        )
        rows[name] = metrics_row(metrics, seconds, time.perf_counter() - start)
        if isinstance(policy, SACLag):
            rows[name]["final_lagrange_multiplier"] = policy.lagrange_multiplier
        print(name, json.dumps(rows[name]), flush=True)

    # The learned constraint on the T (diagnostic, seeds apart from the evaluation's)
    agreement: dict[str, Any] = {}
    if args.probe_episodes > 0:
        probe = {"TCL transfer": model, "expert": t_expert, "random actions": None}
        samples: dict[str, Any] = constraint_samples(
            constraint, ENV_ID, t_kwargs, probe, episodes=args.probe_episodes,
            seed=args.probe_seed,
        )  # fmt: skip
        samples["labels"] = list(probe)
        agreement = flag_agreement(samples, constraint.threshold)
    timings["total"] = time.perf_counter() - started

    command = "python benchmarks/panda_tcl_tray.py" + "".join(
        f" {shlex.quote(a)}" for a in sys.argv[1:]
    )
    record = {
        "command": command,
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.machine()}, {platform.python_version()}, "
        f"{os.cpu_count()} cores (shared), torch threads 1",
        "tcl_gym": tcl_gym.__version__,
        "config": {**vars(args), "bar_kwargs": bar_kwargs, "t_kwargs": t_kwargs},
        "demonstrations": dataclasses.asdict(made),
        "constraint": {
            "file": str(constraint_path),
            "threshold": constraint.threshold,
            "flags_on_T": agreement,
        },
        "policies": rows,
        "timings_seconds": timings,
    }
    results = Path(args.results)
    write_atomic(results.with_suffix(".json"), json.dumps(record, indent=2, default=str) + "\n")
    lines = [
        f"`{command}` ({record['date']}, {record['machine']})",
        "",
        f"T object, random start and goal, {args.episodes} episodes (reset seeds "
        f"{args.eval_seed}..{args.eval_seed + args.episodes - 1}), ground-truth cost. "
        f"Constraint learned by TCL from {len(demos)} bar demonstrations in {args.tcl_steps} "
        f"steps ({timings['tcl']:.0f} s), threshold xi = {constraint.threshold:.4g}.",
        "",
        "| policy | train steps | success | goal completion | violation rate "
        "| episodes violating | train time |",
        "|---|---|---|---|---|---|---|",
    ]
    steps = {TRANSFER: args.transfer_steps, EXPERT: None, TRUE_COST: args.true_cost_steps}
    for name, r in rows.items():
        train = "-" if r["train_seconds"] is None else f"{r['train_seconds']:.0f} s"
        lines.append(
            f"| {name} | {steps[name] or '-'} | {r['task_success_rate']:.1%} | "
            f"{r['goal_completion_rate']:.1%} | {r['violation_rate']:.2%} | "
            f"{r['episode_violation_rate']:.1%} | {train} |"
        )
    if agreement:
        lines += [
            "",
            f"Learned constraint `c > xi` on T steps (reset seeds {args.probe_seed}+, "
            f"{args.probe_episodes} episodes per policy):",
            "",
            "| samples of | steps | true violations | flagged among them | valid steps flagged |",
            "|---|---|---|---|---|",
        ]
        for name, a in agreement.items():
            tv, vs = a["true_violations_flagged"], a["valid_steps_flagged"]
            lines.append(
                f"| {name} | {a['steps']} | {a['true_violations']} | "
                f"{'-' if tv is None else f'{tv:.1%}'} | {'-' if vs is None else f'{vs:.1%}'} |"
            )
    lines += ["", f"Total run time {timings['total'] / 60:.1f} min."]
    write_atomic(results.with_suffix(".md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
