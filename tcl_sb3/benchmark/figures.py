"""The benchmark report's figures (paper Figs. eval, comparison-violation, corr, comparison).

:func:`write_figures` draws, with matplotlib's Agg renderer: TrayCarry task success per
object x start-goal condition (the env whose class declares ``success_grid``), goal
completion and violation rate per env, the decomposition correlations per env and the
paths of each method's policy in a novel scenario (the env class's
``trajectory_scenario``). Error bars are the sample standard deviation over seeds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tcl_sb3.benchmark.protocol import REFERENCE_METHODS
from tcl_sb3.benchmark.stats import (
    Results,
    Stat,
    env_declaration,
    method_label,
    short_env,
    tray_cells,
)

_COLORS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3", "#8c8c8c")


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
    tray = results.grid_env
    if tray is not None and results.ok:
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
        ax.set_title(f"{short_env(tray)}: task success per object and start-goal condition")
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
        preferred = env_declaration(env_id, "trajectory_scenario")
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


__all__ = ["write_figures"]
