"""A progress bar on stderr for the long CLI runs (``compare``, ``simulate``): the phase, rows (or
steps) done of all, their rate per second, elapsed time and time remaining.

It appears only on a terminal and only when the run lasts longer than ``delay_s`` (a pipeline's log
gets nothing), and is gone when the run ends (transient). Callers report through
:meth:`Progress.__call__` ``(done, total, what)`` — the library's progress signature — so the same
object serves :func:`allocator.compare`, :func:`allocator.comparison.write_comparison` and
:func:`allocator.dynamics.simulate`; :meth:`Progress.phase` names a step without a row count
(writing a Parquet file, drawing plots).
"""

from __future__ import annotations

import threading

from rich.console import Console

__all__ = ["Progress"]


class Progress:
    """A transient rich progress bar on stderr; inert when disabled or when stderr is not a terminal."""

    def __init__(self, enabled: bool, *, delay_s: float = 1.0):
        self._bar = None
        self._task = None
        self._timer = None
        console = Console(stderr=True)
        if not enabled or not console.is_terminal:  # nothing on a pipe or in a log file
            return
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress as RichProgress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._bar = RichProgress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("{task.fields[rate]}"), TimeElapsedColumn(),
                                 TextColumn("ETA"), TimeRemainingColumn(), console=console, transient=True)
        self._task = self._bar.add_task("starting", total=None, rate="")
        self._timer = threading.Timer(delay_s, self._bar.start)
        self._timer.daemon = True
        self._timer.start()

    @property
    def active(self) -> bool:
        """Whether anything is shown (a terminal and not disabled)."""
        return self._bar is not None

    def __call__(self, done: int, total: int, what: str) -> None:
        """``done`` of ``total`` (rows, steps, plots: ``what`` says, e.g. ``"allocating · rows · nonnegative_qp"``)."""
        if self._bar is None:
            return
        task = self._bar.tasks[0]
        if task.description != what or task.total != total:  # a new phase: its own rate and ETA
            self._new_task(what, total, done)
            return
        speed = task.speed
        self._bar.update(self._task, completed=done, rate="" if not speed else f"{speed:,.0f}/s")

    def phase(self, what: str) -> None:
        """A step whose length is not counted in rows (``total`` unknown: the bar pulses)."""
        if self._bar is not None:
            self._new_task(what, None, 0)

    def _new_task(self, what: str, total: int | None, done: int) -> None:
        self._bar.remove_task(self._task)
        self._task = self._bar.add_task(what, total=total, completed=done, rate="")

    def close(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer.join()  # a start already under way finishes before the stop below
        if self._bar is not None:
            self._bar.stop()
