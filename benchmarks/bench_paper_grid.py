"""One report over the committed ``tcl bench`` folders: the paper's comparison in one place.

The benchmark was run in pieces (one env, or some TrayCarry scenarios, per folder, budgets
``--learn-timesteps 10000 --transfer-timesteps 60000 --episodes 100``; each folder's
``README.md`` has its command). This script copies the result files of the paper's six
methods and the two reference rows from those folders into one output folder and writes
its report with ``tcl bench``'s own report code (``tcl_sb3.benchmark.report``), which
combines the TrayCarry scenario pieces of one method and seed into one run. The
``*_features`` ablations of WallFollow are left out (they are not the paper's methods),
and so is the mirrored-data folder (a different setting of the same scenarios: the
report would keep only one of the two). TrayCarry seeds 1 and 2 are folders that together
cover the six cells. A method's TrayCarry seed enters the report only when the pieces that
learned one constraint cover every cell that some run covers (a seed with fewer cells would
average TrayCarry over other scenarios than the others'); the seeds that do not yet are set
aside and named in the printed line. A seed retrained on another machine (the same seed can
learn a slightly different constraint on another CPU model) is not mixed with its first
training: the group of pieces covering the most cells is used and the others are listed as
superseded (``select_tray_pieces``).

Besides the report it writes ``summary.md``: one row per method with each env's task
success and violation and TrayCarry's success split by start-goal condition (the means
over the objects), the table that ``docs/results.md`` ("Summary") shows; and a second
table, TrayCarry's task success per cell over every seed run, in which the set-aside
seeds' cells count too.

Usage::

    python benchmarks/bench_paper_grid.py --out benchmarks/results/bench_paper_grid
    python benchmarks/bench_paper_grid.py --summarize benchmarks/results/bench_full

(the second prints the summary table of one folder that ``tcl bench`` wrote whole, and
writes nothing).

Nothing is trained; the output is redrawn from the JSON files alone.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.benchmark.report import (
    METHOD_ORDER,
    Results,
    Stat,
    combine_scenario_pieces,
    method_label,
    short_env,
    tray_cells,
    write_report,
)
from tcl_sb3.benchmark.store import load_results

RESULTS = Path(__file__).resolve().parent / "results"
#: The folders of the paper's grid (demonstration-only data, no mirror images).
FOLDERS = (
    "bench_wall_follow",
    "bench_wipe",
    "bench_tray_carry_bar",
    "bench_tray_carry_T-demo",
    "bench_tray_carry_L-demo",
    "bench_tray_carry_TL-random",
    "bench_tray_carry_bar-seed1",
    "bench_tray_carry_TL-demo-seed1",
    "bench_tray_carry_TL-random-seed1",
    "bench_tray_carry_bar-seed2",
    "bench_tray_carry_TL-demo-seed2",
    "bench_tray_carry_TL-random-seed2",
    "bench_tray_carry_TL-seed2-rerun",
)


TRAY = "TCL/TrayCarry-v0"


def condition_success(results: Results, method: str, condition: str) -> Stat:
    """TrayCarry task success over the cells of one start-goal condition, per seed, then seeds."""
    names = [name for name, _, cond in tray_cells(results, TRAY) if cond == condition]
    per_seed = []
    for r in results.select(method, TRAY):
        values = [r["scenarios"][n]["task_success_rate"] for n in names if n in r["scenarios"]]
        if len(values) == len(names):  # a seed missing a cell would mix cell sets
            per_seed.append(float(np.mean(values)))
    return Stat.of(per_seed)


def select_tray_pieces(
    results: list[dict[str, Any]],
) -> tuple[set[int], set[tuple[str, int]]]:
    """Which TrayCarry result files each (method, seed) uses, as the report would combine them.

    The pieces of a method and seed combine only when they learned the same constraint
    (``combine_scenario_pieces``: equal thresholds). A seed retrained elsewhere (on another
    CPU model the same seed can learn a slightly different constraint) leaves two groups;
    the group covering the most cells is used (of equal ones the latest), the others are
    superseded and left out, so the report never mixes two constraints of one seed. A rerun
    of the same job has the same key as the first run, so pieces are told apart by their
    position in ``results``.

    Returns:
        The positions in ``results`` of the TrayCarry files used, and the (method, seed)
        pairs whose used group misses a cell that another run has (set aside from the
        report). TrayCarry files at other positions are superseded.
    """
    tray = {i: r for i, r in enumerate(results) if r["env_id"] == TRAY}
    every_cell = set().union(*(r.get("scenarios", {}) for r in tray.values()))
    relabelled = [{**r, "key": str(i)} for i, r in tray.items()]
    groups: dict[tuple[str, int], list[Any]] = {}
    for combined in combine_scenario_pieces(relabelled)[0]:
        groups.setdefault((str(combined["method"]), int(combined["seed"])), []).append(combined)
    used: set[int] = set()
    incomplete: set[tuple[str, int]] = set()
    for ident, candidates in groups.items():
        best = max(
            candidates,
            key=lambda c: (len(c.get("scenarios", {})), str(c.get("finished_at") or "")),
        )
        used |= {int(k) for k in (best.get("scenario_keys") or {}).values()} or {int(best["key"])}
        if set(best.get("scenarios", {})) != every_cell:
            incomplete.add(ident)
    return used, incomplete


def summary_table(results: Results) -> str:
    """The compact per-method table: success and violation per env, TrayCarry by condition."""
    header = ["Method"]
    for env_id in results.envs:
        env = short_env(env_id)
        if env_id == TRAY:
            header += [f"{env} demo-like success", f"{env} random success"]
        header += [f"{env} success", f"{env} violation", "seeds"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for m in results.methods:
        row = [method_label(m)]
        for env_id in results.envs:
            if env_id == TRAY:
                row += [condition_success(results, m, c).text() for c in ("demo", "random")]
            row += [
                results.env_stat(m, env_id, "task_success_rate").text(),
                results.env_stat(m, env_id, "violation_rate").text(digits=2),
                str(len(results.select(m, env_id))),
            ]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def cell_table(results: Results) -> str:
    """TrayCarry task success per object x start-goal cell over the seeds that ran it.

    Each cell is the mean ± spread over the seeds with a result in that cell (their number
    in brackets), and each condition's column the mean over the objects, per seed, of the
    seeds that ran all of its cells (:func:`condition_success`).
    """
    cells = tray_cells(results, TRAY)
    conditions = list(dict.fromkeys(cond for _, _, cond in cells))
    header = ["Method", *(f"{obj} / {cond}" for _, obj, cond in cells)]
    header += [f"{cond} (mean of the objects)" for cond in conditions]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for m in results.methods:
        row = [method_label(m)]
        for name, _, _ in cells:
            stat = results.scenario_stat(m, TRAY, name, "task_success_rate")
            row.append(f"{stat.text()} ({stat.n})")
        for cond in conditions:
            stat = condition_success(results, m, cond)
            row.append(f"{stat.text()} ({stat.n})")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=RESULTS / "bench_paper_grid")
    parser.add_argument(
        "--summarize",
        type=Path,
        default=None,
        help="print the summary table of one existing bench folder (e.g. bench_full) instead",
    )
    args = parser.parse_args()
    if args.summarize is not None:  # nothing is copied or written
        print(summary_table(Results(load_results(args.summarize))))
        return
    target = args.out / "results"
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    candidates: list[tuple[Path, dict[str, Any]]] = []
    for folder in FOLDERS:
        for path in sorted((RESULTS / folder / "results").glob("*.json")):
            result = json.loads(path.read_text())
            if result.get("method") in METHOD_ORDER:
                candidates.append((path, result))
    used, incomplete = select_tray_pieces([r for _, r in candidates])
    partial, superseded = [], []
    for i, (path, result) in enumerate(candidates):
        if result["env_id"] == TRAY:
            if i not in used:
                superseded.append(result)
                continue
            if (result["method"], int(result["seed"])) in incomplete:
                partial.append(result)
                continue
        shutil.copy2(path, target / path.name)
    copied = len(candidates) - len(partial) - len(superseded)
    paths = write_report(args.out)
    grid = load_results(args.out)
    summary = args.out / "summary.md"
    summary.write_text(
        "# Summary of the paper grid\n\nTask success and violation in %, mean ± sample "
        "standard deviation over seeds; each env's value is the mean over its test scenarios "
        "per seed; TrayCarry's demo-like and random columns are the means over its objects. "
        "Written by `python benchmarks/bench_paper_grid.py`; the full tables are in "
        "`report.md`.\n\n" + summary_table(Results(grid)) + "\n"
    )
    set_aside = ", ".join(f"{method_label(m)} seed {seed}" for m, seed in sorted(incomplete))
    with summary.open("a") as f:
        f.write(
            "\n## TrayCarry task success per cell, every seed run\n\nIn %, mean ± sample "
            "standard deviation over the seeds that ran the cell (their number in brackets)"
            + (
                f"; this table adds the cells of the seeds not yet run in all six ({set_aside}),"
                " which the report and the table above leave out"
                if incomplete
                else ""
            )
            + ".\n\n"
            + cell_table(Results([*grid, *partial]))
            + "\n"
        )
        if superseded:
            f.write(
                "\nLeft out, superseded by another training of the same method and seed "
                "(another constraint, i.e. threshold, or the same cells again) that covers "
                "more cells or, with as many, finished later:\n\n"
                + "\n".join(
                    f"- {method_label(r['method'])} seed {r['seed']}: "
                    f"{', '.join(r['scenarios'])} (threshold {r['threshold']}, "
                    f"finished {r['finished_at']}, CPU {r.get('cpu', 'not recorded')})"
                    for r in sorted(superseded, key=lambda r: (r["method"], r["finished_at"]))
                )
                + "\n"
            )
    print(
        f"{copied} results from {len(FOLDERS)} folders -> {paths['report']}"
        + (f"; set aside, TrayCarry cells missing: {set_aside}" if incomplete else "")
        + (f"; {len(superseded)} superseded pieces left out" if superseded else "")
    )


if __name__ == "__main__":
    main()
