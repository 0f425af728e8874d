"""Couple a ``Rig``'s callbacks to the sensor processing and a sink of rows.

Runs on the rig's sample-delivery thread: one SAMPLE -> processing (alpha, theta, L,
forces) -> ``SampleRow`` -> the sink (the run engine's document stream, or a writer). Keeps
a short live status and, for the run engine, the per-point bookkeeping **in device time**:
a point starts at the device time its set-point was applied (``Rig.last_applied_t_us``),
samples taken from then on carry its index, its
settled window is the last ``window_fraction`` of the dwell, and it is complete when a
sample taken at or after ``start + dwell`` has arrived. Host-side latency (a loaded machine
delivers samples late and in bursts) therefore changes neither the labels nor the means.
"""

from __future__ import annotations

import math
import threading
from typing import Protocol

from hardware.processing.calibration import RigCalibration
from hardware.protocol import wire
from hardware.protocol.messages import Header, Sample
from hardware.recorder.rows import EventRow, SampleRow

FORCE_FAILED_RAW = 0xFFFF  # PROTOCOL.md: a failed force sensor reports 0xFFFF
WRAP_US = 1 << 32  # the device clock is u32 microseconds

_WINDOW_FIELDS = (
    "p1_kpa", "p2_kpa", "p3_kpa", "alpha_deg", "theta_deg", "length_mm",
    "force1_n", "force2_n", "force3_n", "force1_raw", "force2_raw", "force3_raw",
)


def _num(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


class RowSink(Protocol):
    def add_sample(self, row: SampleRow) -> None: ...

    def add_event(self, event: EventRow) -> None: ...


class Acquisition:
    """Sample/event sink for a ``Rig``. ``point`` tags samples with the plan point index.

    ``latched_in_point``: a sample of the current point reported a latched fault.
    """

    def __init__(self, writer: RowSink | None, calibration: RigCalibration) -> None:
        self.writer = writer
        self.calibration = calibration
        self.processor = calibration.processor()
        self.point: int | None = None  # label of samples taken before the current start
        self.samples = 0
        self.events = 0
        self.last: SampleRow | None = None
        self._lock = threading.RLock()
        self._held: list | None = None  # samples waiting for the next point's start
        self._sums: dict[str, float] = {}
        self._counts: dict[str, int] = {}
        self._last_t32: int | None = None
        self._t64 = 0
        self._current: tuple[int, int, int, int] | None = None  # index, start, window, end
        self.point_complete = threading.Event()
        self.latched_in_point = False

    def unwrap(self, t_us: int) -> int:
        """Device time (u32 us, wrapping) -> monotonic us, relative to the latest sample."""
        if self._last_t32 is None:
            return t_us
        delta = (t_us - self._last_t32) % WRAP_US
        if delta >= WRAP_US // 2:  # slightly before the latest sample (e.g. an ACK)
            delta -= WRAP_US
        return self._t64 + delta

    def hold(self) -> None:
        """Hold the samples that arrive until :meth:`begin_point` (or :meth:`release`): while
        a SET_PRESSURE is waiting for its ACK (a retry takes 250 ms), the point's start is not
        known yet, and samples taken after it must carry its label."""
        with self._lock:
            if self._held is None:
                self._held = []

    def release(self) -> None:
        """Process the held samples with the labels in effect (the point did not start)."""
        with self._lock:
            held, self._held = self._held, None
            for item in held or ():
                self._process(*item)

    def begin_point(self, index: int, start_t_us: int, dwell_s: float,
                    window_fraction: float) -> None:
        """Point ``index`` took effect at device time ``start_t_us`` (when the device applied
        its set-point); held samples are labelled from that time on."""
        with self._lock:
            start = self.unwrap(start_t_us)
            end = start + round(dwell_s * 1e6)
            window = end - round(window_fraction * dwell_s * 1e6)
            self._current = (index, start, window, end)
            self._sums, self._counts = {}, {}
            self.latched_in_point = False
            self.point_complete.clear()
            self.release()

    def _label(self, t64: int) -> int | None:
        """Point index of a sample taken at ``t64``; flags the point complete at its end.

        Samples that arrive between the ACK and :meth:`begin_point` (a few ms) keep the
        previous label; they never fall into the settled window.
        """
        cur = self._current
        if cur is None:
            return self.point
        index, start, _window, end = cur
        if t64 < start:
            return self.point
        if t64 >= end:
            self.point = index
            self.point_complete.set()
            return index
        return index

    def on_sample(self, host_time: float, header: Header, s: Sample) -> None:
        with self._lock:
            if self._held is not None:
                self._held.append((host_time, header, s))
                return
            self._process(host_time, header, s)

    def _process(self, host_time: float, header: Header, s: Sample) -> None:
        with self._lock:  # re-entrant: begin_point processes held samples under it
            t64 = self.unwrap(header.t_us)
            self._last_t32, self._t64 = header.t_us, t64
            label = self._label(t64)
            cur = self._current
            in_window = cur is not None and cur[2] <= t64 < cur[3]
            if cur is not None and cur[1] <= t64 and s.status_bits & wire.STATUS_FAULT_LATCHED:
                self.latched_in_point = True
        alpha, theta, length, forces = self.processor.process(
            header.t_us, s.gyro_dps, s.accel_mps2, s.distance_mm,
            [0 if r == FORCE_FAILED_RAW else r for r in s.force_raw],
        )
        forces = tuple(
            None if raw == FORCE_FAILED_RAW else f
            for f, raw in zip(forces, s.force_raw, strict=True)
        )
        row = SampleRow(
            host_time, header.t_us, header.seq, *s.pressure_kpa, s.distance_mm, *s.gyro_dps,
            *s.accel_mps2, *s.force_raw, s.valve_bits, s.status_bits, *forces,
            _num(alpha), _num(theta), _num(length), label,
        )
        self.samples += 1
        self.last = row
        if self.writer is not None:
            self.writer.add_sample(row)
        if not in_window:
            return
        with self._lock:
            for name in _WINDOW_FIELDS:
                v = getattr(row, name)
                if v is not None and math.isfinite(v):
                    self._sums[name] = self._sums.get(name, 0.0) + v
                    self._counts[name] = self._counts.get(name, 0) + 1

    def on_event(self, event: EventRow) -> None:
        self.events += 1
        if self.writer is not None:
            self.writer.add_event(event)

    def note(self, kind: str, detail: dict, host_time: float) -> None:
        self.on_event(EventRow(host_time, kind, detail))

    def window_means(self) -> dict[str, float | None]:
        """Means of pressures, pose and forces over the settled window (None: no data)."""
        with self._lock:
            out: dict[str, float | None] = {
                name: (self._sums[name] / self._counts[name] if self._counts.get(name) else None)
                for name in _WINDOW_FIELDS
            }
            out["n"] = max(self._counts.values(), default=0)
        return out

    def status_text(self) -> str:
        row = self.last
        if row is None:
            return "no samples yet"
        alpha = "-" if row.alpha_deg is None else f"{row.alpha_deg:5.1f}"
        return (
            f"p=({row.p1_kpa:5.1f},{row.p2_kpa:5.1f},{row.p3_kpa:5.1f}) kPa "
            f"alpha={alpha} deg"
        )
