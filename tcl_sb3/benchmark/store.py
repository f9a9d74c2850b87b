"""The results folder: one JSON file per finished job, written atomically, or a pack of them.

Layout of a benchmark's output folder::

    OUT/
      results/<method>__<env>__seed<k>__<key>.json   # one per finished job (ok or failed)
      results.jsonl.gz                                # or: the results packed (write_pack)
      plan.json                                       # the jobs of the latest run
      .tcl-bench.lock                                 # held by the run using the folder
      report.md, results.csv, correlations.csv, figures/*.png   # written by report

A result file appears only once its job has finished (a temporary file in the same folder,
then ``os.replace``), so an interrupted benchmark leaves either a complete file or none.
Resuming skips the jobs whose result exists: succeeded ones always, failed ones unless
``retry_failed``. Unreadable files (e.g. truncated by a full disk) count as missing and are
rerun.

A folder's results can be packed into one file, ``results.jsonl.gz`` (:func:`write_pack`,
``tcl bench --pack``): one result JSON per line, in file-name order, gzip-compressed
without a time stamp (the same results give the same bytes). Readers see a packed folder as
they see ``results/*.json``: the pack's results and the loose files together, a loose file
replacing the packed result of the same name. Reading a pack parses JSON and nothing else,
within caps (:data:`MAX_PACKED_RESULT_BYTES`, :data:`MAX_PACKED_RESULTS`), through
:func:`tcl_sb3.common.safe_load.loads_json`.

One run at a time uses a folder: :meth:`ResultStore.lock` holds an exclusive lock on
``.tcl-bench.lock`` (``fcntl.flock``, released by the system however the run ends, ``kill
-9`` included), so a second run on the same folder fails at once with
:class:`FolderInUse`, naming the first run's process id.
"""

from __future__ import annotations

import contextlib
import gzip
import json
import logging
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from tcl_sb3.benchmark.jobs import RESULT_FORMAT, Job
from tcl_sb3.common.io import write_bytes_atomic, write_json_atomic
from tcl_sb3.common.safe_load import loads_json

logger = logging.getLogger(__name__)

#: The lock file of an output folder (see :meth:`ResultStore.lock`).
LOCK_FILE = ".tcl-bench.lock"

#: The packed results of an output folder (see :func:`write_pack`).
PACK_FILE = "results.jsonl.gz"

#: Longest line of a pack, one result's compact JSON (16 MiB; a TrayCarry result of the full
#: protocol, six scenarios x 1000 episodes with their per-episode arrays, is about 0.3 MiB).
MAX_PACKED_RESULT_BYTES = 16 * 2**20

#: Most results in a pack (the full protocol at three seeds is 72).
MAX_PACKED_RESULTS = 100_000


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
        self.pack_path = self.root / PACK_FILE
        self._packed: dict[str, dict[str, Any]] | None = None

    def path(self, job: Job) -> Path:
        """Where the result of ``job`` is written."""
        return self.results_dir / job.filename

    def load(self, job: Job) -> dict[str, Any] | None:
        """The stored result of ``job`` (its file, else the pack's), or ``None`` if there is none.

        An unreadable result file counts as none. The pack is read once per store.

        Raises:
            ValueError: If the folder's pack is unreadable (see :func:`read_pack`).
        """
        result = read_result(self.path(job))
        if result is not None:
            return result
        if self._packed is None:
            packed = read_pack(self.pack_path) if self.pack_path.is_file() else []
            self._packed = {result_filename(r): r for r in packed}
        return self._packed.get(job.filename)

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
        """Every readable result in the folder, packed or not, sorted by file name."""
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


def result_filename(result: Mapping[str, Any]) -> str:
    """The file name of a stored result, from its own fields (as :attr:`Job.filename`).

    Args:
        result: A result dict.

    Returns:
        ``<method>__<env>__seed<k>__<key>.json``.

    Raises:
        ValueError: If a field the name needs is missing.
    """
    try:
        env = str(result["env_id"]).split("/")[-1]
        return f"{result['method']}__{env}__seed{result['seed']}__{result['key']}.json"
    except KeyError as exc:
        raise ValueError(f"a benchmark result without {exc.args[0]!r}") from None


def _loose_results(root: Path) -> dict[str, dict[str, Any]]:
    folder = root / "results"
    if not folder.is_dir():
        return {}
    out = {}
    for path in sorted(folder.glob("*.json")):
        result = read_result(path)
        if result is not None:
            out[path.name] = result
    return out


def load_results(root: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Every readable result of a folder: ``root / "results"`` and its pack, if any.

    A loose file replaces the packed result of the same name.

    Args:
        root: A benchmark's output folder.

    Returns:
        The results, sorted by file name.

    Raises:
        ValueError: If the folder's pack is unreadable (see :func:`read_pack`).
    """
    root = Path(root)
    pack = root / PACK_FILE
    merged = {result_filename(r): r for r in read_pack(pack)} if pack.is_file() else {}
    merged.update(_loose_results(root))
    return [merged[name] for name in sorted(merged)]


def read_pack(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The results of a pack (:func:`write_pack`), in its order.

    Only JSON is parsed: each line with :func:`~tcl_sb3.common.safe_load.loads_json`, within
    :data:`MAX_PACKED_RESULT_BYTES` per line and :data:`MAX_PACKED_RESULTS` lines.

    Args:
        path: The pack.

    Returns:
        The result dicts.

    Raises:
        ValueError: If the file is not gzip, a line is over the cap or not JSON, a value is
            not a benchmark result, or there are too many lines; the message names the file
            and the line.
    """
    path = Path(path)
    out: list[dict[str, Any]] = []
    try:
        with gzip.open(path, "rb") as fh:
            while True:
                raw = fh.readline(MAX_PACKED_RESULT_BYTES + 1)
                if not raw:
                    break
                where = f"{str(path)!r} line {len(out) + 1}"
                if len(raw) > MAX_PACKED_RESULT_BYTES:
                    raise ValueError(
                        f"{where} is over MAX_PACKED_RESULT_BYTES ({MAX_PACKED_RESULT_BYTES:,} "
                        "bytes); raise the cap in tcl_sb3.benchmark.store for a trusted pack."
                    )
                if len(out) == MAX_PACKED_RESULTS:
                    raise ValueError(
                        f"{str(path)!r} holds more than MAX_PACKED_RESULTS "
                        f"({MAX_PACKED_RESULTS:,}) results."
                    )
                try:
                    text = raw.decode("utf-8")
                except UnicodeDecodeError as exc:
                    raise ValueError(f"{where} is not UTF-8 text: {exc}") from None
                data = loads_json(text, what=where, max_bytes=MAX_PACKED_RESULT_BYTES)
                if not isinstance(data, dict) or data.get("format") != RESULT_FORMAT:
                    raise ValueError(f"{where} is not a benchmark result.")
                out.append(data)
    except (OSError, EOFError) as exc:  # gzip.BadGzipFile is an OSError
        raise ValueError(f"{str(path)!r} is not a readable results pack: {exc}") from None
    return out


def pack_bytes(results: Iterable[Mapping[str, Any]]) -> bytes:
    """The bytes of a pack of ``results``: compact JSON lines in file-name order, gzipped.

    The gzip header has no time stamp and no file name, so the same results give the same
    bytes.

    Args:
        results: Result dicts (one per file name).

    Returns:
        The pack's content.

    Raises:
        ValueError: If two results have the same file name, or a value is not JSON (NaN
            included).
    """
    named: dict[str, Mapping[str, Any]] = {}
    for result in results:
        name = result_filename(result)
        if name in named:
            raise ValueError(f"two results named {name}")
        named[name] = result
    lines = [
        json.dumps(named[name], separators=(",", ":"), allow_nan=False) + "\n"
        for name in sorted(named)
    ]
    return gzip.compress("".join(lines).encode("utf-8"), compresslevel=9, mtime=0)


def write_pack(root: str | os.PathLike[str], *, remove_loose: bool = True) -> Path:
    """Pack a folder's results into ``root / PACK_FILE``, atomically.

    The pack holds every result :func:`load_results` reads (the previous pack's and the
    loose files); then, with ``remove_loose``, the loose files it holds are deleted (and
    ``results/`` if that leaves it empty). Reports read the packed folder as before.

    Args:
        root: A benchmark's output folder.
        remove_loose: Delete the packed loose files.

    Returns:
        The pack.

    Raises:
        FileNotFoundError: If the folder holds no results.
        ValueError: If the existing pack is unreadable.
    """
    root = Path(root)
    results = load_results(root)
    if not results:
        raise FileNotFoundError(f"No benchmark results in {root / 'results'} to pack.")
    path = write_bytes_atomic(root / PACK_FILE, pack_bytes(results))
    logger.info("packed %d results into %s", len(results), path)
    if remove_loose:
        for name in _loose_results(root):
            (root / "results" / name).unlink()
        with contextlib.suppress(OSError):  # not empty: unreadable files are left
            (root / "results").rmdir()
    return path


__all__ = [
    "LOCK_FILE",
    "MAX_PACKED_RESULTS",
    "MAX_PACKED_RESULT_BYTES",
    "PACK_FILE",
    "FolderInUse",
    "ResultStore",
    "load_results",
    "pack_bytes",
    "read_pack",
    "read_result",
    "result_filename",
    "write_json_atomic",
    "write_pack",
]
