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
- Before anything is written, an existing file must already be a pasoro run database of
  this schema version (a foreign ``runs`` table is refused, not altered), and, when it is
  opened for writing, pass ``PRAGMA quick_check`` (a damaged file is refused, not appended
  to). Reading (``rig runs``, ``rig export``) opens read-only, so archives on read-only media
  can be listed and exported.
- A run still marked ``running`` whose writer process is gone (same host, PID not alive) or
  whose writer heartbeat is older than ``stale_after_s`` is marked ``interrupted`` when the
  database is opened: rows are never deleted, so an interrupted run can be resumed or exported.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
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


#: Columns of the ``runs`` table this version reads (a table without them is foreign).
_RUN_COLUMNS = {"id", "protocol", "parameters", "rig_config", "calibration", "exit_status",
                "writer_pid", "writer_host", "heartbeat_time", "start_time", "stop_time"}
WRAP_US = 1 << 32


class DatabaseRefusedError(ValueError):
    """The file is not a usable run database; ``reason`` says why (no file name in it)."""

    def __init__(self, path: str | os.PathLike, reason: str) -> None:
        super().__init__(f"database {os.fspath(path)} is not allowed: {reason}")
        self.path = os.fspath(path)
        self.reason = reason


def _inspect(conn: sqlite3.Connection, path: str | os.PathLike) -> bool:
    """True if the file holds a pasoro database of this version, False if it is empty;
    :class:`DatabaseRefusedError` otherwise. Reads only."""
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    except sqlite3.DatabaseError as exc:
        raise DatabaseRefusedError(path, f"cannot read it as an SQLite database ({exc})") from None
    if not tables:
        return False
    if "meta" not in tables or "runs" not in tables:
        raise DatabaseRefusedError(
            path, f"it holds tables {sorted(tables)} but is not a pasoro run database (no "
            "meta/runs schema); give a run database or a new file")
    row = conn.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()
    if row is None or row[0] != str(SCHEMA_VERSION):
        found = None if row is None else row[0]
        raise DatabaseRefusedError(
            path, f"schema_version = {found} but this pasoro reads version {SCHEMA_VERSION}; "
            "use a matching pasoro or a new database file")
    columns = {r[1] for r in conn.execute("PRAGMA table_info(runs)")}
    if not columns >= _RUN_COLUMNS:
        raise DatabaseRefusedError(
            path, f"its runs table lacks {sorted(_RUN_COLUMNS - columns)}: not a pasoro run "
            "database")
    return True


def open_readonly(path: str | os.PathLike) -> sqlite3.Connection:
    """A read-only connection; on read-only media (no -shm can be made) an immutable one."""
    p = Path(path).resolve()
    uri = p.as_uri()
    last: Exception | None = None
    # Without a -wal file no writer is active and all is checkpointed: immutable reads create
    # no -wal/-shm beside an archive. With one, a writer may be live: read through the WAL.
    wal = p.with_name(p.name + "-wal").exists()
    queries = ("?mode=ro", "?mode=ro&immutable=1") if wal else ("?mode=ro&immutable=1",)
    for query in queries:
        try:
            conn = sqlite3.connect(uri + query, uri=True, timeout=30.0, isolation_level=None)
            conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
            return conn
        except sqlite3.DatabaseError as exc:
            last = exc
            with contextlib.suppress(Exception):
                conn.close()
            if "not a database" in str(exc) or "malformed" in str(exc):
                break
    raise DatabaseRefusedError(path, f"cannot open it for reading ({last})")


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
    frames lost in those gaps (nearly all SAMPLEs; any frame type counts), faults, and the
    holes in its time series (``holes``: every interval between consecutive samples longer
    than 1.5 sample periods, whatever its cause, plus a lost tail; ``hole_s``: their total
    known length in s)."""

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
    holes: int = 0
    hole_s: float = 0.0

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
        readonly: bool = False,
    ) -> None:
        self.path = Path(path)
        self.synchronous = synchronous
        self.readonly = readonly
        if readonly:
            if not self.path.is_file():
                raise DatabaseRefusedError(path, "no such file")
            self.conn = open_readonly(self.path)
            try:
                if not _inspect(self.conn, path):
                    raise DatabaseRefusedError(path, "it is empty: not a run database")
            except BaseException:
                self.conn.close()
                raise
            return
        self._open_for_writing(stale_after_s if mark_stale else None)

    @staticmethod
    def check_writable(path: str | os.PathLike) -> None:
        """The checks made before writing, without writing: an existing file must be a
        sound pasoro database of this version; a new one needs an existing directory."""
        p = Path(path)
        if p.is_dir():
            raise DatabaseRefusedError(path, "is a directory, need a file")
        if not p.exists():
            if not p.parent.is_dir():
                raise DatabaseRefusedError(path, f"no such directory {str(p.parent)!r}")
            return
        if not p.stat().st_size:
            return
        probe = open_readonly(p)
        try:
            _inspect(probe, p)
            check = [r[0] for r in probe.execute("PRAGMA quick_check(5)")]
        except sqlite3.DatabaseError as exc:
            raise DatabaseRefusedError(p, f"it is damaged ({exc})") from None
        finally:
            probe.close()
        if check != ["ok"]:
            raise DatabaseRefusedError(
                p, f"it is damaged (quick_check: {' '.join(' '.join(check).split())[:200]}); "
                "nothing was "
                "written: recover what it holds with `sqlite3 FILE .recover`, record into a "
                "new file")

    def _open_for_writing(self, stale_after_s: float | None) -> None:
        path = self.path
        self.check_writable(path)
        # looked before writing: journal_mode=WAL and CREATE TABLE would change the file
        try:
            self.conn = connect(self.path, self.synchronous)
        except sqlite3.DatabaseError as exc:  # also OperationalError: no such directory
            raise DatabaseRefusedError(
                path, f"cannot open it as an SQLite run database ({exc}); give a run database "
                "or a new file in a writable directory") from None
        try:
            self._init_schema()
        except sqlite3.DatabaseError as exc:
            self.conn.close()
            raise DatabaseRefusedError(path, f"not a pasoro run database ({exc})") from None
        if stale_after_s is not None:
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
            elif row[0] != str(SCHEMA_VERSION):
                raise DatabaseRefusedError(
                    self.path, f"schema_version = {row[0]} but this pasoro reads version "
                    f"{SCHEMA_VERSION}; use a matching pasoro or a new database file")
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
            raise ValueError(f"resume = {run_id} is not allowed: that run is still running")
        if run["exit_status"] == "success":
            raise ValueError(f"resume = {run_id} is not allowed: that run already succeeded")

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
        stale = self.stale_runs(stale_after_s)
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

    def stale_runs(self, stale_after_s: float = 30.0) -> list[int]:
        """Ids of ``running`` runs whose writer is gone (read only: a read-only database
        shows them as ``interrupted`` without marking them)."""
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
        return stale

    def run(self, run_id: int, field: str = "run") -> dict[str, Any]:
        """Full metadata of one run (JSON columns decoded); ``field`` names the id's origin
        in the error (``run``, ``resume``)."""
        cur = self.conn.execute("SELECT * FROM runs WHERE id=?", (run_id,))
        row = cur.fetchone()
        if row is None:
            ids = [r[0] for r in self.conn.execute("SELECT id FROM runs ORDER BY id")]
            raise ValueError(f"{field} = {run_id} is not allowed: runs in this database: {ids}")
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
        stale = set(self.stale_runs()) if self.readonly else set()
        out = []
        for row in rows:
            row = list(row)
            if row[0] in stale:
                row[2] = "interrupted"
            holes = self.holes(int(row[0]), interrupted=row[0] in stale)
            out.append(RunSummary(*row, len(holes),
                                  sum(h["duration_s"] or 0.0 for h in holes)))
        return out

    def _period_us(self, run_id: int) -> float | None:
        """The run's sample period: from its stated rate, else the median interval."""
        row = self.conn.execute("SELECT rig_config FROM runs WHERE id=?", (run_id,)).fetchone()
        rate = json.loads(row[0]).get("rate_hz") if row and row[0] else None
        if isinstance(rate, int | float) and rate > 0:
            return 1e6 / rate
        t = [r[0] for r in self.conn.execute(
            "SELECT t_us FROM samples WHERE run_id=? ORDER BY rowid LIMIT 2001", (run_id,))]
        steps = sorted((b - a) % WRAP_US for a, b in itertools.pairwise(t))
        steps = [d for d in steps if d]
        return float(steps[len(steps) // 2]) if steps else None

    def holes(self, run_id: int, interrupted: bool = False) -> list[dict[str, Any]]:
        """Every hole in the run's time series, in order: an interval between consecutive
        samples (device clock, unwrapped) longer than 1.5 sample periods, with its cause
        (``overrun``: the device skipped slots; ``link``: frames lost on the way; ``resume``:
        the outage between an interrupted process and the one that resumed; ``clock``: the
        device clock restarted; ``delay`` otherwise), and for a run whose writer died a
        ``tail`` of unknown length (rows after its last commit)."""
        period = self._period_us(run_id)
        out: list[dict[str, Any]] = []
        if period is not None:
            resumes = [t for (t,) in self.conn.execute(
                "SELECT host_time FROM events WHERE run_id=? AND kind='resume'", (run_id,))]
            gaps = [(a % 65536, b % 65536) for a, b in self.conn.execute(
                "SELECT seq_from, seq_to FROM events WHERE run_id=? AND kind='gap'", (run_id,))]
            for seq, t, ht, bits, p_seq, p_t, p_ht in self.conn.execute(
                "SELECT seq, t_us, host_time, status_bits, p_seq, p_t, p_ht FROM ("
                " SELECT seq, t_us, host_time, status_bits, LAG(seq) OVER w AS p_seq,"
                " LAG(t_us) OVER w AS p_t, LAG(host_time) OVER w AS p_ht FROM samples"
                " WHERE run_id=? WINDOW w AS (ORDER BY rowid))"
                " WHERE p_t IS NOT NULL AND ((t_us - p_t) % 4294967296 + 4294967296)"
                " % 4294967296 > ?", (run_id, 1.5 * period)):
                dt = (t - p_t) % WRAP_US
                if dt >= WRAP_US // 2:
                    cause, duration = "clock", None
                else:
                    duration = dt / 1e6
                    first = (p_seq + 1) % 65536
                    if any(p_ht <= r <= ht for r in resumes):
                        cause = "resume"
                    elif bits & 0x20:
                        cause = "overrun"
                    elif any(a <= first <= b or (a > b and (first >= a or first <= b))
                             for a, b in gaps):
                        cause = "link"
                    else:
                        cause = "delay"
                out.append({"after_seq": p_seq, "before_seq": seq, "after_t_us": p_t,
                            "host_time": p_ht, "duration_s": duration, "cause": cause})
        status = self.conn.execute("SELECT exit_status FROM runs WHERE id=?",
                                   (run_id,)).fetchone()
        if interrupted or (status and status[0] == "interrupted"):
            last = self.conn.execute(
                "SELECT seq, t_us, host_time FROM samples WHERE run_id=? ORDER BY rowid DESC "
                "LIMIT 1", (run_id,)).fetchone()
            if last is not None:
                out.append({"after_seq": last[0], "before_seq": None, "after_t_us": last[1],
                            "host_time": last[2], "duration_s": None, "cause": "tail"})
        return out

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
