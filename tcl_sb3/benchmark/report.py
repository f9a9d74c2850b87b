"""The benchmark's report, from the raw results alone.

:func:`write_report` reads a folder's results (``OUT/results/*.json`` and the pack
``OUT/results.jsonl.gz``, :func:`tcl_sb3.benchmark.store.load_results`) and writes, in
``OUT``:

* ``report.md``: the paper's tables with mean ± standard deviation over seeds and the
  number of failed seeds: the summary per method and env (task success and violation,
  TrayCarry's demo-like and random start-goal conditions apart), task success per object x
  start-goal condition (TrayCarry, paper Fig. eval) with TCL's margin over the next best
  learned method, goal completion and violation per env (Fig. comparison-violation), the
  decomposition correlations (Fig. corr), how the failed episodes failed (timeouts or
  violations), every scenario, the runs and the failures;
* ``results.csv`` (one row per job and scenario) and ``correlations.csv`` (one per job);
* the figures of :mod:`tcl_sb3.benchmark.figures` in ``figures/``.

Each table is also a function returning its markdown lines (:func:`summary_table`,
:func:`tray_success_table`, :func:`margin_table`, :func:`goal_violation_table`,
:func:`correlation_tables`, :func:`failure_table`), for pages that quote them.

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
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from tcl_sb3.benchmark.figures import write_figures
from tcl_sb3.benchmark.protocol import REFERENCE_METHODS
from tcl_sb3.benchmark.stats import (
    METHOD_LABELS,
    METHOD_ORDER,
    METRICS,
    FailureCounts,
    Results,
    Stat,
    combine_scenario_pieces,
    condition_success,
    failure_counts,
    failure_split,
    margin_over_next_best,
    method_label,
    order_methods,
    short_env,
    tray_cells,
)
from tcl_sb3.benchmark.store import load_results

logger = logging.getLogger(__name__)


# ---------------------------------------------------------------------- markdown tables
def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def _rows_per_env_and_method(
    results: Results, row: Callable[[str, str], list[str] | None]
) -> list[list[str]]:
    """``row(method, env_id)`` for each env and, within it, each method; ``None``: no row."""
    return [
        cells
        for env_id in results.envs
        for m in results.methods
        if (cells := row(m, env_id)) is not None
    ]


def _per_method_table(
    results: Results,
    columns: Callable[[str], list[str]],
    cells: Callable[[str, str], list[str]],
) -> list[str]:
    """One row per method; per env, the columns ``columns(env_id)`` of ``cells(m, env_id)``."""
    header = ["Method", *(c for env_id in results.envs for c in columns(env_id))]
    rows = [
        [method_label(m), *(c for env_id in results.envs for c in cells(m, env_id))]
        for m in results.methods
    ]
    return _table(header, rows)


def summary_table(results: Results) -> list[str]:
    """One row per method: each env's task success, violation rate and seeds.

    Each env's value is the mean over its test scenarios per seed, then over the seeds;
    TrayCarry also has its demo-like and random start-goal conditions apart, each the mean
    over the objects (:func:`~tcl_sb3.benchmark.stats.condition_success`).

    Args:
        results: The results.

    Returns:
        The markdown table's lines (TrayCarry's group has two more columns).
    """

    def columns(env_id: str) -> list[str]:
        env = short_env(env_id)
        grid = env_id == results.grid_env
        tray = [f"{env} demo-like success", f"{env} random success"] if grid else []
        return [*tray, f"{env} success", f"{env} violation", "seeds"]

    def cells(m: str, env_id: str) -> list[str]:
        tray = (
            [condition_success(results, m, c, env_id).text() for c in ("demo", "random")]
            if env_id == results.grid_env
            else []
        )
        return [
            *tray,
            results.env_stat(m, env_id, "task_success_rate").text(),
            results.env_stat(m, env_id, "violation_rate").text(digits=2),
            str(len(results.select(m, env_id))),
        ]

    return _per_method_table(results, columns, cells)


def tray_success_table(results: Results) -> list[str]:
    """TrayCarry's task success per object x start-goal cell, one row per method.

    Args:
        results: The results (with runs of an env whose class declares ``success_grid``,
            :attr:`~tcl_sb3.benchmark.stats.Results.grid_env`).

    Returns:
        The markdown table's lines (empty without such runs).
    """
    tray = results.grid_env
    if tray is None:
        return []
    cells = tray_cells(results, tray)
    header = ["Method", *(f"{obj} / {cond}" for _, obj, cond in cells), "seeds", "failed"]
    rows = []
    for m in results.methods:
        stats = [results.scenario_stat(m, tray, name, "task_success_rate") for name, _, _ in cells]
        rows.append(
            [
                method_label(m),
                *(s.text() for s in stats),
                str(len(results.select(m, tray))),
                str(results.n_failed(m, tray)),
            ]
        )
    return _table(header, rows)


def margin_table(results: Results) -> list[str]:
    """TCL's margin over the next best learned method per TrayCarry cell, with its lead-in.

    Args:
        results: The results.

    Returns:
        The lines (empty when no cell has a margin,
        :func:`~tcl_sb3.benchmark.stats.margin_over_next_best`, or the results have no
        :attr:`~tcl_sb3.benchmark.stats.Results.grid_env`).
    """
    tray = results.grid_env
    if tray is None:
        return []
    cells = tray_cells(results, tray)
    margins = [margin_over_next_best(results, tray, name) for name, _, _ in cells]
    if not any(margins):
        return []
    rivals = [
        method_label(m)
        for m in results.methods
        if m != "tcl" and m not in REFERENCE_METHODS and results.select(m, tray)
    ]
    margin_row = [
        "-" if mg is None else f"{100 * mg[0]:+.1f} ({', '.join(method_label(m) for m in mg[1])})"
        for mg in margins
    ]
    return [
        "TCL's margin over the next best learned method, in points of task success "
        "(means over each method's seeds; the references do not compete; compared "
        f"with {', '.join(rivals)}):",
        "",
        *_table(
            ["", *(f"{obj} / {cond}" for _, obj, cond in cells)],
            [["TCL - next best", *margin_row]],
        ),
    ]


def goal_violation_table(results: Results) -> list[str]:
    """Per method and env: task success, goal completion, violation rate, seeds, failed.

    Args:
        results: The results.

    Returns:
        The markdown table's lines: a row per method, five columns per env.
    """

    def columns(env_id: str) -> list[str]:
        env = short_env(env_id)
        return [f"{env} success", f"{env} goal", f"{env} violation", "seeds", "failed"]

    def cells(m: str, env_id: str) -> list[str]:
        # the seeds column tells a one-seed cell (no spread) from a spread of zero
        return [
            results.env_stat(m, env_id, "task_success_rate").text(),
            results.env_stat(m, env_id, "goal_completion_rate").text(),
            results.env_stat(m, env_id, "violation_rate").text(digits=2),
            str(len(results.select(m, env_id))),
            str(results.n_failed(m, env_id)),
        ]

    return _per_method_table(results, columns, cells)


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


def correlation_tables(results: Results) -> tuple[list[str], list[str]]:
    """The decomposition correlations of the raw residual and of the constraint at its threshold.

    Args:
        results: The results.

    Returns:
        The tables of ``r_c = -c`` and of ``r_c = -1[c > xi]`` (each empty when no method
        has those correlations).
    """
    corr_methods = [
        m
        for m in results.methods
        if any(results.correlation_stat(m, e, "task_vs_residual").n for e in results.envs)
    ]
    if not corr_methods:
        return [], []
    raw = _correlation_table(
        results, corr_methods, ("task_vs_residual", "constraint_vs_residual"), "r_c"
    )
    indicator = ("indicator_task_vs_residual", "indicator_constraint_vs_residual")
    indicator_methods = [
        m
        for m in corr_methods
        if any(results.correlation_stat(m, e, indicator[0]).n for e in results.envs)
    ]
    if not indicator_methods:
        return raw, []
    return raw, _correlation_table(results, indicator_methods, indicator, "-1[c > xi]")


def _share(counts: FailureCounts, count: int) -> str:
    share = counts.share(count)
    return "-" if math.isnan(share) else f"{count} ({100 * share:.0f}%)"


def failure_table(results: Results) -> list[str]:
    """How each method's failed episodes failed, per env, pooled over seeds and scenarios.

    A failed episode (no task success) is a *timeout* when it never reached the goal and
    never violated, *violating* when some step violated
    (:func:`~tcl_sb3.benchmark.stats.failure_counts`).

    Args:
        results: The results.

    Returns:
        The markdown table's lines (empty when no result has per-episode arrays).
    """

    def row(m: str, env_id: str) -> list[str] | None:
        counts = failure_split(results, m, env_id)
        if counts is None:
            return None
        return [
            short_env(env_id),
            method_label(m),
            str(len(counts.seeds)),
            str(counts.episodes),
            str(counts.failed),
            _share(counts, counts.timeouts),
            _share(counts, counts.violating),
        ]

    rows = _rows_per_env_and_method(results, row)
    header = ["Env", "Method", "seeds", "episodes", "failed", "timeouts", "violating"]
    return _table(header, rows) if rows else []


def scenario_table(results: Results) -> list[str]:
    """Every (method, env, scenario) with a result: success, goal, violation, episodes violating.

    Args:
        results: The results.

    Returns:
        The markdown table's lines, scenarios in the order of each env's.
    """

    def row(m: str, env_id: str, name: str) -> list[str] | None:
        stats = [results.scenario_stat(m, env_id, name, key) for key, _ in METRICS]
        if stats[0].n == 0:
            return None
        return [
            method_label(m),
            short_env(env_id),
            name,
            str(stats[0].n),
            stats[0].text(),
            stats[1].text(),
            stats[2].text(digits=2),
            stats[3].text(),
        ]

    header = ["Method", "Env", "Scenario", "seeds", "success", "goal", "violation", "ep. violating"]
    return _table(
        header,
        [
            cells
            for env_id in results.envs
            for name in results.scenarios(env_id)
            for m in results.methods
            if (cells := row(m, env_id, name)) is not None
        ],
    )


def runs_table(results: Results) -> list[str]:
    """Per method and env: succeeded and failed runs, wall-clock per run.

    Args:
        results: The results.

    Returns:
        The markdown table's lines, one per env and method that ran.
    """

    def row(m: str, env_id: str) -> list[str] | None:
        if not any(r["method"] == m and r["env_id"] == env_id for r in results.all):
            return None
        clock = Stat.of(r.get("wall_clock_s") for r in results.select(m, env_id))
        return [
            method_label(m),
            short_env(env_id),
            str(len(results.select(m, env_id))),
            str(results.n_failed(m, env_id)),
            clock.text(False, 1),
        ]

    header = ["Method", "Env", "succeeded", "failed", "wall-clock per run (s)"]
    return _table(header, _rows_per_env_and_method(results, row))


def hardware_lines(results: Iterable[Mapping[str, Any]]) -> list[str]:
    """The hardware and software the results ran on, one line per distinct setting.

    Each line names the CPU model (``cpu``), its signature where recorded
    (``cpu_signature``), the package versions (``versions``), how many results ran on it
    and the range of their ``finished_at``.

    Args:
        results: Result dicts.

    Returns:
        The lines, most results first.
    """
    groups: dict[str, list[Mapping[str, Any]]] = defaultdict(list)
    for r in results:
        signature = r.get("cpu_signature") or {}
        cpu = str(r.get("cpu") or "CPU not recorded")
        if signature:
            parts = [f"{k} {signature[k]}" for k in ("vendor", "family", "model", "stepping")]
            cpu += f" ({', '.join(p for p in parts if not p.endswith(' None'))}"
            cpu += f", torch {signature.get('torch_capability', '?')})"
        else:
            cpu += " (no cpu_signature)"
        versions = r.get("versions") or {}
        software = ", ".join(f"{k} {v}" for k, v in sorted(versions.items()))
        groups[f"{cpu}; {software or 'versions not recorded'}"].append(r)
    lines = []
    for text, members in sorted(groups.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        finished = sorted(str(r.get("finished_at") or "")[:10] for r in members)
        finished = [f for f in finished if f]
        span = f", finished {finished[0]}" if finished else ""
        if finished and finished[-1] != finished[0]:
            span += f" to {finished[-1]}"
        lines.append(f"{len(members)} results on {text}{span}")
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

    tray = results.grid_env
    if results.envs:
        lines += ["## Summary", ""]
        lines.append(
            "Task success (goal reached with no violation) and violation rate (violating "
            "steps / all steps) per env: the mean over its test scenarios per seed, then over "
            "the seeds."
            + (
                f" {short_env(tray)}'s demo-like and random columns are the means over its "
                "objects under that start-goal condition (seeds that ran all of its cells)."
                if tray is not None
                else ""
            )
        )
        lines += ["", *summary_table(results), ""]

    if tray is not None:
        lines += [f"## Task success on {short_env(tray)} (paper Fig. eval)", ""]
        lines.append(
            "Task success = goal reached with no violation. Objects x start-goal conditions; "
            "the demonstrations used the bar under the demo condition."
        )
        lines += ["", *tray_success_table(results), ""]
        margins = margin_table(results)
        if margins:
            lines += [*margins, ""]
        if "task_success" in figures:
            lines += [f"![Task success]({figures['task_success'].as_posix()})", ""]

    lines += ["## Goal completion and violation (paper Fig. comparison-violation)", ""]
    lines.append(
        "Task success = goal reached with no violation; goal completion ignores violations; "
        "violation rate = violating steps / all steps. Each env's value is the mean over its "
        "test scenarios per seed, then over the seeds."
    )
    lines += ["", *goal_violation_table(results), ""]
    if "goal_violation" in figures:
        lines += [f"![Goal completion and violation]({figures['goal_violation'].as_posix()})", ""]

    raw, indicator = correlation_tables(results)
    lines += ["## Decomposition correlations (paper Fig. corr)", ""]
    if raw:
        lines.append(
            "Sample correlations, over random scenarios, of the learned residual "
            "`r_c = -c` with the true task reward `r_E` (want ~0) and with the true "
            "constraint reward `-c_E` (want high). Empty where the learned cost is constant."
        )
        lines += ["", *raw, ""]
        if "correlations" in figures:
            lines += [f"![Correlations]({figures['correlations'].as_posix()})", ""]
        if indicator:
            lines += [
                "The same samples, the constraint as the transfer uses it: "
                "`r_c = -1[c > xi]` at the learned threshold `xi`.",
                "",
                *indicator,
                "",
            ]
    else:
        lines += ["No correlations in these results.", ""]

    failures = failure_table(results)
    if failures:
        lines += ["## How the failed episodes failed", ""]
        lines.append(
            "Episodes without task success, all seeds and test scenarios pooled: *timeouts* "
            "never reached the goal and never violated (the policy stalled or wandered), "
            "*violating* had at least one violating step (counts, and shares of the failed "
            "episodes)."
        )
        lines += ["", *failures, ""]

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

    lines += ["## Every scenario", "", *scenario_table(results), ""]
    lines += ["## Runs", "", *runs_table(results), ""]
    lines += ["Hardware and software:", "", *(f"- {h}" for h in hardware_lines(results.all)), ""]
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
    "FailureCounts",
    "Results",
    "Stat",
    "combine_scenario_pieces",
    "condition_success",
    "correlation_tables",
    "failure_counts",
    "failure_split",
    "failure_table",
    "goal_violation_table",
    "hardware_lines",
    "margin_over_next_best",
    "margin_table",
    "markdown_report",
    "method_label",
    "order_methods",
    "runs_table",
    "scenario_table",
    "short_env",
    "summary_table",
    "tray_cells",
    "tray_success_table",
    "write_csv",
    "write_figures",
    "write_report",
]
