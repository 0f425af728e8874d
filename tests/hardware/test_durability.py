"""kill -9 durability: a REAL recording subprocess, a REAL SIGKILL.

The child produces samples at 1 kHz, hands each to the recorder and then prints its sequence
number and host time. After the kill we know the last sample the child had produced. The
database must pass ``PRAGMA integrity_check``, hold a contiguous prefix 0..S of the samples,
and lose at most the samples of the last 200 ms. The writer commits every 0.05 s (its default),
so the 200 ms bound leaves 150 ms for the commit thread being scheduled late on a loaded 2-core
box (at load average 5.5, a 0.1 s interval once lost 235 ms).
"""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

from hardware.recorder import RunDatabase

CHILD = r"""
import sys, time
from hardware.recorder import RunDatabase, SampleRow, SampleWriter
path = sys.argv[1]
db = RunDatabase(path)
run = db.create_run("durability", {"rate_hz": 1000})
writer = SampleWriter(path, run)  # the default commit interval
print("run", run, flush=True)
t0 = time.perf_counter()
seq = 0
while True:
    target = t0 + seq / 1000.0
    while time.perf_counter() < target:
        time.sleep(0.0002)
    now = time.time()
    writer.add_sample(SampleRow(now, seq * 1000, seq & 0xFFFF, 1.0, 2.0, 3.0, 100.0,
                                0.0, 0.0, 0.0, 0.0, 0.0, 9.81, 1, 2, 3, 0, 0))
    sys.stdout.write(f"{seq} {now!r}\n")  # one write: a kill never splits a line
    sys.stdout.flush()
    seq += 1
"""


def test_kill_9_loses_at_most_200_ms_and_never_corrupts(tmp_path):
    path = tmp_path / "runs.db"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE, text=True, env=env
    )
    produced: dict[int, float] = {}
    try:
        first = child.stdout.readline().split()
        assert first[0] == "run", first
        run = int(first[1])
        deadline = time.monotonic() + 30
        while len(produced) < 1500 and time.monotonic() < deadline:
            seq, t = child.stdout.readline().split()
            produced[int(seq)] = float(t)
        with RunDatabase(path) as reader:  # a reader meanwhile must not mark a live run stale
            assert reader.run(run)["exit_status"] == "running"
        os.kill(child.pid, signal.SIGKILL)
        # lines written before the kill are still in the pipe
        for line in child.stdout:
            fields = line.split()
            if line.endswith("\n") and len(fields) == 2:  # not a line cut by the kill
                produced[int(fields[0])] = float(fields[1])
    finally:
        child.kill()
        child.wait()  # reap: a zombie's PID still looks alive to os.kill(pid, 0)
    assert child.returncode == -signal.SIGKILL
    assert len(produced) >= 1500

    raw = sqlite3.connect(path)
    assert raw.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    seqs = [s for (s,) in raw.execute("SELECT seq FROM samples WHERE run_id=? ORDER BY rowid",
                                      (run,))]
    raw.close()
    assert seqs == list(range(len(seqs))), "committed samples are not a contiguous prefix"
    last_produced = max(produced)
    last_kept = seqs[-1]
    lost_s = produced[last_produced] - produced[last_kept]
    print(f"kill -9: produced {last_produced + 1}, kept {last_kept + 1}, "
          f"lost {lost_s * 1e3:.0f} ms")
    assert lost_s <= 0.2, f"lost {lost_s * 1e3:.0f} ms of samples ({last_produced - last_kept})"

    with RunDatabase(path) as db:
        summary = db.list_runs()[0]
        assert summary.exit_status == "interrupted"
        assert summary.samples == len(seqs)
