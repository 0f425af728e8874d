"""Bad rig inputs, refused before any work with exit 2 and one line naming the flag (issue 9
items 2, 13, 14, 15, 18, 19, 23), and the benchmark's JSON when it fails (item 17)."""

from __future__ import annotations

import hashlib
import json
import os
import sqlite3
import tempfile
from pathlib import Path

import pytest

from hardware.host.calibrate import fit_forces, parse_force_table
from hardware.processing.calibration import RigCalibration
from hardware.recorder import EventRow, RunDatabase, SampleRow
from validation.cli import run

EXAMPLES = Path(__file__).resolve().parents[2] / "hardware" / "examples"
NO_PORT = ["--port", "/nonexistent/tty"]  # reaching the port would be exit 2 too, later


def _refused(capsys, argv, match):
    code = run(argv)
    err = capsys.readouterr().err
    assert code == 2, (argv, err)
    assert match in err, (argv, err)
    assert "Traceback" not in err and err.count("\n") == 1, err


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _db(path: Path, runs: int = 1) -> int:
    with RunDatabase(path) as db:
        for _ in range(runs):
            run_id = db.create_run("single-sweep", {"max_kpa": 20}, rig_config={"rate_hz": 200})
            db.insert_samples(run_id, [
                SampleRow(100.0 + i * 0.005, i * 5000, i, 1, 2, 3, 100, 0, 0, 0, 0, 0, 9.8, 1,
                          2, 3, 0, 0) for i in range(2000)])
            db.finish_run(run_id, "success")
    return run_id


@pytest.mark.parametrize("value", ["nan", "-5", "1e12", "0"])
def test_calibrate_refuses_bad_straight_lengths(tmp_path, capsys, value):
    out = tmp_path / "cal.json"
    _refused(capsys, ["rig", "calibrate", *NO_PORT, "--straight-length-mm", value, "--out",
                      str(out)], "--straight-length-mm = ")
    assert not out.exists()
    # and the core refuses it too, naming its field
    with pytest.raises(ValueError, match="straight_length_mm = "):
        RigCalibration().with_rest_data([[0, 0, 0]] * 3, [[0, 0, 9.8]] * 3, [75.0] * 3,
                                        float(value))


def test_messages_name_the_flag_that_is_wrong(tmp_path, capsys):
    db = tmp_path / "r.db"
    _db(db)
    run_ = ["rig", "run", "blocked-force", *NO_PORT, "--db", str(db)]
    _refused(capsys, [*run_, "--group-sets", "1;;4"], "--group-sets = '1;;4' is not allowed")
    _refused(capsys, [*run_, "--group-sets", "1;1,4"], "--group-sets = '1;1,4' is not allowed")
    _refused(capsys, ["rig", "run", "step", *NO_PORT, "--db", str(db), "--groups", ""],
             "--groups = '' is not allowed")
    _refused(capsys, ["rig", "run", *NO_PORT, "--db", str(db), "--resume", "99"],
             "--resume = 99 is not allowed: runs in this database: [1]")
    _refused(capsys, ["rig", "run", *NO_PORT, "--db", str(db), "--resume", "-1"],
             "--resume = -1 is not allowed")
    bad_json = tmp_path / "cal.json"
    bad_json.write_text("{,}")
    _refused(capsys, ["rig", "run", "step", *NO_PORT, "--db", str(db), "--calibration",
                      str(bad_json)], f"--calibration = '{bad_json}' is not allowed: not valid "
             "JSON")
    _refused(capsys, ["rig", "run", "step", *NO_PORT, "--db", str(db), "--calibration",
                      str(tmp_path)], "is a directory")
    force = tmp_path / "force.csv"
    force.write_text("sensor,raw,load_n\n1,0,0\n1,abc,1.5\n")
    calibrate = ["rig", "calibrate", *NO_PORT, "--out", str(tmp_path / "c.json")]
    _refused(capsys, [*calibrate, "--force-csv", str(force)],
             f"--force-csv = '{force}' is not allowed: line 3: raw = 'abc' is not allowed: "
             "a number")
    latin = tmp_path / "latin.csv"
    latin.write_bytes("sensor,raw,load_n\n1,0,0\xff\n".encode("latin-1"))
    _refused(capsys, [*calibrate, "--force-csv", str(latin)], "not UTF-8 text")
    _refused(capsys, [*calibrate, "--force-csv", str(tmp_path)], "is a directory")
    _refused(capsys, ["rig", "simulate", "--port-file", str(tmp_path / "p.txt"),
                      "--response-table", str(latin)], "--response-table = ")
    _refused(capsys, ["rig", "simulate", "--port-file", str(tmp_path / "p.txt"), "--max-kpa",
                      "250"], "--max-kpa = 250.0 is not allowed")


def test_unwritable_outputs_are_refused_before_work_without_stray_files(tmp_path, capsys):
    db = tmp_path / "r.db"
    run_id = _db(db)
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    folder = tmp_path / "folder"
    folder.mkdir()
    before = set(os.listdir(tempfile.gettempdir()))
    _refused(capsys, ["rig", "calibrate", *NO_PORT, "--out", str(folder)], "--out = ")
    _refused(capsys, ["rig", "calibrate", *NO_PORT, "--out", str(a_file / "c.json")],
             "--out = ")
    _refused(capsys, ["rig", "export", "--db", str(db), "--run", str(run_id), "--csv",
                      str(folder)], "--csv = ")
    _refused(capsys, ["rig", "export", "--db", str(db), "--run", str(run_id), "--csv",
                      str(tmp_path / "s.csv"), "--events-csv", str(a_file / "e.csv")],
             "--events-csv = ")
    _refused(capsys, ["rig", "simulate", "--port-file", str(folder)], "--port-file = ")
    _refused(capsys, ["rig", "simulate", "--port-file", str(a_file / "p.txt")],
             "--port-file = ")
    _refused(capsys, ["rig", "run", "step", *NO_PORT, "--db", str(folder)], "--db = ")
    assert sorted(os.listdir(tmp_path)) == ["file.txt", "folder", "r.db"]
    assert not list(folder.iterdir())
    stray = {n for n in set(os.listdir(tempfile.gettempdir())) - before
             if n.startswith("pasoro-sim-")}
    assert stray == set()


def test_foreign_runs_table_is_refused_and_left_unchanged(tmp_path, capsys):
    foreign = tmp_path / "o.db"
    with sqlite3.connect(foreign) as c:
        c.execute("create table runs(id integer primary key, foo text)")
    digest = _digest(foreign)
    for argv in (["rig", "runs", "--db", str(foreign)],
                 ["rig", "export", "--db", str(foreign), "--run", "1", "--csv",
                  str(tmp_path / "x.csv")],
                 ["rig", "run", "step", *NO_PORT, "--db", str(foreign)]):
        _refused(capsys, argv, f"--db = {foreign} is not allowed: it holds tables ['runs']")
    assert _digest(foreign) == digest  # no pasoro tables added, still not WAL
    with sqlite3.connect(foreign) as c:
        assert c.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    assert sorted(os.listdir(tmp_path)) == ["o.db"]


def test_corrupted_database_is_refused_for_writing(tmp_path, capsys):
    db = tmp_path / "real.db"
    _db(db, runs=3)
    with sqlite3.connect(db) as c:
        c.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    size = db.stat().st_size
    assert size > 80_000
    with open(db, "r+b") as fh:  # 20 kB of garbage in the middle, as in the report
        fh.seek(size // 2 - 10_000)
        fh.write(os.urandom(20_000))
    digest = _digest(db)
    _refused(capsys, ["rig", "run", "step", *NO_PORT, "--db", str(db)],
             f"--db = {db} is not allowed: it is damaged")
    assert _digest(db) == digest


def test_runs_and_export_open_read_only(tmp_path, capsys):
    db = tmp_path / "archive.db"
    run_id = _db(db)
    digest, files_before = _digest(db), sorted(os.listdir(tmp_path))
    out = tmp_path / "out"
    out.mkdir()
    assert run(["rig", "runs", "--db", str(db), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["runs"][0]["samples"] == 2000
    assert run(["rig", "export", "--db", str(db), "--run", str(run_id), "--csv",
                str(out / "s.csv"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["samples"] == 2000
    # nothing written beside the archive: no -wal/-shm, no stale-run marking, same bytes
    assert _digest(db) == digest
    assert sorted(os.listdir(tmp_path)) == sorted([*files_before, "out"])
    # a read-only file (as on a read-only mount) opens too
    db.chmod(0o444)
    try:
        with RunDatabase(db, readonly=True) as d:
            assert d.list_runs()[0].samples == 2000
    finally:
        db.chmod(0o644)


def test_example_inputs_ship_and_load():
    cal = RigCalibration.from_json((EXAMPLES / "cal.json").read_text())
    forces = fit_forces(parse_force_table((EXAMPLES / "loads.csv").read_text()), 2)
    # cal.json holds the fits of loads.csv (degree 2), as `rig calibrate --force-csv` writes
    for fitted, stored in zip(forces, cal.force, strict=True):
        assert stored is not None
        assert fitted.to_dict()["coefficients"] == pytest.approx(stored.to_dict()["coefficients"])
    # and the fit reproduces its table within the sensors' scatter
    rows = parse_force_table((EXAMPLES / "loads.csv").read_text())
    for sensor, fit in zip((1, 2, 3), forces, strict=True):
        for raw, load in rows[sensor]:
            assert float(fit.apply(raw)) == pytest.approx(load, abs=0.1)


def test_bench_prints_its_json_with_the_failure(monkeypatch, capsys):
    from hardware import benchmark
    from hardware.host.errors import LinkLostError

    def fail(rig, n, warmup=20):
        raise LinkLostError("no ACK for SetPressure after 20 tries (0.25 s each)")

    monkeypatch.setattr(benchmark, "_round_trips", fail)
    assert run(["rig", "bench", "--seconds", "1", "--json", "--no-progress"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] is False and "no ACK for SetPressure" in out["error"]
    assert out["stream_pty"]["samples"] > 100  # the stream result is kept


def test_holes_are_counted_and_listed_whatever_their_cause(tmp_path, capsys):
    """Item 8: at 200 Hz (5 ms), an overrun of 253 ms, a link gap of 3 frames, the outage
    before a resume (1.5 s) and the lost tail of a killed writer each count as a hole."""
    db = tmp_path / "h.db"
    t, seq, rows = 0, 0, []

    def add(n, status=0):
        nonlocal t, seq
        for k in range(n):
            rows.append(SampleRow(1000.0 + t / 1e6, t % (1 << 32), seq % 65536, 0, 0, 0, 80,
                                  0, 0, 0, 0, 0, 9.8, 1, 1, 1, 0, status if k == 0 else 0))
            t += 5000
            seq += 1

    t = (1 << 32) - 50_000  # the device clock wraps inside the run: not a hole
    add(100)
    t += 253_000 - 5000  # the device skipped slots: the next SAMPLE has the OVERRUN bit
    add(100, status=0x20)
    t += 3 * 5000  # three frames lost on the link (a gap event names them)
    gap_from = seq
    seq += 3
    add(100)
    t += 1_500_000 - 5000  # killed, resumed 1.5 s later
    resume_time = 1000.0 + (t - 1000) / 1e6
    add(100)
    with RunDatabase(db) as d:
        run_id = d.create_run("step", {}, rig_config={"rate_hz": 200})
        d.insert_samples(run_id, rows)
        d.insert_events(run_id, [EventRow(1000.0, "gap", {"lost": 3}, gap_from, gap_from + 2),
                                 EventRow(resume_time, "resume", {"completed_points": [0]})])
        d.finish_run(run_id, "success")
        other = d.create_run("step", {}, rig_config={"rate_hz": 200})
        d.insert_samples(other, rows[:50])
        d.conn.execute("UPDATE runs SET writer_pid=999999999 WHERE id=?", (other,))
    assert run(["rig", "runs", "--db", str(db), "--json"]) == 0
    listed = {r["id"]: r for r in json.loads(capsys.readouterr().out)["runs"]}
    assert listed[run_id]["holes"] == 3
    assert listed[run_id]["hole_s"] == pytest.approx(0.253 + 0.020 + 1.5)
    assert listed[other]["exit_status"] == "interrupted" and listed[other]["holes"] == 1
    assert run(["rig", "export", "--db", str(db), "--run", str(run_id), "--csv",
                str(tmp_path / "s.csv"), "--json"]) == 0
    holes = json.loads(capsys.readouterr().out)["holes"]
    assert [h["cause"] for h in holes] == ["overrun", "link", "resume"]
    assert [round(h["duration_s"], 6) for h in holes] == [0.253, 0.02, 1.5]
