"""Recorder: schema, WAL mode, batching cadence, listing, export, stale-run recovery."""

from __future__ import annotations

import csv
import os
import sqlite3
import subprocess
import sys
import time

import pytest

from hardware.recorder import SAMPLE_COLUMNS, EventRow, RunDatabase, SampleRow, SampleWriter


def make_sample(seq: int, t: float | None = None, **kw) -> SampleRow:
    base = dict(
        host_time=time.time() if t is None else t, t_us=seq * 1000, seq=seq,
        p1_kpa=1.0, p2_kpa=2.0, p3_kpa=3.0, distance_mm=100.0,
        gyro_x_dps=0.1, gyro_y_dps=0.2, gyro_z_dps=0.3,
        accel_x_ms2=0.0, accel_y_ms2=0.0, accel_z_ms2=9.81,
        force1_raw=10, force2_raw=20, force3_raw=30, valve_bits=7, status_bits=0,
    )
    base.update(kw)
    return SampleRow(**base)


def test_wal_mode_and_schema_version(tmp_path):
    path = tmp_path / "runs.db"
    with RunDatabase(path) as db:
        run = db.create_run("step", {"max_kpa": 30})
        assert run == 1
    raw = sqlite3.connect(path)
    assert raw.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert raw.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()[0] == "1"
    raw.execute("UPDATE meta SET value='99' WHERE key='schema_version'")
    raw.commit()
    raw.close()
    with pytest.raises(ValueError, match="schema_version = 99"):
        RunDatabase(path)


def test_writer_commits_within_interval_while_producer_keeps_going(tmp_path):
    """A second connection sees rows no later than commit_interval_s + one commit later."""
    path = tmp_path / "runs.db"
    db = RunDatabase(path)
    run = db.create_run("single-sweep", {})
    writer = SampleWriter(path, run, commit_interval_s=0.05)
    reader = sqlite3.connect(path)
    t_add = time.monotonic()
    writer.add_sample(make_sample(0))
    while reader.execute("SELECT COUNT(*) FROM samples").fetchone()[0] == 0:
        assert time.monotonic() - t_add < 0.5, "row not committed within 0.5 s"
        time.sleep(0.002)
    visible_after = time.monotonic() - t_add
    assert visible_after <= 0.2
    for seq in range(1, 500):
        writer.add_sample(make_sample(seq))
    writer.add_event(EventRow(time.time(), "gap", {"n": 3}, seq_from=500, seq_to=502))
    writer.flush()
    assert reader.execute("SELECT COUNT(*) FROM samples").fetchone()[0] == 500
    writer.close()
    assert writer.commits >= 2
    summary = db.list_runs()[0]
    assert (summary.samples, summary.gaps, summary.frames_lost) == (500, 1, 3)
    assert summary.exit_status == "running"
    db.finish_run(run, "success")
    assert db.list_runs()[0].exit_status == "success"


def test_export_csv_round_trip(tmp_path):
    path = tmp_path / "runs.db"
    db = RunDatabase(path)
    run = db.create_run("step", {})
    rows = [make_sample(i, t=1000.0 + i, alpha_deg=i * 0.5, point=i // 2) for i in range(6)]
    db.insert_samples(run, rows)
    out = tmp_path / "run.csv"
    assert db.export_csv(run, out) == 6
    with open(out) as fh:
        data = list(csv.DictReader(fh))
    assert tuple(data[0].keys()) == SAMPLE_COLUMNS
    assert [int(r["seq"]) for r in data] == list(range(6))
    assert float(data[5]["alpha_deg"]) == 2.5
    assert float(data[3]["host_time"]) == 1003.0
    assert data[0]["force1_n"] == ""  # no calibration -> empty, not 0
    with pytest.raises(ValueError, match="run = 7"):
        db.export_csv(7, out)


def test_stale_run_of_dead_process_is_marked_interrupted(tmp_path):
    path = tmp_path / "runs.db"
    code = (
        "import sys; from hardware.recorder import RunDatabase;"
        f"db = RunDatabase({str(path)!r}); print(db.create_run('step', {{}}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    run = int(out.stdout)
    # the child closed without finishing the run: it is gone, so the run is stale
    with RunDatabase(path) as db:
        meta = db.run(run)
        assert meta["exit_status"] == "interrupted"
        assert "ended without closing" in meta["exit_detail"]
        db.claim_run(run)
        assert db.run(run)["exit_status"] == "running"
        assert db.run(run)["writer_pid"] == os.getpid()
    # our own live run is not touched by another open
    with RunDatabase(path) as db:
        assert db.run(run)["exit_status"] == "running"


def test_bad_inputs_name_the_parameter(tmp_path):
    path = tmp_path / "runs.db"
    with pytest.raises(ValueError, match="synchronous = 'OFF'"):
        RunDatabase(path, synchronous="OFF")
    db = RunDatabase(path)
    run = db.create_run("step", {})
    with pytest.raises(ValueError, match=r"commit_interval_s = 0\.5"):
        SampleWriter(path, run, commit_interval_s=0.5)
    with pytest.raises(ValueError, match="exit_status = 'maybe'"):
        db.finish_run(run, "maybe")
    with pytest.raises(ValueError, match="event kind = 'oops'"):
        EventRow(0.0, "oops", {})
