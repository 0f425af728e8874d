"""Durable run database: SQLite in WAL mode, batched writer, CSV export.

``RunDatabase`` owns the schema and run metadata; ``SampleWriter`` batches sample and event
rows on a background thread and commits at least every ``commit_interval_s`` (default
0.05 s, a quarter of the 200 ms the issue allows, so scheduling delays on a loaded machine
stay inside the budget).
"""

from hardware.recorder.database import (
    EXIT_STATUSES,
    SCHEMA_VERSION,
    DatabaseRefusedError,
    RunDatabase,
    RunSummary,
)
from hardware.recorder.rows import SAMPLE_COLUMNS, EventRow, SampleRow
from hardware.recorder.writer import SampleWriter

__all__ = [
    "EXIT_STATUSES",
    "SAMPLE_COLUMNS",
    "SCHEMA_VERSION",
    "DatabaseRefusedError",
    "EventRow",
    "RunDatabase",
    "RunSummary",
    "SampleRow",
    "SampleWriter",
]
