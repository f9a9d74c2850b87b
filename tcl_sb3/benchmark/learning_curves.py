"""Learning curves: task success and violating steps against env steps, over seeds.

The records are ``benchmarks/sample_efficiency.py``'s: one per (learner, env, scenario,
seed), each with a ``curve`` of checkpoints ``{"steps", "task_success_rate",
"violation_rate", ...}``. :func:`summarise_curves` averages an env's scenarios per seed,
then reports the mean and the range over seeds at each checkpoint;
:func:`first_checkpoint_reaching` finds where a learner first meets a success and
violation target.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class CurvePoint:
    """One checkpoint of a learner in one env, over seeds.

    Attributes:
        steps: Env steps of training at the checkpoint.
        seeds: Number of seeds with every scenario of the env at this checkpoint.
        success: Task success rate, mean over seeds (each seed's mean over scenarios).
        success_range: ``(min, max)`` of the seeds' task success rates.
        violation: Violating-step rate, mean over seeds.
        violation_range: ``(min, max)`` of the seeds' violating-step rates.
    """

    steps: int
    seeds: int
    success: float
    success_range: tuple[float, float]
    violation: float
    violation_range: tuple[float, float]


def summarise_curves(
    records: Iterable[Mapping[str, Any]],
) -> dict[tuple[str, str], list[CurvePoint]]:
    """Per ``(env_id, learner)``: the checkpoints, in order of env steps.

    A seed counts at a checkpoint only once all of its env's scenarios that any record
    holds for that (env, learner) reached it, so that a mean never mixes scenario sets.

    Args:
        records: Records with ``learner``, ``env_id``, ``scenario``, ``seed`` and ``curve``.

    Returns:
        ``(env_id, learner)`` -> the checkpoints.
    """
    values: dict[tuple[str, str], dict[int, dict[int, dict[str, tuple[float, float]]]]] = {}
    scenarios: dict[tuple[str, str], set[str]] = {}
    for record in records:
        key = (str(record["env_id"]), str(record["learner"]))
        scenarios.setdefault(key, set()).add(str(record["scenario"]))
        per_step = values.setdefault(key, {})
        for point in record["curve"]:
            per_seed = per_step.setdefault(int(point["steps"]), {})
            per_seed.setdefault(int(record["seed"]), {})[str(record["scenario"])] = (
                float(point["task_success_rate"]),
                float(point["violation_rate"]),
            )
    out: dict[tuple[str, str], list[CurvePoint]] = {}
    for key in sorted(values):
        points = []
        for steps, per_seed in sorted(values[key].items()):
            complete = [v for v in per_seed.values() if set(v) == scenarios[key]]
            if not complete:
                continue
            success = [statistics.fmean(s for s, _ in v.values()) for v in complete]
            violation = [statistics.fmean(c for _, c in v.values()) for v in complete]
            points.append(
                CurvePoint(
                    steps=steps,
                    seeds=len(complete),
                    success=statistics.fmean(success),
                    success_range=(min(success), max(success)),
                    violation=statistics.fmean(violation),
                    violation_range=(min(violation), max(violation)),
                )
            )
        out[key] = points
    return out


def first_checkpoint_reaching(
    points: Sequence[CurvePoint], success: float, violation: float
) -> CurvePoint | None:
    """The first checkpoint whose mean success is >= ``success`` and violation <= ``violation``.

    Args:
        points: A learner's checkpoints in one env (from :func:`summarise_curves`).
        success: The task success target, in ``[0, 1]``.
        violation: The violating-step target, in ``[0, 1]``.

    Returns:
        The checkpoint, or ``None`` if none reaches both targets.
    """
    return next((p for p in points if p.success >= success and p.violation <= violation), None)


__all__ = ["CurvePoint", "first_checkpoint_reaching", "summarise_curves"]
