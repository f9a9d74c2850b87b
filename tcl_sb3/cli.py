"""The ``tcl`` command line.

* ``tcl demo``: the library's main job on embedded defaults (:mod:`tcl_sb3.pipeline`):
  TCL learns a constraint from the shipped demonstrations, SACLag reuses it in a novel
  scenario, and the result is evaluated with the ground-truth cost next to the
  demonstration expert and an unconstrained SAC; prints a table, writes ``metrics.json``
  and a figure of the learned constraint against the true one. On a terminal, one live
  progress bar per phase (``--no-progress``: none).
* ``tcl demos``: record demonstrations in imitation's format.
* ``tcl bench``: the paper's comparison (:mod:`tcl_sb3.benchmark`).

A user error (a bad option, an output folder that cannot be written, a model file that does
not load) is one line on stderr, ``error: ...``, with exit status 2, and is found before
any work starts.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from tcl_sb3.common.cli import Parser, UsageError, check_output_folder, usage_error_exit


def scenario_kwargs(env_id: str, scenario: str) -> dict[str, Any]:
    """Constructor arguments of a named scenario, or a :class:`UsageError` naming the choices."""
    import tcl_gym

    try:
        cls = tcl_gym.env_class(env_id)
    except ValueError:
        raise UsageError(
            f"unknown --env {env_id!r}; choose a registered id, e.g. {list(tcl_gym.ENV_IDS_2D)}."
        ) from None
    scenarios = getattr(cls, "scenarios", None)
    if not isinstance(scenarios, dict):
        raise UsageError(
            f"--env {env_id} declares no named scenarios: set `scenarios` (name -> "
            "constructor arguments) on its class."
        )
    if scenario not in scenarios:
        raise UsageError(
            f"unknown --scenario {scenario!r} for {env_id}; choose one of {sorted(scenarios)}."
        )
    return dict(scenarios[scenario])


def demo(args: argparse.Namespace) -> int:
    """The main job (``tcl demo``): learn, transfer, evaluate; see :mod:`tcl_sb3.pipeline`."""
    import logging

    from tcl_sb3.common.progress import ProgressBars
    from tcl_sb3.pipeline import PipelineConfig, run_pipeline

    config = PipelineConfig(
        env_id=args.env,
        scenario=args.scenario,
        tcl_steps=args.tcl_steps,
        transfer_steps=args.transfer_steps,
        episodes=args.episodes,
        seed=args.seed,
        demonstration_ratio=args.demo_ratio,
        cost_mode=args.cost_mode,
        mirror_demonstrations=args.mirror_demonstrations,
        workers=args.workers,
        out=Path(args.out),
        progress=not args.no_progress,
    )
    try:
        config.validate()
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    check_output_folder(args.out)
    # (to sys.stderr as it is at each line: the bars redirect it to print above them)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=_CurrentStderr())
    start = time.perf_counter()
    with ProgressBars(enabled=config.progress) as bars:
        summary = run_pipeline(config, bars if bars.enabled else None)
    minutes = (time.perf_counter() - start) / 60
    print(
        f"\n{config.env_id}, novel scenario {config.scenario!r} "
        f"({config.episodes} episodes, reset seeds {config.eval_seed}..."
        f"{config.eval_seed + config.episodes - 1}), ground-truth cost:"
    )
    print(f"{'policy':<46}{'success':>9}{'goal':>8}{'violation':>11}{'ep. w/ viol.':>14}")
    for label, m in summary["policies"].items():
        print(
            f"{label:<46}{m['task_success_rate']:>9.1%}{m['goal_completion_rate']:>8.1%}"
            f"{m['violation_rate']:>11.2%}{m['episode_violation_rate']:>14.1%}"
        )
    corr = summary["correlations"]
    flags = summary["constraint"]["learned_flags_true_violations"]

    def fmt(value: float | None, spec: str) -> str:
        return "n/a" if value is None else format(value, spec)

    print(
        f"\nlearned constraint: threshold xi = {summary['constraint']['threshold']:.4g}; "
        f"c > xi on {fmt(flags['true_violations_flagged'], '.1%')} of truly violating and "
        f"{fmt(flags['valid_steps_flagged'], '.1%')} of valid sampled steps; "
        f"corr(r_E, r_c) = {fmt(corr['corr(r_E, r_c)'], '.3f')}, "
        f"corr(-c_E, r_c) = {fmt(corr['corr(-c_E, r_c)'], '.3f')} "
        f"(r_c = -1[c > xi], as the transfer uses it: "
        f"{fmt(corr.get('corr(r_E, -1[c > xi])'), '.3f')} and "
        f"{fmt(corr.get('corr(-c_E, -1[c > xi])'), '.3f')})"
    )
    print(
        f"wrote {summary['files']['metrics']} and {summary['files']['figure']} in {minutes:.1f} min"
    )
    return 0


class _CurrentStderr:
    """A stream that writes to whatever ``sys.stderr`` is at the time."""

    def write(self, text: str) -> int:
        return sys.stderr.write(text)

    def flush(self) -> None:
        sys.stderr.flush()


def _load_policy(expert: str, env: Any) -> tuple[Any, str]:
    """A scripted expert, or an SB3 model saved at a path (SACLag, SAC).

    Loading an SB3 zip unpickles Python objects from it, which can run code: only files the
    user trusts (said in ``tcl demos --help``).
    """
    if expert == "scripted":
        from tcl_gym.experts import make_expert

        policy = make_expert(env)
        return policy, f"scripted {type(policy).__name__}"
    path = Path(expert)
    if not path.exists():
        raise ValueError(
            f"--expert {expert!r} is neither 'scripted' nor an existing model file (.zip)."
        )
    from stable_baselines3 import SAC

    from tcl_sb3 import SACLag

    for cls in (SACLag, SAC):
        try:
            return cls.load(path, device="cpu"), f"{cls.__name__} model {path.name}"
        except Exception:
            continue
    raise ValueError(f"--expert {expert!r} could not be loaded as a SACLag or SAC model.")


def demos(args: argparse.Namespace) -> int:
    """Record demonstrations in imitation's format (``tcl demos``)."""
    import dataclasses

    import gymnasium as gym

    from tcl_sb3.common.io import write_json_atomic
    from tcl_sb3.demonstrations import check_save_target, collect_demonstrations, save

    if args.n < 1:
        raise UsageError(f"--n must be >= 1, got {args.n}.")
    from tcl_sb3.common.checks import check_seed

    try:
        check_seed("--seed", args.seed)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    kwargs = scenario_kwargs(args.env, args.scenario)
    out = check_output_folder(args.out)
    target = out / "trajectories"
    try:
        check_save_target(target, overwrite=args.overwrite)  # what save would refuse, up front
    except ValueError as exc:
        message = str(exc).replace("pass overwrite=True", "pass --overwrite")
        raise UsageError(f"--out {args.out}: {message}") from exc
    try:
        policy, name = _load_policy(args.expert, gym.make(args.env, **kwargs))
        trajectories, record = collect_demonstrations(
            policy,
            args.env,
            n=args.n,
            seed=args.seed,
            env_kwargs=kwargs,
            expert_name=name,
            deterministic=not args.stochastic,
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    save(target, trajectories, overwrite=args.overwrite)
    record.extra["scenario"] = args.scenario
    record.extra["command"] = (
        "tcl "
        + " ".join(
            f"{k} {v}"
            for k, v in (
                ("demos --env", args.env),
                ("--scenario", args.scenario),
                ("--expert", args.expert),
                ("--n", args.n),
                ("--seed", args.seed),
            )
        )
        + (" --stochastic" if args.stochastic else "")
    )
    record.extra["deterministic"] = not args.stochastic
    record.extra["episode_steps"] = [len(t.acts) for t in trajectories]
    if args.expert != "scripted":
        # The demonstrator's actor as plain arrays, so evaluations can re-use it unpickled
        from tcl_sb3.experts import EXPERT_FILE, save_policy_weights

        save_policy_weights(policy, out / EXPERT_FILE)
    write_json_atomic(out / "record.json", dataclasses.asdict(record))
    print(
        f"wrote {len(trajectories)} demonstrations of {args.env} ({args.scenario}) by {name} "
        f"to {out / 'trajectories'}: success {record.success_rate:.1%}, "
        f"{record.discarded_violating} violating episodes discarded"
    )
    return 0


_EXPERT_HELP = (
    "'scripted' or the path of a saved SACLag/SAC model (.zip). Loading a model file can "
    "run code from it (SB3's format stores Python objects with cloudpickle): pass only "
    "files you trust"
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``tcl``."""
    parser = Parser(prog="tcl", description="Transferable constraint learning.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "demo", help="the main job: learn a constraint, transfer it, evaluate (embedded defaults)"
    )
    p.add_argument("--env", default="TCL/WallFollow-v0", help="environment id")
    p.add_argument(
        "--scenario",
        help="novel scenario of the env (default: its class's `trajectory_scenario`, e.g. "
        "WallFollow's 'sinusoidal')",
    )
    p.add_argument(
        "--tcl-steps",
        type=int,
        default=6_000,
        help="env steps of TCL.learn (the default of TCL.learn())",
    )
    p.add_argument(
        "--transfer-steps", type=int, default=60_000, help="env steps of the transfer and SAC"
    )
    p.add_argument("--episodes", type=int, default=100, help="evaluation episodes per policy")
    p.add_argument("--seed", type=int, default=0, help="seed of the learners")
    p.add_argument(
        "--demo-ratio",
        type=float,
        default=0.25,
        help="share of the transfer minibatches from the relabelled demonstrations",
    )
    p.add_argument(
        "--cost-mode",
        default="indicator",
        help="how the transfer constrains the learned cost: 'indicator' (1[c > xi]) or 'raw' "
        "(c - xi)",
    )
    p.add_argument(
        "--mirror-demonstrations",
        action="store_true",
        help="add the mirror images of the demonstrations (TrayCarry: left-right), so that "
        "the constraint sees both directions",
    )
    p.add_argument("--workers", type=int, default=2, help="processes for the two trainings")
    p.add_argument("--out", default="runs/demo", help="output folder")
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bars (none are drawn where stderr is not a terminal)",
    )
    p.set_defaults(func=demo)

    d = sub.add_parser(
        "demos",
        help="record demonstrations in imitation's format",
        description="Record demonstrations in imitation's format. --expert model.zip loads an "
        "SB3 model, which can run code from the file: use only files you trust.",
    )
    d.add_argument("--env", default="TCL/WallFollow-v0", help="environment id")
    d.add_argument("--scenario", default="demo", help="named scenario of the env")
    d.add_argument("--expert", default="scripted", help=_EXPERT_HELP)
    d.add_argument("--n", type=int, default=32, help="demonstrations to keep")
    d.add_argument("--seed", type=int, default=0, help="first episode seed")
    d.add_argument(
        "--stochastic",
        action="store_true",
        help="sample the model's actions (a rollout policy, as the paper's RCPO experts) "
        "instead of taking its mean action",
    )
    d.add_argument("--out", default="runs/demos", help="output folder")
    d.add_argument(
        "--overwrite",
        action="store_true",
        help="replace OUT/trajectories even if it is a directory that is not a "
        "demonstrations dataset (a dataset is replaced without it)",
    )
    d.set_defaults(func=demos)

    from tcl_sb3.benchmark.cli import add_bench_parser

    add_bench_parser(sub)  # tcl bench: tcl_sb3/benchmark/cli.py
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tcl`` console script.

    Args:
        argv: The arguments (``None``: ``sys.argv[1:]``).

    Returns:
        The exit status: 0 on success, 2 on a user error (printed as ``error: ...``), or
        the subcommand's own (``tcl bench``: 1 when a job failed, 130 when interrupted).
    """
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0), or an option argparse rejects (2, printed)
        return exc.code if isinstance(exc.code, int) else 0
    try:
        code: int = args.func(args)
    except UsageError as exc:
        return usage_error_exit(exc)
    return code


if __name__ == "__main__":
    sys.exit(main())
