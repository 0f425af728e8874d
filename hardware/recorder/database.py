"""The run database: schema, run metadata, stale-run recovery, listing and CSV export.

Durability choices (issue 4 item 7):

- ``PRAGMA journal_mode=WAL``: a commit appends to the write-ahead log; a process killed at
  any instant leaves either the whole transaction or none of it, and readers (``pasoro rig
  runs`` during a recording) never block the writer.
- ``PRAGMA synchronous=FULL`` by default: every commit fsyncs the WAL, so the "at most the
  last 200 ms" promise also holds for an OS crash or power cut, not only for ``kill -9``
  (for which ``NORMAL`` would already suffice in WAL mode). The writer commits about 10 times
  a second, so the fsync costs a few ms per second of recording; ``synchronous="NORMAL"`` is
  accepted for throw-away databases.
- A run still marked ``running`` whose writer process is gone (same host, PID not alive) or
  whose writer heartbeat is older than ``stale_after_s`` is marked ``interrupted`` when the
  database is opened: rows are never deleted, so an interrupted run can be resumed or exported.
"""

from __future__ import annotations

import csv
import json
import os
import socket
import sqlite3
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from hardware.recorder.rows import SAMPLE_COLUMNS, EventRow, SampleRow

SCHEMA_VERSION = 1

#: Allowed ``runs.exit_status`` values.
EXIT_STATUSES = ("running", "success", "abort", "fail", "interrupted")

SYNCHRONOUS_MODES = ("NORMAL", "FULL")

_SAMPLE_TYPES = {
    "host_time": "REAL NOT NULL",
    "t_us": "INTEGER NOT NULL",
    "seq": "INTEGER NOT NULL",
    "force1_raw": "INTEGER",
    "force2_raw": "INTEGER",
    "force3_raw": "INTEGER",
    "valve_bits": "INTEGER",
    "status_bits": "INTEGER",
    "point": "INTEGER",
}

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    protocol TEXT NOT NULL,
    parameters TEXT NOT NULL,
    rig_config TEXT NOT NULL,
    calibration TEXT NOT NULL,
    firmware_version TEXT,
    protocol_version INTEGER,
    note TEXT NOT NULL DEFAULT '',
    start_time REAL NOT NULL,
    stop_time REAL,
    exit_status TEXT NOT NULL CHECK (exit_status IN {EXIT_STATUSES!r}),
    exit_detail TEXT NOT NULL DEFAULT '',
    writer_pid INTEGER,
    writer_host TEXT,
    heartbeat_time REAL
);
CREATE TABLE IF NOT EXISTS samples (
    run_id INTEGER NOT NULL REFERENCES runs(id),
    {", ".join(f"{c} {_SAMPLE_TYPES.get(c, 'REAL')}" for c in SAMPLE_COLUMNS)}
);
CREATE INDEX IF NOT EXISTS samples_run ON samples(run_id);
CREATE TABLE IF NOT EXISTS events (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    run_id INTEGER NOT NULL REFERENCES runs(id),
    host_time REAL NOT NULL,
    kind TEXT NOT NULL,
    seq_from INTEGER,
    seq_to INTEGER,
    detail TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS events_run ON events(run_id, kind);
"""

INSERT_SAMPLE_SQL = (
    f"INSERT INTO samples (run_id, {', '.join(SAMPLE_COLUMNS)}) "
    f"VALUES ({', '.join('?' * (len(SAMPLE_COLUMNS) + 1))})"
)
INSERT_EVENT_SQL = (
    "INSERT INTO events (run_id, host_time, kind, seq_from, seq_to, detail) "
    "VALUES (?, ?, ?, ?, ?, ?)"
)


def sample_params(run_id: int, samples: list[SampleRow]) -> list[tuple]:
    """Parameter tuples for :data:`INSERT_SAMPLE_SQL`."""
    return [(run_id, *s.values()) for s in samples]


def event_params(run_id: int, events: list[EventRow]) -> list[tuple]:
    """Parameter tuples for :data:`INSERT_EVENT_SQL` (detail stored as JSON)."""
    return [
        (run_id, e.host_time, e.kind, e.seq_from, e.seq_to, json.dumps(e.detail)) for e in events
    ]


def connect(path: str | os.PathLike, synchronous: str = "FULL") -> sqlite3.Connection:
    """Open ``path`` in WAL mode with the chosen ``synchronous`` level (autocommit mode)."""
    if synchronous not in SYNCHRONOUS_MODES:
        raise ValueError(
            f"synchronous = {synchronous!r} is not allowed: one of {SYNCHRONOUS_MODES}"
        )
    conn = sqlite3.connect(os.fspath(path), timeout=30.0, isolation_level=None)
    try:
        mode = conn.execute("PRAGMA journal_mode=WAL").fetchone()[0]
    except sqlite3.DatabaseError:  # not an SQLite file: the first read of its header fails
        conn.close()
        raise
    if str(mode).lower() != "wal":
        conn.close()
        raise RuntimeError(f"{path}: SQLite refused WAL mode (got {mode!r}); use a local disk")
    conn.execute(f"PRAGMA synchronous={synchronous}")
    conn.execute("PRAGMA busy_timeout=30000")
    return conn


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@dataclass(frozen=True)
class RunSummary:
    """One line of ``pasoro rig runs``: metadata plus counts of samples, gap events, device
    frames lost in those gaps (nearly all SAMPLEs; any frame type counts) and faults."""

    id: int
    protocol: str
    exit_status: str
    samples: int
    gaps: int
    frames_lost: int
    faults: int
    start_time: float
    stop_time: float | None
    note: str
    firmware_version: str | None

    def as_dict(self) -> dict[str, Any]:
        """The fields plus ``start_utc``/``stop_utc`` as ISO-8601 strings for people."""
        out = dict(self.__dict__)
        for key in ("start", "stop"):
            t = out[f"{key}_time"]
            out[f"{key}_utc"] = (
                None if t is None
                else datetime.fromtimestamp(t, tz=UTC).isoformat(timespec="seconds")
            )
        return out


class RunDatabase:
    """A run database file. Use one instance per thread (SQLite connections are per thread).

    ``stale_after_s``: a ``running`` run whose writer heartbeat is older than this (s) and
    whose writer PID cannot be checked on this host counts as interrupted.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        synchronous: str = "FULL",
        stale_after_s: float = 30.0,
        mark_stale: bool = True,
    ) -> None:
        self.path = Path(path)
        self.synchronous = synchronous
        try:
            self.conn = connect(self.path, synchronous)
        except sqlite3.DatabaseError as exc:  # also OperationalError: no such directory
            raise ValueError(
                f"--db = {path} is not allowed: cannot open it as an SQLite run database "
                f"({exc}); give a run database or a new file in a writable directory"
            ) from exc
        try:
            self._init_schema()
        except sqlite3.DatabaseError as exc:
            self.conn.close()
            raise ValueError(
                f"--db = {path} is not allowed: not a pasoro run database ({exc})"
            ) from exc
        if mark_stale:
            self.mark_stale_runs(stale_after_s)

    # -- schema -----------------------------------------------------------------------------
    def _init_schema(self) -> None:
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            for stmt in _SCHEMA.split(";"):
                if stmt.strip():
                    self.conn.execute(stmt)
            row = self.conn.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()
            if row is None:
                self.conn.execute(
                    "INSERT INTO meta (key, value) VALUES ('schema_version', ?)",
                    (str(SCHEMA_VERSION),),
                )
            elif int(row[0]) != SCHEMA_VERSION:
                raise RuntimeError(
                    f"{self.path}: schema_version = {row[0]} but this pasoro reads version "
                    f"{SCHEMA_VERSION}; use a matching pasoro or a new database file"
                )
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> RunDatabase:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- runs -------------------------------------------------------------------------------
    def create_run(
        self,
        protocol: str,
        parameters: dict,
        rig_config: dict | None = None,
        calibration: dict | None = None,
        firmware_version: str | None = None,
        protocol_version: int | None = None,
        note: str = "",
    ) -> int:
        """Insert a new run in state ``running`` owned by this process; return its id."""
        now = time.time()
        cur = self.conn.execute(
            "INSERT INTO runs (protocol, parameters, rig_config, calibration, firmware_version,"
            " protocol_version, note, start_time, exit_status, writer_pid, writer_host,"
            " heartbeat_time) VALUES (?, ?, ?, ?, ?, ?, ?, ?, 'running', ?, ?, ?)",
            (
                protocol,
                json.dumps(parameters),
                json.dumps(rig_config or {}),
                json.dumps(calibration or {}),
                firmware_version,
                protocol_version,
                note,
                now,
                os.getpid(),
                socket.gethostname(),
                now,
            ),
        )
        return int(cur.lastrowid)

    def update_run_metadata(self, run_id: int, **fields: Any) -> None:
        """Set JSON or scalar metadata columns (``rig_config``, ``calibration``, ...)."""
        allowed = {"rig_config", "calibration", "firmware_version", "protocol_version", "note"}
        for key, value in fields.items():
            if key not in allowed:
                raise ValueError(f"run field = {key!r} is not allowed: one of {sorted(allowed)}")
            stored = json.dumps(value) if key in ("rig_config", "calibration") else value
            self.conn.execute(f"UPDATE runs SET {key}=? WHERE id=?", (stored, run_id))

    def check_resumable(self, run_id: int) -> None:
        """``ValueError`` unless ``run_id`` exists and is neither running nor succeeded."""
        run = self.run(run_id)
        if run["exit_status"] == "running":
            raise ValueError(f"--resume = {run_id} is not allowed: that run is still running")
        if run["exit_status"] == "success":
            raise ValueError(f"--resume = {run_id} is not allowed: that run already succeeded")

    def claim_run(self, run_id: int) -> None:
        """Take over an interrupted/failed run (for ``--resume``): mark it running again."""
        self.check_resumable(run_id)
        self.conn.execute(
            "UPDATE runs SET exit_status='running', stop_time=NULL, writer_pid=?, writer_host=?,"
            " heartbeat_time=? WHERE id=?",
            (os.getpid(), socket.gethostname(), time.time(), run_id),
        )

    def finish_run(self, run_id: int, exit_status: str, detail: str = "") -> None:
        """Close a run with ``exit_status`` (success / abort / fail / interrupted)."""
        if exit_status not in EXIT_STATUSES or exit_status == "running":
            raise ValueError(
                f"exit_status = {exit_status!r} is not allowed: one of {EXIT_STATUSES[1:]}"
            )
        self.conn.execute(
            "UPDATE runs SET exit_status=?, exit_detail=?, stop_time=? WHERE id=?",
            (exit_status, detail, time.time(), run_id),
        )

    def mark_stale_runs(self, stale_after_s: float = 30.0) -> list[int]:
        """Mark ``running`` runs whose writer is gone as ``interrupted``; return their ids."""
        host = socket.gethostname()
        now = time.time()
        stale = []
        for run_id, pid, whost, beat in self.conn.execute(
            "SELECT id, writer_pid, writer_host, heartbeat_time FROM runs "
            "WHERE exit_status='running'"
        ).fetchall():
            if whost == host and pid is not None:
                dead = pid != os.getpid() and not _pid_alive(int(pid))
            else:
                dead = beat is None or now - float(beat) > stale_after_s
            if dead:
                stale.append(int(run_id))
        for run_id in stale:
            last = self.conn.execute(
                "SELECT MAX(t) FROM (SELECT MAX(host_time) AS t FROM samples WHERE run_id=?"
                " UNION ALL SELECT MAX(host_time) FROM events WHERE run_id=?"
                " UNION ALL SELECT heartbeat_time FROM runs WHERE id=?)",
                (run_id, run_id, run_id),
            ).fetchone()[0]
            self.conn.execute(
                "UPDATE runs SET exit_status='interrupted', stop_time=?, exit_detail="
                "'writer process ended without closing the run' WHERE id=?",
                (last, run_id),
            )
        return stale

    def run(self, run_id: int) -> dict[str, Any]:
        """Full metadata of one run (JSON columns decoded)."""
        cur = self.conn.execute("SELECT * FROM runs WHERE id=?", (run_id,))
        row = cur.fetchone()
        if row is None:
            ids = [r[0] for r in self.conn.execute("SELECT id FROM runs ORDER BY id")]
            raise ValueError(f"--run = {run_id} is not allowed: runs in this database: {ids}")
        out = dict(zip([d[0] for d in cur.description], row, strict=True))
        for key in ("parameters", "rig_config", "calibration"):
            out[key] = json.loads(out[key])
        return out

    def list_runs(self) -> list[RunSummary]:
        """Every run with its counts of samples, gap events, frames lost and faults."""
        rows = self.conn.execute(
            "SELECT r.id, r.protocol, r.exit_status, "
            " (SELECT COUNT(*) FROM samples s WHERE s.run_id=r.id),"
            " (SELECT COUNT(*) FROM events e WHERE e.run_id=r.id AND e.kind='gap'),"
            " (SELECT COALESCE(SUM(e.seq_to - e.seq_from + 1), 0) FROM events e"
            "   WHERE e.run_id=r.id AND e.kind='gap'),"
            " (SELECT COUNT(*) FROM events e WHERE e.run_id=r.id AND e.kind='fault'),"
            " r.start_time, r.stop_time, r.note, r.firmware_version FROM runs r ORDER BY r.id"
        ).fetchall()
        return [RunSummary(*row) for row in rows]

    # -- rows -------------------------------------------------------------------------------
    def insert_samples(self, run_id: int, samples: list[SampleRow]) -> None:
        """Insert (no commit in an open transaction; autocommit otherwise)."""
        self.conn.executemany(INSERT_SAMPLE_SQL, sample_params(run_id, samples))

    def insert_events(self, run_id: int, events: list[EventRow]) -> None:
        self.conn.executemany(INSERT_EVENT_SQL, event_params(run_id, events))

    def events(self, run_id: int, kind: str | None = None) -> list[dict[str, Any]]:
        sql = "SELECT host_time, kind, seq_from, seq_to, detail FROM events WHERE run_id=?"
        params: tuple = (run_id,)
        if kind is not None:
            sql += " AND kind=?"
            params = (run_id, kind)
        return [
            {"host_time": t, "kind": k, "seq_from": a, "seq_to": b, "detail": json.loads(d)}
            for t, k, a, b, d in self.conn.execute(sql + " ORDER BY id", params)
        ]

    def completed_points(self, run_id: int) -> set[int]:
        """Plan point indices already completed in ``run_id`` (for ``--resume``)."""
        return {
            int(json.loads(d)["point"])
            for (d,) in self.conn.execute(
                "SELECT detail FROM events WHERE run_id=? AND kind='point_done'", (run_id,)
            )
        }

    def sample_seqs(self, run_id: int) -> list[int]:
        return [s for (s,) in self.conn.execute(
            "SELECT seq FROM samples WHERE run_id=? ORDER BY rowid", (run_id,)
        )]

    def export_csv(self, run_id: int, path: str | os.PathLike) -> int:
        """Write the run's samples (header = :data:`SAMPLE_COLUMNS`) to ``path``; return rows."""
        self.run(run_id)  # validates the id
        n = 0
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(SAMPLE_COLUMNS)
            for row in self.conn.execute(
                f"SELECT {', '.join(SAMPLE_COLUMNS)} FROM samples WHERE run_id=? ORDER BY rowid",
                (run_id,),
            ):
                writer.writerow(row)
                n += 1
        return n

    def integrity_check(self) -> str:
        return str(self.conn.execute("PRAGMA integrity_check").fetchone()[0])
