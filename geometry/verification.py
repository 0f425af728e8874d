"""Verification geometries with closed forms, meshed with gmsh (OpenCASCADE) as tagged ``.msh``.

Each builder writes a gmsh mesh with named physical groups and returns its path (the mapped
ring also its ``meshio.Mesh``); the FEA reads it like any user mesh (``fea.mesh_io``), through
``validation.fea_run.build_region``. Lengths in mm.

- ``thick_cylinder``: plane-strain quarter ring A <= r <= B, x >= 0, y >= 0 (triangles);
  boundaries ``inner``, ``outer``, ``x0`` (the x = 0 symmetry line), ``y0``; surface ``silicone``.
  ``layout="mapped"`` (:func:`thick_cylinder_mapped`): a structured polar grid instead of gmsh.
- ``thick_sphere``: 3D octant shell A <= r <= B (tetrahedra); boundaries ``inner``, ``outer``,
  ``x0``, ``y0``, ``z0``; volume ``silicone``.
- ``block``: box [0, Lx] x [0, Ly] x [0, Lz] (or the rectangle, 2D) for homogeneous tests;
  faces ``x0``, ``x1``, ``y0``, ``y1`` (, ``z0``, ``z1``); volume ``silicone``.

Order 2 places the mid-edge nodes ON the curved surfaces (gmsh projects them onto the CAD
geometry), which is what makes the P2 cylinder/sphere converge at the P2 rate.
"""

from __future__ import annotations

import math
from pathlib import Path

from geometry.solids import gmsh_session

KINDS = ("thick_cylinder", "thick_sphere", "block")
LAYOUTS = ("unstructured", "mapped")


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} is not allowed: must be a finite number > 0")


def _check_mesh(size_mm: float, order: int, smallest_length_mm: float) -> None:
    _check_positive("size_mm", size_mm)
    if size_mm > smallest_length_mm:
        raise ValueError(
            f"size_mm = {size_mm!r} is not allowed: must be <= {smallest_length_mm:g} mm "
            "(the smallest dimension of the geometry)"
        )
    if order not in (1, 2):
        raise ValueError(f"order = {order!r} is not allowed: must be 1 or 2")


def _mesh_and_write(gmsh, dim: int, size_mm: float, order: int, path: Path) -> Path:
    """Mesh with uniform element size ``size_mm``, set the order, write MSH 4.1 (binary)."""
    gmsh.option.setNumber("Mesh.MeshSizeMin", size_mm)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size_mm)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay: well-shaped triangles
    gmsh.model.mesh.generate(dim)
    if order == 2:
        gmsh.model.mesh.setOrder(2)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    gmsh.write(str(path))
    return path


def thick_cylinder(
    path: str | Path,
    inner_radius_mm: float,
    outer_radius_mm: float,
    size_mm: float,
    order: int = 2,
) -> Path:
    """Quarter ring A <= r <= B in the first quadrant (plane strain), written to ``path``."""
    _check_shell(inner_radius_mm, outer_radius_mm, size_mm, order)
    A, B = float(inner_radius_mm), float(outer_radius_mm)
    with gmsh_session() as gmsh:
        occ = gmsh.model.occ
        gmsh.model.add("thick_cylinder")
        c = occ.addPoint(0, 0, 0)
        p1, p2 = occ.addPoint(A, 0, 0), occ.addPoint(B, 0, 0)
        p3, p4 = occ.addPoint(0, B, 0), occ.addPoint(0, A, 0)
        y0 = occ.addLine(p1, p2)
        outer = occ.addCircleArc(p2, c, p3)
        x0 = occ.addLine(p3, p4)
        inner = occ.addCircleArc(p4, c, p1)
        loop = occ.addCurveLoop([y0, outer, x0, inner])
        surface = occ.addPlaneSurface([loop])
        occ.remove([(0, c)])
        occ.synchronize()
        for name, tag in (("inner", inner), ("outer", outer), ("x0", x0), ("y0", y0)):
            gmsh.model.addPhysicalGroup(1, [tag], name=name)
        gmsh.model.addPhysicalGroup(2, [surface], name="silicone")
        return _mesh_and_write(gmsh, 2, size_mm, order, Path(path))


def mapped_ring_divisions(inner_radius_mm: float, outer_radius_mm: float, size_mm: float
                          ) -> tuple[int, int]:
    """(radial, circumferential) element divisions of the mapped quarter ring: edges of about
    ``size_mm`` across the wall and along the mid-radius arc."""
    wall = outer_radius_mm - inner_radius_mm
    arc = 0.25 * math.pi * (inner_radius_mm + outer_radius_mm)
    return (max(1, math.ceil(wall / size_mm - 1e-9)), max(1, math.ceil(arc / size_mm - 1e-9)))


def thick_cylinder_mapped(
    path: str | Path | None,
    inner_radius_mm: float,
    outer_radius_mm: float,
    size_mm: float,
    order: int = 2,
):
    """Structured quarter ring: a (radius, angle) grid, each cell split into two triangles,
    ALL nodes (mid-edge ones too) mapped by x = r cos(theta), y = r sin(theta).

    The elements are then curved in x-y, straight in (r, theta), so the radial displacement
    field u_r(R) of the inflated ring is represented far better than on gmsh's straight-sided
    interior elements (measured: 210 DOFs reach an inner-stretch error of 9e-6 at stretch 1.5,
    gmsh's transfinite triangles with straight interior edges 3.8e-4, its unstructured ones
    need ~1600 DOFs). It is the triangle analogue of the usual mapped quad9 ring. Returns a
    ``meshio.Mesh`` (triangle6 / triangle cells, line3 / line boundary cells, gmsh physical
    tags), written as MSH 2.2 (binary) to ``path`` unless None.
    """
    import meshio
    import numpy as np

    _check_shell(inner_radius_mm, outer_radius_mm, size_mm, order)
    n_r, n_t = mapped_ring_divisions(inner_radius_mm, outer_radius_mm, size_mm)
    k = int(order)  # lattice nodes per element edge - 1
    m_r, m_t = k * n_r + 1, k * n_t + 1
    r = np.linspace(inner_radius_mm, outer_radius_mm, m_r)
    t = np.linspace(0.0, 0.5 * math.pi, m_t)
    rr, tt = np.meshgrid(r, t, indexing="ij")
    points = np.zeros((m_r * m_t, 3))
    points[:, 0] = (rr * np.cos(tt)).ravel()
    points[:, 1] = (rr * np.sin(tt)).ravel()
    points[tt.ravel() == t[-1], 0] = 0.0  # exactly on the symmetry line x = 0
    node = np.arange(m_r * m_t).reshape(m_r, m_t)
    i0, j0 = np.meshgrid(k * np.arange(n_r), k * np.arange(n_t), indexing="ij")
    i0, j0 = i0.ravel(), j0.ravel()

    def at(di: int, dj: int) -> np.ndarray:
        return node[i0 + di, j0 + dj]

    # counter-clockwise in (r, theta), hence in (x, y); mid-edge nodes in VTK/gmsh order
    if k == 2:
        lower = [at(0, 0), at(2, 0), at(2, 2), at(1, 0), at(2, 1), at(1, 1)]
        upper = [at(0, 0), at(2, 2), at(0, 2), at(1, 1), at(1, 2), at(0, 1)]
    else:
        lower = [at(0, 0), at(1, 0), at(1, 1)]
        upper = [at(0, 0), at(1, 1), at(0, 1)]
    cells = np.concatenate([np.stack(lower, axis=1), np.stack(upper, axis=1)])

    def chain(line: np.ndarray) -> np.ndarray:  # boundary line cells: ends, then the middle
        ends = np.stack([line[:-1:k], line[k::k]], axis=1)
        return np.column_stack([ends, line[1::k]]) if k == 2 else ends

    boundary = {"inner": chain(node[0, :]), "outer": chain(node[-1, :]),
                "y0": chain(node[:, 0]), "x0": chain(node[:, -1])}
    cell_type, line_type = ("triangle6", "line3") if k == 2 else ("triangle", "line")
    blocks = [meshio.CellBlock(line_type, c) for c in boundary.values()]
    blocks.append(meshio.CellBlock(cell_type, cells))
    tags = [np.full(len(c), i + 1) for i, c in enumerate(boundary.values())]
    tags.append(np.full(len(cells), 1))
    field_data = {name: np.array([i + 1, 1]) for i, name in enumerate(boundary)}
    field_data["silicone"] = np.array([1, 2])
    mesh = meshio.Mesh(points, blocks, cell_data={"gmsh:physical": tags,
                                                  "gmsh:geometrical": tags},
                       field_data=field_data)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        meshio.write(str(path), mesh, file_format="gmsh22", binary=True)  # 4.1 needs entities
    return mesh


def thick_sphere(
    path: str | Path,
    inner_radius_mm: float,
    outer_radius_mm: float,
    size_mm: float,
    order: int = 2,
) -> Path:
    """Octant shell A <= r <= B, x, y, z >= 0 (3D), written to ``path``."""
    _check_shell(inner_radius_mm, outer_radius_mm, size_mm, order)
    A, B = float(inner_radius_mm), float(outer_radius_mm)
    with gmsh_session() as gmsh:
        occ = gmsh.model.occ
        gmsh.model.add("thick_sphere")
        shell, _ = occ.cut([(3, occ.addSphere(0, 0, 0, B))], [(3, occ.addSphere(0, 0, 0, A))])
        box = occ.addBox(0, 0, 0, 2 * B, 2 * B, 2 * B)
        octant, _ = occ.intersect(shell, [(3, box)])
        occ.synchronize()
        groups: dict[str, list[int]] = {k: [] for k in ("inner", "outer", "x0", "y0", "z0")}
        tol = 1e-6 * B
        for _, tag in gmsh.model.getBoundary(octant, oriented=False):
            xmax, ymax, zmax = gmsh.model.getBoundingBox(2, tag)[3:]
            if xmax < tol:
                groups["x0"].append(tag)
            elif ymax < tol:
                groups["y0"].append(tag)
            elif zmax < tol:
                groups["z0"].append(tag)
            elif max(xmax, ymax, zmax) < 0.5 * (A + B):
                groups["inner"].append(tag)
            else:
                groups["outer"].append(tag)
        if any(len(v) != 1 for v in groups.values()):
            raise RuntimeError(f"thick_sphere: unexpected OCC faces {groups}")
        for name, tags in groups.items():
            gmsh.model.addPhysicalGroup(2, tags, name=name)
        gmsh.model.addPhysicalGroup(3, [t for _, t in octant], name="silicone")
        return _mesh_and_write(gmsh, 3, size_mm, order, Path(path))


def block(
    path: str | Path,
    lengths_mm: tuple[float, ...] = (1.0, 1.0, 1.0),
    size_mm: float = 0.5,
    order: int = 2,
) -> Path:
    """Box (3 lengths) or rectangle (2 lengths) at the origin with faces tagged per side."""
    if len(lengths_mm) not in (2, 3):
        raise ValueError(
            f"lengths_mm = {list(lengths_mm)!r} is not allowed: give 2 (plane strain) "
            "or 3 (3D) lengths"
        )
    for i, length in enumerate(lengths_mm):
        _check_positive(f"lengths_mm[{i}]", length)
    _check_mesh(size_mm, order, min(lengths_mm))
    dim = len(lengths_mm)
    axes = "xyz"[:dim]
    with gmsh_session() as gmsh:
        occ = gmsh.model.occ
        gmsh.model.add("block")
        if dim == 3:
            body = occ.addBox(0, 0, 0, *lengths_mm)
        else:
            body = occ.addRectangle(0, 0, 0, *lengths_mm)
        occ.synchronize()
        groups: dict[str, list[int]] = {f"{a}{s}": [] for a in axes for s in "01"}
        for _, tag in gmsh.model.getBoundary([(dim, body)], oriented=False):
            bbox = gmsh.model.getBoundingBox(dim - 1, tag)
            lo, hi = bbox[:3], bbox[3:]
            for i, a in enumerate(axes):
                tol = 1e-6 * lengths_mm[i]  # gmsh pads OCC bounding boxes by ~1e-7
                if hi[i] - lo[i] < tol:
                    side = "0" if abs(lo[i]) < tol else "1"
                    groups[f"{a}{side}"].append(tag)
        for name, tags in groups.items():
            gmsh.model.addPhysicalGroup(dim - 1, tags, name=name)
        gmsh.model.addPhysicalGroup(dim, [body], name="silicone")
        return _mesh_and_write(gmsh, dim, size_mm, order, Path(path))


def _check_shell(
    inner_radius_mm: float, outer_radius_mm: float, size_mm: float, order: int
) -> None:
    """Validate a ring/shell A < B and its mesh size and order, before any meshing."""
    _check_positive("inner_radius_mm", inner_radius_mm)
    _check_radii(inner_radius_mm, outer_radius_mm)
    _check_mesh(size_mm, order, outer_radius_mm - inner_radius_mm)


def _check_radii(inner_radius_mm: float, outer_radius_mm: float) -> None:
    _check_positive("outer_radius_mm", outer_radius_mm)
    if not outer_radius_mm > inner_radius_mm:
        raise ValueError(
            f"outer_radius_mm = {outer_radius_mm!r} is not allowed: must be > "
            f"inner_radius_mm = {inner_radius_mm!r}"
        )
