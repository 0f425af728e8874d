"""Couple a ``Rig``'s callbacks to the sensor processing and the run database writer.

Runs on the rig's reader thread: one SAMPLE -> processing (alpha, theta, L, forces) ->
``SampleRow`` -> the writer's queue. Keeps a short live status and a windowed mean for
the protocol engine's per-point summary.
"""

from __future__ import annotations

import math
import threading

from hardware.processing.calibration import RigCalibration
from hardware.protocol.messages import Header, Sample
from hardware.recorder.rows import EventRow, SampleRow
from hardware.recorder.writer import SampleWriter

FORCE_FAILED_RAW = 0xFFFF

_WINDOW_FIELDS = (
    "p1_kpa", "p2_kpa", "p3_kpa", "alpha_deg", "theta_deg", "length_mm",
    "force1_n", "force2_n", "force3_n", "force1_raw", "force2_raw", "force3_raw",
)


def _num(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


class Acquisition:
    """Sample/event sink for a ``Rig``. ``point`` tags samples with the plan point index."""

    def __init__(self, writer: SampleWriter | None, calibration: RigCalibration) -> None:
        self.writer = writer
        self.calibration = calibration
        self.processor = calibration.processor()
        self.point: int | None = None
        self.samples = 0
        self.events = 0
        self.last: SampleRow | None = None
        self._lock = threading.Lock()
        self._sums: dict[str, float] = {}
        self._counts: dict[str, int] = {}

    def on_sample(self, host_time: float, header: Header, s: Sample) -> None:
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
            _num(alpha), _num(theta), _num(length), self.point,
        )
        self.samples += 1
        self.last = row
        if self.writer is not None:
            self.writer.add_sample(row)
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

    def start_window(self) -> None:
        """Start averaging (the settled part of a dwell)."""
        with self._lock:
            self._sums, self._counts = {}, {}

    def window_means(self) -> dict[str, float | None]:
        """Means of the pressures, pose and forces since :meth:`start_window` (None: no data)."""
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
