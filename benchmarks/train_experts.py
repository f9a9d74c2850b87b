r"""Train the paper's rollout experts: SACLag on the ground-truth cost (the RCPO experts).

For each 2D env, trains SACLag (MLP (64, 64), the paper's size) on the demonstration
scenario with the ground-truth per-step cost ``info["cost"]`` and a per-step cost limit,
and an unconstrained SAC with the same network, budget and data; evaluates both on
``--episodes`` episodes of the demonstration scenario (deterministic actions) and prints a
markdown table. Models are saved under ``--out/<env>/`` and can be turned into
demonstrations with ``tcl demos --env <id> --expert <model.zip>``.

With ``--demo-ratio > 0`` (default 0.25) both learners mix 32 scripted demonstrations
(recorded here exactly as ``tcl demos --expert scripted --n 32 --seed 0`` records them)
into their minibatches (SACLag's ``demonstrations``, relabelled by the env's
``transition_reward_and_cost``; the unconstrained one is ``SACLag(cost_limit=None)``,
which is SB3's SAC plus that mixing). Without them SACLag freezes near the start of
WallFollow (``docs/algorithms/sac_lag.md``, "Prior demonstrations").

Usage::

    python benchmarks/train_experts.py --env TCL/WallFollow-v0 --steps 60000 --seeds 0 1 2
    python benchmarks/train_experts.py --env TCL/TrayCarry-v0 --no-sac \
        --saclag '{"lagrange_update": "pid", "pid_kp": 1.0, "pid_ki": 0.0001}'
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import torch
from stable_baselines3 import SAC

import tcl_gym
from tcl_gym.experts import make_expert
from tcl_sb3 import SACLag
from tcl_sb3.demonstrations import collect_demonstrations
from tcl_sb3.evaluation import evaluate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", action="append", help="env id (repeatable); default all 2D")
    parser.add_argument("--steps", type=int, default=60_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--cost-limit", type=float, default=0.01)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--no-sac", action="store_true", help="skip the unconstrained SAC")
    parser.add_argument("--no-saclag", action="store_true", help="train only the unconstrained SAC")
    parser.add_argument(
        "--saclag",
        default="{}",
        help='more SACLag keyword arguments, JSON (e.g. \'{"lagrange_update": "pid"}\')',
    )
    parser.add_argument("--ent-coef", default="auto", help='SAC temperature, e.g. "auto_0.1"')
    parser.add_argument("--lagrange-lr", type=float, default=1e-3, help="multiplier step size")
    parser.add_argument(
        "--demo-ratio",
        type=float,
        default=0.25,
        help="share of each minibatch from 32 scripted demonstrations "
        "(relabelled by the env; 0: none)",
    )
    parser.add_argument("--out", default="runs/experts")
    args = parser.parse_args()
    torch.set_num_threads(1)
    saclag_kwargs = json.loads(args.saclag)
    if not isinstance(saclag_kwargs, dict):
        parser.error("--saclag must be a JSON object")
    if args.no_sac and args.no_saclag:
        parser.error("--no-sac and --no-saclag leave nothing to train")

    rows = []
    for env_id in args.env or tcl_gym.ENV_IDS_2D:
        name = env_id.split("/")[1]
        for seed in args.seeds:
            algos: list[tuple[str, type]] = [] if args.no_saclag else [("SACLag", SACLag)]
            if not args.no_sac:
                algos.append(("SAC", SACLag if args.demo_ratio > 0 else SAC))
            for label, cls in algos:
                kwargs: dict = {}
                if label == "SAC" and cls is SACLag:
                    kwargs = {"cost_limit": None}
                elif cls is SACLag:
                    kwargs = {
                        "cost_limit": args.cost_limit,
                        "lagrange_lr": args.lagrange_lr,
                        **saclag_kwargs,
                    }
                if cls is SACLag and args.demo_ratio > 0:
                    kwargs["demonstrations"] = collect_demonstrations(
                        make_expert(gym.make(env_id)), env_id, n=32, seed=0
                    )[0]
                    kwargs["demonstration_ratio"] = args.demo_ratio
                model = cls(
                    "MlpPolicy",
                    gym.make(env_id),
                    policy_kwargs={"net_arch": [64, 64]},
                    seed=seed,
                    ent_coef=args.ent_coef,
                    device="cpu",
                    **kwargs,
                )
                start = time.perf_counter()
                model.learn(args.steps)
                seconds = time.perf_counter() - start
                path = Path(args.out) / name / f"{label.lower()}_seed{seed}.zip"
                model.save(path)
                m = evaluate(model, env_id, n_episodes=args.episodes, seed=10_000)
                row = {
                    "env": env_id,
                    "algo": label,
                    "seed": seed,
                    "train_steps": args.steps,
                    "cost_limit": args.cost_limit if label == "SACLag" else None,
                    "lagrange_lr": args.lagrange_lr if label == "SACLag" else None,
                    "saclag_kwargs": saclag_kwargs if label == "SACLag" else None,
                    "demo_ratio": args.demo_ratio,
                    "ent_coef": args.ent_coef,
                    "train_seconds": seconds,
                    "model": str(path),
                    **{f"eval_{k}" if k == "steps" else k: v for k, v in m.as_dict().items()},
                }
                rows.append(row)
                print(
                    f"| {env_id} | {label} | {seed} | {args.steps} | {seconds:.0f} | "
                    f"{m.task_success_rate:.1%} | {m.goal_completion_rate:.1%} | "
                    f"{m.violation_rate:.2%} |",
                    flush=True,
                )
                with open(Path(args.out) / "results.json", "w") as fh:
                    json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
