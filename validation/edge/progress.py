"""The one progress renderer: every core reports through a plain callback, this draws it.

The callback convention, shared by every package (no import needed, so the map holds)::

    progress(stage: str, done: float, total: float | None = None, info: str = "") -> None

``stage`` names the work ("mesh", "newton", "sweep"), ``done``/``total`` count its units
(``total`` None when unknown) and ``info`` is a short status ("p = 12.5 kPa, it 3"). On a
terminal it is a live ``rich`` bar per stage on stderr; otherwise (CI, a pipe, a log file) a
plain line per stage at most every ``interval_s`` and when a stage completes, so long work is
never silent. ``rich`` is imported here only.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

ProgressCallback = Callable[..., None]


def _quiet(stage: str, done: float, total: float | None = None, info: str = "") -> None:
    del stage, done, total, info


class ProgressRenderer:
    """Context manager yielding the callback; ``enabled=False`` yields one that does nothing.

    >>> with ProgressRenderer(enabled=False) as progress:
    ...     progress("mesh", 1, 2, "tets")
    """

    def __init__(self, enabled: bool = True, *, stream: TextIO | None = None,
                 interval_s: float = 5.0, live: bool | None = None) -> None:
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.interval_s = interval_s
        self.live = self.stream.isatty() if live is None else live
        self._rich: Any = None
        self._tasks: dict[str, Any] = {}
        self._last_line: dict[str, float] = {}
        self._start: dict[str, float] = {}

    def __enter__(self) -> ProgressCallback:
        if not self.enabled:
            return _quiet
        if self.live:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._rich = Progress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[info]}"), TimeElapsedColumn(), TimeRemainingColumn(),
                console=Console(file=self.stream), transient=False,
            )
            self._rich.start()
        return self.update

    def __exit__(self, *exc: object) -> None:
        if self._rich is not None:
            self._rich.stop()
            self._rich = None

    def update(self, stage: str, done: float, total: float | None = None,
               info: str = "") -> None:
        """Report ``done`` of ``total`` units of ``stage`` (the callback itself)."""
        if not self.enabled:
            return
        now = time.monotonic()
        self._start.setdefault(stage, now)
        if self._rich is not None:
            task = self._tasks.get(stage)
            if task is None:
                task = self._rich.add_task(stage, total=total, info=info)
                self._tasks[stage] = task
            self._rich.update(task, completed=done, total=total, info=info)
            return
        finished = total is not None and done >= total
        if not finished and now - self._last_line.get(stage, -1e9) < self.interval_s:
            return
        self._last_line[stage] = now
        count = f"{done:g}/{total:g}" if total is not None else f"{done:g}"
        elapsed = now - self._start[stage]
        line = f"[{stage}] {count} {info}".rstrip() + f" ({elapsed:.0f} s)"
        print(line, file=self.stream, flush=True)
