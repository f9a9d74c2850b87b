"""Jobs whose results are appended, one JSON line each, to a file: read it, run the rest.

What ``benchmarks/sample_efficiency.py`` and ``benchmarks/custom_scenarios.py`` share: a
results file that survives an interrupted run (finished jobs are skipped when the command
runs again), a ``spawn`` process pool, one job per worker process, the folder's
``record.json`` (command, code commit, hardware), and the command line's ``--workers`` and
``--report``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import subprocess
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The records of a JSON-lines file (none if it does not exist; blank lines skipped)."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def run_jobs(
    function: Callable[[dict[str, Any]], dict[str, Any]],
    jobs: Sequence[dict[str, Any]],
    results: Path,
    workers: int,
) -> Iterator[dict[str, Any]]:
    """Run ``function`` on each job in ``workers`` processes, appending each result.

    Args:
        function: A module-level function (the workers import it), job -> result.
        jobs: The jobs (JSON-serialisable dicts).
        results: The JSON-lines file each result is appended to as it finishes.
        workers: Worker processes; each runs one job, then a fresh one takes over.

    Yields:
        Each result, once it is written.
    """
    context = multiprocessing.get_context("spawn")
    with context.Pool(workers, maxtasksperchild=1) as pool:
        for result in pool.imap_unordered(function, jobs):
            with results.open("a") as f:
                f.write(json.dumps(result) + "\n")
            yield result


def write_record(path: Path, command: str, argv: Sequence[str]) -> None:
    """Write a results folder's ``record.json`` unless it exists: what made the results.

    Args:
        path: The record's path.
        command: The command without its arguments (e.g. ``"python benchmarks/X.py"``).
        argv: Its arguments.
    """
    from tcl_sb3.benchmark.jobs import cpu_model, cpu_signature
    from tcl_sb3.common.io import write_json_atomic

    if path.exists():
        return
    try:
        commit: str | None = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    write_json_atomic(
        path,
        {
            "command": " ".join([command, *argv]),
            "commit": commit,
            "cpu": cpu_model(),
            "cpu_signature": cpu_signature(),
            "started_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        },
    )


def add_job_arguments(parser: argparse.ArgumentParser, results: str) -> None:
    """Add ``--workers`` (worker processes, 2) and ``--report`` to a command's options.

    Args:
        parser: The command's parser.
        results: The name of the results file in ``--out`` (``--report``'s help).
    """
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--report", action="store_true", help=f"only report OUT/{results}")


def run_or_report(
    args: argparse.Namespace,
    run: Callable[[argparse.Namespace], None],
    report: Callable[[argparse.Namespace], None],
) -> int:
    """Call ``report(args)`` with ``--report``, else ``run(args)``.

    Args:
        args: The parsed command line (with :func:`add_job_arguments`' options).
        run: Runs the jobs not in the results file yet.
        report: Reports the results file.

    Returns:
        The command's exit status, 0.
    """
    if args.report:
        report(args)
    else:
        run(args)
    return 0


__all__ = ["add_job_arguments", "read_jsonl", "run_jobs", "run_or_report", "write_record"]
