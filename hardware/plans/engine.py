"""Run engine: execute a plan on a rig, one point at a time, as a stream of run documents.

Per point: a ``point_start`` log event, SET_PRESSURE, the settling dwell (timed on the
device's clock from when the device applied the set-point, see ``hardware.host.acquisition``),
then a ``point_done`` log event carrying the means over the last ``window_fraction`` of the
dwell (the settled part). ``point_done`` is what ``--resume`` skips, so it is written only
for a point held for a full, uninterrupted dwell with no fault latched: if the device
vented on its own during the dwell (lost link or heartbeats) the rig restores the set-point
and the dwell starts again (once per outage); if the device latched a fault, the run fails
with :class:`~hardware.host.errors.FaultLatchedError` and the point stays undone.

The engine emits documents (``hardware.plans.documents``) to its subscribers, as Bluesky's
RunEngine does: the recorder is one of them, not something the engine drives.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Protocol

from hardware.host.acquisition import Acquisition
from hardware.host.errors import CommandRefusedError, FaultLatchedError
from hardware.plans.documents import DocumentStream, Subscriber
from hardware.plans.plans import PlanPoint
from hardware.processing.calibration import RigCalibration
from hardware.protocol import wire

Progress = Callable[..., None]


class RigLike(Protocol):
    """What the engine needs of a device (``hardware.host.Rig`` or a test double)."""

    link_generation: int
    last_applied_t_us: int
    link_failed: str | None  # set when the reconnect attempts are used up
    latched: object | None  # the latched fault the device reported, or None
    on_sample: object
    on_event: object

    def set_pressure(self, targets_kpa: Sequence[float]) -> object: ...

    def stats(self) -> dict: ...

    def close(self) -> None: ...


class RunEngine:
    """Executes plans on ``rig`` and emits the run's documents to its subscribers.

    Args:
        window_fraction: the trailing fraction of each dwell averaged into the point summary.
        progress: the progress callback ``progress(stage, done, total, info)`` or None.
        max_restarts: how often one point's dwell may restart after the device vented.
        sample_timeout_s: how long past the dwell to wait for the sample that ends it.
    """

    def __init__(
        self,
        rig: RigLike,
        calibration: RigCalibration | None = None,
        window_fraction: float = 0.25,
        progress: Progress | None = None,
        max_restarts: int = 10,
        sample_timeout_s: float = 5.0,
    ) -> None:
        if not 0 < window_fraction <= 1:
            raise ValueError(f"window_fraction = {window_fraction} is not allowed: (0, 1]")
        self.rig = rig
        self.calibration = calibration or RigCalibration()
        self.window_fraction = window_fraction
        self.progress = progress
        self.max_restarts = max_restarts
        self.sample_timeout_s = sample_timeout_s
        self.summaries: list[dict] = []  # points completed by this engine, also after Ctrl-C
        self.acq: Acquisition | None = None
        self._subscribers: list[Subscriber] = []
        self._rate_mark: tuple[float, int] | None = None
        self._rate = 0.0

    def subscribe(self, subscriber: Subscriber) -> None:
        """``subscriber(name, doc)`` receives every document of the next runs."""
        self._subscribers.append(subscriber)

    def run(self, plan: list[PlanPoint], metadata: dict,
            completed: set[int] | None = None) -> list[dict]:
        """Emit ``start``, run every point of ``plan`` not in ``completed``, emit ``stop``.

        The rig is closed (vented, its samples delivered) before ``stop``, on every way out.
        ``stop`` carries ``success``, ``abort`` (KeyboardInterrupt, re-raised) or ``fail``.
        """
        done = set() if completed is None else set(completed)
        todo = [p for p in plan if p.index not in done]
        stream = DocumentStream(self._subscribers)
        self.acq = acq = Acquisition(stream, self.calibration)
        stream.start(**metadata)
        self.rig.on_sample, self.rig.on_event = acq.on_sample, acq.on_event
        status, reason = "fail", ""
        try:
            if metadata.get("resume") is not None:
                acq.note("resume", {"completed_points": sorted(done),
                                    "pid": metadata.get("pid")}, time.time())
            for k, point in enumerate(todo):
                self._report(len(plan) - len(todo) + k, len(plan), point)
                self._run_point(point, len(plan) - len(todo) + k, len(plan))
            self._report(len(plan), len(plan), None)
            status = "success"
        except KeyboardInterrupt as exc:
            status, reason = "abort", f"interrupted ({type(exc).__name__})"
            raise
        except BaseException as exc:
            status, reason = "fail", f"{type(exc).__name__}: {exc}"
            raise
        finally:
            try:
                self.rig.close()
            finally:
                stream.stop(status, reason)
        return self.summaries

    # -- one point ----------------------------------------------------------------------------
    def _report(self, done: int, total: int, point: PlanPoint | None) -> None:
        if self.progress is None:
            return
        now = time.monotonic()
        acq = self.acq
        if self._rate_mark is None or now - self._rate_mark[0] > 1.0:
            if self._rate_mark is not None:
                self._rate = (acq.samples - self._rate_mark[1]) / (now - self._rate_mark[0])
            self._rate_mark = (now, acq.samples)
        lost = self.rig.stats()["frames_lost"]
        where = f"#{point.index} " if point is not None else ""
        self.progress("points", done, total,
                      f"{where}{acq.status_text()} {self._rate:.0f} samples/s lost={lost}")

    def _latched_error(self, point: PlanPoint) -> FaultLatchedError:
        latch = self.rig.latched
        code = getattr(latch, "code", wire.FAULT_OVER_PRESSURE)
        channel = getattr(latch, "channel", wire.CHANNEL_NONE)
        value = getattr(latch, "value", None)
        name = getattr(latch, "name", "a fault")
        at = "" if value is None else f" ({value:.2f} kPa)"
        return FaultLatchedError(
            f"point {point.index}: the device latched {name} on channel {channel}{at} and "
            "vented; the point is not done", code, channel, value)

    def _run_point(self, point: PlanPoint, done: int, total: int) -> None:
        acq = self.acq
        for _ in range(self.max_restarts + 1):
            if self.rig.latched is not None:
                raise self._latched_error(point)
            generation = self.rig.link_generation
            acq.note("point_start", {"point": point.index,
                                     "targets_kpa": list(point.targets_kpa),
                                     "label": point.label}, time.time())
            acq.hold()  # samples wait for the start, known once the ACK (or STATUS) is in
            try:
                self.rig.set_pressure(point.targets_kpa)
            except CommandRefusedError as exc:
                acq.release()
                if exc.reason == wire.NAK_FAULT_LATCHED:
                    raise self._latched_error(point) from exc
                raise
            except BaseException:
                acq.release()
                raise
            # the dwell runs on the device clock from when the device applied the set-point
            start_t_us = self.rig.last_applied_t_us
            acq.begin_point(point.index, start_t_us, point.dwell_s, self.window_fraction)
            give_up = time.monotonic() + point.dwell_s + self.sample_timeout_s
            while not acq.point_complete.is_set() and self.rig.link_generation == generation:
                if self.rig.latched is not None or acq.latched_in_point:
                    raise self._latched_error(point)
                failed = self.rig.link_failed
                if failed:  # reconnect attempts used up: fail now, not after the timeout
                    raise RuntimeError(f"point {point.index}: {failed}")
                if time.monotonic() > give_up:
                    raise RuntimeError(
                        f"point {point.index}: no sample taken after its {point.dwell_s} s "
                        f"dwell arrived within {self.sample_timeout_s} s more: is the rig "
                        "streaming?"
                    )
                self._report(done, total, point)
                acq.point_complete.wait(0.05)
            if self.rig.link_generation == generation:
                if self.rig.latched is not None or acq.latched_in_point:
                    raise self._latched_error(point)
                summary = {"point": point.index, "targets_kpa": list(point.targets_kpa),
                           "label": point.label, "dwell_s": point.dwell_s,
                           "start_t_us": start_t_us, **acq.window_means()}
                acq.note("point_done", summary, time.time())
                self.summaries.append(summary)
                return
            acq.note("note", {"point": point.index,
                              "restart": "link re-established or device vented during "
                              "the dwell"}, time.time())
        raise RuntimeError(
            f"point {point.index} could not be held for {point.dwell_s} s: the device vented "
            f"{self.max_restarts + 1} times"
        )
