"""Transfer one saved constraint under one setting and evaluate it on the novel scenario.

The ablations of the transfer step on the Results page (cost mode, budget, multiplier
rule) run this on the ``constraint.npz`` that ``tcl demo`` wrote, so the constraint is
fixed and only the transfer changes::

    python benchmarks/transfer_ablation.py runs/demo/constraint.npz --cost-mode raw \
        --steps 20000 --seed 0 --out benchmarks/results/transfer_raw_seed0.json
    python benchmarks/transfer_ablation.py runs/demo/constraint.npz --steps 60000 \
        --saclag '{"lagrange_update": "pid", "pid_kp": 1.0, "pid_ki": 1e-4}' --out ...
    python benchmarks/transfer_ablation.py runs/tray_T_s0/constraint.npz \
        --env TCL/TrayCarry-v0 --env-kwargs '{"object": "T", "start_goal": "random"}' \
        --mirror-demonstrations --steps 60000 --seed 0 --out ...

SACLag as in ``tcl demo``: MLP (64, 64), the demonstrations of the env relabelled in 25%
of each minibatch, one thread; 100 evaluation episodes, reset seeds 10000-10099, with the
ground-truth cost.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch

from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.demonstrations import load, load_demonstrations, mirror_demonstrations
from tcl_sb3.evaluation import evaluate
from tcl_sb3.transfer import transfer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("constraint", help="a constraint file (constraint.npz of tcl demo)")
    parser.add_argument("--env", default="TCL/WallFollow-v0")
    parser.add_argument("--env-kwargs", default='{"wall": "sinusoidal"}', help="JSON")
    parser.add_argument("--cost-mode", default="indicator", choices=["indicator", "raw"])
    parser.add_argument(
        "--indicator-limit",
        type=float,
        default=0.01,
        help="per-step limit of the indicator cost (transfer's default 0.01)",
    )
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--demos", default=None, help="demonstration folder (default: shipped)")
    parser.add_argument(
        "--mirror-demonstrations",
        action="store_true",
        help="mix the demonstrations and their mirror images (the env's symmetry) into SACLag",
    )
    parser.add_argument("--demo-ratio", type=float, default=0.25)
    parser.add_argument("--saclag", default="{}", help="more SACLag keyword arguments, JSON")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--out", required=True, help="result JSON")
    parser.add_argument("--save-model", default=None, help="also save the policy (.zip) here")
    args = parser.parse_args()

    torch.set_num_threads(1)
    env_kwargs = json.loads(args.env_kwargs)
    demos: Any = load(args.demos) if args.demos else load_demonstrations(args.env)
    if args.mirror_demonstrations:
        demos = mirror_demonstrations(demos, gym.make(args.env))
    start = time.perf_counter()
    model = transfer(
        args.constraint,
        args.env,
        env_kwargs,
        cost_mode=args.cost_mode,
        indicator_limit=args.indicator_limit,
        demonstrations=demos,
        demonstration_ratio=args.demo_ratio,
        total_timesteps=args.steps,
        seed=args.seed,
        policy_kwargs={"net_arch": [64, 64]},
        device="cpu",
        **json.loads(args.saclag),
    )
    seconds = time.perf_counter() - start
    if args.save_model is not None:  # for replays (tray_carry_failures.py, constraint_figure.py)
        model.save(args.save_model)
    metrics = evaluate(
        model, args.env, env_kwargs=env_kwargs, n_episodes=args.episodes, seed=10_000
    ).as_dict()
    result = {
        "args": vars(args),
        "train_seconds": seconds,
        "final_lagrange_multiplier": model.lagrange_multiplier,
        **metrics,
    }
    write_json_atomic(Path(args.out), result)
    print(
        f"{args.cost_mode} {args.steps} seed {args.seed}: success "
        f"{metrics['task_success_rate']:.1%}, goal {metrics['goal_completion_rate']:.1%}, "
        f"violation {metrics['violation_rate']:.2%}, lambda {model.lagrange_multiplier:.3g}, "
        f"train {seconds:.0f} s"
    )


if __name__ == "__main__":
    main()
