"""The results folder: one JSON file per finished job, written atomically.

Layout of a benchmark's output folder::

    OUT/
      results/<method>__<env>__seed<k>__<key>.json   # one per finished job (ok or failed)
      plan.json                                       # the jobs of the latest run
      .tcl-bench.lock                                 # held by the run using the folder
      report.md, results.csv, correlations.csv, figures/*.png   # written by report

A result file appears only once its job has finished (a temporary file in the same folder,
then ``os.replace``), so an interrupted benchmark leaves either a complete file or none.
Resuming skips the jobs whose file exists: succeeded ones always, failed ones unless
``retry_failed``. Unreadable files (e.g. truncated by a full disk) count as missing and are
rerun.

One run at a time uses a folder: :meth:`ResultStore.lock` holds an exclusive lock on
``.tcl-bench.lock`` (``fcntl.flock``, released by the system however the run ends, ``kill
-9`` included), so a second run on the same folder fails at once with
:class:`FolderInUse`, naming the first run's process id.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from tcl_sb3.benchmark.jobs import RESULT_FORMAT, Job
from tcl_sb3.common.io import write_json_atomic

logger = logging.getLogger(__name__)

#: The lock file of an output folder (see :meth:`ResultStore.lock`).
LOCK_FILE = ".tcl-bench.lock"


class FolderInUse(RuntimeError):
    """Another run holds the lock of a benchmark's output folder.

    Attributes:
        folder: The output folder.
        pid: The process id of the run holding it (``None`` if it has not written it yet).
    """

    def __init__(self, folder: Path, pid: int | None) -> None:
        self.folder = folder
        self.pid = pid
        who = "another benchmark run" if pid is None else f"another benchmark run (pid {pid})"
        super().__init__(
            f"{who} is using {folder}; wait for it to end or stop it"
            f"{'' if pid is None else f' (kill {pid})'}, or use another output folder."
        )


class ResultStore:
    """The results of a benchmark's jobs in ``root / "results"`` (see the module docstring).

    Args:
        root: The benchmark's output folder.
    """

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)
        self.results_dir = self.root / "results"

    def path(self, job: Job) -> Path:
        """Where the result of ``job`` lives."""
        return self.results_dir / job.filename

    def load(self, job: Job) -> dict[str, Any] | None:
        """The stored result of ``job``, or ``None`` if there is none (or it is unreadable)."""
        return read_result(self.path(job))

    def status(self, job: Job) -> str | None:
        """``"ok"``, ``"failed"`` or ``None`` (not run, or unreadable)."""
        result = self.load(job)
        return None if result is None else str(result.get("status"))

    def write(self, job: Job, result: dict[str, Any]) -> Path:
        """Store the result of ``job`` atomically.

        Args:
            job: The job.
            result: Its result (from :func:`~tcl_sb3.benchmark.jobs.run_job`).

        Returns:
            The result file.
        """
        if result.get("key") != job.key:
            raise ValueError(f"The result's key {result.get('key')} is not the job's {job.key}.")
        return write_json_atomic(self.path(job), result)

    def pending(self, jobs: Sequence[Job], *, retry_failed: bool = False) -> list[Job]:
        """The jobs to run: no result yet, or a failed one when ``retry_failed``.

        Args:
            jobs: The planned jobs.
            retry_failed: Rerun failed jobs too.

        Returns:
            The jobs to run, in order.
        """
        out = []
        for job in jobs:
            status = self.status(job)
            if status is None or (status != "ok" and retry_failed):
                out.append(job)
        return out

    def results(self) -> list[dict[str, Any]]:
        """Every readable result in the folder, sorted by file name."""
        return load_results(self.root)

    def write_plan(self, jobs: Iterable[Job], extra: dict[str, Any] | None = None) -> Path:
        """Record the planned jobs (``plan.json``), for the report's count of missing runs.

        Args:
            jobs: The jobs.
            extra: More JSON data to store (e.g. the protocol).

        Returns:
            The plan file.
        """
        data = {**(extra or {}), "jobs": [{"key": j.key, "name": j.name} for j in jobs]}
        return write_json_atomic(self.root / "plan.json", data)

    @contextlib.contextmanager
    def lock(self) -> Iterator[Path]:
        """Hold the folder's lock while the block runs (creates the folder).

        Yields:
            The lock file, which holds this process's id while locked.

        Raises:
            FolderInUse: If another process holds the lock.
        """
        try:
            import fcntl
        except ImportError:  # Windows
            logger.warning("%s is not locked: two runs on it would both run every job", self.root)
            yield self.root / LOCK_FILE
            return
        self.root.mkdir(parents=True, exist_ok=True)
        path = self.root / LOCK_FILE
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise FolderInUse(self.root, _read_pid(fd)) from None
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            try:
                yield path
            finally:
                os.ftruncate(fd, 0)
        finally:
            os.close(fd)  # releases the lock

    def clean_temporary(self) -> int:
        """Remove temporary files left by an interrupted write.

        Returns:
            How many were removed.
        """
        if not self.results_dir.is_dir():
            return 0
        count = 0
        for tmp in self.results_dir.glob(".*.tmp"):
            tmp.unlink(missing_ok=True)
            count += 1
        return count


def _read_pid(fd: int) -> int | None:
    text = os.pread(fd, 32, 0).decode(errors="replace").strip()
    return int(text) if text.isdigit() else None


def read_result(path: Path) -> dict[str, Any] | None:
    """A result file's content, or ``None`` if missing, unreadable or not a result.

    Args:
        path: The file.

    Returns:
        The result dict or ``None``.
    """
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        logger.warning("ignoring unreadable result %s (%s); its job will be rerun", path, exc)
        return None
    if not isinstance(data, dict) or data.get("format") != RESULT_FORMAT:
        logger.warning("ignoring %s: not a benchmark result", path)
        return None
    return data


def load_results(root: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Every readable result in ``root / "results"``.

    Args:
        root: A benchmark's output folder.

    Returns:
        The results, sorted by file name.
    """
    folder = Path(root) / "results"
    if not folder.is_dir():
        return []
    out = []
    for path in sorted(folder.glob("*.json")):
        result = read_result(path)
        if result is not None:
            out.append(result)
    return out


__all__ = [
    "LOCK_FILE",
    "FolderInUse",
    "ResultStore",
    "load_results",
    "read_result",
    "write_json_atomic",
]
