"""The recorder as a subscriber of a run's documents (``hardware.plans.documents``).

``start`` creates the run (or, with ``resume``, claims the interrupted one) and starts the
batched writer; ``samples`` and ``log`` events become rows; ``stop`` flushes the writer and
closes the run with its exit status. Nothing else drives the database during a run.
"""

from __future__ import annotations

import os

from hardware.recorder.database import RunDatabase
from hardware.recorder.rows import EventRow, SampleRow
from hardware.recorder.writer import SampleWriter


class RunRecorder:
    """Subscriber ``recorder(name, doc)`` writing one run into ``db`` (an open database)."""

    def __init__(self, db: RunDatabase, synchronous: str = "FULL") -> None:
        self.db = db
        self.synchronous = synchronous
        self.run_id: int | None = None
        self.writer: SampleWriter | None = None
        self._streams: dict[str, str] = {}  # descriptor uid -> stream name
        self.closed = False

    def __call__(self, name: str, doc: dict) -> None:
        getattr(self, f"_{name}")(doc)

    def _start(self, doc: dict) -> None:
        if doc.get("resume") is not None:
            self.run_id = int(doc["resume"])
            self.db.claim_run(self.run_id)
        else:
            self.run_id = self.db.create_run(
                doc["protocol"], doc["parameters"], rig_config=doc.get("rig_config"),
                calibration=doc.get("calibration"), note=doc.get("note", ""),
            )
        rig = doc.get("rig") or {}
        if rig:
            self.db.update_run_metadata(
                self.run_id, firmware_version=rig.get("firmware_version"),
                protocol_version=rig.get("protocol_version"), rig_config=doc["rig_config"],
            )
        self.writer = SampleWriter(os.fspath(self.db.path), self.run_id,
                                   synchronous=self.synchronous)

    def _descriptor(self, doc: dict) -> None:
        self._streams[doc["uid"]] = doc["name"]

    def _event(self, doc: dict) -> None:
        stream = self._streams[doc["descriptor"]]
        data = doc["data"]
        if stream == "samples":
            self.writer.add_sample(SampleRow(**data))
        else:
            self.writer.add_event(EventRow(doc["time"], data["kind"], data["detail"],
                                           data["seq_from"], data["seq_to"]))

    def _stop(self, doc: dict) -> None:
        try:
            if self.writer is not None:
                self.writer.close()
        finally:
            if self.run_id is not None:
                self.db.finish_run(self.run_id, doc["exit_status"], doc.get("reason", ""))
            self.closed = True
