"""Small manifold3d helpers shared by the mold builders (units: mm).

Everything here returns :class:`manifold3d.Manifold` solids, which stay watertight and
manifold through booleans; conversion to :class:`trimesh.Trimesh` happens only at export.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import manifold3d as mf
import numpy as np


def revolve_polygons(polygons: Sequence[np.ndarray], segments: int) -> mf.Manifold:
    """Solid of revolution about z of closed (r, z) polygons (r >= 0), ``segments`` facets."""
    section = mf.CrossSection([np.asarray(p, dtype=float) for p in polygons])
    return mf.Manifold.revolve(section, segments, 360.0)


def circle_polygon(center_r: float, center_z: float, radius: float, segments: int) -> np.ndarray:
    """(r, z) polygon of a circle, inscribed with ``segments`` vertices."""
    t = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    return np.column_stack([center_r + radius * np.cos(t), center_z + radius * np.sin(t)])


def box(lo: Sequence[float], hi: Sequence[float]) -> mf.Manifold:
    """Axis-aligned box between corners ``lo`` and ``hi``."""
    lo = np.asarray(lo, dtype=float)
    size = np.asarray(hi, dtype=float) - lo
    return mf.Manifold.cube(tuple(size)).translate(tuple(lo))


def rotation_to(direction: np.ndarray) -> np.ndarray:
    """3x3 rotation taking +z onto the unit vector ``direction`` (Rodrigues' formula)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ d)
    if c > 1.0 - 1e-12:
        return np.eye(3)
    if c < -1.0 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    v = np.cross(z, d)
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def cylinder_between(
    start: Sequence[float], end: Sequence[float], radius: float, segments: int
) -> mf.Manifold:
    """Circular cylinder of ``radius`` whose axis runs from ``start`` to ``end``."""
    a = np.asarray(start, dtype=float)
    b = np.asarray(end, dtype=float)
    length = float(np.linalg.norm(b - a))
    cyl = mf.Manifold.cylinder(length, radius, radius, segments)
    matrix = np.zeros((3, 4))
    matrix[:, :3] = rotation_to(b - a)
    matrix[:, 3] = a
    return cyl.transform(matrix)


def union_all(solids: Sequence[mf.Manifold]) -> mf.Manifold:
    """Boolean union of many solids (empty manifold for an empty list)."""
    solids = [s for s in solids if not s.is_empty()]
    if not solids:
        return mf.Manifold()
    return mf.Manifold.batch_boolean(solids, mf.OpType.Add)


def rotate_z(solid: mf.Manifold, angle_rad: float) -> mf.Manifold:
    """Rotate ``solid`` about the z axis by ``angle_rad``."""
    return solid.rotate((0.0, 0.0, float(np.degrees(angle_rad))))


def drop_slivers(solid: mf.Manifold, min_volume_mm3: float = 1e-6) -> mf.Manifold:
    """The solid without zero-volume shells.

    Booleans whose faces coincide with a vertex plane of the other operand (a rib box ending
    exactly at a fold vertex) can leave degenerate shells of no volume; they are valid
    manifolds but break watertightness checks once a mesh tool merges their vertices.
    """
    pieces = solid.decompose()
    if len(pieces) <= 1:
        return solid
    keep = [p for p in pieces if abs(p.volume()) > min_volume_mm3]
    return mf.Manifold.compose(keep) if keep else mf.Manifold()


def to_trimesh(solid: mf.Manifold) -> Any:
    """Triangle mesh (``trimesh.Trimesh``) of a manifold solid (vertices shared, so
    watertightness is checkable)."""
    import trimesh  # here: seconds to import, and ``pasoro --help`` needs none of it

    mesh = solid.to_mesh()
    return trimesh.Trimesh(
        vertices=np.asarray(mesh.vert_properties[:, :3], dtype=float),
        faces=np.asarray(mesh.tri_verts, dtype=np.int64),
        process=True,
    )


def polygon_circle_area(radius: float, segments: int) -> float:
    """Area of the regular ``segments``-gon inscribed in a circle (what manifold3d builds)."""
    return 0.5 * segments * radius**2 * np.sin(2.0 * np.pi / segments)
