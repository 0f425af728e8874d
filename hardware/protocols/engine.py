"""Run engine: execute a plan on a rig, one point at a time, recorded and resumable.

Per point: ``point_start`` event, SET_PRESSURE, the settling dwell (timed on the device's
clock from the ACK, see ``hardware.host.acquisition``), then a ``point_done`` event carrying
the means over the last ``window_fraction`` of the dwell (the settled part).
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
    """What the engine needs of a device (``hardware.host.Rig`` or a test double)."""

    link_generation: int
    last_ack_t_us: int
    link_failed: str | None  # set when the reconnect attempts are used up

    def set_pressure(self, targets_kpa: Sequence[float]) -> object: ...

    def stats(self) -> dict: ...


class RunEngine:
    """Executes plans on ``rig``, recording through ``acquisition``.

    Args:
        window_fraction: the trailing fraction of each dwell averaged into the point summary.
        progress: show a rich progress bar with live status on stderr.
        max_restarts: how often one point's dwell may restart after reconnects.
        sample_timeout_s: how long past the dwell to wait for the sample that ends it.
    """

    def __init__(
        self,
        rig: RigLike,
        acquisition: Acquisition,
        window_fraction: float = 0.25,
        progress: bool = True,
        max_restarts: int = 10,
        sample_timeout_s: float = 5.0,
    ) -> None:
        if not 0 < window_fraction <= 1:
            raise ValueError(f"window_fraction = {window_fraction} is not allowed: (0, 1]")
        self.rig = rig
        self.acq = acquisition
        self.window_fraction = window_fraction
        self.progress = progress
        self.max_restarts = max_restarts
        self.sample_timeout_s = sample_timeout_s
        self.summaries: list[dict] = []
        self._rate_mark: tuple[float, int] | None = None
        self._rate = 0.0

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

    def _status(self, point: PlanPoint) -> str:
        """Live status: point, pressures, alpha, sample rate and frames lost so far."""
        now = time.monotonic()
        if self._rate_mark is None or now - self._rate_mark[0] > 1.0:
            if self._rate_mark is not None:
                self._rate = (self.acq.samples - self._rate_mark[1]) / (now - self._rate_mark[0])
            self._rate_mark = (now, self.acq.samples)
        lost = self.rig.stats()["frames_lost"]
        return f"#{point.index} {self.acq.status_text()} {self._rate:.0f} samples/s lost={lost}"

    def _run_point(self, point: PlanPoint, show) -> None:
        for _ in range(self.max_restarts + 1):
            generation = self.rig.link_generation
            self.acq.note("point_start", {"point": point.index,
                                          "targets_kpa": list(point.targets_kpa),
                                          "label": point.label}, time.time())
            self.rig.set_pressure(point.targets_kpa)
            # the dwell runs on the device clock from the ACK (see Acquisition)
            start_t_us = self.rig.last_ack_t_us
            self.acq.begin_point(point.index, start_t_us, point.dwell_s,
                                 self.window_fraction)
            give_up = time.monotonic() + point.dwell_s + self.sample_timeout_s
            while not self.acq.point_complete.is_set() and \
                    self.rig.link_generation == generation:
                failed = self.rig.link_failed
                if failed:  # reconnect attempts used up: fail now, not after the timeout
                    raise RuntimeError(f"point {point.index}: {failed}")
                if time.monotonic() > give_up:
                    raise RuntimeError(
                        f"point {point.index}: no sample taken after its {point.dwell_s} s "
                        f"dwell arrived within {self.sample_timeout_s} s more: is the rig "
                        "streaming?"
                    )
                if show is not None:
                    show(self._status(point))
                self.acq.point_complete.wait(0.05)
            if self.rig.link_generation == generation:
                summary = {"point": point.index, "targets_kpa": list(point.targets_kpa),
                           "label": point.label, "dwell_s": point.dwell_s,
                           "start_t_us": start_t_us, **self.acq.window_means()}
                self.acq.note("point_done", summary, time.time())
                self.summaries.append(summary)
                return
            self.acq.note("note", {"point": point.index,
                                   "restart": "link re-established or device vented during "
                                   "the dwell"}, time.time())
        raise RuntimeError(
            f"point {point.index} could not be held for {point.dwell_s} s: the link dropped "
            f"{self.max_restarts + 1} times"
        )
