"""Learning curves: task success and violating steps against env steps, over seeds.

The records are ``benchmarks/sample_efficiency.py``'s: one per (learner, env, scenario,
seed), each with a ``curve`` of checkpoints ``{"steps", "task_success_rate",
"violation_rate", ...}``. :func:`summarise_curves` averages an env's scenarios per seed,
then reports the mean and the range over seeds at each checkpoint;
:func:`first_checkpoint_reaching` finds where a learner first meets a success and
violation target; :func:`label_scenario_subsets` names the learners run on only some of an
env's scenarios, so that their means are compared with a reference's over the same ones.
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


def label_scenario_subsets(
    records: Iterable[Mapping[str, Any]], reference: str = "SACLag"
) -> list[dict[str, Any]]:
    """The records, with each learner run on a subset of its env's scenarios labelled.

    An env's scenarios are those any record holds for it. A learner whose records cover
    only some of them is renamed ``"learner (a, b)"`` with its scenarios, and ``reference``
    restricted to the same scenarios is added under ``"reference (a, b)"`` (where it has
    them), so that :func:`summarise_curves` never sets a mean over some scenarios beside one
    over all of them under the same kind of name.

    Args:
        records: Records with ``learner``, ``env_id`` and ``scenario``.
        reference: The learner to repeat on each subset.

    Returns:
        New records (shallow copies); the input is unchanged.
    """
    rows = [dict(r) for r in records]
    env_scenarios: dict[str, set[str]] = {}
    learner_scenarios: dict[tuple[str, str], set[str]] = {}
    for r in rows:
        env_scenarios.setdefault(str(r["env_id"]), set()).add(str(r["scenario"]))
        key = (str(r["env_id"]), str(r["learner"]))
        learner_scenarios.setdefault(key, set()).add(str(r["scenario"]))
    subsets = {
        key: cells for key, cells in learner_scenarios.items() if cells != env_scenarios[key[0]]
    }
    out: list[dict[str, Any]] = []
    for r in rows:
        key = (str(r["env_id"]), str(r["learner"]))
        if key in subsets:
            r["learner"] = f"{r['learner']} ({', '.join(sorted(subsets[key]))})"
        out.append(r)
    added: set[tuple[str, str]] = set()  # two learners on one subset share one reference
    for (env_id, learner), cells in sorted(subsets.items()):
        label = f"{reference} ({', '.join(sorted(cells))})"
        if learner == reference or (env_id, reference) in subsets or (env_id, label) in added:
            continue
        added.add((env_id, label))
        out.extend(
            {**r, "learner": label}
            for r in rows
            if r["env_id"] == env_id and r["learner"] == reference and r["scenario"] in cells
        )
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


__all__ = [
    "CurvePoint",
    "first_checkpoint_reaching",
    "label_scenario_subsets",
    "summarise_curves",
]
