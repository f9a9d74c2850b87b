"""The demonstration expert, re-used unchanged, in novel scenarios (``tcl demo``'s reference).

``tcl demo`` evaluates the policy that recorded the shipped demonstrations next to the
transfer; runs made with ``benchmarks/transfer_ablation.py`` (a constraint transferred to
another scenario) do not, so this script gives their reference row: the same expert
(:func:`tcl_sb3.experts.demonstration_expert`), the same 100 evaluation episodes (reset
seeds 10000+) and the ground-truth cost, for each named scenario.

Usage::

    python benchmarks/demonstration_expert_eval.py --env TCL/TrayCarry-v0 \
        --scenarios T-demo T-random L-demo L-random \
        --out benchmarks/results/demonstration_expert_tray_carry.json
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import tcl_gym  # noqa: F401  (registers the envs)
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.evaluation import evaluate
from tcl_sb3.experts import demonstration_expert
from tcl_sb3.pipeline import PipelineConfig


def main() -> None:
    """Evaluate the expert in each scenario and write one JSON list."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="TCL/TrayCarry-v0")
    parser.add_argument("--scenarios", nargs="+", required=True)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--out", required=True, help="result JSON")
    args = parser.parse_args()
    results = []
    for scenario in args.scenarios:
        # the pipeline's own validation and evaluation seed, so rows match tcl demo's
        config = PipelineConfig(env_id=args.env, scenario=scenario, episodes=args.episodes)
        config.validate()
        env_kwargs = config.env_kwargs
        start = time.perf_counter()
        expert = demonstration_expert(args.env, gym.make(args.env, **env_kwargs))
        metrics = evaluate(
            expert,
            args.env,
            env_kwargs=env_kwargs,
            n_episodes=config.episodes,
            seed=config.eval_seed,
        )
        m = metrics.as_dict()
        results.append(
            {
                "env": args.env,
                "scenario": scenario,
                "env_kwargs": env_kwargs,
                "metrics": m,
                "seconds": time.perf_counter() - start,
            }
        )
        print(
            f"{scenario}: success {100 * m['task_success_rate']:.1f}%, goal "
            f"{100 * m['goal_completion_rate']:.1f}%, violating steps "
            f"{100 * m['violation_rate']:.2f}%, episodes violating "
            f"{100 * m['episode_violation_rate']:.1f}%"
        )
    write_json_atomic(args.out, results)


if __name__ == "__main__":
    main()
