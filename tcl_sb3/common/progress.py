"""Progress of long phases: a hook the library reports to, and the bars that render it.

Library code never draws: it reports to a :class:`ProgressHook`,
``hook(task, done, total, unit)``, e.g. ``("SACLag transfer", 12_000, 60_000, "steps")``.

* :class:`ProgressCallback` reports an SB3 learner's ``num_timesteps`` to a hook, throttled.
* :class:`QueueHook` is a hook for a worker process: it puts the reports on a queue
  (e.g. a ``multiprocessing.Manager().Queue()``), and :func:`drain` hands them to the
  parent's hook.
* :class:`ProgressBars` is the hook the command line renders with: one rich bar per task
  on stderr, nothing when stderr is not a terminal.
"""

from __future__ import annotations

import queue as queue_module
import time
from typing import Any, Protocol

from stable_baselines3.common.callbacks import BaseCallback


class ProgressHook(Protocol):
    """Receives progress reports: ``done`` of ``total`` ``unit`` of the named ``task``.

    Reports of one task come in order, ``done`` never decreasing; the first one may come
    with ``done = 0`` and the last one with ``done = total`` (an SB3 learner on several
    envs may end a little past its budget).
    """

    def __call__(self, task: str, done: int, total: int, unit: str) -> None:
        """Report ``done`` of ``total`` ``unit`` of ``task``."""


class ProgressCallback(BaseCallback):
    """Reports an SB3 learner's env steps of this ``learn`` call to a :class:`ProgressHook`.

    A report goes out at the start, whenever ``min_fraction`` of the budget or
    ``min_interval_s`` seconds have passed since the last one, and at the end.

    :param hook: The receiver.
    :param task: The task's name in the reports.
    :param min_fraction: Share of the budget between two reports.
    :param min_interval_s: Seconds between two reports.
    """

    def __init__(
        self,
        hook: ProgressHook,
        task: str,
        *,
        min_fraction: float = 0.01,
        min_interval_s: float = 0.5,
    ) -> None:
        super().__init__()
        if not 0.0 < min_fraction <= 1.0:
            raise ValueError(f"min_fraction must be in (0, 1], got {min_fraction}.")
        if min_interval_s < 0.0:
            raise ValueError(f"min_interval_s must be >= 0, got {min_interval_s}.")
        self.hook = hook
        self.task = task
        self.min_fraction = min_fraction
        self.min_interval_s = min_interval_s
        self._start = self._total = self._step_interval = self._last_done = 0
        self._last_time = 0.0

    def _on_training_start(self) -> None:
        # SB3's own bar counts the same: the budget of this call, past steps excluded
        self._start = self.model.num_timesteps
        self._total = int(self.locals["total_timesteps"]) - self._start
        self._step_interval = max(1, int(self._total * self.min_fraction))
        self._report(0)

    def _on_step(self) -> bool:
        done = self.model.num_timesteps - self._start
        if done - self._last_done >= self._step_interval or (
            done > self._last_done and time.monotonic() - self._last_time >= self.min_interval_s
        ):
            self._report(done)
        return True

    def _on_training_end(self) -> None:
        self._report(self.model.num_timesteps - self._start)

    def _report(self, done: int) -> None:
        self._last_done, self._last_time = done, time.monotonic()
        self.hook(self.task, done, self._total, "steps")


class QueueHook:
    """A :class:`ProgressHook` that puts each report on a queue, for another process.

    :param queue: Anything with ``put`` (a ``multiprocessing`` queue or its proxy).
    """

    def __init__(self, queue: Any) -> None:
        self.queue = queue

    def __call__(self, task: str, done: int, total: int, unit: str) -> None:
        """Put the report on the queue."""
        self.queue.put((task, done, total, unit))


def drain(queue: Any, hook: ProgressHook) -> None:
    """Hand every report waiting on ``queue`` (put by :class:`QueueHook`) to ``hook``."""
    while True:
        try:
            task, done, total, unit = queue.get_nowait()
        except queue_module.Empty:
            return
        hook(task, done, total, unit)


class ProgressBars:
    """Renders a :class:`ProgressHook`'s reports as rich bars on stderr, one per task.

    Use it as a context manager around the work. It draws only where stderr is a terminal
    (and ``enabled``); while it draws, what is written to ``sys.stdout`` and ``sys.stderr``
    prints above the bars.

    :param enabled: Draw at all.
    :param console: The rich console to draw on (default: stderr's).
    """

    def __init__(self, *, enabled: bool = True, console: Any = None) -> None:
        from rich.console import Console

        self.console = console if console is not None else Console(stderr=True)
        self.enabled = enabled and bool(self.console.is_terminal)
        self._progress: Any = None
        self._tasks: dict[str, Any] = {}

    def __enter__(self) -> ProgressBars:
        if self.enabled:
            from rich import progress as rp

            self._progress = rp.Progress(
                rp.TextColumn("{task.description}"),
                rp.BarColumn(bar_width=None),
                rp.TaskProgressColumn(),
                rp.TextColumn("{task.completed}/{task.total} {task.fields[unit]}"),
                rp.TimeElapsedColumn(),
                rp.TimeRemainingColumn(),
                console=self.console,
                expand=True,
            )
            self._progress.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None

    def __call__(self, task: str, done: int, total: int, unit: str) -> None:
        """Draw the report on ``task``'s bar (added at its first report)."""
        if self._progress is None:
            return
        task_id = self._tasks.get(task)
        if task_id is None:
            task_id = self._tasks[task] = self._progress.add_task(task, total=total, unit=unit)
        self._progress.update(task_id, completed=done, total=total)


__all__ = ["ProgressBars", "ProgressCallback", "ProgressHook", "QueueHook", "drain"]
