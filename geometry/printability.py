"""Printability and process checks of mold parts: wall thickness, overhangs, temperatures.

- :func:`min_wall_thickness_mm`: local wall thickness by casting rays from surface samples
  inward along the inverted face normal (the "ray" thickness of CAD wall-thickness analyses),
  vectorised Moller-Trumbore in numpy, so no optional ray back-end is needed.
- :func:`overhang_report`: area share of down-facing facets flatter than 45 deg to the build
  plate (normal within 45 deg of straight down), excluding facets lying on the plate.
- :func:`process_warnings`: clashes between pour temperatures and mold softening temperatures.

Softening temperatures are Vicat softening points (ISO 306 B50, typical datasheet values of
unfilled filament grades) rounded to 5 K; they are indicative, not guarantees.
Units: mm, mm^2, deg C.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Smallest printable wall of an FDM part with a 0.4 mm nozzle (three perimeters), mm.
FDM_MIN_WALL_MM = 1.2


@dataclass(frozen=True)
class MoldMaterial:
    """A mold material and the temperature above which it creeps / warps (deg C)."""

    name: str
    softening_c: float
    source: str


@dataclass(frozen=True)
class CoreMaterial:
    """A fugitive core material and the temperature it is poured at (deg C)."""

    name: str
    pour_c: float
    melt_c: float


MOLD_MATERIALS: dict[str, MoldMaterial] = {
    m.name: m
    for m in (
        MoldMaterial("PLA", 55.0, "Vicat B50 of PLA filaments 55-60 C"),
        MoldMaterial("PETG", 85.0, "Vicat B50 of PETG (e.g. Eastar 6763) about 85 C"),
        MoldMaterial("ABS", 100.0, "Vicat B50 of ABS 95-105 C"),
        MoldMaterial("ASA", 100.0, "Vicat B50 of ASA 95-105 C"),
        MoldMaterial("silicone", 200.0, "platinum-cure mold silicone, serviceable to 200 C"),
    )
}

CORE_MATERIALS: dict[str, CoreMaterial] = {
    m.name: m
    for m in (
        CoreMaterial("casting_wax", pour_c=85.0, melt_c=70.0),
        CoreMaterial("paraffin", pour_c=70.0, melt_c=58.0),
    )
}

#: Room-temperature-vulcanising silicone is poured and cured at about this temperature.
SILICONE_POUR_C = 25.0


def process_warnings(mold_material: str, core_mold_material: str, core_material: str) -> list[str]:
    """Warnings where a pour temperature exceeds the softening point of the mold it goes into.

    The wax core is poured into the core mold (``core_mold_material``); the silicone (at room
    temperature) into the outer mold (``mold_material``) around the finished wax core, whose
    melting point must stay above the silicone's pour and cure temperature.
    """
    warnings: list[str] = []
    core = CORE_MATERIALS[core_material]
    core_mold = MOLD_MATERIALS[core_mold_material]
    if core.pour_c > core_mold.softening_c:
        better = sorted(n for n, m in MOLD_MATERIALS.items() if m.softening_c >= core.pour_c)
        warnings.append(
            f"{core.name} is poured at about {core.pour_c:.0f} C into a {core_mold.name} core "
            f"mold that softens near {core_mold.softening_c:.0f} C: print the core mold in "
            f"{' / '.join(better)} (or cast a silicone core mold)"
        )
    outer = MOLD_MATERIALS[mold_material]
    if outer.softening_c < SILICONE_POUR_C + 20.0:
        warnings.append(
            f"the {outer.name} outer mold softens near {outer.softening_c:.0f} C: no heat cure"
        )
    if core.melt_c <= SILICONE_POUR_C + 10.0:
        warnings.append(
            f"{core.name} melts at {core.melt_c:.0f} C, too close to the silicone's "
            f"{SILICONE_POUR_C:.0f} C pour temperature: the core may deform"
        )
    return warnings


def _ray_hits(
    origins: np.ndarray, directions: np.ndarray, triangles: np.ndarray, chunk: int = 64
) -> tuple[np.ndarray, np.ndarray]:
    """Nearest positive hit distance of each ray on the triangles (inf if none) and the index
    of the triangle hit (-1 if none): Moller-Trumbore, vectorised over rays x triangles."""
    v0, v1, v2 = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    e1, e2 = v1 - v0, v2 - v0
    dist = np.full(len(origins), np.inf)
    index = np.full(len(origins), -1)
    for start in range(0, len(origins), chunk):
        o = origins[start : start + chunk, None, :]
        d = directions[start : start + chunk, None, :]
        p = np.cross(d, e2[None])
        det = np.einsum("rtk,tk->rt", p, e1)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = o - v0[None]
        u = np.einsum("rtk,rtk->rt", s, p) * inv
        q = np.cross(s, e1[None])
        v = np.einsum("rtk,rtk->rt", d, q) * inv
        t = np.einsum("tk,rtk->rt", e2, q) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6)
        t = np.where(hit, t, np.inf)
        best = t.argmin(axis=1)
        dist[start : start + chunk] = t[np.arange(len(best)), best]
        index[start : start + chunk] = np.where(np.isfinite(dist[start : start + chunk]), best, -1)
    return dist, index


#: Opposite faces closer than this to parallel form a *wall*; a ray that meets a face at a
#: steeper angle crossed a tooth or an edge (the negative of a V fold, a fillet), whose
#: thinness near its crest is the shape itself, not a wall that can be too thin.
WALL_FACE_ANGLE_DEG = 30.0


def wall_thickness_samples_mm(
    vertices: np.ndarray, faces: np.ndarray, samples: int = 600, seed: int = 0
) -> np.ndarray:
    """Local wall thickness (mm) at ``samples`` area-weighted random points of a closed mesh.

    Rays start just inside the surface and run along the inverted outward normal; the distance
    to the first face hit is the local thickness there if that face is within
    ``WALL_FACE_ANGLE_DEG`` of parallel to the start face (a wall), else inf (a tooth or an
    edge, see :data:`WALL_FACE_ANGLE_DEG`), inf also where a ray escapes. The points are
    area-weighted, so the share of samples below a limit estimates the share of the surface
    area; ``seed`` makes it repeatable.
    """
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area2 = np.linalg.norm(normal, axis=1)
    keep = area2 > 1e-12
    tri, normal, area2 = tri[keep], normal[keep], area2[keep]
    normal = normal / area2[:, None]
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(tri), size=samples, replace=True, p=area2 / area2.sum())
    a, b = rng.random((2, len(pick)))
    flip = a + b > 1.0
    a[flip], b[flip] = 1.0 - a[flip], 1.0 - b[flip]
    t = tri[pick]
    points = t[:, 0] + a[:, None] * (t[:, 1] - t[:, 0]) + b[:, None] * (t[:, 2] - t[:, 0])
    directions = -normal[pick]
    origins = points + 1e-4 * directions
    dist, index = _ray_hits(origins, directions, tri)
    dist = dist + 1e-4
    hit = index >= 0
    facing = np.zeros(len(pick), dtype=bool)
    facing[hit] = np.einsum("ij,ij->i", normal[index[hit]], normal[pick][hit]) < -np.cos(
        np.radians(WALL_FACE_ANGLE_DEG)
    )
    return np.where(facing, dist, np.inf)


#: A wall counts as thin only when it is more than this fraction under the limit (faceting
#: of a round wall by the mesh costs up to about 0.1 %).
WALL_TOLERANCE = 0.01

#: Share of the surface allowed below the minimum wall (sampling noise at wall ends).
THIN_SHARE_LIMIT = 0.01


def wall_report(
    vertices: np.ndarray,
    faces: np.ndarray,
    min_wall_mm: float = FDM_MIN_WALL_MM,
    samples: int = 600,
) -> dict[str, float | bool]:
    """Sampled minimum wall, the surface share below ``min_wall_mm`` and the verdict."""
    t = wall_thickness_samples_mm(vertices, faces, samples)
    finite = t[np.isfinite(t)]
    share = float(np.mean(t < (1.0 - WALL_TOLERANCE) * min_wall_mm))
    return {
        "min_wall_mm": float(finite.min()) if finite.size else float("nan"),
        "thin_area_share": share,
        "min_wall_limit_mm": float(min_wall_mm),
        "min_wall_ok": bool(share <= THIN_SHARE_LIMIT),
    }


def overhang_report(
    vertices: np.ndarray, faces: np.ndarray, up: np.ndarray, limit_deg: float = 45.0
) -> dict[str, float]:
    """Area and area share of facets needing support when printed with ``up`` as +z.

    A facet overhangs when its outward normal points down within ``90 - limit_deg`` of the
    build direction's opposite, i.e. the facet is flatter than ``limit_deg`` to the plate while
    facing it; facets lying on the build plate (the lowest plane) are not counted.
    """
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces)
    u = np.asarray(up, dtype=float) / np.linalg.norm(up)
    tri = v[f]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    nz = (cross @ u) / np.maximum(2.0 * area, 1e-30)
    height = tri @ u
    on_plate = np.all(np.abs(height - (v @ u).min()) < 1e-6, axis=1)
    overhang = (nz < -np.cos(np.radians(limit_deg))) & ~on_plate
    total = float(area.sum())
    over = float(area[overhang].sum())
    return {
        "overhang_area_mm2": over,
        "total_area_mm2": total,
        "overhang_share": over / total if total > 0 else 0.0,
        "limit_deg": float(limit_deg),
    }
