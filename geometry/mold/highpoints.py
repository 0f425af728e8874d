"""Where air gets trapped while pouring: local maxima of a region's ceiling in (r, z).

The silicone region of an axisymmetric cast is the inside of the outer polygon minus the
inside of the cavity polygons. A *ceiling high point* is a boundary run (one vertex or a flat
run of vertices at equal z) with the region directly below it, nothing of the region directly
above it, and lower boundary on both sides: poured liquid rising there traps the air unless a
vent leaves from it. Units: mm.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HighPoint:
    """A ring (or disc) of ceiling high points at ``z_mm``, radii ``r_lo_mm`` .. ``r_hi_mm``."""

    r_lo_mm: float
    r_hi_mm: float
    z_mm: float


def point_in_polygon(r: float, z: float, polygon: np.ndarray) -> bool:
    """Even-odd ray test of the point (r, z) against a closed polygon."""
    p = np.asarray(polygon, dtype=float)
    r0, z0 = p[:, 0], p[:, 1]
    r1, z1 = np.roll(r0, -1), np.roll(z0, -1)
    crosses = (z0 > z) != (z1 > z)
    with np.errstate(divide="ignore", invalid="ignore"):
        r_at = r0 + (z - z0) * (r1 - r0) / (z1 - z0)
    return bool(np.count_nonzero(crosses & (r < r_at)) % 2)


def in_region(outer: np.ndarray, holes: Sequence[np.ndarray]) -> Callable[[float, float], bool]:
    """Membership test of the region inside ``outer`` and outside every hole."""

    def inside(r: float, z: float) -> bool:
        if not point_in_polygon(r, z, outer):
            return False
        return not any(point_in_polygon(r, z, h) for h in holes)

    return inside


def ceiling_high_points(
    boundaries: Sequence[np.ndarray],
    inside: Callable[[float, float], bool],
    tol_mm: float = 1e-6,
    probe_mm: float = 0.05,
) -> list[HighPoint]:
    """Ceiling high points of the region ``inside`` on the given boundary polygons."""
    found: list[HighPoint] = []
    for polygon in boundaries:
        p = np.asarray(polygon, dtype=float)
        n = len(p)
        z = p[:, 1]
        seen: set[int] = set()
        for i in range(n):
            if i in seen:
                continue
            run = [i]
            j = (i + 1) % n
            while j != i and abs(z[j] - z[i]) < tol_mm:
                run.append(j)
                j = (j + 1) % n
            k = (i - 1) % n
            while k not in run and abs(z[k] - z[i]) < tol_mm:
                run.insert(0, k)
                k = (k - 1) % n
            seen.update(run)
            if len(run) >= n:
                continue
            if not (z[k] < z[i] - tol_mm and z[j] < z[i] - tol_mm):
                continue
            radii = p[run, 0]
            r_mid = 0.5 * (radii.min() + radii.max())
            below = inside(r_mid, z[i] - probe_mm)
            above = inside(r_mid, z[i] + probe_mm)
            if below and not above:
                found.append(HighPoint(float(radii.min()), float(radii.max()), float(z[i])))
    return found
