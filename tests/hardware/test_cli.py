"""``pasoro rig runs|export|run`` argument handling (the simulator end-to-end is elsewhere)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from hardware.recorder import EventRow, RunDatabase, SampleRow
from validation.cli import run


def _db_with_one_run(path):
    with RunDatabase(path) as db:
        run_id = db.create_run("single-sweep", {"max_kpa": 20}, note="bench A")
        db.insert_samples(run_id, [
            SampleRow(100.0 + i, i * 5000, i, 1, 2, 3, 100, 0, 0, 0, 0, 0, 9.8, 1, 2, 3, 0, 0)
            for i in range(4)
        ])
        db.insert_events(run_id, [EventRow(101.5, "gap", {"lost": 2}, 2, 3)])
        db.finish_run(run_id, "success")
    return run_id


def test_runs_and_export_json(tmp_path, capsys):
    db = tmp_path / "r.db"
    run_id = _db_with_one_run(db)
    assert run(["rig", "runs", "--db", str(db), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (entry,) = out["runs"]
    assert {k: entry[k] for k in ("id", "protocol", "exit_status", "samples", "gaps")} == {
        "id": run_id, "protocol": "single-sweep", "exit_status": "success", "samples": 4,
        "gaps": 1}
    assert entry["frames_lost"] == 2
    csv_path, ev_path = tmp_path / "s.csv", tmp_path / "e.csv"
    assert run(["rig", "export", "--db", str(db), "--run", str(run_id), "--csv", str(csv_path),
                "--events-csv", str(ev_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["samples"] == 4 and out["events"] == 1
    assert out["metadata"]["note"] == "bench A"
    with open(csv_path) as fh:
        assert [int(r["seq"]) for r in csv.DictReader(fh)] == [0, 1, 2, 3]


def test_bad_inputs_exit_2_with_one_line(tmp_path, capsys):
    db = tmp_path / "r.db"
    _db_with_one_run(db)
    not_db = tmp_path / "notes.db"
    not_db.write_text("operator notes, not an SQLite database\n" * 20)
    no_port = str(tmp_path / "no-port.txt")  # connecting first would fail with exit 1
    cases = [
        (["rig", "runs", "--db", str(not_db)], f"--db = {not_db} is not allowed"),
        (["rig", "export", "--db", str(not_db), "--run", "1", "--csv", "x.csv"],
         f"--db = {not_db} is not allowed"),
        (["rig", "run", "step", "--port-file", no_port, "--db", "/nonexistent/dir/x.db"],
         "--db = /nonexistent/dir/x.db is not allowed"),
        (["rig", "run", "step", "--port-file", no_port, "--db", str(not_db)],
         f"--db = {not_db} is not allowed"),
        (["rig", "runs", "--db", str(tmp_path / "none.db")], "--db = "),
        (["rig", "export", "--db", str(db), "--run", "9", "--csv", "x.csv"], "--run = 9"),
        (["rig", "run", "step", "--db", str(db)], "--port = None"),
        (["rig", "run", "step", "--port", "loop://", "--db", str(db), "--dwell-s", "0"],
         "--dwell-s = 0.0"),
        (["rig", "run", "single-sweep", "--port", "loop://", "--db", str(db), "--groups",
          "1,x"], "--groups = '1,x'"),
        (["rig", "run", "--port", "loop://", "--db", str(db)], "PROTOCOL = None"),
        (["rig", "run", "step", "--port", "loop://", "--db", str(db), "--reconnect-attempts",
          "-1"], "--reconnect-attempts = -1 is not allowed"),
        (["rig", "run", "--port", "loop://", "--db", str(db), "--resume", "1"],
         "--resume = 1 is not allowed: that run already succeeded"),
    ]
    for argv, match in cases:
        assert run(argv) == 2, argv
        err = capsys.readouterr().err
        assert match in err, (argv, err)
        assert "Traceback" not in err and err.count("\n") == 1
    assert not_db.read_text().startswith("operator notes")  # left as it was


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_bad_ports_are_refused_before_any_run_is_recorded(tmp_path, capsys):
    """Issue 9 item 16: every kind of bad port exits 2 naming its flag; the database gets no
    run (it is not even created)."""
    nowhere = tmp_path / "nowhere.txt"
    nowhere.write_text(str(tmp_path / "no-such-pty") + "\n")
    empty = tmp_path / "empty.txt"
    empty.write_text("")
    cases = [
        (["--port-file", str(nowhere)], "--port-file = "),
        (["--port-file", str(tmp_path / "missing.txt")], "no such file"),
        (["--port-file", str(empty)], "the file is empty"),
        (["--port", "/dev/null"], "--port = '/dev/null' is not allowed"),
        (["--port", f"socket://127.0.0.1:{_free_port()}"], "--port = 'socket://"),
        (["--port", "bogus://x"], "--port = 'bogus://x' is not allowed"),
        (["--port", "/nonexistent/tty"], "--port = '/nonexistent/tty' is not allowed"),
    ]
    db = tmp_path / "r.db"
    for port_args, match in cases:
        code = run(["rig", "run", "step", *port_args, "--db", str(db), "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2, (port_args, err)
        assert match in err and err.count("\n") == 1, (port_args, err)
        assert not db.exists() or RunDatabase(db).list_runs() == []


def test_subprocess_runs_json(tmp_path):
    db = tmp_path / "r.db"
    _db_with_one_run(db)
    proc = subprocess.run([sys.executable, "-m", "validation.cli", "rig", "runs", "--db",
                           str(db), "--json"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["runs"][0]["samples"] == 4


def test_bench_smoke_one_second_at_1khz(capsys):
    """The benchmark's own path, short: 1 s at 1 kHz over the pty, no frame lost."""
    assert run(["rig", "bench", "--seconds", "1", "--round-trips", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    stream = out["stream_pty"]
    assert stream["frames_lost"] == 0 and out["zero_lost_frames"]
    # the rate on the device's clock (a loaded host receives in bursts, so its wall-clock
    # arrival rate says little): 1 kHz unless the simulator itself skipped slots
    assert stream["rate_device_hz"] == pytest.approx(1000, rel=0.02) or \
        stream["device_overruns"] > 0
    assert out["set_pressure_ack_pty"]["n"] == 10 and out["set_pressure_ack_tcp"]["n"] == 10
    assert run(["rig", "bench", "--seconds", "0.5"]) == 2
    assert "--seconds = 0.5 is not allowed" in capsys.readouterr().err
