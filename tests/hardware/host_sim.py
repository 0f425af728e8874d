"""Test helpers of the host tests: the real simulator over a real pty.

``simulator_process`` runs ``python -m hardware.simulator.serve`` as its own process (its real-time
loop then does not share a GIL with the host under test: the realistic set-up, and robust on
a loaded 2-core machine); its fault log is parsed from its stderr JSON lines.
``simulator`` runs it on a thread of this process, for tests that inspect the firmware and
the simulated valves directly (the host under test is then a subprocess).
"""

from __future__ import annotations

import contextlib
import json
import os
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from hardware.simulator.faults import lost_seqs_of, parse_fault_spec
from hardware.simulator.response import ModelResponse
from hardware.simulator.server import SimulatorServer


@contextlib.contextmanager
def simulator(tmp_path: Path, faults: str = "", seed: int = 1, tcp: bool = False,
              **firmware) -> Iterator[SimulatorServer]:
    """A ``SimulatorServer`` on a thread; ``server.port_file`` holds the pty path."""
    config = None
    if firmware:
        from hardware.firmware.config import FirmwareConfig

        config = FirmwareConfig(**firmware)
    server = SimulatorServer(ModelResponse(), config=config, plan=parse_fault_spec(faults),
                             seed=seed, port_file=tmp_path / "port.txt",
                             tcp_port=0 if tcp else None, log_stream=False)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.stop()
        thread.join(5)


def gap_seqs(db_path: Path, run_id: int) -> set[int]:
    """Device sequence numbers the host flagged as lost (gap events), modulo 2^16."""
    with contextlib.closing(sqlite3.connect(db_path)) as c:
        rows = c.execute("SELECT seq_from, seq_to FROM events WHERE run_id=? AND kind='gap'",
                         (run_id,)).fetchall()
    return {s % 65536 for a, b in rows for s in range(a, b + 1)}


def events(db_path: Path, run_id: int, kind: str) -> list[tuple]:
    with contextlib.closing(sqlite3.connect(db_path)) as c:
        return c.execute("SELECT seq_from, seq_to, detail FROM events WHERE run_id=? AND kind=?"
                         " ORDER BY id", (run_id, kind)).fetchall()


def sample_seqs(db_path: Path, run_id: int) -> list[int]:
    with contextlib.closing(sqlite3.connect(db_path)) as c:
        return [s for (s,) in c.execute("SELECT seq FROM samples WHERE run_id=? ORDER BY rowid",
                                        (run_id,))]


class SimProcess:
    """Handle of a simulator subprocess: ``port_file``, and after exit ``events``/``summary``."""

    def __init__(self, tmp_path: Path, faults: str, seed: int, extra: list[str]) -> None:
        self.port_file = tmp_path / "port.txt"
        self.log_path = tmp_path / "sim-stderr.jsonl"
        self.events: list[dict] = []
        self.watchdog_vents: list[dict] = []  # {"t_s", "since_host_ms"} per watchdog vent
        self.summary: dict = {}
        spec = {"port_file": str(self.port_file), "seed": seed, "faults": faults}
        for flag, value in zip(extra[::2], extra[1::2], strict=True):  # ["--tcp", "0", ...]
            spec[flag.lstrip("-").replace("-", "_")] = json.loads(value)
        cmd = [sys.executable, "-m", "hardware.simulator.serve", json.dumps(spec)]
        with open(self.log_path, "w") as log:
            self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=log, text=True,
                                         env=dict(os.environ, PYTHONUNBUFFERED="1"))
        self.url: str | None = None  # socket://127.0.0.1:PORT with extra=["--tcp", "0"]
        deadline = time.monotonic() + 30
        while not (self.port_file.exists() and self.port_file.read_text().strip()):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"simulator did not start: {self.log_path.read_text()}")
            time.sleep(0.02)
        for line in self.log_path.read_text().splitlines():
            with contextlib.suppress(json.JSONDecodeError):
                event = json.loads(line)
                if event.get("event") == "serving":
                    self.url = event.get("url")

    def stop(self) -> None:
        """Stop the simulator and parse its logs (idempotent: a second call changes nothing)."""
        if self.proc.returncode is not None:
            return
        self.proc.terminate()
        out, _ = self.proc.communicate(timeout=20)
        with contextlib.suppress(json.JSONDecodeError):
            self.summary = json.loads(out.strip().splitlines()[-1]) if out.strip() else {}
        for line in self.log_path.read_text().splitlines():
            with contextlib.suppress(json.JSONDecodeError):
                event = json.loads(line)
                if event.get("event") == "fault":
                    self.events.append(event)
                elif event.get("event") == "watchdog_vent":
                    self.watchdog_vents.append(event)

    def lost_seqs(self) -> set[int]:
        """Device sequence numbers the injected faults cost (as the simulator logged them)."""
        return lost_seqs_of(self.events)

    def count(self, kind: str) -> int:
        return sum(1 for e in self.events if e["kind"] == kind)


@contextlib.contextmanager
def simulator_process(tmp_path: Path, faults: str = "", seed: int = 1,
                      extra: list[str] | None = None) -> Iterator[SimProcess]:
    sim = SimProcess(tmp_path, faults, seed, extra or [])
    try:
        yield sim
    finally:
        if sim.proc.poll() is None:
            sim.stop()
