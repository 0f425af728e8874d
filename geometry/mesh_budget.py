"""Element count of a tetra10 mesh, estimated before any CAD or meshing work (counts, mm).

The estimate integrates the element density ``1 / (kappa h(x)^3)`` of the size field that
:func:`geometry.mesh.apply_mesh_size` gives gmsh, over the silicone and coil volume:

* ``h = size_mm`` in the bulk;
* ``h_thin = min(size_mm, t / thin_elements)`` in the expansion zones (the box fields),
  rising linearly to ``size_mm`` over one ``size_mm`` outside them (the boxes' thickness);
* at the wire, gmsh's curvature sizing gives ``h_wire = pi d_w / wire_elements``; the size
  grows with the distance s from the wire surface as ``h_wire + GRADING * s`` (gmsh extends
  boundary sizes into the volume), the wire itself is meshed at ``h_wire``;
* the upper layers' air channels get ``pi d_ch / wire_elements`` at their wall, graded the
  same way.

The silicone and coil are integrated on a 0.1 mm grid of the (r, z) half-section (Pappus:
``dV = 2 pi r dA``), the coil as the closed rings of :func:`geometry.profile.coil_sections`;
the channels as straight tubes. ``KAPPA`` and ``GRADING`` were fitted once to gmsh HXT
counts (FAU and FAE); docs/geometry.md has the fit and the check against other counts.
Grid cost: about 0.1 s for an FAE, independent of ``size_mm``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from geometry import profile
from geometry.parameters import FAEParameters, ParameterError, RobotGeometryParameters

#: Mean tetra volume over h^3 for gmsh HXT at local size h, in the silicone and in the
#: wire (fitted to six gmsh counts, docs/geometry.md).
KAPPA = 0.10
KAPPA_COIL = 0.19
#: Growth of the element size per mm away from the wire / channel wall (fitted).
GRADING = 0.5
#: Grid spacing of the (r, z) integration, mm.
GRID_MM = 0.1


@dataclass(frozen=True)
class ElementEstimate:
    """Estimated tetra10 counts of one solid: ``bulk`` (silicone, platforms), ``coil``,
    ``channels`` and their ``total``."""

    bulk: float
    coil: float
    channels: float

    @property
    def total(self) -> float:
        return self.bulk + self.coil + self.channels


def _inside_rows(r: np.ndarray, z: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """``(len(z), len(r))`` mask of the grid points inside a closed ``(N, 2)`` polygon: per
    row, the edges crossing it give the boundary's r values, and a point is inside when an
    odd number of them lie to its left (even-odd rule; one pass per row, not per point)."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    mask = np.zeros((len(z), len(r)), dtype=bool)
    for j, zj in enumerate(z):
        crosses = (a[:, 1] > zj) != (b[:, 1] > zj)
        if not crosses.any():
            continue
        pa, pb = a[crosses], b[crosses]
        rc = np.sort(pa[:, 0] + (zj - pa[:, 1]) * (pb[:, 0] - pa[:, 0]) / (pb[:, 1] - pa[:, 1]))
        mask[j] = np.searchsorted(rc, r) % 2 == 1
    return mask


@functools.lru_cache(maxsize=8)
def _section(fae: FAEParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid points of the silicone + coil half-section: ``r`` (mm), the distance to the
    nearest expansion zone along z (mm) and to the nearest wire surface (mm, < 0 inside);
    cached, so a bisection over sizes costs milliseconds."""
    fau, n = fae.fau, fae.layers
    poly = profile.silicone_outline(fau, n)
    r = np.arange(GRID_MM / 2, poly[:, 0].max(), GRID_MM)
    z = np.arange(poly[:, 1].min() + GRID_MM / 2, poly[:, 1].max(), GRID_MM)
    keep = _inside_rows(r, z, poly).ravel()
    rr, zz = (v.ravel()[keep] for v in np.meshgrid(r, z))
    dz = np.full(rr.shape, np.inf)
    for k in range(1, n + 1):
        for z0, z1 in profile.fold_zone_z_mm(fau, k):
            dz = np.minimum(dz, np.maximum(np.maximum(z0 - zz, zz - z1), 0.0))
    centres = profile.coil_sections(fau, n)
    dist = np.min(np.hypot(rr[:, None] - centres[None, :, 0],
                           zz[:, None] - centres[None, :, 1]), axis=1)
    return rr, dz, dist - fau.wire_diameter_mm / 2


def _stack_counts(fae: FAEParameters, size: float, thin_elements: int,
                  wire_elements: int) -> tuple[float, float]:
    """(silicone, coil) estimates of one FAE stack (``layers == 1``: a FAU)."""
    rr, dz, dist = _section(fae)
    h_thin = min(size, fae.fau.expansion_wall_thickness_mm / thin_elements)
    h = h_thin + (size - h_thin) * np.minimum(dz / size, 1.0)
    h_wire = math.pi * fae.fau.wire_diameter_mm / wire_elements
    h = np.minimum(h, h_wire + GRADING * np.maximum(dist, 0.0))
    density = 2 * math.pi * rr * GRID_MM**2 / h**3
    in_wire = dist <= 0
    return float(density[~in_wire].sum()) / KAPPA, float(density[in_wire].sum()) / KAPPA_COIL


def _tube_count(radius: float, length: float, size: float, wire_elements: int) -> float:
    """Elements around an air tube of ``radius`` (its wall at the curvature size), graded."""
    h_wall = min(size, 2 * math.pi * radius / wire_elements)
    s_max = (size - h_wall) / GRADING
    if s_max <= 0:
        return 0.0
    s = np.linspace(0.0, s_max, 200)
    integrand = 2 * math.pi * (radius + s) / (KAPPA * (h_wall + GRADING * s) ** 3)
    background = 2 * math.pi * (radius + s) / (KAPPA * size**3)
    return float(length * np.trapezoid(integrand - background, s))


def _channel_count(fae: FAEParameters, size: float, wire_elements: int) -> float:
    fau = fae.fau
    total = 0.0
    for layer in range(2, fae.layers + 1):
        length = (layer - 1) * fau.height_mm + fau.plate_thickness_mm
        total += _tube_count(fae.channel_diameter_mm / 2, length, size, wire_elements)
    return total


def estimate_elements(params: RobotGeometryParameters, what: str, size_mm: float,
                      thin_elements: int, wire_elements: int) -> ElementEstimate:
    """Estimated tetra10 count of ``what`` (``fau``, ``fae`` or ``robot``) at these sizes."""
    fae = FAEParameters(fau=params.fae.fau, layers=1) if what == "fau" else params.fae
    silicone, coil = _stack_counts(fae, size_mm, thin_elements, wire_elements)
    channels = _channel_count(fae, size_mm, wire_elements)
    if what != "robot":
        return ElementEstimate(silicone, coil, channels)
    rp = params.platform_diameter_mm / 2
    platforms = 2 * math.pi * rp**2 * params.platform_thickness_mm / (KAPPA * size_mm**3)
    return ElementEstimate(3 * silicone + platforms, 3 * coil, 3 * channels)


def check_element_budget(params: RobotGeometryParameters, what: str, size_mm: float,
                         thin_elements: int, wire_elements: int,
                         max_elements: int) -> ElementEstimate:
    """The estimate, or ``ParameterError`` naming the setting that makes it exceed
    ``max_elements``: ``size_mm`` (with the smallest size that fits) when the bulk would fit
    at the largest size, else ``wire_elements`` or ``thin_elements``."""
    est = estimate_elements(params, what, size_mm, thin_elements, wire_elements)
    if est.total <= max_elements:
        return est
    found = (f"about {est.total:.2g} tetra10 elements estimated (limit max_elements = "
             f"{max_elements})")
    coarse = estimate_elements(params, what, 50.0, thin_elements, wire_elements)
    if coarse.total <= max_elements:
        lo, hi = size_mm, 50.0  # bisection: the count falls monotonically with the size
        for _ in range(20):  # ratio hi/lo ends below 1.0001
            mid = math.sqrt(lo * hi)
            fits = estimate_elements(params, what, mid, thin_elements, wire_elements)
            lo, hi = (lo, mid) if fits.total <= max_elements else (mid, hi)
        raise ParameterError("size_mm", size_mm, f"{found}; allowed size_mm >= {hi:.3g}")
    if coarse.coil + coarse.channels >= coarse.bulk and wire_elements > 3:
        raise ParameterError("wire_elements", wire_elements,
                             f"{found} even at size_mm = 50; use fewer wire_elements")
    raise ParameterError("thin_elements", thin_elements,
                         f"{found} even at size_mm = 50; use fewer thin_elements")
