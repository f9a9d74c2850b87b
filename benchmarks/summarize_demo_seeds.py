"""Mean and spread over seeds of ``tcl demo`` runs (the table of the Results page).

Usage::

    for s in 0 1 2; do tcl demo --seed $s --out runs/demo_s$s; done
    python benchmarks/summarize_demo_seeds.py runs/demo_s0 runs/demo_s1 runs/demo_s2

Each argument is a ``tcl demo`` output folder or its ``metrics.json`` (for example the
copies in ``benchmarks/results/tcl_demo_*.json``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def fmt(values: list[float], digits: int = 1) -> str:
    mean = float(np.mean(values))
    std = float(np.std(values, ddof=1)) if len(values) > 1 else float("nan")
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def main() -> None:
    paths = [Path(p) for p in sys.argv[1:]]
    runs = [json.loads((p / "metrics.json" if p.is_dir() else p).read_text()) for p in paths]
    seeds = [r["config"]["seed"] for r in runs]
    print(f"seeds {seeds}\n")
    print("| policy | success | goal reached | violating steps | seeds with 0% success |")
    print("|---|---|---|---|---|")
    for name in runs[0]["policies"]:
        rows = [r["policies"][name] for r in runs]
        success = [100 * m["task_success_rate"] for m in rows]
        goal = [100 * m["goal_completion_rate"] for m in rows]
        violation = [100 * m["violation_rate"] for m in rows]
        failed = sum(s == 0.0 for s in success)
        print(
            f"| {name} | {fmt(success)}% | {fmt(goal)}% | {fmt(violation, 2)}% | "
            f"{failed} of {len(rows)} |"
        )
        print(
            "|  per seed |"
            + " / ".join(f"{s:.0f}" for s in success)
            + " | "
            + " / ".join(f"{g:.0f}" for g in goal)
            + " | "
            + " / ".join(f"{v:.2f}" for v in violation)
            + " | |"
        )
    print()
    for key in ("corr(r_E, r_c)", "corr(-c_E, r_c)"):
        values = [r["correlations"][key] for r in runs]
        print(f"{key}: {fmt(values, 3)} (per seed {', '.join(f'{v:.3f}' for v in values)})")
    flags = [r["constraint"]["learned_flags_true_violations"] for r in runs]
    for key in ("true_violations_flagged", "valid_steps_flagged"):
        values = [100 * f[key] for f in flags]
        print(f"{key}: {fmt(values)}% (per seed {', '.join(f'{v:.1f}' for v in values)})")
    thresholds = [r["constraint"]["threshold"] for r in runs]
    print(f"thresholds: {', '.join(f'{t:.4f}' for t in thresholds)}")
    minutes = [sum(r["timings_seconds"].values()) / 60 for r in runs]
    print(f"TCL + transfer/SAC wall-clock (min): {', '.join(f'{m:.1f}' for m in minutes)}")


if __name__ == "__main__":
    main()
