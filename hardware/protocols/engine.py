"""Run engine: execute a plan on a rig, one point at a time, recorded and resumable.

Per point: ``point_start`` event, SET_PRESSURE, the settling dwell, then a ``point_done``
event carrying the means over the last ``window_fraction`` of the dwell (the settled part).
``point_done`` events are what ``--resume`` skips. If the link was re-established during a
dwell (the device vented meanwhile) the rig restores the set-point and the dwell starts
again, so every completed point was held for a full, uninterrupted dwell.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Protocol

from hardware.host.acquisition import Acquisition
from hardware.protocols.plans import PlanPoint


class RigLike(Protocol):
    link_generation: int

    def set_pressure(self, targets_kpa: Sequence[float]) -> object: ...

    def stats(self) -> dict: ...


class RunEngine:
    """Executes plans on ``rig``, recording through ``acquisition``.

    Args:
        window_fraction: the trailing fraction of each dwell averaged into the point summary.
        progress: show a rich progress bar with live status on stderr.
        max_restarts: how often one point's dwell may restart after reconnects.
    """

    def __init__(
        self,
        rig: RigLike,
        acquisition: Acquisition,
        window_fraction: float = 0.25,
        progress: bool = True,
        max_restarts: int = 10,
    ) -> None:
        if not 0 < window_fraction <= 1:
            raise ValueError(f"window_fraction = {window_fraction} is not allowed: (0, 1]")
        self.rig = rig
        self.acq = acquisition
        self.window_fraction = window_fraction
        self.progress = progress
        self.max_restarts = max_restarts
        self.summaries: list[dict] = []

    def execute(self, plan: list[PlanPoint], completed: set[int] | None = None) -> list[dict]:
        """Run every point of ``plan`` not in ``completed``; return the new point summaries."""
        done = set() if completed is None else set(completed)
        todo = [p for p in plan if p.index not in done]
        if not self.progress:
            for point in todo:
                self._run_point(point, None)
            return self.summaries
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        columns = (
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[status]}"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
        )
        with Progress(*columns, console=Console(stderr=True), transient=False) as bar:
            task = bar.add_task("points", total=len(plan), completed=len(plan) - len(todo),
                                status="")
            for point in todo:
                self._run_point(point, lambda s, b=bar, t=task: b.update(t, status=s))
                bar.advance(task)
        return self.summaries

    def _run_point(self, point: PlanPoint, show) -> None:
        for _ in range(self.max_restarts + 1):
            generation = self.rig.link_generation
            self.acq.point = point.index
            self.acq.note("point_start", {"point": point.index,
                                          "targets_kpa": list(point.targets_kpa),
                                          "label": point.label}, time.time())
            self.rig.set_pressure(point.targets_kpa)
            start = time.monotonic()
            window_at = start + point.dwell_s * (1.0 - self.window_fraction)
            end = start + point.dwell_s
            windowed = False
            while (now := time.monotonic()) < end and self.rig.link_generation == generation:
                if not windowed and now >= window_at:
                    self.acq.start_window()
                    windowed = True
                if show is not None:
                    stats = self.rig.stats()
                    show(f"#{point.index} {self.acq.status_text()} lost={stats['frames_lost']}")
                time.sleep(min(0.05, max(0.0, end - now)))
            if self.rig.link_generation == generation:
                means = self.acq.window_means() if windowed else {"n": 0}
                summary = {"point": point.index, "targets_kpa": list(point.targets_kpa),
                           "label": point.label, "dwell_s": point.dwell_s, **means}
                self.acq.note("point_done", summary, time.time())
                self.summaries.append(summary)
                return
            self.acq.note("note", {"point": point.index,
                                   "restart": "link re-established during the dwell"},
                          time.time())
        raise RuntimeError(
            f"point {point.index} could not be held for {point.dwell_s} s: the link dropped "
            f"{self.max_restarts + 1} times"
        )
