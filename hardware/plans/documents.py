"""Run documents, in Bluesky's model: one ``start``, a ``descriptor`` per data stream, an
``event`` per reading, one ``stop``.

The run engine emits them to its subscribers (``subscriber(name, doc)``); the recorder is one
subscriber (``hardware.recorder.subscriber.RunRecorder``), a progress view or a test can be
others. Two streams: ``samples`` (one event per SAMPLE frame, its data a
``hardware.recorder.rows.SampleRow``'s fields) and ``log`` (link and engine events: gaps,
faults, reconnects, point start/done, with ``kind``, ``detail``, ``seq_from``, ``seq_to``).
Documents are plain dicts so that a subscriber needs nothing of ours to read them.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from typing import Any

from hardware.recorder.rows import SAMPLE_COLUMNS, EventRow, SampleRow

Subscriber = Callable[[str, dict], None]
DOCUMENT_NAMES = ("start", "descriptor", "event", "stop")

#: Units of the ``samples`` stream (PROTOCOL.md's, plus the processed pose and forces).
SAMPLE_UNITS = {
    "host_time": "s", "t_us": "us", "seq": "", "p1_kpa": "kPa", "p2_kpa": "kPa",
    "p3_kpa": "kPa", "distance_mm": "mm", "gyro_x_dps": "deg/s", "gyro_y_dps": "deg/s",
    "gyro_z_dps": "deg/s", "accel_x_ms2": "m/s^2", "accel_y_ms2": "m/s^2",
    "accel_z_ms2": "m/s^2", "force1_raw": "counts", "force2_raw": "counts",
    "force3_raw": "counts", "valve_bits": "", "status_bits": "", "force1_n": "N",
    "force2_n": "N", "force3_n": "N", "alpha_deg": "deg", "theta_deg": "deg",
    "length_mm": "mm", "point": "",
}
LOG_KEYS = {"kind": {"dtype": "string"}, "detail": {"dtype": "object"},
            "seq_from": {"dtype": "integer"}, "seq_to": {"dtype": "integer"}}


class DocumentStream:
    """Makes the documents of one run and hands each to every subscriber, in order."""

    def __init__(self, subscribers: list[Subscriber]) -> None:
        self.subscribers = list(subscribers)
        self.start_uid: str | None = None
        self.descriptors: dict[str, str] = {}  # stream name -> descriptor uid
        self.counts: dict[str, int] = {}
        self._stopped = False

    def _emit(self, name: str, doc: dict) -> None:
        for subscriber in self.subscribers:
            subscriber(name, doc)

    def start(self, **metadata: Any) -> str:
        self.start_uid = uuid.uuid4().hex
        self._emit("start", {"uid": self.start_uid, "time": time.time(), **metadata})
        self._descriptor("samples", {
            name: {"dtype": "number", "units": SAMPLE_UNITS.get(name, "")}
            for name in SAMPLE_COLUMNS
        })
        self._descriptor("log", LOG_KEYS)
        return self.start_uid

    def _descriptor(self, stream: str, data_keys: dict) -> None:
        uid = uuid.uuid4().hex
        self.descriptors[stream] = uid
        self.counts[stream] = 0
        self._emit("descriptor", {"uid": uid, "run_start": self.start_uid, "name": stream,
                                  "time": time.time(), "data_keys": data_keys})

    def _event(self, stream: str, t: float, data: dict) -> None:
        self.counts[stream] += 1
        self._emit("event", {"descriptor": self.descriptors[stream],
                             "seq_num": self.counts[stream], "time": t, "data": data})

    # the acquisition's sink interface (see hardware.host.acquisition)
    def add_sample(self, row: SampleRow) -> None:
        self._event("samples", row.host_time, dict(zip(SAMPLE_COLUMNS, row.values(),
                                                        strict=True)))

    def add_event(self, event: EventRow) -> None:
        self._event("log", event.host_time, {"kind": event.kind, "detail": event.detail,
                                             "seq_from": event.seq_from,
                                             "seq_to": event.seq_to})

    def stop(self, exit_status: str, reason: str = "") -> None:
        if self._stopped:
            return
        self._stopped = True
        self._emit("stop", {"uid": uuid.uuid4().hex, "run_start": self.start_uid,
                            "time": time.time(), "exit_status": exit_status, "reason": reason,
                            "num_events": dict(self.counts)})

