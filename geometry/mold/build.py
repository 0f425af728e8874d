"""Builders of the mold set: outer mold (two halves + base), wax cores, core molds.

Outer mold (pour orientation z up): a block around the cast's envelope, split on the vertical
parting plane y = 0 into ``mold_half_a`` (y > 0) and ``mold_half_b`` (y < 0), standing on
``mold_base`` whose top face is the cast's bottom face z = z_min. Half A carries pins into
half B; the base carries pins into both halves; the sprue and vents leave through the top, in
the parting plane; coil seats (combs) sit in the parting plane; the wax cores hang on
their core prints, which stand in sockets of the base.

Core mold: per wax core, a block split on the meridian plane that contains the core's own
channel (rotated to y = 0), with a sprue on the axis at the core's top and vents at its high
points. Units: mm.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import manifold3d as mf
import numpy as np

from geometry.mold.cast import CastModel, CoreSpec
from geometry.mold.features import (
    EMBED_MM,
    base_keys,
    coil_seats,
    half_keys,
    key_band_mm,
    pour_features,
)
from geometry.mold.highpoints import ceiling_high_points, in_region
from geometry.mold.settings import MoldSettings
from geometry.mold.solids import box, cylinder_between, drop_slivers, rotate_z, union_all


@dataclass
class Part:
    """One exported solid: ``kind`` is ``printed`` (FDM), ``wax`` or ``steel``; ``up`` its
    build direction for the overhang report; ``quantity`` how many a full set needs."""

    name: str
    solid: mf.Manifold
    kind: str
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    quantity: int = 1
    explode: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        self.solid = drop_slivers(self.solid)


@dataclass
class OuterMold:
    """The outer mold's parts and the bookkeeping the checks need."""

    parts: list[Part]
    box: mf.Manifold
    sprue_and_vents: mf.Manifold
    seats_in_cast: mf.Manifold
    key_gap_volume_mm3: float
    key_count: int
    seat_count: int
    vents: tuple[tuple[float, float], ...]
    sprue_x_mm: float
    warnings: list[str] = field(default_factory=list)


def core_with_prints(core: CoreSpec, settings: MoldSettings, solid: mf.Manifold | None = None):
    """The core (``solid`` or the core's own) plus its prints, each ``core_print_length_mm``."""
    pieces = [core.solid if solid is None else solid]
    for pr in core.prints:
        exit_point, d = np.asarray(pr.exit_mm), np.asarray(pr.direction)
        end = exit_point + settings.core_print_length_mm * d
        pieces.append(cylinder_between(exit_point, end, pr.diameter_mm / 2, 32))
        # the joint: a plug inside the channel bore, overlapping the print and the core
        plug_r = 0.45 * min(pr.channel_diameter_mm, pr.diameter_mm)
        pieces.append(
            cylinder_between(exit_point - EMBED_MM * d, exit_point + EMBED_MM * d, plug_r, 16)
        )
    return union_all(pieces)


def block_dims(radius: float, z_lo: float, z_hi: float, settings: MoldSettings):
    """Half-extents of a mold block: x has the key band beyond the margin, y only the margin."""
    m = settings.mold_margin_mm
    hx = radius + m + key_band_mm(settings)
    hy = radius + m
    return hx, hy, z_lo - m, z_hi + m


def _check_prints(cast: CastModel) -> list[str]:
    """Warnings for core prints a straight pull of the base or the halves cannot release."""
    warnings = []
    for core in cast.cores:
        for pr in core.prints:
            d = np.asarray(pr.direction)
            in_plane = abs(d[1]) < 1e-9 and abs(pr.exit_mm[1]) < 1e-9
            downward = d[2] < -1.0 + 1e-9
            if not (in_plane or downward):
                warnings.append(
                    f"{core.name}: core print at {pr.exit_mm} leaves along {tuple(d)}, neither "
                    "through the base nor in the parting plane: the mold locks on it"
                )
    return warnings


def build_outer_mold(cast: CastModel, settings: MoldSettings) -> OuterMold:
    """Outer mold of ``cast``: two halves split on y = 0 and a base (see module doc)."""
    R = cast.radius_mm
    z0, z1 = cast.z_range_mm
    hx, hy, zb, zt = block_dims(R, z0, z1, settings)
    m, band = settings.mold_margin_mm, key_band_mm(settings)
    block = box((-hx, -hy, zb), (hx, hy, zt))
    upper = box((-hx, -hy, z0), (hx, hy, zt)) - cast.envelope
    base = box((-hx, -hy, zb), (hx, hy, z0))

    seats, n_seats = coil_seats(cast.coils, R, settings)
    seats = seats - cast.coil_solid
    upper = upper + (seats ^ box((-hx, -hy, z0), (hx, hy, zt)))

    # the silicone region is the envelope minus every core: a core's underside (a fold
    # valley, the cavity floor) is a ceiling the rising silicone can trap air under
    holes = [c.polygon_mm for c in cast.cores]
    inside = in_region(cast.envelope_polygon_mm, holes)
    highs = ceiling_high_points([cast.envelope_polygon_mm, *holes], inside)
    pour = pour_features(highs, cast.envelope_polygon_mm, zt, settings)
    upper = upper - pour.solid

    cores = union_all([core_with_prints(c, settings) for c in cast.cores])
    base = base - cores

    x_key = hx - band / 2
    height = zt - z0
    ab = half_keys((-x_key, x_key), (z0 + 0.3 * height, z0 + 0.75 * height), settings)
    y_key = 0.5 * hy
    bk = base_keys([(sx * x_key, sy * y_key) for sx in (-1, 1) for sy in (-1, 1)], z0, settings)

    half_a = (upper ^ box((-hx, 0.0, z0), (hx, hy, zt))) + ab.pins - bk.sockets
    half_b = (upper ^ box((-hx, -hy, z0), (hx, 0.0, zt))) - ab.sockets - bk.sockets
    base = base + bk.pins

    # the clearance gaps: socket minus pin, counted where they leave the pin's own part
    gap_volume = (
        (ab.sockets ^ box((-hx, -hy, z0), (hx, 0.0, zt))).volume()
        - (ab.pins ^ box((-hx, -hy, z0), (hx, 0.0, zt))).volume()
        + (bk.sockets ^ box((-hx, -hy, z0), (hx, hy, zt))).volume()
        - (bk.pins ^ box((-hx, -hy, z0), (hx, hy, zt))).volume()
    )
    explode = 0.6 * (2 * R + 2 * m)
    parts = [
        # halves print on their back face, parting face up: the cavity is an open trough
        Part("mold_half_a", half_a, "printed", up=(0.0, -1.0, 0.0), explode=(0.0, explode, 0.0)),
        Part("mold_half_b", half_b, "printed", up=(0.0, 1.0, 0.0), explode=(0.0, -explode, 0.0)),
        Part("mold_base", base, "printed", up=(0.0, 0.0, 1.0), explode=(0.0, 0.0, -explode)),
    ]
    warnings = _check_prints(cast)
    for trap in pour.traps:
        warnings.append(
            f"air trap at r = {trap.r_lo_mm:.2f}..{trap.r_hi_mm:.2f} mm, z = {trap.z_mm:.2f} mm "
            "cannot be vented vertically: degas the silicone in vacuum or tilt while pouring"
        )
    return OuterMold(
        parts=parts,
        box=block,
        sprue_and_vents=pour.solid ^ box((-hx, -hy, z1), (hx, hy, zt)),
        seats_in_cast=seats ^ cast.envelope,
        key_gap_volume_mm3=float(gap_volume),
        key_count=ab.count + bk.count,
        seat_count=n_seats,
        vents=pour.vents,
        sprue_x_mm=pour.sprue_x_mm,
        warnings=warnings,
    )


@dataclass
class CoreMold:
    """Both halves of the mold a wax core is cast in, plus what it leaves to be cut by hand."""

    parts: list[Part]
    cavity: mf.Manifold
    slots_to_cut: list[str]
    vent_count: int = 0
    key_count: int = 0


def build_core_mold(core: CoreSpec, settings: MoldSettings) -> CoreMold:
    """Two-half mold of one wax core, split on the meridian plane of the core's channel.

    Rib slots of the core whose azimuth is perpendicular to the parting plane pull straight
    out and are molded; others would lock the halves, so the core mold forms the blank there
    and the slot is listed in ``slots_to_cut`` (a knife cut through soft wax).
    """
    turn = -core.parting_azimuth_rad
    solid = core.blank
    slots_to_cut: list[str] = []
    for azimuth, slot in zip(core.slot_azimuths_rad, core.slot_solids, strict=True):
        if abs(np.cos(azimuth - core.parting_azimuth_rad)) < 1e-6:
            solid = solid - slot
        else:
            slots_to_cut.append(
                f"{core.name}: cut the rib slot at {np.degrees(azimuth):.0f} deg "
                f"({slot.volume():.0f} mm^3 of wax) after casting"
            )
    cavity = rotate_z(core_with_prints(core, settings, solid), turn)
    (xl, yl, zl), (xh, yh, zh) = _bounds(cavity)
    radius = max(abs(xl), abs(xh), abs(yl), abs(yh))
    hx, hy, zb, zt = block_dims(radius, zl, zh, settings)
    block = box((-hx, -hy, zb), (hx, hy, zt)) - cavity
    polygon = core.polygon_mm
    highs = ceiling_high_points([polygon], in_region(polygon, []))
    pour = pour_features(highs, polygon, zt, settings, sprue_at_axis=True)
    block = block - pour.solid
    band = key_band_mm(settings)
    keys = half_keys(
        (-(hx - band / 2), hx - band / 2), (zb + 0.3 * (zt - zb), zb + 0.75 * (zt - zb)), settings
    )
    half_a = (block ^ box((-hx, 0.0, zb), (hx, hy, zt))) + keys.pins
    half_b = (block ^ box((-hx, -hy, zb), (hx, 0.0, zt))) - keys.sockets
    e = 0.6 * 2 * hy
    parts = [
        Part(f"{core.name}_mold_a", half_a, "printed", up=(0.0, -1.0, 0.0), explode=(0, e, 0)),
        Part(f"{core.name}_mold_b", half_b, "printed", up=(0.0, 1.0, 0.0), explode=(0, -e, 0)),
    ]
    return CoreMold(parts, cavity, slots_to_cut, len(pour.vents), keys.count)


def _bounds(solid: mf.Manifold) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Lower and upper corner of a manifold's bounding box."""
    b = solid.bounding_box()
    return (b[0], b[1], b[2]), (b[3], b[4], b[5])
