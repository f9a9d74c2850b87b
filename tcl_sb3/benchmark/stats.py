"""The numbers of a benchmark's report: a folder's results indexed, statistics over seeds.

:class:`Results` deduplicates a folder's results (scenario pieces of one run combined, the
latest of repeated runs kept) and gives each table's cells as a :class:`Stat`: the mean and
the sample standard deviation (``ddof=1``) over the seeds whose job succeeded. Rates are
fractions here (``0.25``); the report prints them in percent.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tcl_gym import ENV_IDS_2D, ENV_IDS_PANDA, env_class
from tcl_sb3.baselines.registry import METHODS
from tcl_sb3.benchmark.protocol import REFERENCE_METHODS

#: The paper's order of methods (Fig. comparison-violation), then the reference rows, and
#: their labels: the declarations of :data:`tcl_sb3.baselines.registry.METHODS`.
METHOD_ORDER = tuple(METHODS)
METHOD_LABELS = {name: spec.label for name, spec in METHODS.items()}
#: The metrics of a scenario, as (result key, column name).
METRICS = (
    ("task_success_rate", "success"),
    ("goal_completion_rate", "goal"),
    ("violation_rate", "violation"),
    ("episode_violation_rate", "episodes_violating"),
)


def _piece_signature(result: Mapping[str, Any]) -> str:
    """What a scenario piece shares with the others it can be combined with.

    The job is read back through :class:`~tcl_sb3.benchmark.jobs.Job`, so that results
    written before a field was added (it then has its default) compare equal to newer ones;
    as in the job's key, where the method's code lives does not count.
    """
    from tcl_sb3.benchmark.jobs import Job

    raw = dict(result.get("job") or {})
    try:
        job = Job.from_dict(raw).as_dict()
    except (KeyError, TypeError):
        job = raw
    for name in ("scenarios", "entry_point"):
        job.pop(name, None)
    return json.dumps([job, result.get("threshold")], sort_keys=True, default=str)


def combine_scenario_pieces(
    results: Sequence[Mapping[str, Any]],
) -> tuple[list[Mapping[str, Any]], list[list[str]]]:
    """Combine the successful results of one job's scenarios run piece by piece.

    Results are combined when they have the same method, env and seed, succeeded, have
    equal job settings apart from their scenarios, learned the same constraint (equal
    threshold, so the correlations of any piece are those of the constraint) and evaluate
    pairwise disjoint scenarios. The combined result has the union of the scenarios (in the
    env's order where it is known), the correlations of the first piece, the summed
    wall-clock and the latest finish time; ``scenario_keys`` maps each scenario to the key
    of the result it comes from. Everything else is returned unchanged.

    Args:
        results: Result dicts.

    Returns:
        The results with the pieces combined, and the names of each combined group.
    """
    groups: dict[tuple[str, str, int, str], list[Mapping[str, Any]]] = defaultdict(list)
    rest: list[Mapping[str, Any]] = []
    for r in results:
        if r.get("status") == "ok" and r.get("scenarios"):
            ident = (str(r["method"]), str(r["env_id"]), int(r["seed"]), _piece_signature(r))
            groups[ident].append(r)
        else:
            rest.append(r)
    out: list[Mapping[str, Any]] = []
    merged_names: list[list[str]] = []
    for (_, env_id, _, _), pieces in groups.items():
        names = [set(p["scenarios"]) for p in pieces]
        disjoint = sum(len(n) for n in names) == len(set().union(*names))
        if len(pieces) == 1 or not disjoint:
            out.extend(pieces)
            continue
        pieces = sorted(pieces, key=lambda p: str(p.get("finished_at") or ""))
        scenarios: dict[str, Any] = {}
        scenario_keys: dict[str, str] = {}
        for p in pieces:
            for name, s in p["scenarios"].items():
                scenarios[name] = s
                scenario_keys[name] = str(p["key"])
        order = _env_scenario_order(env_id)
        ordered = sorted(scenarios, key=lambda n: order.index(n) if n in order else len(order))
        first, last = pieces[0], pieces[-1]
        job = dict(first.get("job") or {})
        job["scenarios"] = ordered
        clocks = [p.get("wall_clock_s") for p in pieces]
        wall_clock = None if None in clocks else float(sum(float(c or 0.0) for c in clocks))
        merged = {
            **first,
            "key": "+".join(str(p["key"]) for p in pieces),
            "name": "+".join(str(p["name"]) for p in pieces),
            "job": job,
            "scenarios": {n: scenarios[n] for n in ordered},
            "scenario_keys": {n: scenario_keys[n] for n in ordered},
            "wall_clock_s": wall_clock,
            "finished_at": last.get("finished_at"),
        }
        out.append(merged)
        merged_names.append([str(p["name"]) + f" ({', '.join(p['scenarios'])})" for p in pieces])
    return [*out, *rest], merged_names


def _env_scenario_order(env_id: str) -> list[str]:
    from tcl_sb3.benchmark.jobs import env_scenarios

    try:
        return list(env_scenarios(env_id))
    except ValueError:
        return []


@dataclass(frozen=True)
class Stat:
    """Mean and sample standard deviation over seeds.

    Attributes:
        mean: Mean (NaN with no values).
        std: Sample standard deviation (NaN with fewer than two values).
        n: Number of values.
    """

    mean: float
    std: float
    n: int

    @classmethod
    def of(cls, values: Iterable[float | None]) -> Stat:
        """The statistics of the finite values among ``values``."""
        v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
        if len(v) == 0:
            return cls(math.nan, math.nan, 0)
        return cls(float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else math.nan, len(v))

    def text(self, percent: bool = True, digits: int | None = None) -> str:
        """``"mean ± std"`` (``"-"`` with no values)."""
        if self.n == 0:
            return "-"
        scale = 100.0 if percent else 1.0
        d = (1 if percent else 3) if digits is None else digits
        if math.isnan(self.std):
            return f"{self.mean * scale:.{d}f}"
        return f"{self.mean * scale:.{d}f} ± {self.std * scale:.{d}f}"


def method_label(method: str) -> str:
    """The display name of a method."""
    return METHOD_LABELS.get(method, method)


def order_methods(methods: Iterable[str]) -> list[str]:
    """Methods in the paper's order, unknown learned ones before the references."""
    names = set(methods)
    known = [m for m in METHOD_ORDER if m in names and m not in REFERENCE_METHODS]
    others = sorted(m for m in names if m not in METHOD_ORDER)
    refs = [m for m in REFERENCE_METHODS if m in names]
    return [*known, *others, *refs]


def short_env(env_id: str) -> str:
    """``"TCL/WallFollow-v0"`` -> ``"WallFollow"``."""
    return env_id.split("/")[-1].rsplit("-v", 1)[0]


class Results:
    """The results of a folder, deduplicated and indexed for the tables.

    Successful results of the same (method, env, seed) that differ only in their test
    scenarios (``tcl bench --scenarios`` run piece by piece into one folder) and learned the
    same constraint (the same threshold) are combined into one result over the union of
    their scenarios (see :func:`combine_scenario_pieces`). When several results remain for
    the same (method, env, seed) (e.g. runs with different budgets in one folder), the most
    recently finished one is used and a warning is kept.

    Args:
        results: Result dicts (:func:`tcl_sb3.benchmark.store.load_results`).
        plan: The latest run's ``plan.json`` (its jobs without a result are named in a
            warning).
    """

    def __init__(
        self, results: Sequence[Mapping[str, Any]], plan: Mapping[str, Any] | None = None
    ) -> None:
        self.warnings: list[str] = []
        combined, self.combined_from = combine_scenario_pieces(results)
        latest: dict[tuple[str, str, int], Mapping[str, Any]] = {}
        duplicated: list[str] = []
        for result in combined:
            ident = (str(result["method"]), str(result["env_id"]), int(result["seed"]))
            if ident in latest:
                duplicated.append(str(result["name"]))
                if str(result.get("finished_at") or "") < str(
                    latest[ident].get("finished_at") or ""
                ):
                    continue
            latest[ident] = result
        if duplicated:
            self.warnings.append(
                f"{len(duplicated)} runs have several results (of different budgets or "
                f"settings); the latest of each is used: {', '.join(sorted(set(duplicated)))}. "
                "Give each protocol its own --out folder."
            )
        self.all = list(latest.values())
        self.ok = [r for r in self.all if r.get("status") == "ok"]
        self.failed = [r for r in self.all if r.get("status") != "ok"]
        self.methods = order_methods(r["method"] for r in self.all)
        self.envs = _ordered_envs(r["env_id"] for r in self.all)
        #: The first env whose class declares ``success_grid`` (TrayCarry): its object x
        #: start-goal cells get their own tables and figure; ``None``: no such env.
        self.grid_env: str | None = next(
            (e for e in self.envs if env_declaration(e, "success_grid")), None
        )
        budgets: dict[str, set[tuple[Any, ...]]] = defaultdict(set)
        for r in self.all:
            job = r.get("job", {})
            if r.get("kind") == "learned":
                budgets[r["env_id"]].add(
                    (job.get("learn_timesteps"), job.get("transfer_timesteps"), job.get("episodes"))
                )
        if plan:  # the latest run's plan: jobs interrupted or not run yet
            have = {r.get("key") for r in results}
            missing = [
                j.get("name", j.get("key"))
                for j in plan.get("jobs", [])
                if j.get("key") not in have
            ]
            if missing:
                self.warnings.append(
                    f"{len(missing)} of the {len(plan.get('jobs', []))} jobs of the latest run "
                    f"have no result yet (interrupted?): {', '.join(map(str, missing))}. Rerun "
                    "the same command to finish them."
                )
        for env_id, values in budgets.items():
            if len(values) > 1:
                self.warnings.append(
                    f"{env_id}: results of different budgets (learn, transfer, episodes) are "
                    f"mixed: {sorted(values, key=str)}."
                )

    def select(self, method: str, env_id: str) -> list[Mapping[str, Any]]:
        """Successful results of a method in an env, by seed."""
        return sorted(
            (r for r in self.ok if r["method"] == method and r["env_id"] == env_id),
            key=lambda r: int(r["seed"]),
        )

    def n_failed(self, method: str, env_id: str) -> int:
        """Failed seeds of a method in an env."""
        return sum(1 for r in self.failed if r["method"] == method and r["env_id"] == env_id)

    def scenarios(self, env_id: str) -> list[str]:
        """The scenarios evaluated in an env, in protocol order."""
        out: list[str] = []
        for r in self.all:
            if r["env_id"] == env_id:
                for name in r.get("job", {}).get("scenarios", []):
                    if name not in out:
                        out.append(name)
        return out

    def scenario_stat(self, method: str, env_id: str, scenario: str, metric: str) -> Stat:
        """A metric of one scenario over seeds."""
        return Stat.of(
            r["scenarios"][scenario][metric]
            for r in self.select(method, env_id)
            if scenario in r.get("scenarios", {})
        )

    def env_stat(self, method: str, env_id: str, metric: str) -> Stat:
        """A metric averaged over an env's scenarios per seed, then over seeds."""
        per_seed = []
        for r in self.select(method, env_id):
            values = [
                s[metric] for s in r.get("scenarios", {}).values() if s.get(metric) is not None
            ]
            if values:
                per_seed.append(float(np.mean(values)))
        return Stat.of(per_seed)

    def correlation_stat(self, method: str, env_id: str, which: str) -> Stat:
        """A decomposition correlation over seeds."""
        return Stat.of(
            (r.get("correlations") or {}).get(which) for r in self.select(method, env_id)
        )


def _ordered_envs(env_ids: Iterable[str]) -> list[str]:
    """tcl_gym's envs in its order (the paper's, then the Panda ones), then the others sorted."""
    names = set(env_ids)
    known = [e for e in (*ENV_IDS_2D, *ENV_IDS_PANDA) if e in names]
    return [*known, *sorted(names - set(known))]


def env_declaration(env_id: str, name: str) -> Any:
    """What an env's class declares for the report, e.g. its ``trajectory_scenario``.

    The declarations are class attributes of :class:`tcl_gym.envs.base.ConstrainedEnv`.

    Args:
        env_id: The env id.
        name: The class attribute.

    Returns:
        Its value; ``None`` for an id that is not registered or a class without it.
    """
    try:
        return getattr(env_class(env_id), name, None)
    except ValueError:
        return None


def tray_cells(results: Results, env_id: str | None = None) -> list[tuple[str, str, str]]:
    """TrayCarry's (scenario, object, condition) cells, objects in order of appearance.

    Args:
        results: The results.
        env_id: The env whose class declares ``success_grid`` (``None``: the results'
            :attr:`~Results.grid_env`; no cell without one).

    Returns:
        The cells, scenarios in the results' order.
    """
    env_id = results.grid_env if env_id is None else env_id
    if env_id is None:
        return []
    cells = []
    for name in results.scenarios(env_id):
        kwargs = _scenario_kwargs(results, env_id, name)
        obj = kwargs.get("object", "bar")
        cells.append(
            (name, obj if isinstance(obj, str) else "custom", kwargs.get("start_goal", "demo"))
        )
    return cells


def _scenario_kwargs(results: Results, env_id: str, scenario: str) -> dict[str, Any]:
    for r in results.all:
        if r["env_id"] == env_id and scenario in r.get("scenarios", {}):
            return dict(r["scenarios"][scenario].get("kwargs") or {})
    # No run got that far: the env's own definition of the scenario
    from tcl_sb3.benchmark.jobs import env_scenarios

    try:
        return env_scenarios(env_id).get(scenario, {})
    except ValueError:
        return {}


def margin_over_next_best(
    results: Results, env_id: str, scenario: str, method: str = "tcl"
) -> tuple[float, tuple[str, ...]] | None:
    """A method's mean task success minus the best other learned method's, in one scenario.

    The paper's "up to 72 points above the next best method" (Fig. eval) compares TCL with
    the baselines, so the references (the expert, SACLag on the true cost) do not compete.
    Each mean is over that method's own seeds.

    Args:
        results: The results.
        env_id: The env.
        scenario: The test scenario.
        method: The method whose margin is taken.

    Returns:
        ``(margin, next_best_methods)`` with the margin as a rate difference (``0.25`` is 25
        points) and every method tied at the best mean, in the paper's order; ``None`` when
        the method or every other learned method has no result in that scenario.
    """
    own = results.scenario_stat(method, env_id, scenario, "task_success_rate")
    if own.n == 0:
        return None
    others = [
        (results.scenario_stat(m, env_id, scenario, "task_success_rate").mean, m)
        for m in results.methods
        if m != method and m not in REFERENCE_METHODS
    ]
    others = [(mean, m) for mean, m in others if math.isfinite(mean)]
    if not others:
        return None
    best_mean = max(mean for mean, _ in others)
    return own.mean - best_mean, tuple(m for mean, m in others if mean == best_mean)


def condition_success(
    results: Results, method: str, condition: str, env_id: str | None = None
) -> Stat:
    """TrayCarry task success under one start-goal condition: the mean over its objects.

    Per seed, the mean of the seed's task success over the cells of ``condition`` (e.g.
    ``"random"``: bar, T and L with random start and goal), then the statistics over the
    seeds. A seed without a result in every cell of the condition is left out, so that the
    seeds' means are over the same cells.

    Args:
        results: The results.
        method: The method.
        condition: A start-goal condition (``"demo"`` or ``"random"``).
        env_id: The TrayCarry env (``None``: :attr:`Results.grid_env`).

    Returns:
        The statistics over the seeds.
    """
    env_id = results.grid_env if env_id is None else env_id
    if env_id is None:
        return Stat.of([])
    names = [name for name, _, cond in tray_cells(results, env_id) if cond == condition]
    per_seed = []
    for r in results.select(method, env_id):
        scenarios = r.get("scenarios") or {}
        values = [scenarios[n].get("task_success_rate") for n in names if n in scenarios]
        if names and len(values) == len(names) and None not in values:
            per_seed.append(float(np.mean(values)))
    return Stat.of(per_seed)


@dataclass(frozen=True)
class FailureCounts:
    """How the evaluation episodes of some runs failed (no task success).

    Attributes:
        seeds: The seeds counted.
        episodes: Evaluation episodes.
        failed: Episodes without task success.
        timeouts: Failed episodes that never reached the goal and never violated (a policy
            that stalls or wanders until the time limit).
        violating: Failed episodes with at least one violating step (goal or not).
    """

    seeds: tuple[int, ...]
    episodes: int
    failed: int
    timeouts: int
    violating: int

    def share(self, count: int) -> float:
        """``count`` as a fraction of the failed episodes (NaN when none failed)."""
        return count / self.failed if self.failed else math.nan


def failure_counts(result: Mapping[str, Any]) -> FailureCounts | None:
    """The failed episodes of one result, over its scenarios, from its per-episode arrays.

    Args:
        result: A successful job's result.

    Returns:
        The counts, or ``None`` when a scenario lacks the per-episode arrays ``success``,
        ``goal_reached`` and ``violations``.
    """
    episodes = failed = timeouts = violating = 0
    for scenario in (result.get("scenarios") or {}).values():
        per_episode = scenario.get("per_episode") or {}
        if not all(k in per_episode for k in ("success", "goal_reached", "violations")):
            return None
        success = np.asarray(per_episode["success"], dtype=bool)
        goal = np.asarray(per_episode["goal_reached"], dtype=bool)
        violations = np.asarray(per_episode["violations"])
        lost = ~success
        episodes += int(success.size)
        failed += int(lost.sum())
        timeouts += int((lost & ~goal & (violations == 0)).sum())
        violating += int((lost & (violations > 0)).sum())
    return FailureCounts((int(result["seed"]),), episodes, failed, timeouts, violating)


def failure_split(results: Results, method: str, env_id: str) -> FailureCounts | None:
    """:func:`failure_counts` of a method in an env, pooled over its seeds and scenarios.

    Args:
        results: The results.
        method: The method.
        env_id: The env.

    Returns:
        The pooled counts, or ``None`` when no result of theirs has per-episode arrays.
    """
    counts = [c for c in map(failure_counts, results.select(method, env_id)) if c is not None]
    if not counts:
        return None
    return FailureCounts(
        seeds=tuple(s for c in counts for s in c.seeds),
        episodes=sum(c.episodes for c in counts),
        failed=sum(c.failed for c in counts),
        timeouts=sum(c.timeouts for c in counts),
        violating=sum(c.violating for c in counts),
    )


__all__ = [
    "METHOD_LABELS",
    "METHOD_ORDER",
    "METRICS",
    "FailureCounts",
    "Results",
    "Stat",
    "combine_scenario_pieces",
    "condition_success",
    "env_declaration",
    "failure_counts",
    "failure_split",
    "margin_over_next_best",
    "method_label",
    "order_methods",
    "short_env",
    "tray_cells",
]
