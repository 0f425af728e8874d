"""How many elements a mesh puts through the thin fold membranes (the expansion zones).

The membrane is the silicone between an outer fold flank (a straight (r, z) segment of the V
folds, :func:`geometry.profile.silicone_outline`) and the parallel inner flank at the normal
thickness ``t = expansion_wall_thickness_mm`` further in. An element is a membrane element if
all its corners lie between the heights of a flank's ends and at depths in [0, t] below
that flank (the parallelogram of wall under the flank); its *extent* is the spread of its
corners' depths, and ``t / extent`` the number of such elements a line through the wall
crosses. In 3D the corners are taken to the (r, z) half-plane of their FAE (``centres``);
sectors around the channel ribs (solid silicone, not a thin wall) are left out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from geometry import profile
from geometry.parameters import FAEParameters


def _flanks(fae: FAEParameters) -> list[tuple[np.ndarray, np.ndarray]]:
    fau = fae.fau
    R, t = fau.outer_radius_mm, fau.expansion_wall_thickness_mm
    outline = profile.silicone_outline(fau, fae.layers)
    return [
        (a, b) for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True)
        if abs(a[0] - b[0]) > 1e-9 and abs(a[1] - b[1]) > 1e-9 and min(a[0], b[0]) > R - 2 * t
        and max(a[0], b[0]) >= R - 1e-9
    ]


def nearest_axis(points_xy: np.ndarray, axes_xy: np.ndarray) -> np.ndarray:
    """Index ``(n,)`` of the vertical axis (rows of ``axes_xy``, mm) nearest to each point of
    ``points_xy`` ``(n, 2)``: which FAE of the robot an element belongs to."""
    dist = np.linalg.norm(np.asarray(points_xy)[:, None, :] - np.asarray(axes_xy)[None], axis=2)
    return np.argmin(dist, axis=1)


def membrane_depths(
    corners: np.ndarray,
    fae: FAEParameters,
    centres: list[tuple[float, float, float]] | None = None,
    rib_half_angle_rad: float = 0.0,
) -> np.ndarray:
    """Depths ``(n_corner, k)`` below their flank of the membrane elements' corners (mm).

    ``corners``: ``(nel, n_corner, 3)`` tetra corners (3D) or ``(nel, n_corner, 2)`` (r, z)
    triangle corners. ``centres``: per FAE ``(x, y, phase_rad)`` of its axis (3D; default
    one FAE on the z axis); elements go to the nearest axis. Corners within
    ``rib_half_angle_rad`` of a channel angle (the FAE's ribs) are left out.
    """
    x = np.asarray(corners, dtype=float)
    t = fae.fau.expansion_wall_thickness_mm
    if x.shape[2] == 3:
        cs = centres or [(0.0, 0.0, 0.0)]
        cen = x.mean(axis=1)
        which = nearest_axis(cen[:, :2], np.array([c[:2] for c in cs], dtype=float))
        cx = np.array([c[0] for c in cs])[which][:, None]
        cy = np.array([c[1] for c in cs])[which][:, None]
        phase = np.array([c[2] for c in cs])[which]
        rz = np.stack([np.hypot(x[..., 0] - cx, x[..., 1] - cy), x[..., 2]])  # (2, nel, nc)
        keep = np.ones(len(x), dtype=bool)
        if rib_half_angle_rad > 0 and fae.layers > 1:
            ang = np.arctan2(cen[:, 1] - cy[:, 0], cen[:, 0] - cx[:, 0]) - phase
            for a in fae.channel_angles_deg:
                gap = np.abs((ang - math.radians(a) + math.pi) % (2 * math.pi) - math.pi)
                keep &= gap > rib_half_angle_rad
        rz = rz[:, keep]
    else:
        rz = np.moveaxis(x, 2, 0)
    rz = np.moveaxis(rz, 1, 2)  # (2, nc, nel)
    out = []
    for a, b in _flanks(fae):
        u = (b - a) / np.linalg.norm(b - a)
        n = np.array([u[1], -u[0]])
        if n[0] > 0:  # inward normal (towards smaller r)
            n = -n
        depth = np.einsum("i,ijk->jk", n, rz - a[:, None, None])
        tol = 1e-3 * t
        z = rz[1]  # (nc, nel): the flank's piece of wall lies between its end heights
        sel = (z.min(axis=0) > min(a[1], b[1]) - tol) & (z.max(axis=0) < max(a[1], b[1]) + tol)
        sel &= (depth.min(axis=0) > -tol) & (depth.max(axis=0) < t + tol)
        out.append(depth[:, sel])
    return np.concatenate(out, axis=1)


def elements_through(depths: np.ndarray, thickness_mm: float) -> dict[str, Any]:
    """Statistics of ``t / extent`` over the membrane elements: min, 5th percentile, median,
    the share of elements that span the whole wall alone, and the element count."""
    if depths.shape[1] == 0:
        return {"elements": 0, "min": None, "p05": None, "median": None, "spanning_share": None}
    extent = np.ptp(depths, axis=0)
    n = thickness_mm / np.maximum(extent, 1e-12)
    spanning = (depths.min(axis=0) < 0.05 * thickness_mm) & (
        depths.max(axis=0) > 0.95 * thickness_mm
    )
    return {
        "elements": int(depths.shape[1]),
        "min": float(n.min()),
        "p05": float(np.percentile(n, 5)),
        "median": float(np.median(n)),
        "spanning_share": float(spanning.mean()),
    }
