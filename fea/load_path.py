"""Piecewise-linear load paths: a load's value as a function of the solver's load factor t.

A path is a tuple of knots ``((t0, f0), (t1, f1), ...)`` with ``t0 = 0 < t1 < ... = 1``; the
load is ``f(t) * final value`` by linear interpolation. ``None`` is the default straight ramp
f(t) = t. Multi-stage loads (hold one cavity while another is swept, or pose a platform and
then inflate) are such paths, one per load.
"""

from __future__ import annotations

import itertools
import math

LoadPath = tuple[tuple[float, float], ...]


def scale(path: LoadPath | None, t: float) -> float:
    """f(t) of ``path`` (t itself for ``None``)."""
    if path is None:
        return t
    for (t0, f0), (t1, f1) in itertools.pairwise(path):
        if t <= t1:
            return f0 + (f1 - f0) * (t - t0) / (t1 - t0)
    return path[-1][1]


def check_path(path: LoadPath | None, field: str) -> None:
    """ValueError naming ``field`` unless ``path`` is None or valid knots (module doc)."""
    if path is None:
        return
    ok = len(path) >= 2 and all(len(k) == 2 and all(math.isfinite(v) for v in k) for k in path)
    ts = [k[0] for k in path] if ok else []
    if not ok or ts[0] != 0.0 or ts[-1] != 1.0 or any(b <= a for a, b in itertools.pairwise(ts)):
        raise ValueError(
            f"{field} = {path!r} is not allowed: knots (t, f) with t rising from 0 to 1")
