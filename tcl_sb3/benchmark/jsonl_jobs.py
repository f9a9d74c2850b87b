"""Jobs whose results are appended, one JSON line each, to a file: read it, run the rest.

What ``benchmarks/sample_efficiency.py`` and ``benchmarks/custom_scenarios.py`` share: a
results file that survives an interrupted run (finished jobs are skipped when the command
runs again), a ``spawn`` process pool, one job per worker process, and the folder's
``record.json`` (command, code commit, hardware).
"""

from __future__ import annotations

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


__all__ = ["read_jsonl", "run_jobs", "write_record"]
