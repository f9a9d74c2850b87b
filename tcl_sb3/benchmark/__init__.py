"""The one-command benchmark: every constraint-learning method, env, scenario and seed.

Each method learns a constraint from the env's demonstrations, the constraint is
transferred with the same SACLag to each test scenario, and the policy is evaluated with
the paper's metrics (ground-truth cost); the results are stored one JSON file per run and
turned into the paper's tables and figures. From the command line::

    tcl bench                    # the small default
    tcl bench --full             # the paper's protocol

From Python::

    from tcl_sb3.benchmark import SMALL, run_benchmark

    run = run_benchmark(SMALL, "runs/bench/small", methods=["tcl", "expert"])

Modules: :mod:`~tcl_sb3.benchmark.protocol` (the protocols as data),
:mod:`~tcl_sb3.benchmark.methods` (the registry of methods),
:mod:`~tcl_sb3.benchmark.jobs` (one run), :mod:`~tcl_sb3.benchmark.backends` (process
pool, Ray), :mod:`~tcl_sb3.benchmark.store` (the results folder, resume),
:mod:`~tcl_sb3.benchmark.report` (tables, CSV, figures), :mod:`~tcl_sb3.benchmark.runner`
and :mod:`~tcl_sb3.benchmark.cli`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tcl_sb3.common.lazy import lazy_attributes

if TYPE_CHECKING:
    from tcl_sb3.benchmark.protocol import EXPERT, FULL, SMALL, TRUE_COST, EnvProtocol, Protocol
    from tcl_sb3.benchmark.runner import BenchmarkRun, run_benchmark

#: Loaded on first use, so that ``tcl --help`` stays light (the protocols read the env
#: classes, the runner imports gymnasium).
_LAZY = {
    **dict.fromkeys(
        ("EXPERT", "FULL", "SMALL", "TRUE_COST", "EnvProtocol", "Protocol"),
        "tcl_sb3.benchmark.protocol",
    ),
    **dict.fromkeys(("BenchmarkRun", "run_benchmark"), "tcl_sb3.benchmark.runner"),
}

__getattr__ = lazy_attributes(__name__, _LAZY)


__all__ = [
    "EXPERT",
    "FULL",
    "SMALL",
    "TRUE_COST",
    "BenchmarkRun",
    "EnvProtocol",
    "Protocol",
    "run_benchmark",
]
