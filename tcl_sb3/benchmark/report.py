"""The benchmark's report, from the raw result files alone.

:func:`write_report` reads ``OUT/results/*.json`` and writes, in ``OUT``:

* ``report.md``: the paper's tables with mean ± standard deviation over seeds and the
  number of failed seeds: task success per object x start-goal condition (TrayCarry,
  paper Fig. eval) with TCL's margin over the next best learned method, goal completion
  and violation per env (Fig. comparison-violation), the decomposition correlations (Fig.
  corr), every scenario, the runs and the failures;
* ``results.csv`` (one row per job and scenario) and ``correlations.csv`` (one per job);
* ``figures/task_success.png``, ``figures/goal_violation.png``,
  ``figures/correlations.png`` and ``figures/trajectories.png`` (paths of each method's
  policy in a novel scenario, paper Fig. comparison).

Means are over the seeds whose job succeeded; the spread is the sample standard deviation
(``ddof=1``; shown only with two seeds or more). A seed that failed counts in "failed"
and nowhere else. Rates are in percent.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.benchmark.protocol import EXPERT, REFERENCE_METHODS, TRUE_COST
from tcl_sb3.benchmark.store import load_results

logger = logging.getLogger(__name__)

#: The paper's order of methods (Fig. comparison-violation), then the reference rows.
METHOD_ORDER = ("gc", "ac", "icl_soft", "fc", "icrl", "tcl", EXPERT, TRUE_COST)
METHOD_LABELS = {
    "gc": "GC",
    "ac": "AC",
    "icl_soft": "ICL-Soft",
    "fc": "FC",
    "icrl": "ICRL",
    "tcl": "TCL",
    EXPERT: "Demonstration expert (reference)",
    TRUE_COST: "SACLag on true cost (reference)",
}
#: The novel scenario drawn in the trajectory figure, per env (else the first non-"demo").
TRAJECTORY_SCENARIOS = {
    "TCL/TrayCarry-v0": "T-random",
    "TCL/WallFollow-v0": "sinusoidal",
    "TCL/Wipe-v0": "sinusoidal",
}
#: The metrics of a scenario, as (result key, column name).
METRICS = (
    ("task_success_rate", "success"),
    ("goal_completion_rate", "goal"),
    ("violation_rate", "violation"),
    ("episode_violation_rate", "episodes_violating"),
)
_COLORS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3", "#8c8c8c")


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


def _correlation_table(
    results: Results, methods: Sequence[str], keys: tuple[str, str], residual: str
) -> list[str]:
    """Markdown rows: per method and env, ``corr(r_E, .)`` and ``corr(-c_E, .)`` over seeds."""
    header = ["Method"]
    for env_id in results.envs:
        header += [
            f"{short_env(env_id)} corr(r_E, {residual})",
            f"{short_env(env_id)} corr(-c_E, {residual})",
        ]
    rows = [
        [
            method_label(m),
            *(
                results.correlation_stat(m, env_id, key).text(False, 2)
                for env_id in results.envs
                for key in keys
            ),
        ]
        for m in methods
    ]
    return _table(header, rows)


def _ordered_envs(env_ids: Iterable[str]) -> list[str]:
    names = set(env_ids)
    known = [e for e in TRAJECTORY_SCENARIOS if e in names]
    return [*known, *sorted(names - set(known))]


def tray_cells(results: Results, env_id: str = "TCL/TrayCarry-v0") -> list[tuple[str, str, str]]:
    """TrayCarry's (scenario, object, condition) cells, objects in order of appearance."""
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


# ---------------------------------------------------------------------- markdown
def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def markdown_report(results: Results, figures: Mapping[str, Path] | None = None) -> str:
    """The report's markdown (see the module docstring).

    Args:
        results: The results.
        figures: Figure name -> path relative to the report.

    Returns:
        The markdown text.
    """
    figures = figures or {}
    lines = ["# Benchmark report", ""]
    lines.append(
        f"{len(results.all)} runs ({len(results.ok)} succeeded, {len(results.failed)} failed) "
        f"of {len(results.methods)} methods in {len(results.envs)} environments. Rates in %, "
        "mean ± sample standard deviation over the seeds that succeeded; *failed* counts the "
        "seeds that did not. Regenerate with `tcl bench --report-only --out DIR`."
    )
    lines.append("")
    for warning in results.warnings:
        lines.append(f"> **Warning:** {warning}")
        lines.append("")
    if results.combined_from:
        lines.append(
            "Runs of the same job over different scenarios (`--scenarios`), combined: "
            + "; ".join(" + ".join(f"`{n}`" for n in group) for group in results.combined_from)
            + "."
        )
        lines.append("")
    _budget_lines(results, lines)

    tray = "TCL/TrayCarry-v0"
    if tray in results.envs:
        cells = tray_cells(results, tray)
        lines += ["## Task success on TrayCarry (paper Fig. eval)", ""]
        lines.append(
            "Task success = goal reached with no violation. Objects x start-goal conditions; "
            "the demonstrations used the bar under the demo condition."
        )
        lines.append("")
        header = ["Method", *(f"{obj} / {cond}" for _, obj, cond in cells), "seeds", "failed"]
        rows = []
        for m in results.methods:
            stats = [
                results.scenario_stat(m, tray, name, "task_success_rate") for name, _, _ in cells
            ]
            rows.append(
                [
                    method_label(m),
                    *(s.text() for s in stats),
                    str(len(results.select(m, tray))),
                    str(results.n_failed(m, tray)),
                ]
            )
        lines += [*_table(header, rows), ""]
        margins = [margin_over_next_best(results, tray, name) for name, _, _ in cells]
        if any(margins):
            rivals = [
                method_label(m)
                for m in results.methods
                if m != "tcl" and m not in REFERENCE_METHODS and results.select(m, tray)
            ]
            lines.append(
                "TCL's margin over the next best learned method, in points of task success "
                "(means over each method's seeds; the references do not compete; compared "
                f"with {', '.join(rivals)}):"
            )
            lines.append("")
            margin_row = [
                "-"
                if mg is None
                else f"{100 * mg[0]:+.1f} ({', '.join(method_label(m) for m in mg[1])})"
                for mg in margins
            ]
            lines += [
                *_table(
                    ["", *(f"{obj} / {cond}" for _, obj, cond in cells)],
                    [["TCL - next best", *margin_row]],
                ),
                "",
            ]
        if "task_success" in figures:
            lines += [f"![Task success]({figures['task_success'].as_posix()})", ""]

    lines += ["## Goal completion and violation (paper Fig. comparison-violation)", ""]
    lines.append(
        "Task success = goal reached with no violation; goal completion ignores violations; "
        "violation rate = violating steps / all steps. Each env's value is the mean over its "
        "test scenarios per seed, then over the seeds."
    )
    lines.append("")
    header = ["Method"]
    for env_id in results.envs:
        env = short_env(env_id)
        header += [f"{env} success", f"{env} goal", f"{env} violation", "seeds", "failed"]
    rows = []
    for m in results.methods:
        row = [method_label(m)]
        for env_id in results.envs:
            # the seeds column tells a one-seed cell (no spread) from a spread of zero
            row += [
                results.env_stat(m, env_id, "task_success_rate").text(),
                results.env_stat(m, env_id, "goal_completion_rate").text(),
                results.env_stat(m, env_id, "violation_rate").text(digits=2),
                str(len(results.select(m, env_id))),
                str(results.n_failed(m, env_id)),
            ]
        rows.append(row)
    lines += [*_table(header, rows), ""]
    if "goal_violation" in figures:
        lines += [f"![Goal completion and violation]({figures['goal_violation'].as_posix()})", ""]

    corr_methods = [
        m
        for m in results.methods
        if any(results.correlation_stat(m, e, "task_vs_residual").n for e in results.envs)
    ]
    lines += ["## Decomposition correlations (paper Fig. corr)", ""]
    if corr_methods:
        lines.append(
            "Sample correlations, over random scenarios, of the learned residual "
            "`r_c = -c` with the true task reward `r_E` (want ~0) and with the true "
            "constraint reward `-c_E` (want high). Empty where the learned cost is constant."
        )
        lines.append("")
        lines += [
            *_correlation_table(
                results, corr_methods, ("task_vs_residual", "constraint_vs_residual"), "r_c"
            ),
            "",
        ]
        if "correlations" in figures:
            lines += [f"![Correlations]({figures['correlations'].as_posix()})", ""]
        indicator = ("indicator_task_vs_residual", "indicator_constraint_vs_residual")
        indicator_methods = [
            m
            for m in corr_methods
            if any(results.correlation_stat(m, e, indicator[0]).n for e in results.envs)
        ]
        if indicator_methods:
            lines += [
                "The same samples, the constraint as the transfer uses it: "
                "`r_c = -1[c > xi]` at the learned threshold `xi`.",
                "",
                *_correlation_table(results, indicator_methods, indicator, "-1[c > xi]"),
                "",
            ]
    else:
        lines += ["No correlations in these results.", ""]

    if "trajectories" in figures:
        lines += [
            "## Trajectories in novel scenarios (paper Fig. comparison)",
            "",
            "The first evaluation episodes of each method's policy (lowest seed): red where "
            "the constraint holds, orange where it is violated; green start, purple goal.",
            "",
            f"![Trajectories]({figures['trajectories'].as_posix()})",
            "",
        ]

    lines += ["## Every scenario", ""]
    header = ["Method", "Env", "Scenario", "seeds", "success", "goal", "violation", "ep. violating"]
    rows = []
    for env_id in results.envs:
        for name in results.scenarios(env_id):
            for m in results.methods:
                stats = [results.scenario_stat(m, env_id, name, key) for key, _ in METRICS]
                if stats[0].n == 0:
                    continue
                rows.append(
                    [
                        method_label(m),
                        short_env(env_id),
                        name,
                        str(stats[0].n),
                        stats[0].text(),
                        stats[1].text(),
                        stats[2].text(digits=2),
                        stats[3].text(),
                    ]
                )
    lines += [*_table(header, rows), ""]

    lines += ["## Runs", ""]
    header = ["Method", "Env", "succeeded", "failed", "wall-clock per run (s)"]
    rows = []
    for env_id in results.envs:
        for m in results.methods:
            runs = [r for r in results.all if r["method"] == m and r["env_id"] == env_id]
            if not runs:
                continue
            clock = Stat.of(r.get("wall_clock_s") for r in results.select(m, env_id))
            rows.append(
                [
                    method_label(m),
                    short_env(env_id),
                    str(len(results.select(m, env_id))),
                    str(results.n_failed(m, env_id)),
                    clock.text(False, 1),
                ]
            )
    lines += [*_table(header, rows), ""]
    if results.failed:
        lines += ["## Failures", ""]
        for r in results.failed:
            message = str(r.get("error_message") or "").strip().splitlines()
            lines.append(
                f"- `{r['name']}`: {r.get('error_type')}: {message[0] if message else ''} "
                f"(traceback in `results/{_filename(r)}`)"
            )
        lines.append("")
    return "\n".join(lines)


def _budget_lines(results: Results, lines: list[str]) -> None:
    seen: dict[tuple[Any, ...], list[str]] = defaultdict(list)
    for r in results.all:
        if r.get("kind") != "learned":
            continue
        job = r.get("job", {})
        key = (job.get("learn_timesteps"), job.get("transfer_timesteps"))
        if short_env(r["env_id"]) not in seen[key]:
            seen[key].append(short_env(r["env_id"]))
    for (learn, transfer), envs in seen.items():
        lines.append(
            f"Budgets ({', '.join(envs)}): {learn} learning steps, {transfer} SACLag transfer "
            "steps per scenario."
        )
    mirrored = sorted(
        {
            short_env(r["env_id"])
            for r in results.all
            if r.get("job", {}).get("mirror_demonstrations")
        }
    )
    if mirrored:
        lines.append(
            f"Demonstrations and their mirror images (`--mirror-demonstrations`) in "
            f"{', '.join(mirrored)}, for every method and the true-cost reference."
        )
    if seen or mirrored:
        lines.append("")


def _filename(result: Mapping[str, Any]) -> str:
    from tcl_sb3.benchmark.jobs import Job

    try:
        return Job.from_dict(result["job"]).filename
    except (KeyError, TypeError):
        return f"*{result.get('key')}.json"


# ---------------------------------------------------------------------- CSV
def write_csv(results: Results, out: Path) -> dict[str, Path]:
    """``results.csv`` (per job and scenario) and ``correlations.csv`` (per job).

    Args:
        results: The results.
        out: The folder.

    Returns:
        Name -> path.
    """
    rows = []
    for r in results.all:
        base = {
            "key": r["key"],
            "method": r["method"],
            "kind": r.get("kind"),
            "env_id": r["env_id"],
            "seed": r["seed"],
            "status": r.get("status"),
            "error_type": r.get("error_type") or "",
            "wall_clock_s": r.get("wall_clock_s"),
            "threshold": r.get("threshold"),
        }
        scenarios = r.get("scenarios", {})
        if not scenarios:
            rows.append({**base, "scenario": ""})
        for name, s in scenarios.items():
            kwargs = s.get("kwargs") or {}
            rows.append(
                {
                    **base,
                    "key": (r.get("scenario_keys") or {}).get(name, r["key"]),
                    "scenario": name,
                    "object": kwargs.get("object", "")
                    if isinstance(kwargs.get("object"), str)
                    else "",
                    "start_goal": kwargs.get("start_goal", ""),
                    "episodes": s.get("episodes"),
                    "steps": s.get("steps"),
                    **{key: s.get(key) for key, _ in METRICS},
                    "mean_return": s.get("mean_return"),
                    "train_s": s.get("train_s"),
                    "evaluate_s": s.get("evaluate_s"),
                }
            )
    fields = [
        "key", "method", "kind", "env_id", "seed", "status", "error_type", "scenario",
        "object", "start_goal", "episodes", "steps", *(key for key, _ in METRICS),
        "mean_return", "threshold", "wall_clock_s", "train_s", "evaluate_s",
    ]  # fmt: skip
    paths = {"results_csv": out / "results.csv", "correlations_csv": out / "correlations.csv"}
    _write_csv(paths["results_csv"], fields, rows)
    corr_rows = []
    for r in results.all:
        c = r.get("correlations")
        if c:
            corr_rows.append(
                {
                    "key": r["key"],
                    "method": r["method"],
                    "env_id": r["env_id"],
                    "seed": r["seed"],
                    "scenario": c.get("scenario"),
                    "task_vs_residual": c.get("task_vs_residual"),
                    "constraint_vs_residual": c.get("constraint_vs_residual"),
                    "indicator_task_vs_residual": c.get("indicator_task_vs_residual"),
                    "indicator_constraint_vs_residual": c.get("indicator_constraint_vs_residual"),
                    "samples": c.get("samples"),
                }
            )
    _write_csv(paths["correlations_csv"], list(corr_rows[0]) if corr_rows else ["key"], corr_rows)
    return paths


def _write_csv(path: Path, fields: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(fields), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
    os.replace(tmp, path)


# ---------------------------------------------------------------------- figures
def _grouped_bars(
    ax: Any,
    groups: Sequence[str],
    series: Sequence[tuple[str, Sequence[Stat]]],
    *,
    scale: float = 100.0,
) -> None:
    """Bars per group, one series per method; error bars are the spread over seeds.

    Series with no value anywhere (every seed failed) are left out; reference methods are
    drawn in grey, hatched.
    """
    series = [(m, stats) for m, stats in series if any(s.n for s in stats)]
    n = max(len(series), 1)
    width = 0.8 / n
    x = np.arange(len(groups))
    learned = 0
    for i, (method, stats) in enumerate(series):
        means = [s.mean * scale if s.n else 0.0 for s in stats]
        errs = [s.std * scale if s.n > 1 else 0.0 for s in stats]
        style: dict[str, Any] = {}
        if method in REFERENCE_METHODS:
            grey = REFERENCE_METHODS.index(method)
            style = {"color": ("#7f7f7f", "#c7c7c7")[grey % 2], "hatch": ("//", "..")[grey % 2]}
        else:
            style = {"color": _COLORS[learned % len(_COLORS)]}
            learned += 1
        ax.bar(
            x - 0.4 + width * (i + 0.5),
            means,
            width,
            yerr=errs,
            capsize=2,
            label=method_label(method),
            edgecolor="white",
            linewidth=0.5,
            **style,
        )
    ax.set_xticks(x)
    ax.set_xticklabels(groups, fontsize=8)
    ax.grid(axis="y", alpha=0.3)


def write_figures(results: Results, folder: Path) -> dict[str, Path]:
    """The PNG figures (see the module docstring), with matplotlib's Agg renderer.

    Args:
        results: The results.
        folder: Where to write them.

    Returns:
        Figure name -> path.
    """
    from matplotlib.figure import Figure

    folder.mkdir(parents=True, exist_ok=True)
    out: dict[str, Path] = {}
    methods = results.methods
    tray = "TCL/TrayCarry-v0"
    if tray in results.envs and results.ok:
        cells = tray_cells(results, tray)
        fig = Figure(figsize=(max(6.0, 1.3 * len(cells) + 2), 3.6))
        ax = fig.subplots()
        series = [
            (
                method_label(m),
                [results.scenario_stat(m, tray, n, "task_success_rate") for n, _, _ in cells],
            )
            for m in methods
        ]
        _grouped_bars(ax, [f"{o}\n{c}" for _, o, c in cells], series)
        ax.set_ylabel("task success (%)")
        ax.set_ylim(0, 105)
        ax.set_title("TrayCarry: task success per object and start-goal condition")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        fig.tight_layout()
        out["task_success"] = _save(fig, folder / "task_success.png")

    if results.envs and results.ok:
        fig = Figure(figsize=(max(6.0, 2.2 * len(results.envs) + 3), 5.6))
        axes = fig.subplots(2, 1, sharex=True)
        groups = [short_env(e) for e in results.envs]
        for ax, metric, label in (
            (axes[0], "goal_completion_rate", "goal completion (%)"),
            (axes[1], "violation_rate", "violation rate (%)"),
        ):
            series = [(m, [results.env_stat(m, e, metric) for e in results.envs]) for m in methods]
            _grouped_bars(ax, groups, series)
            ax.set_ylabel(label)
        axes[0].set_ylim(0, 105)
        axes[0].set_title("Goal completion and constraint violation in novel scenarios")
        axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        fig.tight_layout()
        out["goal_violation"] = _save(fig, folder / "goal_violation.png")

    corr_envs = [
        e
        for e in results.envs
        if any(results.correlation_stat(m, e, "task_vs_residual").n for m in methods)
    ]
    if corr_envs:
        corr_methods = [
            m
            for m in methods
            if any(results.correlation_stat(m, e, "task_vs_residual").n for e in corr_envs)
        ]
        fig = Figure(figsize=(max(8.0, 2.5 * len(corr_envs) + 4), 3.4))
        axes = fig.subplots(1, 2)
        for ax, which, title in (
            (axes[0], "task_vs_residual", "corr(r_E, r_c): want ~0"),
            (axes[1], "constraint_vs_residual", "corr(-c_E, r_c): want high"),
        ):
            series = [
                (m, [results.correlation_stat(m, e, which) for e in corr_envs])
                for m in corr_methods
            ]
            _grouped_bars(ax, [short_env(e) for e in corr_envs], series, scale=1.0)
            ax.axhline(0.0, color="black", linewidth=0.8)
            ax.set_ylim(-1.05, 1.05)
            ax.set_title(title, fontsize=10)
        axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        fig.tight_layout()
        out["correlations"] = _save(fig, folder / "correlations.png")

    panels = _trajectory_panels(results)
    if panels:
        rows = [m for m in methods if any(p[0] == m for p in panels)]
        cols = [e for e in results.envs if any(p[1] == e for p in panels)]
        fig = Figure(figsize=(3.6 * len(cols), 2.6 * len(rows)))
        axes = np.atleast_2d(fig.subplots(len(rows), len(cols), squeeze=False))
        for ax in axes.flat:
            ax.set_visible(False)
        for method, env_id, scenario, seed, episodes in panels:
            ax = axes[rows.index(method), cols.index(env_id)]
            ax.set_visible(True)
            _draw_trajectories(ax, episodes)
            ax.set_title(
                f"{method_label(method)}\n{short_env(env_id)} {scenario}, seed {seed}", fontsize=8
            )
        fig.tight_layout()
        out["trajectories"] = _save(fig, folder / "trajectories.png")
    return out


def _trajectory_panels(results: Results) -> list[tuple[str, str, str, int, list[dict[str, Any]]]]:
    panels = []
    for env_id in results.envs:
        names = results.scenarios(env_id)
        preferred = TRAJECTORY_SCENARIOS.get(env_id)
        novel = [n for n in names if n != "demo"]
        if not names:
            continue
        scenario = preferred if preferred in names else (novel or names)[0]
        for m in results.methods:
            for r in results.select(m, env_id):
                episodes = r.get("scenarios", {}).get(scenario, {}).get("trajectories") or []
                if episodes:
                    panels.append((m, env_id, scenario, int(r["seed"]), episodes))
                    break
    return panels


def _draw_trajectories(ax: Any, episodes: Sequence[Mapping[str, Any]]) -> None:
    first = episodes[0]
    if first.get("curve"):
        curve = np.asarray(first["curve"])
        ax.plot(curve[:, 0], curve[:, 1], color="black", linewidth=1.5)
    if first.get("limit") is not None:
        for sign in (1, -1):
            ax.axhline(sign * float(first["limit"]), color="black", linestyle="--", linewidth=0.8)
    # Episodes of another wall or surface than the first would not match the drawn curve
    same_scene = [e for e in episodes if e.get("curve") == first.get("curve")]
    for episode in same_scene:
        x, y = np.asarray(episode["x"]), np.asarray(episode["y"])
        violated = np.asarray(episode["cost"]) > 0
        # The path above the start and goal markers (a policy that does not move shows)
        ax.plot(x, y, color="#d62728", linewidth=0.8, alpha=0.6, zorder=2)
        ax.scatter(x[~violated], y[~violated], s=4, color="#d62728", zorder=3)
        ax.scatter(x[violated], y[violated], s=6, color="#ff7f0e", zorder=3)
        if episode.get("start") is not None:
            ax.scatter(*episode["start"], s=50, color="#2ca02c", marker="o", zorder=1)
        if episode.get("goal") is not None:
            ax.scatter(*episode["goal"], s=80, color="#9467bd", marker="*", zorder=1)
    ax.set_xlabel(first.get("x_label", ""), fontsize=7)
    ax.set_ylabel(first.get("y_label", ""), fontsize=7)
    ax.tick_params(labelsize=7)


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    return path


# ---------------------------------------------------------------------- entry point
def write_report(out: str | os.PathLike[str]) -> dict[str, Path]:
    """Read ``out/results/*.json`` and write the report, CSV files and figures.

    Args:
        out: The benchmark's output folder.

    Returns:
        Output name -> path (``report``, ``results_csv``, ``correlations_csv`` and the
        figures).

    Raises:
        FileNotFoundError: If the folder holds no results.
    """
    root = Path(out)
    raw = load_results(root)
    if not raw:
        raise FileNotFoundError(f"No benchmark results in {root / 'results'}.")
    plan = None
    if (root / "plan.json").is_file():
        try:
            plan = json.loads((root / "plan.json").read_text())
        except ValueError:
            logger.warning("ignoring unreadable %s", root / "plan.json")
    results = Results(raw, plan if isinstance(plan, dict) else None)
    paths: dict[str, Path] = {}
    figures = write_figures(results, root / "figures")
    paths.update(figures)
    paths.update(write_csv(results, root))
    text = markdown_report(results, {k: p.relative_to(root) for k, p in figures.items()})
    report = root / "report.md"
    tmp = report.with_name(".report.md.tmp")
    tmp.write_text(text + "\n")
    os.replace(tmp, report)
    paths["report"] = report
    logger.info("wrote %s", report)
    return paths


__all__ = [
    "METHOD_LABELS",
    "METHOD_ORDER",
    "Results",
    "Stat",
    "combine_scenario_pieces",
    "markdown_report",
    "method_label",
    "order_methods",
    "write_csv",
    "write_figures",
    "write_report",
]
