"""Tagged quadratic meshes with gmsh: tetra10 (3D) and triangle6 (axisymmetric, x = r, y = z).

* :func:`apply_mesh_size`: global size plus refinement boxes in the thin expansion zones, so
  that at least ``thin_elements`` quadratic elements span the membrane thickness
  (element size <= thickness / thin_elements), and curvature-based sizing that resolves
  the coil wire.
* :func:`generate`: mesh, elevate to order 2 (straight-sided), and report counts, meshed
  volumes per group and the minimum scaled Jacobian of the straight elements
  (:func:`scaled_jacobian`).
* :func:`build_axisymmetric_model`: the (r, z) profile of a FAU or FAE as a 2D gmsh model
  with physical curves ``cavity_L{j}``, ``base``, ``top``, ``axis`` and surfaces
  ``silicone``, ``coil`` (the coil sections as closed rings: an approximation of the helix).
* :func:`read_skfem`: read a written ``.msh`` back with meshio into scikit-fem (``MeshTet2`` /
  ``MeshTri2``) with subdomains and boundaries by name. meshio already reorders gmsh's tetra10
  (its nodes 8 and 9 are swapped relative to scikit-fem/VTK); boundaries are matched by the
  facets' corner vertices, not by midpoints (DESIGN.md pitfall on curved quadratic facets).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from geometry import profile
from geometry.parameters import FAEParameters, ParameterError
from geometry.solids import BuiltModel

#: gmsh element type codes
TET10, TRI6, TET4, TRI3 = 11, 9, 4, 2


@dataclass
class MeshReport:
    """Counts and quality of the generated volume mesh.

    ``min_scaled_jacobian`` is the smallest scaled Jacobian of the straight (corner) simplex
    of any element, :func:`scaled_jacobian` (1 regular, 1/sqrt(2) a right-corner tetra, 0
    flat, < 0 inverted). gmsh's own ``minSJ`` (min/max of the Jacobian determinant inside the
    element) is 1 for every straight-sided quadratic element, so it says nothing here.
    ``min_sicn`` is gmsh's signed inverse condition number (0 degenerate .. 1 regular).
    ``volumes_mm3`` is the meshed volume (3D; 2D: area in mm^2) of every physical group of
    the mesh's dimension, e.g. the coil's, which the linear facets make smaller than the CAD.
    """

    path: str
    nodes: int
    elements: int
    element_type: str
    min_scaled_jacobian: float
    min_sicn: float
    groups: dict[str, int]
    volumes_mm3: dict[str, float]

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def scaled_jacobian(corners: np.ndarray) -> np.ndarray:
    """Scaled Jacobian of straight simplices: ``(k, 4, 3)`` tetra or ``(k, 3, 2)`` triangle
    corners -> ``(k,)``.

    Tetra (Verdict's definition): ``sqrt(2) det[x1-x0, x2-x0, x3-x0] / max_i(l_a l_b l_c)``,
    the maximum over the corners i of the product of the three edge lengths at i. Triangle:
    ``(2/sqrt(3)) 2A / max_i(l_a l_b)``. 1 for the regular simplex, 0 flat, < 0 inverted.
    """
    x = np.asarray(corners, dtype=float)
    nc = x.shape[1]
    edge = {(i, j): np.linalg.norm(x[:, j] - x[:, i], axis=1)
            for i in range(nc) for j in range(i + 1, nc)}
    length = lambda i, j: edge[(min(i, j), max(i, j))]  # noqa: E731
    products = [np.prod([length(i, j) for j in range(nc) if j != i], axis=0) for i in range(nc)]
    d = x[:, 1:] - x[:, :1]  # (k, dim, dim) edge vectors from corner 0
    det = np.linalg.det(d)
    scale = math.sqrt(2.0) if nc == 4 else 2.0 / math.sqrt(3.0)
    return scale * det / np.max(products, axis=0)


#: Default global element size (mm) and elements around the coil wire's circumference
#: (12 keeps the meshed coil within ~3.5 % of the CAD volume; docs/geometry.md).
DEFAULT_SIZE_MM = 2.5
WIRE_ELEMENTS = 12
AXISYM_WIRE_ELEMENTS = 8
#: Largest global element size (mm): beyond it the curvature and thin-wall sizes decide alone.
MAX_SIZE_MM = 50.0
#: Default limit on the estimated tetra10 count: 1.1-1.5 GB of memory per million elements
#: were measured for build (docs/geometry.md), so 10 M needs about 11-15 GB.
MAX_ELEMENTS = 10_000_000


def check_size(size_mm: float) -> float:
    """``size_mm`` as a float, or ``ParameterError``: a finite number in (0, 50] mm."""
    if isinstance(size_mm, bool) or not isinstance(size_mm, int | float) or not (
        math.isfinite(size_mm) and 0 < size_mm <= MAX_SIZE_MM
    ):
        raise ParameterError("size_mm", size_mm, f"a number in (0, {MAX_SIZE_MM:g}] mm")
    return float(size_mm)


@dataclass(frozen=True)
class MeshSettings:
    """Resolution of the tetra10 mesh (the ``[mesh]`` table).

    Attributes:
        size_mm: global element size, mm.
        thin_elements: quadratic elements through the thin expansion membrane.
        wire_elements: elements around the coil wire's circumference (curvature sizing).
        max_elements: refuse a mesh whose estimated tetra10 count exceeds this
            (:func:`geometry.mesh_budget.check_element_budget`).
    """

    size_mm: float = DEFAULT_SIZE_MM
    thin_elements: int = 2
    wire_elements: int = WIRE_ELEMENTS
    max_elements: int = MAX_ELEMENTS

    def __post_init__(self) -> None:
        object.__setattr__(self, "size_mm", check_size(self.size_mm))
        for name, lo, hi in (("thin_elements", 1, 6), ("wire_elements", 3, 24),
                             ("max_elements", 1000, 10**9)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
                raise ParameterError(name, value, f"integer in [{lo}, {hi}]")


def apply_mesh_size(
    built: BuiltModel,
    size_mm: float = DEFAULT_SIZE_MM,
    thin_elements: int = 2,
    dim: int = 3,
    wire_elements: int = WIRE_ELEMENTS,
) -> float:
    """Set global and thin-wall mesh sizes; return the size used in the thin walls (mm).

    Thin walls (the expansion zones' boxes) get ``thickness / thin_elements``; curved faces
    get ``wire_elements`` elements per full circle (resolves the coil wire and the channel
    bores, no effect on the large radii at the default size).
    """
    import gmsh

    size = check_size(size_mm)
    thin = min(size, built.thin_wall_mm / thin_elements)
    fld = gmsh.model.mesh.field
    boxes = []
    for xmin, ymin, zmin, xmax, ymax, zmax in built.fold_zones:
        b = fld.add("Box")
        if dim == 3:
            lims = (xmin, xmax, ymin, ymax, zmin, zmax)
        else:  # (r, z) plane: x = r, y = z
            lims = (xmin, xmax, zmin, zmax, -1.0, 1.0)
        for key, v in zip(("XMin", "XMax", "YMin", "YMax", "ZMin", "ZMax"), lims, strict=True):
            fld.setNumber(b, key, v)
        fld.setNumber(b, "VIn", thin)
        fld.setNumber(b, "VOut", size)
        fld.setNumber(b, "Thickness", size)
        boxes.append(b)
    if boxes:
        m = fld.add("Min")
        fld.setNumbers(m, "FieldsList", boxes)
        fld.setAsBackgroundMesh(m)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    wire_size = math.pi * built.wire_diameter_mm / wire_elements
    gmsh.option.setNumber("Mesh.MeshSizeMin", min(thin, built.wire_diameter_mm / 2, wire_size) / 2)
    if dim == 3:
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", wire_elements)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    else:
        # 2D: curvature sizing is slow on this geo model (docs/geometry.md); the wire
        # circles carry point sizes instead (AXISYM_WIRE_ELEMENTS per circle).
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 1)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    return thin


def generate(built: BuiltModel, dim: int = 3, path: str | Path | None = None) -> MeshReport:
    """Mesh (order 2), compute quality, optionally write ``path`` (gmsh 4.1 ``.msh``)."""
    import gmsh

    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("Mesh.Algorithm3D", 10 if dim == 3 else 1)
    # Straight-sided quadratic elements: curved ones on the spline coil cost more time and
    # left inverted elements (docs/geometry.md); the error is the facets' chordal error.
    gmsh.option.setNumber("Mesh.ElementOrder", 2)
    gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
    gmsh.model.mesh.generate(dim)
    etype = TET10 if dim == 3 else TRI6
    nc = dim + 1  # corner nodes come first in gmsh's node order
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    where = np.full(int(node_tags.max()) + 1, -1, dtype=np.int64)
    where[node_tags.astype(np.int64)] = np.arange(len(node_tags))
    xyz = coords.reshape(-1, 3)[:, :dim]
    tags: list[int] = []
    sj: list[np.ndarray] = []
    groups: dict[str, int] = {}
    volumes: dict[str, float] = {}
    for d, ptag in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(d, ptag)
        count, volume = 0, 0.0
        for ent in gmsh.model.getEntitiesForPhysicalGroup(d, ptag):
            types, etags, enodes = gmsh.model.mesh.getElements(d, ent)
            for t, e, nodes in zip(types, etags, enodes, strict=True):
                count += len(e)
                if d == dim and t == etype:
                    tags += [int(x) for x in e]
                    npe = len(nodes) // len(e)
                    corner = xyz[where[np.asarray(nodes, dtype=np.int64).reshape(-1, npe)[:, :nc]]]
                    sj.append(scaled_jacobian(corner))
                    det = np.linalg.det(corner[:, 1:] - corner[:, :1])
                    volume += float(np.sum(np.abs(det))) / math.factorial(dim)
        groups[name] = count
        if d == dim:
            volumes[name] = volume
    if not tags:
        raise RuntimeError("mesh generation produced no volume elements")
    sicn = gmsh.model.mesh.getElementQualities(tags, "minSICN")
    out = ""
    if path is not None:
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(path))
        out = str(path)
    return MeshReport(
        path=out,
        nodes=len(node_tags),
        elements=len(tags),
        element_type="tetra10" if dim == 3 else "triangle6",
        min_scaled_jacobian=float(np.min(np.concatenate(sj))),
        min_sicn=float(np.min(sicn)),
        groups=groups,
        volumes_mm3=volumes,
    )


# -- axisymmetric profile model ------------------------------------------------------------


def build_axisymmetric_model(fae: FAEParameters, coil: bool = True) -> BuiltModel:
    """The (r, z) section of an FAE (``layers == 1``: a FAU) as a tagged 2D gmsh model.

    Off-axis channels of layers > 1 are not axisymmetric and are left out (those cavities are
    closed in this model); layer 1 keeps its axial inlet. ``coil=False``: silicone only (the
    FEA variant embeds the coil).
    """
    import gmsh

    geo = gmsh.model.geo
    fau, n = fae.fau, fae.layers
    segs = profile.stack_segments(fau, n)
    poly = profile.silicone_outline(fau, n)
    key = {tuple(np.round(p, 9)): geo.addPoint(float(p[0]), float(p[1]), 0.0) for p in poly}
    curves: dict[str, list[int]] = {}
    loop: list[int] = []
    for s in segs:
        pts = [key[tuple(np.round(p, 9))] for p in s.points]
        for a, b in itertools.pairwise(pts):
            line = geo.addLine(a, b)
            loop.append(line)
            curves.setdefault(s.name, []).append(line)
    outer = geo.addCurveLoop(loop)
    rw = fau.wire_diameter_mm / 2
    lc = 2 * math.pi * rw / AXISYM_WIRE_ELEMENTS
    holes, disks = [], []
    for r, z in profile.coil_sections(fau, n) if coil else []:
        c = geo.addPoint(r, z, 0, lc)
        p = [geo.addPoint(r + rw * dx, z + rw * dy, 0, lc)
             for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1))]
        arcs = [geo.addCircleArc(p[i], c, p[(i + 1) % 4]) for i in range(4)]
        cl = geo.addCurveLoop(arcs)
        holes.append(cl)
        disks.append(geo.addPlaneSurface([cl]))
    silicone = geo.addPlaneSurface([outer, *holes])
    geo.synchronize()
    built = BuiltModel(kind="fae_axisym" if n > 1 else "fau_axisym")
    built.volumes = {"silicone": [silicone], "coil": disks} if coil else {"silicone": [silicone]}
    built.surfaces = {k: v for k, v in sorted(curves.items()) if k != "outer"}
    for name, tags in built.volumes.items():
        gmsh.model.addPhysicalGroup(2, tags, name=name)
    for name, tags in built.surfaces.items():
        gmsh.model.addPhysicalGroup(1, tags, name=name)
    R = fau.outer_radius_mm
    built.fold_zones = []
    for k in range(1, n + 1):
        zb = (k - 1) * fau.height_mm
        tp, he, h = fau.plate_thickness_mm, fau.expansion_zone_height_mm, fau.height_mm
        for z0, z1 in ((zb + tp, zb + tp + he), (zb + h - tp - he, zb + h - tp)):
            built.fold_zones.append((R - fau.fold_depth_mm - 2 * fau.fold_wall_width_mm, 0.0,
                                     z0, R + 0.5, 0.0, z1))
    built.wire_diameter_mm = fau.wire_diameter_mm
    built.thin_wall_mm = fau.expansion_wall_thickness_mm
    built.z_top_mm = fae.height_mm
    return built


# -- read back into scikit-fem ---------------------------------------------------------------


def read_skfem(path: str | Path) -> Any:
    """Read a gmsh ``.msh`` with meshio into scikit-fem with named subdomains and boundaries.

    Returns ``MeshTet2`` (tetra10 files) or ``MeshTri2`` (triangle6 files); ``subdomains``
    are element index arrays per physical volume (2D: surface) group, ``boundaries`` facet
    index arrays per physical surface (2D: curve) group, matched by corner vertices.
    """
    import meshio
    import skfem
    from skfem.io.meshio import from_meshio

    m = meshio.read(str(path))
    mesh = from_meshio(m)
    is3d = isinstance(mesh, skfem.MeshTet2)
    facet_type = "triangle6" if is3d else "line3"
    nv = 3 if is3d else 2
    # scikit-fem renumbers a quadratic mesh's vertices to 0..nv-1 in sorted order of the
    # file's vertex indices (Mesh.__post_init__); map file indices the same way
    vertices = np.unique(m.cells_dict["tetra10" if is3d else "triangle6"][:, : nv + 1])
    def keys(f: np.ndarray) -> np.ndarray:  # (k, nv) sorted vertex indices -> one int64
        k = np.zeros(len(f), dtype=np.int64)
        for col in range(f.shape[1]):
            k = k * (1 << 21) + f[:, col].astype(np.int64)
        return k

    facet_keys = keys(np.sort(mesh.facets, axis=0).T)
    order = np.argsort(facet_keys)
    boundaries: dict[str, np.ndarray] = {}
    for name, blocks in m.cell_sets_dict.items():
        if facet_type not in blocks or name.startswith("gmsh:"):
            continue
        corners = m.cells_dict[facet_type][blocks[facet_type]][:, :nv]
        pos = np.searchsorted(vertices, corners).clip(0, len(vertices) - 1)
        if not np.all(vertices[pos] == corners):
            raise RuntimeError(f"boundary '{name}' uses nodes that are not element vertices")
        want = keys(np.sort(pos, axis=1))
        at = np.searchsorted(facet_keys, want, sorter=order).clip(0, len(order) - 1)
        idx = order[at]
        if not np.all(facet_keys[idx] == want):
            raise RuntimeError(f"boundary '{name}' has facets that are not mesh facets")
        boundaries[name] = idx.astype(np.int64)
    return mesh.with_boundaries(boundaries)
