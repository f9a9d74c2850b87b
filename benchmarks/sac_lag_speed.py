"""Training speed of SACLag against SB3's SAC on the same env, network and steps.

Both algorithms train on Pendulum-v1 with a synthetic cost (``info["cost"] = 1[|theta_dot|
> 4]``, added by :class:`tcl_sb3.common.envs.CostWrapper`; SAC ignores it), with the same
network, batch size and number of steps, one torch thread each. Runs alternate the order
(SAC first, then SACLag first, ...) and the median of each is reported::

    python benchmarks/sac_lag_speed.py --steps 3000 --repeats 3
    python benchmarks/sac_lag_speed.py --steps 3000 --repeats 3 --optimizer loop

``--optimizer defaults`` compares each algorithm as shipped (SB3's SAC uses PyTorch's
per-tensor Adam loop on CPU, SACLag fused Adam); ``loop`` and ``fused`` give both the same
Adam implementation, so the ratio shows the cost of the extra critics alone. SACLag runs
with ``cost_limit=0`` and ``lambda = 1`` at the start, so its cost term is on at every step
(its worst case: with a slack constraint ``lambda`` reaches 0 and the actor skips the cost
critics).

Speed is env steps per second over ``learn()`` after ``learning_starts`` (the warm-up
steps, where neither trains, are excluded by timing from the first training step on).
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback

from tcl_sb3 import SACLag
from tcl_sb3.common.envs import CostWrapper


class _TrainingClock(BaseCallback):
    """Time the steps after ``learning_starts`` (when training runs)."""

    def __init__(self, learning_starts: int, clock: str) -> None:
        super().__init__()
        self.learning_starts = learning_starts
        self.clock = time.perf_counter if clock == "wall" else time.process_time
        self.start: float | None = None
        self.start_step = 0

    def _on_step(self) -> bool:
        if self.start is None and self.num_timesteps >= self.learning_starts:
            self.start = self.clock()
            self.start_step = self.num_timesteps
        return True

    def steps_per_second(self) -> float:
        assert self.start is not None, "training never started"
        return (self.num_timesteps - self.start_step) / (self.clock() - self.start)


def make_env() -> gym.Env[Any, Any]:
    return CostWrapper(gym.make("Pendulum-v1"), lambda obs, action: float(abs(obs[2]) > 4.0))


#: --optimizer: the optimiser keyword arguments of (SAC, SACLag); None is the algorithm's own
#: default (SB3: PyTorch's per-tensor Adam loop on CPU; SACLag: fused Adam).
OPTIMIZERS: dict[str, tuple[dict[str, Any] | None, dict[str, Any] | None]] = {
    "defaults": (None, None),
    "loop": ({}, {}),
    "fused": ({"fused": True}, {"fused": True}),
}


def run(algo: str, args: argparse.Namespace, seed: int) -> float:
    optimizer_kwargs = OPTIMIZERS[args.optimizer][0 if algo == "SAC" else 1]
    policy_kwargs: dict[str, Any] = dict(net_arch=args.net_arch)
    if optimizer_kwargs is not None:
        policy_kwargs["optimizer_kwargs"] = optimizer_kwargs
    common: dict[str, Any] = dict(
        learning_starts=args.learning_starts,
        batch_size=args.batch_size,
        policy_kwargs=policy_kwargs,
        seed=seed,
        device="cpu",
    )
    model: SAC
    if algo == "SAC":
        model = SAC("MlpPolicy", make_env(), **common)
    else:
        model = SACLag(
            "MlpPolicy",
            make_env(),
            cost_limit=args.cost_limit,
            initial_lagrange_multiplier=args.initial_lambda,
            **common,
        )
    clock = _TrainingClock(args.learning_starts, args.clock)
    model.learn(args.steps, callback=clock)
    return clock.steps_per_second()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per run")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each algorithm")
    parser.add_argument("--learning-starts", type=int, default=100)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--net-arch", type=int, nargs="+", default=[64, 64])
    parser.add_argument(
        "--cost-limit",
        type=float,
        default=0.0,
        help="SACLag's per-step limit (0: lambda never decreases, the cost term is always on)",
    )
    parser.add_argument(
        "--initial-lambda",
        type=float,
        default=1.0,
        help="SACLag's initial multiplier (> 0 so that the cost term is on from the start)",
    )
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument(
        "--optimizer",
        choices=tuple(OPTIMIZERS),
        default="defaults",
        help="Adam implementation: each algorithm's default (SAC: per-tensor loop, SACLag: "
        "fused), or the same for both ('loop' or 'fused')",
    )
    parser.add_argument(
        "--clock",
        choices=("wall", "process"),
        default="wall",
        help="wall-clock time, or this process' CPU time (steadier on a shared machine)",
    )
    args = parser.parse_args()
    th.set_num_threads(args.threads)

    speeds: dict[str, list[float]] = {"SAC": [], "SACLag": []}
    for repeat in range(args.repeats):
        order = ("SAC", "SACLag") if repeat % 2 == 0 else ("SACLag", "SAC")
        for algo in order:
            speeds[algo].append(run(algo, args, seed=repeat))
            print(f"repeat {repeat} {algo:7s} {speeds[algo][-1]:7.1f} steps/s")
    ratios = [lag / sac for lag, sac in zip(speeds["SACLag"], speeds["SAC"], strict=True)]
    sac, lag = statistics.median(speeds["SAC"]), statistics.median(speeds["SACLag"])
    print(
        f"median: SAC {sac:.1f} steps/s, SACLag {lag:.1f} steps/s, ratio {lag / sac:.3f} "
        f"(per-repeat ratios {np.round(ratios, 3).tolist()}; net {args.net_arch}, "
        f"{args.steps} steps, batch {args.batch_size}, {args.threads} torch thread(s), "
        f"{args.clock} clock, optimizer {args.optimizer})"
    )


if __name__ == "__main__":
    main()
