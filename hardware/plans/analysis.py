"""Post-run analysis read back from the run database: the ``step`` protocol's responses."""

from __future__ import annotations

import itertools

import numpy as np

from hardware.processing.step import step_metrics
from hardware.recorder.database import RunDatabase

WRAP_US = 1 << 32
_CHANNEL_COLUMNS = ("p1_kpa", "p2_kpa", "p3_kpa")


def unwrap_us(t_us: np.ndarray) -> np.ndarray:
    """A u32 microsecond clock series (wrapping every 2^32 us) as a monotonic int64 series,
    valid while consecutive values are less than 2^31 us (35.8 min) apart."""
    t = np.asarray(t_us, dtype=np.int64)
    if t.size == 0:
        return t
    steps = (np.diff(t) + WRAP_US // 2) % WRAP_US - WRAP_US // 2
    return t[0] + np.concatenate(([0], np.cumsum(steps)))


def step_response(db: RunDatabase, run_id: int) -> list[dict]:
    """Rise/settling time and overshoot of each step of a ``step`` run.

    For every completed point after the first, the commanded channels' measured pressure
    and the bending angle alpha, on the device clock from when the device applied the
    point's set-point (``start_t_us`` of its ``point_done`` event). A point that restarted
    (the device vented during a dwell) carries samples of its earlier attempts: only those
    taken from the final attempt's start on count. The step's end values are the previous
    and this point's settled means (pressures: the set-points).
    """
    done = sorted((e["detail"] for e in db.events(run_id, "point_done")),
                  key=lambda d: d["point"])
    out = []
    for prev, cur in itertools.pairwise(done):
        if cur["point"] != prev["point"] + 1:
            continue  # resumed across a gap: no clean step
        rows = db.conn.execute(
            "SELECT t_us, p1_kpa, p2_kpa, p3_kpa, alpha_deg FROM samples "
            "WHERE run_id=? AND point=? ORDER BY rowid", (run_id, cur["point"])).fetchall()
        if len(rows) < 3:
            continue
        data = np.array(rows, dtype=float)
        t64 = unwrap_us(data[:, 0].astype(np.int64))
        # the start, unwrapped next to the last sample (the final attempt is the latest)
        start = int(cur["start_t_us"])
        last = int(rows[-1][0])
        start64 = t64[-1] - ((last - start + WRAP_US // 2) % WRAP_US - WRAP_US // 2)
        keep = t64 >= start64
        if keep.sum() < 3:
            continue
        data, t = data[keep], (t64[keep] - start64) / 1e6
        entry: dict = {"point": cur["point"], "from_kpa": prev["targets_kpa"],
                       "to_kpa": cur["targets_kpa"]}
        for ch, name in enumerate(_CHANNEL_COLUMNS):
            y0, y1 = prev["targets_kpa"][ch], cur["targets_kpa"][ch]
            if y0 != y1:
                entry[name] = step_metrics(t, data[:, 1 + ch], y0, y1)
        a0, a1 = prev.get("alpha_deg"), cur.get("alpha_deg")
        if a0 is not None and a1 is not None and abs(a1 - a0) > 0.5:
            entry["alpha_deg"] = step_metrics(t, data[:, 4], a0, a1)
        out.append(entry)
    return out
