"""Step-response metrics of a recorded signal (the ``step`` protocol).

For a step from ``y0`` to ``y1`` starting at ``t = 0``: the 10-90 % rise time, the time
after which the signal stays within ``band`` (default 2 %) of the step, and the overshoot
in percent of the step. Linear interpolation between samples; a first-order lag of time
constant tau gives rise time tau ln 9 and 2 % settling time tau ln 50 (tested).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def _crossing(t: np.ndarray, u: np.ndarray, level: float) -> float:
    """First time the normalised response ``u`` reaches ``level`` (interpolated)."""
    above = np.nonzero(u >= level)[0]
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - u[i - 1]) * (t[i] - t[i - 1]) / (u[i] - u[i - 1]))


def step_metrics(t_s: ArrayLike, y: ArrayLike, y0: float, y1: float,
                 band: float = 0.02) -> dict[str, float]:
    """Rise time (s), settling time (s) and overshoot (%) of ``y(t)`` for a step y0 -> y1."""
    t = np.asarray(t_s, dtype=float)
    v = np.asarray(y, dtype=float)
    ok = np.isfinite(t) & np.isfinite(v)
    t, v = t[ok], v[ok]
    if t.size < 3:
        raise ValueError(f"step samples = {t.size} is not allowed: need >= 3 finite samples")
    if y1 == y0:
        raise ValueError(f"step y0 = y1 = {y0} is not allowed: the step must be nonzero")
    u = (v - y0) / (y1 - y0)  # 0 -> 1 whatever the direction of the step
    outside = np.nonzero(np.abs(u - 1.0) > band)[0]
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == u.size - 1:
        settling = math.nan  # not settled by the end of the record
    else:
        settling = float(t[outside[-1] + 1])
    return {
        "rise_time_s": _crossing(t, u, 0.9) - _crossing(t, u, 0.1),
        "settling_time_s": settling,
        "overshoot_percent": max(0.0, float(u.max()) - 1.0) * 100.0,
        "final_value": float(np.mean(v[-max(1, v.size // 10):])),
    }
