"""The results table of a study: SQLite, one row per design point, keyed by its input hash.

Every finished point is committed at once (WAL mode), so ``kill -9`` of a study loses only the
points in flight, and a re-run skips the points already ``done``. A failed point is a row
with ``status = 'failed'`` and its reason; a re-run tries it again.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path
from typing import Any

SCHEMA_VERSION = 1
_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS points (
    key TEXT PRIMARY KEY,
    point_index INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('done', 'failed')),
    params TEXT NOT NULL,
    metrics TEXT,
    error TEXT,
    wall_s REAL,
    worker TEXT,
    finished_unix REAL NOT NULL
);
"""


class StudyStore:
    """Open (or create) the table at ``path``; refuses a file that is not a study table."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        fresh = not self.path.exists()
        self._db = sqlite3.connect(self.path, timeout=30.0)
        try:
            if not fresh:
                self._check_existing()
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.executescript(_SCHEMA)
            self._db.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)",
                             (str(SCHEMA_VERSION),))
            self._db.commit()
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise ValueError(f"{str(self.path)!r} is not a study results table: {exc}") from None

    def _check_existing(self) -> None:
        tables = {r[0] for r in self._db.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}
        if tables and not {"meta", "points"} <= tables:
            raise sqlite3.DatabaseError(f"it has the tables {sorted(tables)}")
        if "meta" in tables:
            row = self._db.execute(
                "SELECT value FROM meta WHERE name = 'schema_version'").fetchone()
            if row is None or int(row[0]) != SCHEMA_VERSION:
                raise sqlite3.DatabaseError(f"schema version {row and row[0]}, this pasoro "
                                            f"writes {SCHEMA_VERSION}")

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> StudyStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def done_keys(self) -> set[str]:
        return {r[0] for r in self._db.execute("SELECT key FROM points WHERE status = 'done'")}

    def record(self, key: str, index: int, params: dict[str, Any], status: str,
               metrics: dict[str, Any] | None, error: str | None, wall_s: float | None,
               worker: str | None) -> None:
        """Write one finished point (replacing an earlier failed attempt) and commit."""
        self._db.execute(
            "INSERT OR REPLACE INTO points VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (key, index, status, json.dumps(params, sort_keys=True),
             None if metrics is None else json.dumps(metrics), error, wall_s, worker,
             time.time()),
        )
        self._db.commit()

    def rows(self) -> list[dict[str, Any]]:
        """Every recorded point, in design order."""
        out = []
        for key, index, status, params, metrics, error, wall_s, worker, _ in self._db.execute(
                "SELECT * FROM points ORDER BY point_index"):
            out.append({"key": key, "index": index, "status": status,
                        "params": json.loads(params),
                        "metrics": json.loads(metrics) if metrics else {},
                        "error": error, "wall_s": wall_s, "worker": worker})
        return out


def flat_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One flat record per point: ``key, index, status, <param keys>, <metric names>, error``."""
    flat = []
    for row in rows:
        record = {"key": row["key"], "index": row["index"], "status": row["status"]}
        record.update(row["params"])
        record.update({k: v for k, v in row["metrics"].items() if not isinstance(v, dict | list)})
        record.update({"error": row["error"], "wall_s": row["wall_s"], "worker": row["worker"]})
        flat.append(record)
    return flat


def write_parquet(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """The table as Parquet (pyarrow), one column per parameter and scalar metric."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    records = flat_rows(rows)
    columns: dict[str, list[Any]] = {}
    for record in records:
        for name in record:
            columns.setdefault(name, [])
    for record in records:
        for name, values in columns.items():
            values.append(record.get(name))
    table = pa.table({name: pa.array(values) for name, values in columns.items()})
    pq.write_table(table, str(path))
    return Path(path)
