"""Benchmark: vectorized forward and inverse chains against a plain Python loop.

Run by ``pasoro model bench [--size N] [--json]``; figures and their machine are in
docs/model.md. Both chains are elementwise numpy (ufuncs, no BLAS/LAPACK), which numpy runs on
one thread whatever OPENBLAS/OMP settings say; the report includes CPU time / wall time to
show it. The peer, measured in the same run, is a Python loop calling the same public
functions on one pose at a time; it runs on a smaller sample and is scaled per pose.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from model.chain import forward, inverse
from model.parameters import DEFAULT_PARAMETERS, KPA_PER_MPA

#: Sizes the benchmark accepts (poses per vectorized run).
MIN_SIZE, MAX_SIZE = 10_000, 20_000_000


def _timed(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Best wall time and its CPU time over ``repeats`` runs (s)."""
    best = (float("inf"), 0.0)
    for _ in range(repeats):
        wall0, cpu0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        if wall < best[0]:
            best = (wall, cpu)
    return best


def run(size: int = 1_000_000, loop_size: int = 2_000, repeats: int = 3, seed: int = 0,
        progress: Callable[..., None] | None = None) -> dict:
    """Measure poses/s of both chains, vectorized and looped; return a JSON-ready dict.

    ``progress(stage, done, total, info)`` is called after each of the four timed runs.
    """
    if isinstance(size, bool) or not (isinstance(size, int) and MIN_SIZE <= size <= MAX_SIZE):
        raise ValueError(f"size = {size!r} is not allowed: integer in [{MIN_SIZE}, {MAX_SIZE}]")
    rng = np.random.default_rng(seed)
    law = DEFAULT_PARAMETERS.law
    pressures = rng.uniform(law.min_pressure_mpa, law.max_pressure_mpa, (size, 3))
    fwd = forward(pressures)
    theta, alpha, length = fwd.theta_rad, fwd.alpha_rad, fwd.length_mm
    small = slice(0, min(loop_size, size))

    def loop_forward() -> None:
        for p in pressures[small]:
            forward(p)

    def loop_inverse() -> None:
        for t, a, s in zip(theta[small], alpha[small], length[small], strict=True):
            inverse(t, a, s)

    n_loop = pressures[small].shape[0]
    rows: dict = {}
    for k, (name, vector, loop) in enumerate((
        ("forward", lambda: forward(pressures), loop_forward),
        ("inverse", lambda: inverse(theta, alpha, length), loop_inverse),
    )):
        wall, cpu = _timed(vector, repeats)
        if progress is not None:
            progress("bench", 2 * k + 1, 4, f"{name} vectorized")
        loop_wall, _ = _timed(loop, 1)
        if progress is not None:
            progress("bench", 2 * k + 2, 4, f"{name} loop")
        rate, loop_rate = size / wall, n_loop / loop_wall
        rows[name] = {
            "poses": size,
            "repeats": repeats,
            "seconds": wall,
            "poses_per_s": rate,
            "cpu_over_wall": cpu / wall,
            "loop_poses": n_loop,
            "loop_seconds": loop_wall,
            "loop_poses_per_s": loop_rate,
            "speedup_vs_loop": rate / loop_rate,
        }
    check = inverse(theta, alpha, length)
    error_kpa = np.abs(check.pressures_mpa - pressures) * KPA_PER_MPA
    rows["round_trip_max_error_kpa"] = float(np.nanmax(error_kpa))
    # The law is flat at its top (see docs/model.md): round trips are exact to 1e-9 below.
    below = pressures * KPA_PER_MPA <= 66.0
    rows["round_trip_max_error_kpa_below_66"] = float(np.nanmax(error_kpa[below]))
    rows["targets"] = {"forward_poses_per_s": 1_000_000, "inverse_poses_per_s": 200_000}
    return rows


def table(result: dict) -> str:
    """Human-readable table of :func:`run`'s result."""
    lines = [
        f"{'chain':8} {'poses':>9} {'vector poses/s':>15} {'cpu/wall':>9} "
        f"{'loop poses/s':>13} {'speedup':>8}"
    ]
    for name in ("forward", "inverse"):
        r = result[name]
        lines.append(
            f"{name:8} {r['poses']:>9} {r['poses_per_s']:>15,.0f} {r['cpu_over_wall']:>9.2f} "
            f"{r['loop_poses_per_s']:>13,.0f} {r['speedup_vs_loop']:>7.0f}x"
        )
    lines.append(
        f"round trip max |P - P'| = {result['round_trip_max_error_kpa']:.2e} kPa "
        f"({result['round_trip_max_error_kpa_below_66']:.2e} kPa for P <= 66 kPa)"
    )
    return "\n".join(lines)
