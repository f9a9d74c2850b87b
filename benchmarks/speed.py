"""Speed: env steps/s of the learners (the constrained ones next to SB3's SAC) and of the envs.

Three sub-commands, each printing a markdown table (``--out FILE.json`` also writes the rows
with the command and the hardware: CPU model and signature, package versions)::

    python benchmarks/speed.py learners --steps 3000 --repeats 3 [--optimizer loop|fused]
    python benchmarks/speed.py envs --steps 10000
    python benchmarks/speed.py panda --steps 2000

``learners``: SB3's SAC and the constrained learners (``--algos``: SACLag, TQCLag,
CrossQLag; sb3-contrib's TQC and CrossQ on request) train on ``--env`` (default
``TCL/WallFollow-v0``, whose ``info["cost"]`` the unconstrained learners ignore;
``Pendulum-v1`` gets a synthetic cost ``1[|theta_dot| > 4]`` through
:class:`tcl_sb3.common.envs.CostWrapper`), with the same network (``--net-arch``, default
[64, 64] for the actor and every critic), batch size (256), steps, one gradient step per env
step and one torch thread. In each repeat every learner runs next to a SAC run of its own
(the pair's order alternating between repeats), and its ratio is to that run: the cores'
load drifts over minutes. Medians and per-repeat ratios are reported. Each learner keeps its
own algorithm's other defaults (TQC: 2 critics x 25 quantiles; CrossQ: batch-renorm critics
without targets, an actor update every 3 critic updates). Speed is env steps per second of
``learn()`` from the first training step on (the ``learning_starts`` warm-up is not timed).
The constrained learners run with ``cost_limit=0`` and ``lambda = 1`` from the start, so
their cost term is on at every step (the worst case). ``--optimizer defaults`` compares each
as shipped (SB3's SAC: PyTorch's per-tensor Adam loop on CPU; SACLag: its lean modules,
``FusedAdam`` included; TQCLag, CrossQLag: fused Adam); ``loop`` and ``fused`` give all
the same ``torch.optim.Adam``.

``envs``: each 2D env on its demonstration scenario, uniform random actions, reset every
100 steps: steps/s of the bare env (``env.unwrapped.step``) and through ``gym.make``'s
wrappers, the share of the bare step in pymunk's ``Space.step`` (cProfile), and the total
steps/s of ``gym.make_vec(id, num_envs=2)`` in ``sync`` and ``async`` modes.

``panda``: each Panda env (needs the ``mujoco`` extra) and its 2D counterpart: bare and
``gym.make`` steps/s, the mean ``reset`` time, and the shares of a Panda step in its 1 kHz
controller (``OperationalSpaceController.torques``) and in MuJoCo's ``mj_step1/2``.

A record written with ``--out`` also names the code's commit (``git rev-parse``), the
system's load average when it finished (other jobs on the cores slow every number) and
when it finished.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import datetime
import os
import platform
import pstats
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym
from tcl_sb3.benchmark.jobs import cpu_model, cpu_signature
from tcl_sb3.common.io import write_json_atomic

PANDA_PAIRS = (
    ("TCL/PandaTrayCarry-v0", "TCL/TrayCarry-v0"),
    ("TCL/PandaWallFollow-v0", "TCL/WallFollow-v0"),
)


def hardware() -> dict[str, Any]:
    """The CPU (model name and signature), the package versions and the code's commit."""
    versions = {"python": platform.python_version()}
    for dist in ("tcl-rl", "torch", "stable-baselines3", "gymnasium", "numpy", "pymunk", "mujoco"):
        with contextlib.suppress(metadata.PackageNotFoundError):
            versions[dist] = metadata.version(dist)
    try:
        commit: str | None = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    load = [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else None
    return {
        "cpu": cpu_model(),
        "cpu_signature": cpu_signature(),
        "versions": versions,
        "commit": commit,
        "load_average": load,
        "finished_at": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }


def print_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---" for _ in header) + "|")
    for row in rows:
        print("| " + " | ".join(row) + " |", flush=True)


# ---------------------------------------------------------------------- learners
#: --optimizer: the optimiser keyword arguments of (SAC, SACLag); None is the algorithm's own
#: default (SB3: PyTorch's per-tensor Adam loop on CPU; SACLag: FusedAdam, fused Adam's
#: kernel without ``Adam.step``'s Python).
OPTIMIZERS: dict[str, tuple[dict[str, Any] | None, dict[str, Any] | None]] = {
    "defaults": (None, None),
    "loop": ({}, {}),
    "fused": ({"fused": True}, {"fused": True}),
}


#: --algos: the learners ``learners`` can time, SB3's SAC first (the reference); sb3-contrib's
#: unconstrained TQC and CrossQ are there to compare with their Lagrangian versions.
LEARNERS = ("SAC", "SACLag", "TQCLag", "CrossQLag", "TQC", "CrossQ")
DEFAULT_LEARNERS = ("SAC", "SACLag", "TQCLag", "CrossQLag")


def make_learner_env(env_id: str) -> gym.Env[Any, Any]:
    """``env_id`` made by gymnasium; Pendulum-v1 gets the synthetic cost of the docstring."""
    from tcl_sb3.common.envs import CostWrapper

    env = gym.make(env_id)
    if env_id == "Pendulum-v1":
        return CostWrapper(env, lambda obs, action: float(abs(obs[2]) > 4.0))
    return env


def learner_speed(algo: str, args: argparse.Namespace, seed: int) -> float:
    """Env steps/s of one training run of ``algo`` (one of :data:`LEARNERS`)."""
    import torch as th
    from sb3_contrib import TQC, CrossQ
    from stable_baselines3 import SAC
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.callbacks import BaseCallback

    from tcl_sb3 import CrossQLag, SACLag, TQCLag

    class TrainingClock(BaseCallback):
        """Times the steps from ``learning_starts`` on (when training runs)."""

        def __init__(self) -> None:
            super().__init__()
            self.clock = time.perf_counter if args.clock == "wall" else time.process_time
            self.start: float | None = None
            self.start_step = 0

        def _on_step(self) -> bool:
            if self.start is None and self.num_timesteps >= args.learning_starts:
                self.start, self.start_step = self.clock(), self.num_timesteps
            return True

    env = make_learner_env(args.env)
    sb3 = algo in ("SAC", "TQC", "CrossQ")
    optimizer_kwargs = OPTIMIZERS[args.optimizer][0 if sb3 else 1]
    policy_kwargs: dict[str, Any] = {"net_arch": args.net_arch}
    if optimizer_kwargs is not None:
        policy_kwargs["optimizer_kwargs"] = optimizer_kwargs
        # The same torch.optim.Adam for every learner (SACLag's default is FusedAdam)
        policy_kwargs["optimizer_class"] = th.optim.Adam
    common: dict[str, Any] = dict(
        learning_starts=args.learning_starts,
        batch_size=args.batch_size,
        policy_kwargs=policy_kwargs,
        seed=seed,
        device="cpu",
    )
    constraint: dict[str, Any] = dict(
        cost_limit=args.cost_limit, initial_lagrange_multiplier=args.initial_lambda
    )
    model: BaseAlgorithm
    if algo in ("SAC", "TQC", "CrossQ"):
        model = {"SAC": SAC, "TQC": TQC, "CrossQ": CrossQ}[algo]("MlpPolicy", env, **common)
    elif algo == "SACLag":
        model = SACLag("MlpPolicy", env, **constraint, **common)
    elif algo == "TQCLag":
        model = TQCLag("MlpPolicy", env, **constraint, **common)
    else:
        assert algo == "CrossQLag", algo
        model = CrossQLag("MlpPolicy", env, **constraint, **common)
    clock = TrainingClock()
    model.learn(args.steps, callback=clock)
    assert clock.start is not None, "training never started: --steps <= --learning-starts"
    return (clock.num_timesteps - clock.start_step) / (clock.clock() - clock.start)


def learners(args: argparse.Namespace) -> dict[str, Any]:
    import torch

    torch.set_num_threads(args.threads)
    algos = [a for a in args.algos if a != "SAC"]
    speeds: dict[str, list[float]] = {algo: [] for algo in algos}
    paired_sac: dict[str, list[float]] = {algo: [] for algo in algos}
    for repeat in range(args.repeats):
        # Each learner runs next to its own SAC run (the cores' load drifts over minutes),
        # the pair's order alternating between repeats
        for algo in algos:
            for name in ("SAC", algo) if repeat % 2 == 0 else (algo, "SAC"):
                speed = learner_speed(name, args, seed=repeat)
                (paired_sac[algo] if name == "SAC" else speeds[algo]).append(speed)
                print(f"repeat {repeat} {name:9s} {speed:7.1f} steps/s", flush=True)
    ratios = {
        algo: [x / sac for x, sac in zip(speeds[algo], paired_sac[algo], strict=True)]
        for algo in algos
    }
    print_table(
        ["learner", "steps/s (median)", "steps/s (per repeat)", "its SAC run (per repeat)",
         "/ SAC (median)", "/ SAC (per repeat)"],
        [
            [algo, f"{statistics.median(speeds[algo]):.1f}",
             ", ".join(f"{x:.1f}" for x in speeds[algo]),
             ", ".join(f"{x:.1f}" for x in paired_sac[algo]),
             f"{statistics.median(ratios[algo]):.3f}",
             ", ".join(f"{r:.3f}" for r in ratios[algo])]
            for algo in algos
        ],
    )  # fmt: skip
    return {
        "env": args.env,
        "optimizer": args.optimizer,
        "clock": args.clock,
        "speeds": speeds,
        "paired_sac_speeds": paired_sac,
        "ratios_to_sac": ratios,
        "median_ratio_to_sac": {algo: statistics.median(r) for algo, r in ratios.items()},
    }


# ---------------------------------------------------------------------- envs
def step_through(env: Any, actions: np.ndarray, reset_every: int = 100) -> float:
    """Seconds to step ``env`` through ``actions``.

    The env is reset at episode ends and every ``reset_every`` steps (never with 0).
    """
    env.reset(seed=0)
    start = time.perf_counter()
    t = 0
    for act in actions:
        _, _, term, trunc, _ = env.step(act)
        t += 1
        if term or trunc or (reset_every and t >= reset_every):
            env.reset()
            t = 0
    return time.perf_counter() - start


def time_shares(
    env: Any,
    actions: np.ndarray,
    parts: dict[str, Callable[[str, str], bool]],
    reset_every: int = 100,
) -> dict[str, float]:
    """Shares of :func:`step_through`'s time in functions, from cProfile's cumulative times.

    Args:
        env: The env.
        actions: The actions.
        parts: Name -> ``match(filename, function name)``; the cumulative times of the
            matching functions are summed.
        reset_every: As in :func:`step_through`.

    Returns:
        Name -> share of the total.
    """
    profiler = cProfile.Profile()
    profiler.enable()
    step_through(env, actions, reset_every)
    profiler.disable()
    stats: Any = pstats.Stats(profiler)
    total = 0.0
    sums = dict.fromkeys(parts, 0.0)
    for (filename, _, funcname), (_, _, _, cumtime, _) in stats.stats.items():
        path = filename.replace("\\", "/")
        if funcname == "step_through" and path == Path(__file__).as_posix():
            total = cumtime
        for name, match in parts.items():
            if match(path, funcname):
                sums[name] += cumtime
    return {name: value / total if total else float("nan") for name, value in sums.items()}


def random_actions(env: gym.Env[Any, Any], steps: int) -> np.ndarray:
    space = env.action_space
    assert isinstance(space, gym.spaces.Box)
    rng = np.random.default_rng(0)
    return rng.uniform(space.low, space.high, size=(steps, *space.shape)).astype(np.float32)


def vec_speed(env_id: str, mode: str, steps: int) -> float:
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
    envs.reset(seed=0)
    actions = np.stack([random_actions(gym.make(env_id), steps // 2)] * 2, axis=1)
    start = time.perf_counter()
    for act in actions:
        envs.step(act)  # autoreset handles episode ends
    elapsed = time.perf_counter() - start
    envs.close()
    return steps / elapsed


def envs(args: argparse.Namespace) -> dict[str, Any]:
    rows = []
    for env_id in tcl_gym.ENV_IDS_2D:
        env = gym.make(env_id)
        actions = random_actions(env, args.steps)
        share = time_shares(
            env.unwrapped,
            actions[: max(2000, args.steps // 4)],
            {"physics": lambda path, name: name == "step" and path.endswith("pymunk/space.py")},
        )["physics"]
        rows.append(
            {
                "env": env_id,
                "bare_steps_per_s": args.steps / step_through(env.unwrapped, actions),
                "make_steps_per_s": args.steps / step_through(env, actions),
                "physics_share": share,
                "vec2_sync_steps_per_s": vec_speed(env_id, "sync", args.steps),
                "vec2_async_steps_per_s": vec_speed(env_id, "async", args.steps),
            }
        )
    print_table(
        ["env", "bare steps/s", "gym.make steps/s", "time in Space.step", "make_vec(2) sync",
         "make_vec(2) async"],
        [
            [r["env"], f"{r['bare_steps_per_s']:.0f}", f"{r['make_steps_per_s']:.0f}",
             f"{100 * r['physics_share']:.0f}%", f"{r['vec2_sync_steps_per_s']:.0f}",
             f"{r['vec2_async_steps_per_s']:.0f}"]
            for r in rows
        ],
    )  # fmt: skip
    return {"rows": rows}


def _is_mujoco_step(path: str, name: str) -> bool:
    return name in ("mj_step1", "mj_step2") or (
        name.startswith("<built-in method mujoco") and "mj_step" in name
    )


def panda(args: argparse.Namespace) -> dict[str, Any]:
    rows = []
    for pair in PANDA_PAIRS:
        for env_id in pair:
            is_panda = "Panda" in env_id
            steps = args.steps if is_panda else 10 * args.steps
            made = gym.make(env_id)
            bare: Any = made.unwrapped
            actions = random_actions(made, steps)
            row: dict[str, Any] = {
                "env": env_id,
                "steps": steps,
                "bare_steps_per_s": steps / step_through(bare, actions),
                "make_steps_per_s": steps / step_through(made, actions),
            }
            start = time.perf_counter()
            for seed in range(20):
                bare.reset(seed=seed)
            row["reset_ms"] = 1000 * (time.perf_counter() - start) / 20
            if is_panda:
                row.update(
                    time_shares(
                        bare,
                        actions[: min(steps, 300)],
                        {
                            "controller": lambda path, name: (
                                name == "torques" and path.endswith("base.py")
                            ),
                            "mujoco_step": _is_mujoco_step,
                        },
                        reset_every=0,
                    )
                )
            rows.append(row)

    def share(r: dict[str, Any], key: str) -> str:
        return f"{100 * r[key]:.0f}%" if key in r else "-"

    print_table(
        ["env", "bare steps/s", "gym.make steps/s", "reset (ms)", "controller", "mj_step1/2"],
        [
            [r["env"], f"{r['bare_steps_per_s']:.0f}", f"{r['make_steps_per_s']:.0f}",
             f"{r['reset_ms']:.1f}", share(r, "controller"), share(r, "mujoco_step")]
            for r in rows
        ],
    )  # fmt: skip
    return {"rows": rows}


# ---------------------------------------------------------------------- command line
def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("learners", help="the constrained learners next to SB3's SAC: steps/s")
    p.add_argument("--env", default="TCL/WallFollow-v0", help="env id (info['cost'])")
    p.add_argument(
        "--algos",
        nargs="+",
        choices=LEARNERS,
        default=list(DEFAULT_LEARNERS),
        help="learners to time (SAC always runs, as the reference)",
    )
    p.add_argument("--steps", type=int, default=3000, help="env steps per run")
    p.add_argument("--repeats", type=int, default=3, help="runs of each algorithm")
    p.add_argument("--learning-starts", type=int, default=100)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--net-arch", type=int, nargs="+", default=[64, 64])
    p.add_argument(
        "--cost-limit",
        type=float,
        default=0.0,
        help="the per-step limit (0: lambda never decreases, the cost term is always on)",
    )
    p.add_argument("--initial-lambda", type=float, default=1.0, help="the initial multiplier")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--optimizer", choices=tuple(OPTIMIZERS), default="defaults")
    p.add_argument(
        "--clock",
        choices=("wall", "process"),
        default="wall",
        help="wall-clock time, or this process' CPU time (steadier on a shared machine)",
    )
    p.set_defaults(func=learners)

    p = sub.add_parser("envs", help="2D env steps/s (bare, gym.make, make_vec), time in pymunk")
    p.add_argument("--steps", type=int, default=20000, help="steps per measurement")
    p.set_defaults(func=envs)

    p = sub.add_parser("panda", help="Panda env steps/s, reset time, controller and MuJoCo shares")
    p.add_argument("--steps", type=int, default=2000, help="Panda steps (10x for the 2D envs)")
    p.set_defaults(func=panda)

    for p in sub.choices.values():
        p.add_argument("--out", type=Path, default=None, help="also write the rows here (JSON)")
    args = parser.parse_args(argv)
    record = args.func(args)
    if args.out is not None:
        command = "python benchmarks/speed.py " + " ".join(sys.argv[1:] if argv is None else argv)
        write_json_atomic(args.out, {"command": command, **hardware(), **record})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
