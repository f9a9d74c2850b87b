"""Run a benchmark: plan the jobs, skip the finished ones, run the rest, write the report."""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from tcl_sb3.benchmark.backends import Backend, LocalBackend
from tcl_sb3.benchmark.jobs import Job, plan_jobs
from tcl_sb3.benchmark.methods import Registry, default_registry
from tcl_sb3.benchmark.protocol import REFERENCE_METHODS, Protocol
from tcl_sb3.benchmark.store import ResultStore

logger = logging.getLogger(__name__)


@dataclass
class BenchmarkRun:
    """What a :func:`run_benchmark` call did.

    Attributes:
        jobs: The planned jobs.
        skipped: Jobs not run because their result was already stored.
        succeeded: Names of jobs run now that succeeded.
        failed: Names of jobs run now that failed.
        previously_failed: Names of skipped jobs whose stored result is a failure.
        wall_clock_s: Seconds of the call.
        report: Files the report wrote (empty without a report).
    """

    jobs: list[Job]
    skipped: list[Job] = field(default_factory=list)
    succeeded: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    previously_failed: list[str] = field(default_factory=list)
    wall_clock_s: float = 0.0
    report: dict[str, Path] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether every planned job has a successful result."""
        return not self.failed and not self.previously_failed


def default_methods(registry: Registry) -> list[str]:
    """Every registered method, then the reference methods."""
    return [*registry, *REFERENCE_METHODS]


def run_benchmark(
    protocol: Protocol,
    out: str | os.PathLike[str],
    *,
    methods: Sequence[str] | None = None,
    registry: Registry | None = None,
    env_ids: Sequence[str] | None = None,
    seeds: Sequence[int] | None = None,
    backend: Backend | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    report: bool = True,
) -> BenchmarkRun:
    """Run the benchmark's jobs that have no stored result, then write the report.

    Args:
        protocol: The protocol (:data:`~tcl_sb3.benchmark.protocol.SMALL`,
            :data:`~tcl_sb3.benchmark.protocol.FULL` or your own).
        out: The output folder (results, report, figures).
        methods: Method names (``None``: every registered one and the references).
        registry: Method name -> entry point (``None``:
            :func:`~tcl_sb3.benchmark.methods.default_registry`).
        env_ids: A subset of the protocol's envs.
        seeds: Seeds replacing the protocol's.
        backend: Where jobs run (``None``: :class:`~tcl_sb3.benchmark.backends.LocalBackend`
            on every usable core).
        retry_failed: Rerun jobs whose stored result is a failure.
        progress: Show a progress bar of jobs done and failed.
        report: Write the report when done.

    Returns:
        What was run.

    Raises:
        ValueError: On an unknown method, env or scenario (before anything is written).
        FolderInUse: If another run is using ``out``
            (:meth:`~tcl_sb3.benchmark.store.ResultStore.lock`).
    """
    start = time.perf_counter()
    registry = default_registry() if registry is None else registry
    methods = default_methods(registry) if methods is None else list(methods)
    jobs = plan_jobs(protocol, methods, registry, env_ids=env_ids, seeds=seeds)
    store = ResultStore(out)
    with store.lock():
        run = _run_jobs(jobs, store, protocol, methods, backend, retry_failed, progress)
        run.wall_clock_s = time.perf_counter() - start
        if report:
            from tcl_sb3.benchmark.report import write_report

            run.report = write_report(out)
    return run


def _run_jobs(
    jobs: list[Job],
    store: ResultStore,
    protocol: Protocol,
    methods: Sequence[str],
    backend: Backend | None,
    retry_failed: bool,
    progress: bool,
) -> BenchmarkRun:
    """Run the jobs without a stored result (:func:`run_benchmark`, under the folder's lock)."""
    store.clean_temporary()
    store.write_plan(jobs, {"protocol": _protocol_dict(protocol), "methods": list(methods)})
    todo = store.pending(jobs, retry_failed=retry_failed)
    todo_keys = {job.key for job in todo}
    run = BenchmarkRun(jobs=jobs, skipped=[j for j in jobs if j.key not in todo_keys])
    run.previously_failed = [j.name for j in run.skipped if store.status(j) != "ok"]
    backend = LocalBackend() if backend is None else backend
    logger.info(
        "benchmark %r: %d jobs, %d already done, %d to run on %s; results in %s",
        protocol.name,
        len(jobs),
        len(run.skipped),
        len(todo),
        backend.describe(),
        store.results_dir,
    )
    if run.previously_failed:
        logger.warning(
            "%d jobs failed before and are not rerun (pass --retry-failed): %s",
            len(run.previously_failed),
            ", ".join(run.previously_failed),
        )

    bar = _progress_bar(len(todo), enabled=progress)

    def on_result(job: Job, result: dict[str, Any]) -> None:
        path = store.write(job, result)
        if result.get("status") == "ok":
            run.succeeded.append(job.name)
            logger.info("done %s in %.1f s -> %s", job.name, result["wall_clock_s"] or 0, path)
        else:
            run.failed.append(job.name)
            logger.error(
                "FAILED %s: %s: %s (traceback in %s)",
                job.name,
                result.get("error_type"),
                result.get("error_message"),
                path,
            )
        if bar is not None:
            bar.update(1)
            bar.set_postfix(failed=len(run.failed), refresh=False)

    try:
        if bar is None:
            backend.run(todo, on_result)
        else:
            from tqdm.contrib.logging import logging_redirect_tqdm

            # Log lines print above the bar instead of through it
            with logging_redirect_tqdm(loggers=[logging.getLogger("tcl_sb3.benchmark")]):
                backend.run(todo, on_result)
    finally:
        if bar is not None:
            bar.close()
    return run


def _progress_bar(total: int, *, enabled: bool) -> Any:
    if not enabled or total == 0:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="tcl bench", unit="job", dynamic_ncols=True)


def _protocol_dict(protocol: Protocol) -> dict[str, Any]:
    from tcl_sb3.benchmark.jobs import jsonable

    data = asdict(protocol)
    return dict(jsonable(data))


__all__ = ["BenchmarkRun", "default_methods", "run_benchmark"]
