"""Where jobs run: in this process, on a local process pool, or on Ray.

Every backend runs :func:`tcl_sb3.benchmark.jobs.run_job` on each job and hands each result
to a callback *in this process* as soon as it arrives (the callback stores it), so results
are kept as jobs finish, whatever the order. A worker that dies (killed, out of memory)
gives a failed result naming what happened, never a lost job.

* :class:`LocalBackend` (``--backend local``, the default): ``workers=1`` runs the jobs one
  after the other in this process; more uses a :class:`concurrent.futures.ProcessPoolExecutor`
  of fresh processes (``forkserver``, else ``spawn``: no state inherited from the parent,
  torch safe). The workers end with the process that started them, however it ends
  (``kill -9`` included): see :func:`end_with_parent`.
* :class:`RayBackend` (``--backend ray``): one Ray task per job (1 CPU each). Without an
  address it joins the Ray instance already running here, the one ``ray.init()`` finds
  (``RAY_ADDRESS``, else the latest ``ray start`` on this machine), and starts a local Ray
  with ``workers`` CPUs when there is none; an address picks a cluster (e.g.
  ``"ray://head:10001"`` or ``"auto"``), and ``"local"`` always starts a separate local
  Ray. Ray is imported only here; without it the error names ``pip install "tcl-rl[ray]"``.
  The cluster's workers need ``tcl-rl`` (and the methods' modules) installed.
"""

from __future__ import annotations

import abc
import logging
import multiprocessing
import os
import select
import signal
import socket
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from tcl_sb3.benchmark.jobs import Job, failure_result, run_job

logger = logging.getLogger(__name__)

#: Called with each job and its result as soon as it arrives.
ResultCallback = Callable[[Job, dict[str, Any]], None]

BACKENDS = ("local", "ray")


class Backend(abc.ABC):
    """Runs jobs and reports each result as it arrives."""

    name: str = "backend"

    @abc.abstractmethod
    def run(self, jobs: Sequence[Job], on_result: ResultCallback) -> None:
        """Run ``jobs``; call ``on_result(job, result)`` once per job, in this process.

        Args:
            jobs: The jobs.
            on_result: The callback.
        """

    def describe(self) -> str:
        """A short description for logs."""
        return self.name


def default_workers() -> int:
    """The CPU cores this process may use (each job uses one torch thread)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class LocalBackend(Backend):
    """This machine: in-process for one worker, else a pool of ``spawn`` processes.

    Args:
        workers: Parallel jobs (``None``: the usable CPU cores).
    """

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = default_workers() if workers is None else int(workers)
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}.")

    def describe(self) -> str:
        """A short description for logs."""
        return f"local ({self.workers} worker{'s' if self.workers > 1 else ''})"

    def run(self, jobs: Sequence[Job], on_result: ResultCallback) -> None:
        """Run the jobs (see the class)."""
        if not jobs:
            return
        if self.workers == 1:
            for job in jobs:
                on_result(job, run_job(job))
            return
        with tempfile.TemporaryDirectory(prefix="tcl-bench-") as markers:
            lost = _run_pool(jobs, on_result, self.workers, Path(markers))
            while lost:
                # A dead worker breaks the whole pool. The jobs that had started when it broke
                # (their marker files remain) run again one by one, each in a fresh process,
                # so that a crash is recorded against its own job only; the others go to a
                # fresh pool.
                started = [job for job in lost if (Path(markers) / job.key).exists()]
                queued = [job for job in lost if job not in started]
                logger.warning(
                    "a worker process died: %d running jobs rerun one by one, %d queued rerun",
                    len(started),
                    len(queued),
                )
                for job in started:
                    (Path(markers) / job.key).unlink(missing_ok=True)
                    if _run_pool([job], on_result, 1, Path(markers)):
                        on_result(
                            job,
                            failure_result(
                                job,
                                "The worker process running this job died (killed, out of "
                                "memory, or a crash in native code). Rerun with --retry-failed.",
                                "BrokenProcessPool",
                            ),
                        )
                lost = _run_pool(queued, on_result, self.workers, Path(markers)) if queued else []


#: Modules the fork server imports once, so that each worker starts without importing them.
_PRELOAD = [
    "tcl_sb3.benchmark.jobs",
    "torch",
    "stable_baselines3",
    "tcl_gym",
    "tcl_sb3.demonstrations",
    "tcl_sb3.evaluation",
    "tcl_sb3.sac_lag",
    "tcl_sb3.transfer",
]


def _mp_context() -> Any:
    """``forkserver`` with the heavy modules preloaded where available, else ``spawn``.

    Both start workers from a clean interpreter (no threads or state of this process are
    inherited); the fork server imports torch and SB3 once, so a fresh worker (one per
    pool, and one per rerun after a crash) starts in a fraction of a second instead of
    seconds.
    """
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(_PRELOAD)
        return context
    return multiprocessing.get_context("spawn")


#: ``prctl`` option that sends a signal to this process when its parent ends (linux/prctl.h).
_PR_SET_PDEATHSIG = 1


def end_with_parent(parent_pid: int) -> None:
    """Initializer of a pool worker: the worker ends when process ``parent_pid`` ends.

    A pool's workers are children of the fork server, not of the benchmark process, and
    they keep the fork server and multiprocessing's resource tracker alive. So that a
    ``kill -9`` of the benchmark leaves no process training, each worker watches the
    benchmark process itself, on Linux through a pidfd (woken at once when it ends), on
    other POSIX systems by polling it every second (on Windows it is not watched), and
    exits when it is gone; the fork server and the resource tracker then end too. On Linux
    the worker also gets ``SIGKILL`` when its direct parent (the fork server, or the
    benchmark under ``spawn``) ends (``PR_SET_PDEATHSIG``).

    Args:
        parent_pid: The benchmark process.
    """
    try:
        if sys.platform.startswith("linux"):
            _kill_on_parent_death()
        _watch_process(parent_pid)
    except Exception:  # a failing initializer would break the pool: run unwatched instead
        logger.warning("cannot watch the benchmark process %d", parent_pid, exc_info=True)


def _kill_on_parent_death() -> None:
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")


def _watch_process(pid: int) -> None:
    """End this process (from a daemon thread) once process ``pid`` has ended (POSIX)."""
    try:
        pidfd = os.pidfd_open(pid)
    except ProcessLookupError:  # already gone
        os._exit(1)
    except (AttributeError, OSError):  # not Linux >= 5.3
        if os.name != "posix":
            logger.warning("workers are not tied to the benchmark process on %s", sys.platform)
            return
        pidfd = -1
    if pidfd < 0 and not _alive(pid):
        os._exit(1)

    def watch() -> None:
        if pidfd >= 0:
            select.select([pidfd], [], [])  # readable once the process has ended
        else:
            while _alive(pid):
                time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="tcl-bench-watch-parent", daemon=True).start()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # POSIX: signal 0 only checks that the process exists
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _run_marked(job: Job, markers: Path) -> dict[str, Any]:
    """:func:`run_job` in a pool worker, with a marker file while it runs."""
    marker = markers / job.key
    marker.touch()
    result = run_job(job)
    marker.unlink(missing_ok=True)
    return result


def _run_pool(
    jobs: Sequence[Job], on_result: ResultCallback, workers: int, markers: Path
) -> list[Job]:
    """Run jobs on a fresh pool; return those lost to a dead worker (not reported)."""
    context = _mp_context()
    executor = ProcessPoolExecutor(
        max_workers=min(workers, len(jobs)),
        mp_context=context,
        initializer=end_with_parent,
        initargs=(os.getpid(),),
    )
    futures: dict[Future[dict[str, Any]], Job] = {}
    lost: list[Job] = []
    try:
        futures = {executor.submit(_run_marked, job, markers): job for job in jobs}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                job = futures[future]
                try:
                    result = future.result()
                except BrokenProcessPool:
                    lost.append(job)
                    continue
                except Exception as exc:  # e.g. the result could not be unpickled
                    result = failure_result(job, traceback.format_exc(), type(exc).__name__)
                on_result(job, result)
    finally:
        interrupted = any(not f.done() for f in futures)
        if interrupted:  # drop queued jobs and stop running ones (they leave no file)
            for process in list((getattr(executor, "_processes", None) or {}).values()):
                process.terminate()
        executor.shutdown(wait=not interrupted, cancel_futures=True)
    return lost


class RayUnavailable(ConnectionError):
    """The Ray cluster that the backend was to join does not answer."""


class RayBackend(Backend):
    """Ray tasks, one per job (see the module docstring).

    Args:
        address: A Ray cluster address; ``"local"`` starts a separate local Ray. ``None``:
            the Ray instance already initialised in this process, else the one running on
            this machine that ``ray.init()`` finds (``RAY_ADDRESS``, else the latest
            ``ray start``), else a local Ray started for the run.
        workers: CPUs of the local Ray this backend starts (``None``: all); ignored, with a
            warning, when it joins a running instance.
    """

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        self.address = address
        self.workers = workers
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}.")

    def describe(self) -> str:
        """A short description for logs."""
        if self.address == "local":
            return f"ray (a new local Ray, {self.workers or 'all'} CPUs)"
        if self.address:
            return f"ray (cluster {self.address})"
        return f"ray (the running Ray instance, else a local one with {self.workers or 'all'} CPUs)"

    def init_kwargs(self) -> dict[str, Any]:
        """The arguments of ``ray.init`` for this backend, found now (see the class).

        Returns:
            Keyword arguments; ``address`` names the instance to join, if any.
        """
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        address = self.address or running_ray_address()
        if address is None or address == "local":
            kwargs["address"] = "local"
            if self.workers is not None:
                kwargs["num_cpus"] = self.workers
            logger.info("starting a local Ray with %s CPUs", self.workers or "all")
            return kwargs
        kwargs["address"] = address
        if self.address:
            logger.info("connecting to the Ray cluster at %s", address)
        else:
            logger.info(
                "joining the Ray instance running at %s (RAY_ADDRESS or the latest `ray "
                "start` here; --ray-address local starts a separate one)",
                address,
            )
            if self.workers is not None:
                logger.warning(
                    "--workers %d is ignored: the running Ray instance has its own CPUs",
                    self.workers,
                )
        return kwargs

    def run(self, jobs: Sequence[Job], on_result: ResultCallback) -> None:
        """Run the jobs (see the class)."""
        if not jobs:
            return
        ray = import_ray()
        started = False
        if not ray.is_initialized():
            kwargs = self.init_kwargs()
            try:
                ray.init(**kwargs)
            except ConnectionError as exc:
                raise RayUnavailable(
                    f"Ray at {kwargs['address']}: {exc} Start the cluster, or pass "
                    "--ray-address local to start a separate local Ray."
                ) from exc
            started = True
        remote_run = ray.remote(num_cpus=1, max_retries=0)(run_job)
        refs: dict[Any, Job] = {}
        try:
            refs = {remote_run.remote(job): job for job in jobs}
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    job = refs[ref]
                    try:
                        result = ray.get(ref)
                    except Exception as exc:  # the worker died or the task could not run
                        result = failure_result(job, f"{type(exc).__name__}: {exc}", "RayError")
                    on_result(job, result)
                    del refs[ref]
        finally:
            for ref in refs:  # interrupted: stop what is left
                ray.cancel(ref, force=True)
            if started:
                ray.shutdown()  # leaves a joined instance running


def running_ray_address() -> str | None:
    """The address of the Ray instance that ``ray.init()`` would join here, if any.

    That is ``RAY_ADDRESS``, else the instance that the latest ``ray start`` on this machine
    recorded (in Ray's temporary folder: ``RAY_TMPDIR`` or ``/tmp``), if it still answers.
    A recorded instance that does not answer (its head ended without ``ray stop``) counts
    as none, with a warning: ``ray.init()`` would wait for it forever.

    Returns:
        The address, or ``None`` when a new local Ray is to be started.
    """
    import_ray()
    explicit = os.environ.get("RAY_ADDRESS")
    try:
        from ray._private.services import canonicalize_bootstrap_address
    except ImportError:  # Ray moved its lookup: the variable alone
        return explicit or None
    lookup: Any = canonicalize_bootstrap_address  # what ray.init(address=None) calls
    address = lookup(None)
    if address is None or explicit:
        return address
    if not _answers(str(address)):
        logger.warning(
            "the latest `ray start` here recorded a Ray instance at %s that does not answer; "
            "starting a local Ray instead (`ray stop` clears the record)",
            address,
        )
        return None
    return str(address)


def _answers(address: str, timeout: float = 2.0) -> bool:
    """Whether something accepts TCP connections at ``host:port``."""
    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            return True
    except (OSError, ValueError):
        return False


def import_ray() -> Any:
    """Import Ray, or fail with the command that installs it.

    Returns:
        The ``ray`` module.

    Raises:
        ImportError: If Ray is not installed.
    """
    try:
        import ray
    except ImportError as exc:
        raise ImportError(
            'The ray backend needs Ray: pip install "tcl-rl[ray]" (or pip install "ray>=2.9").'
        ) from exc
    return ray


def make_backend(
    name: str, *, workers: int | None = None, ray_address: str | None = None
) -> Backend:
    """A backend by name.

    Args:
        name: ``"local"`` or ``"ray"``.
        workers: Parallel jobs (local) or CPUs of the local Ray.
        ray_address: The Ray cluster's address, or ``"local"`` (``ray`` only).

    Returns:
        The backend.

    Raises:
        ValueError: On an unknown name or options that do not fit it.
    """
    if name == "local":
        if ray_address:
            raise ValueError("--ray-address needs --backend ray.")
        return LocalBackend(workers)
    if name == "ray":
        if ray_address and ray_address != "local" and workers is not None:
            raise ValueError(
                "--workers sets the CPUs of a local Ray; a cluster (--ray-address) has its "
                "own. Drop one of them (--ray-address local starts a local Ray)."
            )
        return RayBackend(ray_address, workers)
    raise ValueError(f"Unknown backend {name!r}; choose one of {list(BACKENDS)}.")


__all__ = [
    "BACKENDS",
    "Backend",
    "LocalBackend",
    "RayBackend",
    "RayUnavailable",
    "ResultCallback",
    "default_workers",
    "end_with_parent",
    "import_ray",
    "make_backend",
    "running_ray_address",
]
