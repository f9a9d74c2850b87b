r"""Experts under the paper's metrics: the scripted ones, and the recorders of the shipped sets.

Every row is :func:`tcl_sb3.evaluation.evaluate` with the ground-truth cost: task success
(goal reached with no violation), goal completion, violation rate (violating steps / all
steps, the paper's) and the share of episodes with a violating step. Two sub-commands,
each printing a markdown table (``--out FILE.json`` also writes the rows)::

    python benchmarks/experts.py scripted --episodes 200
    python benchmarks/experts.py scripted --env TCL/TrayCarry-v0 --policies expert,for-object
    python benchmarks/experts.py scripted --env TCL/PandaTrayCarry-v0 --episodes 30
    python benchmarks/experts.py demonstration --env TCL/TrayCarry-v0 \
        --scenarios T-demo,T-random,L-demo,L-random

``scripted``: for each env (default: every 2D env) and each of its named scenarios
(``EnvClass.scenarios``, or ``--scenarios``), the scripted expert
(:func:`tcl_gym.experts.make_expert`), the greedy policy that ignores the constraint
(:func:`tcl_gym.experts.make_greedy`) and, for TrayCarry, the expert adapted to the object
(``for-object``: :meth:`tcl_gym.experts.TrayCarryExpert.for_object`); episode ``k`` is
reset with seed ``k``.

``demonstration``: the policy that recorded an env's shipped demonstrations
(:func:`tcl_sb3.experts.demonstration_expert`) re-used unchanged in named scenarios, on
the evaluation episodes of ``tcl demo`` (reset seeds 10000 + k): ``tcl demo``'s reference
row for any scenario.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

import tcl_gym
from tcl_gym import env_class
from tcl_gym.experts import TrayCarryExpert, make_expert, make_greedy
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.evaluation import RolloutMetrics, evaluate

#: ``scripted --policies``: name -> (policy maker, env class names it applies to or None).
SCRIPTED: dict[str, tuple[Callable[[gym.Env[Any, Any]], Any], tuple[str, ...] | None]] = {
    "expert": (make_expert, None),
    "greedy": (make_greedy, None),
    "for-object": (TrayCarryExpert.for_object, ("TrayCarryEnv",)),
}

HEADER = ["env", "scenario", "policy", "success", "goal reached", "violation rate",
          "episodes with violation"]  # fmt: skip


def row(env_id: str, scenario: str, policy: str, m: RolloutMetrics) -> list[str]:
    return [
        env_id,
        scenario,
        policy,
        f"{m.task_success_rate:.1%}",
        f"{m.goal_completion_rate:.1%}",
        f"{m.violation_rate:.2%}",
        f"{m.episode_violation_rate:.1%}",
    ]


def print_row(cells: Sequence[str]) -> None:
    print("| " + " | ".join(cells) + " |", flush=True)


def _split(text: str | None) -> list[str] | None:
    return None if text is None else [t.strip() for t in text.split(",") if t.strip()]


def scenarios_of(env_id: str, names: list[str] | None) -> dict[str, dict[str, Any]]:
    """The env's named scenarios, all or those in ``names`` (a ``ValueError`` names the rest)."""
    known = dict(env_class(env_id).scenarios)
    unknown = [n for n in names or [] if n not in known]
    if unknown:
        raise ValueError(f"{env_id} has no scenario {unknown}; it has {sorted(known)}.")
    return {n: known[n] for n in names} if names else known


def scripted(args: argparse.Namespace) -> list[dict[str, Any]]:
    policies = _split(args.policies) or list(SCRIPTED)
    unknown = [p for p in policies if p not in SCRIPTED]
    if unknown:
        raise ValueError(f"unknown --policies {unknown}; choose from {list(SCRIPTED)}.")
    rows = []
    print_row(HEADER)
    print("|" + "---|" * len(HEADER))
    for env_id in args.env or tcl_gym.ENV_IDS_2D:
        for scenario, kwargs in scenarios_of(env_id, _split(args.scenarios)).items():
            probe = gym.make(env_id, **kwargs)
            for name in policies:
                maker, applies_to = SCRIPTED[name]
                if applies_to is not None and type(probe.unwrapped).__name__ not in applies_to:
                    continue
                start = time.perf_counter()
                m = evaluate(maker(probe), env_id, env_kwargs=kwargs, n_episodes=args.episodes)
                rows.append(
                    {
                        "env": env_id,
                        "scenario": scenario,
                        "policy": name,
                        "seconds": time.perf_counter() - start,
                        **m.as_dict(),
                    }
                )
                print_row(row(env_id, scenario, name, m))
            probe.close()
    return rows


def demonstration(args: argparse.Namespace) -> list[dict[str, Any]]:
    from tcl_sb3.experts import demonstration_expert
    from tcl_sb3.pipeline import PipelineConfig

    rows = []
    print_row(HEADER)
    print("|" + "---|" * len(HEADER))
    for env_id in args.env or tcl_gym.ENV_IDS_2D:
        for scenario, kwargs in scenarios_of(env_id, _split(args.scenarios)).items():
            # tcl demo's own evaluation episodes, so rows match its reference row
            config = PipelineConfig(env_id=env_id, scenario=scenario, episodes=args.episodes)
            config.validate()
            start = time.perf_counter()
            expert = demonstration_expert(env_id, gym.make(env_id, **kwargs))
            m = evaluate(
                expert, env_id, env_kwargs=kwargs, n_episodes=args.episodes, seed=config.eval_seed
            )
            rows.append(
                {
                    "env": env_id,
                    "scenario": scenario,
                    "env_kwargs": kwargs,
                    "seconds": time.perf_counter() - start,
                    **m.as_dict(),
                }
            )
            print_row(row(env_id, scenario, "demonstration expert", m))
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("scripted", help="scripted expert and greedy policy, every scenario")
    p.add_argument("--episodes", type=int, default=200, help="episodes per row (seeds 0..N-1)")
    p.add_argument(
        "--policies",
        default=None,
        help=f"comma-separated, of {','.join(SCRIPTED)} (default: all that apply)",
    )
    p.set_defaults(func=scripted)
    p = sub.add_parser("demonstration", help="the shipped demonstrations' recorder, unchanged")
    p.add_argument("--episodes", type=int, default=100, help="episodes per row (seeds 10000+)")
    p.set_defaults(func=demonstration)
    for p in sub.choices.values():
        p.add_argument("--env", action="append", help="env id (repeatable; default: the 2D envs)")
        p.add_argument("--scenarios", default=None, help="comma-separated (default: all)")
        p.add_argument("--out", type=Path, default=None, help="also write the rows here (JSON)")
    args = parser.parse_args(argv)
    try:
        rows = args.func(args)
    except ValueError as exc:
        parser.error(str(exc))
    if args.out is not None:
        write_json_atomic(args.out, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
