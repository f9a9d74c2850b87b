"""Jobs whose results are appended, one JSON line each, to a file: read it, run the rest.

What ``benchmarks/sample_efficiency.py`` and ``benchmarks/custom_scenarios.py`` share: a
results file that survives an interrupted run (finished jobs are skipped when the command
runs again) and a ``spawn`` process pool, one job per worker process.
"""

from __future__ import annotations

import json
import multiprocessing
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


__all__ = ["read_jsonl", "run_jobs"]
