"""Mold features: registration keys, pour sprue and vents, coil seats (units: mm).

All features are placed in the parting plane y = 0 of a two-half mold (split into y > 0 and
y < 0) or in its base, so every half can be pulled straight off along +-y (halves) or -z
(base) without locking on a feature.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import manifold3d as mf
import numpy as np

from geometry.mold.cast import CoilHelix
from geometry.mold.highpoints import HighPoint, point_in_polygon
from geometry.mold.settings import MoldSettings
from geometry.mold.solids import box, cylinder_between, union_all

#: Overlap of a feature into the solid it is joined to, so booleans never leave slivers.
EMBED_MM = 0.5


@dataclass(frozen=True)
class Keys:
    """Registration pins (added to one part) and sockets (cut from the mating part)."""

    pins: mf.Manifold
    sockets: mf.Manifold
    count: int


def key_band_mm(settings: MoldSettings) -> float:
    """Width of the strip beyond the mold margin that carries the keys."""
    return settings.key_diameter_mm + 2.0 * settings.clearance_mm + 2.0 * settings.min_wall_mm


def key_pair(
    base_point: Sequence[float], direction: Sequence[float], settings: MoldSettings
) -> tuple[mf.Manifold, mf.Manifold]:
    """One pin standing ``key_length_mm`` out of a face at ``base_point`` along ``direction``
    and the socket that receives it: radius + clearance, depth + clearance."""
    p = np.asarray(base_point, dtype=float)
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    r, length, c = settings.key_diameter_mm / 2, settings.key_length_mm, settings.clearance_mm
    seg = settings.segments // 2
    pin = cylinder_between(p - EMBED_MM * d, p + length * d, r, seg)
    socket = cylinder_between(p - EMBED_MM * d, p + (length + c) * d, r + c, seg)
    return pin, socket


def half_keys(
    x_positions: Sequence[float], z_positions: Sequence[float], settings: MoldSettings
) -> Keys:
    """Pins on the +y half's parting face pointing into -y, sockets in the -y half."""
    pins, sockets = [], []
    for x in x_positions:
        for z in z_positions:
            pin, socket = key_pair((x, 0.0, z), (0.0, -1.0, 0.0), settings)
            pins.append(pin)
            sockets.append(socket)
    return Keys(union_all(pins), union_all(sockets), len(pins))


def base_keys(points_xy: Sequence[Sequence[float]], z_mm: float, settings: MoldSettings) -> Keys:
    """Pins standing up from the base's top face at ``z_mm``, sockets in the halves above."""
    pins, sockets = [], []
    for x, y in points_xy:
        pin, socket = key_pair((x, y, z_mm), (0.0, 0.0, 1.0), settings)
        pins.append(pin)
        sockets.append(socket)
    return Keys(union_all(pins), union_all(sockets), len(pins))


def vertical_clear(r: float, z: float, top: float, polygon: np.ndarray, steps: int = 40) -> bool:
    """True if the vertical line at radius ``r`` from ``z`` up to ``top`` stays out of the
    region inside ``polygon`` (so a vent drilled there does not cross the cast)."""
    zs = np.linspace(z + 0.2, top, steps)
    return not any(point_in_polygon(r, zz, polygon) for zz in zs)


@dataclass(frozen=True)
class PourFeatures:
    """Sprue and vents cut from the mold, with where they sit (x on y = 0, z of the start)."""

    solid: mf.Manifold
    sprue_x_mm: float
    vents: tuple[tuple[float, float], ...]
    traps: tuple[HighPoint, ...]


def pour_features(
    high_points: Sequence[HighPoint],
    polygon: np.ndarray,
    mold_top_mm: float,
    settings: MoldSettings,
    sprue_at_axis: bool = False,
) -> PourFeatures:
    """A sprue on the highest ceiling run and a vent at every other reachable high point.

    The sprue enters the highest run of ceiling high points, near its outer edge (above the
    side wall, so the liquid drops to the bottom and fills upwards) or on the axis when
    ``sprue_at_axis``; vents leave the far side of that run, its centre, and every other
    high point whose vertical line to the mold top is clear of the cast; high points without
    a clear line are returned as ``traps`` (to be degassed or tilted out).
    """
    if not high_points:
        raise RuntimeError("no ceiling high point found: the cast has no top to pour into")
    top = max(high_points, key=lambda hp: hp.z_mm)
    rs, rv = settings.sprue_diameter_mm / 2, settings.vent_diameter_mm / 2
    sprue_x = 0.0 if sprue_at_axis else -max(top.r_lo_mm, top.r_hi_mm - rs - 0.5)
    end = mold_top_mm + 1.0
    cuts = [cylinder_between((sprue_x, 0.0, top.z_mm - EMBED_MM), (sprue_x, 0.0, end), rs, 48)]
    vents: list[tuple[float, float]] = []
    traps: list[HighPoint] = []
    for hp in high_points:
        if hp is top:
            candidates = [max(hp.r_lo_mm, hp.r_hi_mm - rv - 0.5)]
            if hp.r_lo_mm == 0.0 and not sprue_at_axis:
                candidates.append(0.0)
            if sprue_at_axis:
                candidates.append(-candidates[0])
        else:
            r_mid = 0.5 * (hp.r_lo_mm + hp.r_hi_mm)
            if not vertical_clear(r_mid, hp.z_mm, mold_top_mm, polygon):
                traps.append(hp)
                continue
            candidates = [r_mid, -r_mid]
        for x in candidates:
            if abs(x - sprue_x) < rs + rv + settings.min_wall_mm:
                continue
            cuts.append(cylinder_between((x, 0.0, hp.z_mm - EMBED_MM), (x, 0.0, end), rv, 24))
            vents.append((float(x), float(hp.z_mm)))
    return PourFeatures(union_all(cuts), float(sprue_x), tuple(vents), tuple(traps))


def coil_seats(coils: Sequence[CoilHelix], outer_radius_mm: float, settings: MoldSettings):
    """Comb seats in the parting plane that locate each coil (one at +x, one at -x).

    A comb is a rib of width ``coil_seat_width_mm`` (split by the parting plane, half on each
    mold half) from just outside the coil's centre line radially out into the mold wall,
    spanning the two central wire crossings at its azimuth from the lower wire's centre
    height to the upper one's. The caller subtracts the wire, which leaves a shallow notch at
    each crossing; the comb's end sits at ``r_c + f r_w`` with ``f`` chosen so that the tooth
    between the notches keeps ``min_wall_mm`` (``pitch - 2 r_w sqrt(1 - f^2) >= min_wall``).
    The two opposite combs centre the coil along the parting plane and, with the notches,
    hold it axially; they stay within the coil's own height, so they keep the coil's
    castable margin from the cavity. Returns the combs and their number.
    """
    combs = []
    half = settings.coil_seat_width_mm / 2
    for coil in coils:
        rw = coil.wire_diameter_mm / 2
        gap = (coil.pitch_mm - settings.min_wall_mm) / (2.0 * rw)
        f = float(np.sqrt(1.0 - gap**2)) if gap < 1.0 else 0.0
        r_seat = coil.radius_mm + f * rw
        for azimuth, sign in ((0.0, 1.0), (np.pi, -1.0)):
            z = np.sort(coil.crossings_z_mm(azimuth))
            if z.size < 2:
                continue
            mid = (z.size - 1) // 2
            z_lo, z_hi = z[mid], z[mid + 1]
            r_out = outer_radius_mm + EMBED_MM + 1.0
            x0, x1 = sorted((sign * r_seat, sign * r_out))
            combs.append(box((x0, -half, z_lo), (x1, half, z_hi)))
    return union_all(combs), len(combs)
