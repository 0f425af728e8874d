"""Axisymmetric (r, z) cross-section of the FAU and of an FAE stack, with Pappus identities.

API (stable; used by the solids, meshes and the molds):

* ``stack_segments(fau, layers=1) -> list[Segment]``: the silicone region's boundary as
  named open polylines (``base``, ``outer``, ``top``, ``axis``, ``cavity_L1`` ...), in order,
  each an ``(N, 2)`` array of (r, z) points in mm; consecutive segments share end points.
  Together they form ONE closed simple polygon traversed counter-clockwise in the (r, z)
  plane (r to the right, z up), i.e. the silicone lies on the left.
* ``silicone_outline(fau, layers=1) -> (N, 2)``: that polygon, closed implicitly (first point
  not repeated), counter-clockwise. It includes the space of the coil (the wire is a separate
  solid).
* ``cavity_outline(fau, layer=1, include_inlet=True) -> (N, 2)``: the air region of one layer
  (the part to be pressurized), counter-clockwise, touching the axis r = 0. With
  ``include_inlet`` the axial inlet bore of layer 1 through the base plate is part of it.
  For ``layer > 1`` the stack position is ``z0 = (layer - 1) * height_mm``; layers > 1 have no
  axial inlet (they are fed by off-axis channels, which are not axisymmetric).
* ``envelope_outline(fau, layers=1) -> (N, 2)``: silicone plus cavities (the outer shape),
  counter-clockwise; what an outer mold must enclose.
* ``coil_sections(fau, layers=1) -> (K, 2)``: centres (r, z) of the wire's cross-sections in
  the half-plane phi = 0 (radius ``wire_diameter_mm / 2``). The axisymmetric model treats
  them as closed rings (an approximation of the helix).
* ``pappus_volume_mm3(polygon)``, ``pappus_area_mm2(polyline)``, ``polygon_area_mm2``: exact
  for straight segments: ``V = pi * sum dz (r_a^2 + r_a r_b + r_b^2) / 3`` (counter-clockwise
  polygon), ``A = 2 pi * sum L (r_a + r_b) / 2``.
* ``silicone_volume_mm3``, ``cavity_volume_mm3``, ``coil_volume_mm3``, ``coil_length_mm``,
  ``cavity_surface_area_mm2``: analytic values.
* ``plane_connection_area_mm2(fau)`` vs ``ring_connection_area_mm2(fau)``: bonding area of the
  plane connection (full disc) and of the ring connection of a conventional bellows of the same
  outer diameter and wall thickness (paper section II.B, Fig. 2).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from geometry.parameters import FAUParameters


class Segment(NamedTuple):
    """A named open polyline of the silicone boundary: ``points`` is ``(N, 2)`` (r, z) mm."""

    name: str
    points: np.ndarray


def _fold_outer(fau: FAUParameters, z0: float) -> np.ndarray:
    """Outer surface of one expansion zone from z0 upwards: peaks at R, valleys at R - d."""
    n, R, d = fau.fold_count, fau.outer_radius_mm, fau.fold_depth_mm
    k = np.arange(2 * n + 1)
    z = z0 + k * fau.fold_half_pitch_mm
    r = np.where(k % 2 == 0, R, R - d)
    return np.column_stack([r, z])


def _outer_side(fau: FAUParameters, z_base: float) -> np.ndarray:
    """Outer boundary of one FAU from (R, z_base) up to (R, z_base + h)."""
    R, h, tp, he = fau.outer_radius_mm, fau.height_mm, fau.plate_thickness_mm, (
        fau.expansion_zone_height_mm
    )
    bottom = _fold_outer(fau, z_base + tp)
    top = _fold_outer(fau, z_base + h - tp - he)
    return np.vstack([[[R, z_base]], bottom, top, [[R, z_base + h]]])


def cavity_outline(fau: FAUParameters, layer: int = 1, include_inlet: bool = True) -> np.ndarray:
    """Air region of FAU ``layer`` (1 = base), counter-clockwise, see module doc."""
    z_base = (layer - 1) * fau.height_mm
    h, tp, he = fau.height_mm, fau.plate_thickness_mm, fau.expansion_zone_height_mm
    w, ri = fau.fold_wall_width_mm, fau.side_wall_inner_radius_mm
    floor, ceiling = z_base + tp, z_base + h - tp
    inner_bottom = _fold_outer(fau, floor) - [w, 0.0]
    inner_top = _fold_outer(fau, ceiling - he) - [w, 0.0]
    z0, z1 = z_base + tp + he, z_base + h - tp - he
    pts: list[list[float]] = []
    if include_inlet and layer == 1:
        rin = fau.inlet_diameter_mm / 2
        pts += [[0.0, z_base], [rin, z_base], [rin, floor]]
    else:
        pts += [[0.0, floor]]
    pts += inner_bottom.tolist()
    pts += [[ri, z0], [ri, z1]]
    pts += inner_top.tolist()
    pts += [[0.0, ceiling]]
    return np.asarray(pts, dtype=float)


def stack_segments(fau: FAUParameters, layers: int = 1) -> list[Segment]:
    """Named boundary polylines of a stack of ``layers`` FAUs (see module doc)."""
    h, R = fau.height_mm, fau.outer_radius_mm
    rin = fau.inlet_diameter_mm / 2
    segs = [Segment("base", np.array([[rin, 0.0], [R, 0.0]]))]
    outer = np.vstack([_outer_side(fau, k * h)[(1 if k else 0) :] for k in range(layers)])
    segs.append(Segment("outer", outer))
    H = layers * h
    segs.append(Segment("top", np.array([[R, H], [0.0, H]])))
    for k in range(layers, 0, -1):
        cav = cavity_outline(fau, k, include_inlet=True)
        # Silicone side = reversed air outline without its axis edge (last -> first point).
        cavity_part = cav[::-1]
        if k == 1:
            # ends at the inlet, (rin, floor) -> (rin, 0), where the base segment starts
            cavity_part = cavity_part[:-1]
        top_of_axis = H if k == layers else k * h + fau.plate_thickness_mm
        axis = np.array([[0.0, top_of_axis], [0.0, cavity_part[0, 1]]])
        segs.append(Segment("axis", axis))
        segs.append(Segment(f"cavity_L{k}", cavity_part))
    return segs


def silicone_outline(fau: FAUParameters, layers: int = 1) -> np.ndarray:
    """Closed counter-clockwise polygon of the silicone region (first point not repeated)."""
    segs = stack_segments(fau, layers)
    pts = [segs[0].points]
    pts += [s.points[1:] for s in segs[1:]]
    poly = np.vstack(pts)
    # the last segment ends where the first begins
    if np.allclose(poly[0], poly[-1]):
        poly = poly[:-1]
    return poly


def envelope_outline(fau: FAUParameters, layers: int = 1) -> np.ndarray:
    """Outer shape (silicone + cavities), counter-clockwise, first point not repeated."""
    H = layers * fau.height_mm
    outer = np.vstack(
        [_outer_side(fau, k * fau.height_mm)[(1 if k else 0) :] for k in range(layers)]
    )
    return np.vstack([[[0.0, 0.0]], outer, [[0.0, H]]])


def coil_sections(fau: FAUParameters, layers: int = 1) -> np.ndarray:
    """Wire cross-section centres (r, z) in the half-plane phi = 0, one per full turn crossed."""
    z0, z1 = fau.coil_z_range_mm
    rc = fau.coil_diameter_mm / 2
    zs = np.arange(z0, z1 + 1e-9, fau.coil_pitch_mm)
    out = [[rc, k * fau.height_mm + z] for k in range(layers) for z in zs]
    return np.asarray(out, dtype=float)


# -- Pappus identities (exact for straight segments) --------------------------------------


def polygon_area_mm2(polygon: np.ndarray) -> float:
    """Signed area of a closed polygon in the (r, z) plane (> 0 if counter-clockwise)."""
    r, z = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.sum(r * np.roll(z, -1) - np.roll(r, -1) * z))


def pappus_volume_mm3(polygon: np.ndarray) -> float:
    """Volume of the solid of revolution of a closed counter-clockwise (r, z) polygon.

    ``V = 2 pi * integral r dA = pi * closed-integral r^2 dz`` (Green), evaluated exactly on
    straight segments.
    """
    ra, za = polygon[:, 0], polygon[:, 1]
    rb, zb = np.roll(ra, -1), np.roll(za, -1)
    return math.pi * float(np.sum((zb - za) * (ra * ra + ra * rb + rb * rb) / 3.0))


def pappus_area_mm2(polyline: np.ndarray) -> float:
    """Area of the surface swept by an open (r, z) polyline revolved about the z axis."""
    d = np.diff(polyline, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    rmid = 0.5 * (polyline[1:, 0] + polyline[:-1, 0])
    return 2 * math.pi * float(np.sum(length * rmid))


def coil_length_mm(fau: FAUParameters) -> float:
    """Length of the helical wire centre line: turns * sqrt((pi Dc)^2 + pitch^2)."""
    return fau.coil_turns * math.hypot(math.pi * fau.coil_diameter_mm, fau.coil_pitch_mm)


def coil_volume_mm3(fau: FAUParameters) -> float:
    """Wire volume (Pappus for a swept disc): pi (dw/2)^2 * centre-line length."""
    return math.pi * (fau.wire_diameter_mm / 2) ** 2 * coil_length_mm(fau)


def silicone_volume_mm3(fau: FAUParameters, layers: int = 1) -> float:
    """Silicone volume of an axisymmetric stack: Pappus of the outline minus the helix wire."""
    return pappus_volume_mm3(silicone_outline(fau, layers)) - layers * coil_volume_mm3(fau)


def cavity_volume_mm3(fau: FAUParameters, include_inlet: bool = False) -> float:
    """Volume of one FAU's cavity (the pressurized chamber), optionally with the inlet bore."""
    return pappus_volume_mm3(cavity_outline(fau, 1, include_inlet=include_inlet))


def cavity_surface_area_mm2(fau: FAUParameters, layers: int = 1, layer: int = 1) -> float:
    """Area of the silicone surface facing cavity ``layer`` (incl. the inlet bore, layer 1)."""
    seg = next(s for s in stack_segments(fau, layers) if s.name == f"cavity_L{layer}")
    return pappus_area_mm2(seg.points)


def plane_connection_area_mm2(fau: FAUParameters) -> float:
    """Bonding area of the plane connection between two FAUs: the full disc pi R^2."""
    return math.pi * fau.outer_radius_mm**2


def ring_connection_area_mm2(fau: FAUParameters, ring_width_mm: float | None = None) -> float:
    """Bonding area of a conventional bellows' ring connection of the same outer diameter.

    The ring's radial width defaults to the expansion membrane's thickness (a bellows of the
    same wall): ``pi (R^2 - (R - t)^2)``.
    """
    t = fau.expansion_wall_thickness_mm if ring_width_mm is None else ring_width_mm
    R = fau.outer_radius_mm
    if not 0 < t <= R:
        raise ValueError(f"ring_width_mm = {t} is not allowed: must be in (0, {R}]")
    return math.pi * (R**2 - (R - t) ** 2)


def fold_zone_z_mm(fau: FAUParameters, layer: int = 1) -> list[tuple[float, float]]:
    """The (z_low, z_high) spans (mm) of FAU ``layer``'s two expansion zones in its FAE stack."""
    zb = (layer - 1) * fau.height_mm
    tp, he, h = fau.plate_thickness_mm, fau.expansion_zone_height_mm, fau.height_mm
    return [(zb + tp, zb + tp + he), (zb + h - tp - he, zb + h - tp)]


def rib_box_mm(
    fau: FAUParameters, width_mm: float, z_low: float, z_high: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Corners (lo, hi) of one channel rib before its rotation about z (x is radial, mm).

    The rib runs from ``r_i - min_wall_mm`` (a castable ledge, no sliver at r = r_i) to 1 mm
    beyond the outer radius, ``width_mm`` wide tangentially, over one expansion zone. The CAD
    solids (gmsh) and the mold cast model (manifold3d) both cut this box.
    """
    x0 = fau.side_wall_inner_radius_mm - fau.min_wall_mm
    half = width_mm / 2.0
    return (x0, -half, z_low), (fau.outer_radius_mm + 1.0, half, z_high)
