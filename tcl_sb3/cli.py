"""The ``tcl`` command line.

``tcl demo`` is the library's main job on embedded defaults. Until the learning pipeline
lands it rolls out the scripted constraint-respecting expert and the constraint-ignoring
greedy policy in a scenario, prints their success and violation rates, and saves a
film strip of one episode of each.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np


class UsageError(Exception):
    """A bad command-line option; ``main`` prints it and exits with status 2."""


def scenario_kwargs(env_id: str, scenario: str) -> dict[str, Any]:
    """Constructor arguments of a named scenario, or a :class:`UsageError` naming the choices."""
    classes = _env_classes()
    if env_id not in classes:
        raise UsageError(f"unknown --env {env_id!r}; choose one of {sorted(classes)}.")
    scenarios = classes[env_id].scenarios
    if scenario not in scenarios:
        raise UsageError(
            f"unknown --scenario {scenario!r} for {env_id}; choose one of {sorted(scenarios)}."
        )
    return dict(scenarios[scenario])


def _env_classes() -> dict[str, Any]:
    import gymnasium as gym

    import tcl_gym

    out = {}
    for env_id in tcl_gym.ENV_IDS_2D:
        entry = gym.spec(env_id).entry_point
        assert isinstance(entry, str)
        module, name = entry.split(":")
        out[env_id] = getattr(__import__(module, fromlist=[name]), name)
    return out


def _frames(env_id: str, kwargs: dict[str, Any], policy_maker: Any, seed: int) -> list[Any]:
    """Frames at the start, at 1/3 and 2/3 of the episode and at its end."""
    import gymnasium as gym

    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    policy = policy_maker(env)
    obs, _ = env.reset(seed=seed)
    frames: list[Any] = [env.render()]
    state: Any = None
    start = True
    for t in range(1, 101):
        act, state = policy.predict(obs, state, episode_start=np.array([start]))
        start = False
        obs, _, term, trunc, _ = env.step(act)
        if t in (33, 66) or term or trunc:
            frames.append(env.render())
        if term or trunc:
            break
    env.close()
    return frames


def demo(args: argparse.Namespace) -> int:
    """Run the scripted-expert demo (see the module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tcl_gym.experts import make_expert, make_greedy
    from tcl_sb3.evaluation import evaluate

    if args.episodes < 1:
        raise UsageError("--episodes must be >= 1.")
    kwargs = scenario_kwargs(args.env, args.scenario)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    rows = {}
    for label, maker in (("scripted expert", make_expert), ("greedy (ignores c_E)", make_greedy)):
        start = time.perf_counter()
        # A throwaway env gives the policy its spaces and documented constants.
        import gymnasium as gym

        probe = gym.make(args.env, **kwargs)
        metrics = evaluate(
            maker(probe), args.env, env_kwargs=kwargs, n_episodes=args.episodes, seed=args.seed
        )
        rows[label] = metrics
        print(f"  {label}: {args.episodes} episodes in {time.perf_counter() - start:.1f} s")

    print(
        f"\n{args.env}, scenario {args.scenario!r}, "
        f"seeds {args.seed}..{args.seed + args.episodes - 1}"
    )
    print(f"{'policy':<24}{'success':>10}{'goal':>10}{'violation':>12}{'ep. w/ viol.':>14}")
    for label, m in rows.items():
        print(
            f"{label:<24}{m.task_success_rate:>10.1%}{m.goal_completion_rate:>10.1%}"
            f"{m.violation_rate:>12.2%}{m.episode_violation_rate:>14.1%}"
        )
    with open(out / "metrics.json", "w") as fh:
        json.dump({k: v.as_dict() for k, v in rows.items()}, fh, indent=2)

    strips = [
        (label, _frames(args.env, kwargs, maker, args.seed))
        for label, maker in (("scripted expert", make_expert), ("greedy", make_greedy))
    ]
    cols = max(len(frames) for _, frames in strips)
    fig, axes = plt.subplots(2, cols, figsize=(4 * cols, 5), squeeze=False)
    for row, (label, frames) in enumerate(strips):
        for col in range(cols):
            ax = axes[row][col]
            ax.axis("off")
            if col < len(frames):
                ax.imshow(frames[col])
                ax.set_title(f"{label}, frame {col + 1}", fontsize=9)
    fig.suptitle(f"{args.env} ({args.scenario}): orange = constraint violated")
    fig.tight_layout()
    fig.savefig(out / "episodes.png", dpi=100)
    plt.close(fig)
    print(f"\nwrote {out / 'metrics.json'} and {out / 'episodes.png'}")
    return 0


def _load_policy(expert: str, env: Any) -> tuple[Any, str]:
    """A scripted expert, or an SB3 model saved at a path (SACLag, SAC)."""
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

    from tcl_sb3.demonstrations import collect_demonstrations, save

    if args.n < 1:
        raise UsageError("--n must be >= 1.")
    kwargs = scenario_kwargs(args.env, args.scenario)
    try:
        policy, name = _load_policy(args.expert, gym.make(args.env, **kwargs))
        trajectories, record = collect_demonstrations(
            policy, args.env, n=args.n, seed=args.seed, env_kwargs=kwargs, expert_name=name
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    out = Path(args.out)
    save(out / "trajectories", trajectories)
    record.extra["scenario"] = args.scenario
    record.extra["command"] = "tcl " + " ".join(
        f"{k} {v}"
        for k, v in (
            ("demos --env", args.env),
            ("--scenario", args.scenario),
            ("--expert", args.expert),
            ("--n", args.n),
            ("--seed", args.seed),
        )
    )
    record.extra["episode_steps"] = [len(t.acts) for t in trajectories]
    tmp = out / "record.json.tmp"
    tmp.write_text(json.dumps(dataclasses.asdict(record), indent=2))
    os.replace(tmp, out / "record.json")
    print(
        f"wrote {len(trajectories)} demonstrations of {args.env} ({args.scenario}) by {name} "
        f"to {out / 'trajectories'}: success {record.success_rate:.1%}, "
        f"{record.discarded_violating} violating episodes discarded"
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``tcl``."""
    parser = argparse.ArgumentParser(prog="tcl", description="Transferable constraint learning.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("demo", help="the main job on embedded defaults")
    p.add_argument("--env", default="TCL/WallFollow-v0", help="environment id")
    p.add_argument("--scenario", default="sinusoidal", help="named scenario of the env")
    p.add_argument("--episodes", type=int, default=200, help="evaluation episodes")
    p.add_argument("--seed", type=int, default=0, help="first episode seed")
    p.add_argument("--out", default="runs/demo", help="output folder")
    p.set_defaults(func=demo)

    d = sub.add_parser("demos", help="record demonstrations in imitation's format")
    d.add_argument("--env", default="TCL/WallFollow-v0", help="environment id")
    d.add_argument("--scenario", default="demo", help="named scenario of the env")
    d.add_argument(
        "--expert",
        default="scripted",
        help="'scripted' or the path of a saved SACLag/SAC model (.zip)",
    )
    d.add_argument("--n", type=int, default=32, help="demonstrations to keep")
    d.add_argument("--seed", type=int, default=0, help="first episode seed")
    d.add_argument("--out", default="runs/demos", help="output folder")
    d.set_defaults(func=demos)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tcl`` console script."""
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    args = build_parser().parse_args(argv)
    try:
        code: int = args.func(args)
    except UsageError as exc:
        print(f"tcl {args.command}: {exc}", file=sys.stderr)
        return 2
    return code


if __name__ == "__main__":
    sys.exit(main())
