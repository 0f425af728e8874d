"""FEA meshes of the FAU, the FAE and the robot: silicone only, the coil as an embedded curve.

:func:`build_fea_mesh` writes a gmsh 4.1 ``.msh`` and a JSON sidecar ``<stem>.json``; the
contract with ``fea`` (docs/fea-meshes.md):

* one volume group ``silicone`` (3D tetra10; axisymmetric triangle6 with x = r, y = z); no
  wire and no platform volumes (the platforms are rigid bodies in the FEA);
* boundary groups (3D surfaces, axisymmetric curves): ``cavity_L{j}`` (FAU/FAE; layer 1 at
  the base, with its inlet / channel walls) or ``cavity_E{i}_L{j}`` (robot, FAE i in the
  paper's numbering and phase), ``base`` and ``top``; for the robot also ``base_E{i}`` and
  ``top_E{i}``, the faces each FAE bonds to the fixed and to the moving platform (``base``
  and ``top`` are their unions and carry the higher physical tags, so a reader that keeps one
  tag per element sees the per-FAE groups); axisymmetric also ``axis``;
* ``coil``: 3D a group of dimension 1, 2-node lines along each wire centre line
  (:mod:`geometry.coil_path`; their nodes are not mesh nodes); axisymmetric a group of
  dimension 0, one vertex at each wire-section centre (r, z).

Thin walls: the fold membranes are cut (an OCC fragment with radial planes and annuli at
the fold levels) into hexahedron-like pieces, one per fold flank and angular sector (at most
60 degrees), and meshed transfinite: ``thin_elements`` tetrahedra through the wall, two
along each flank and ``ring_size_mm`` around the axis, instead of an isotropic
``t / thin_elements`` everywhere (3.7x fewer elements for the FAE). Every piece takes one
orientation (across the wall outwards, up the flank, counter-clockwise), so neighbouring
pieces split their shared faces alike. gmsh splits each hex
cell of a transfinite volume along fixed diagonals; a surface whose own triangulation
differs is re-meshed with the other arrangement, and a mesh that still does not conform is
an error. The sectors around the channel ribs (solid silicone) stay unstructured. The rest
is gmsh's Delaunay 3D, graded from the structured faces. The boundary groups are assigned
from where each meshed face lies (:func:`_classify_boundary`), not from CAD tags.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from geometry import arc_nodes, coil_path, membrane, mesh, profile, solids
from geometry.parameters import FAEParameters, RobotGeometryParameters

#: Bumped when the mesh a given input produces changes (part of the input hash).
FORMAT_VERSION = 5
KINDS = ("fau", "fae", "robot")
ANALYSES = ("3d", "axisymmetric")
#: Global element size (mm) of the shipped FEA meshes.
DEFAULT_SIZE_MM = 3.0
#: Elements around the bore of inlets and channels (curvature sizing).
BORE_ELEMENTS = 8
#: Default membrane element length around the axis, as a share of ``size_mm``: 0.75 put the
#: FAE at 57k tets (0.5: 78k) with 0.6 x 1.0 x 2.25 mm cells in the membrane.
RING_FACTOR = 0.75
#: Angular sectors of the structured membrane are at most this wide (radians).
MAX_SECTOR_RAD = math.radians(60.0)
#: Rib sectors (unstructured, the rib is solid): the rib's half width plus this margin at
#: the membrane's inner radius (mm); the membrane statistics leave them out too.
RIB_MARGIN_MM = 0.5

Progress = Callable[..., None]


def _quiet(stage: str, done: float, total: float | None = None, info: str = "") -> None:
    del stage, done, total, info


@dataclass
class FeaMeshReport:
    """What :func:`build_fea_mesh` wrote and measured (lengths mm, times s)."""

    path: str
    sidecar: str
    kind: str
    analysis: str
    input_hash: str
    nodes: int
    elements: int
    element_type: str
    groups: dict[str, int]
    coil_cells: int
    coil_length_mm: float
    min_scaled_jacobian: float
    membrane_method: str
    membrane_elements_through: dict[str, Any]
    seconds: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


# -- inputs ----------------------------------------------------------------------------------


def check_inputs(
    kind: str,
    analysis: str,
    size_mm: float,
    thin_elements: int,
    ring_size_mm: float | None,
    segments_per_turn: int,
) -> None:
    """Raise ``ValueError`` naming the field for any bad input (before any CAD work)."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r} is not allowed: one of {', '.join(KINDS)}")
    if analysis not in ANALYSES:
        raise ValueError(f"analysis = {analysis!r} is not allowed: one of {', '.join(ANALYSES)}")
    if kind == "robot" and analysis != "3d":
        raise ValueError("analysis = 'axisymmetric' is not allowed for kind = 'robot': '3d'")
    v = size_mm
    if isinstance(v, bool) or not isinstance(v, int | float) or not (
        math.isfinite(v) and 0.2 <= v <= 20.0
    ):
        raise ValueError(f"size_mm = {v!r} is not allowed: a number in [0.2, 20] mm")
    r = ring_size_mm
    if r is not None and (isinstance(r, bool) or not isinstance(r, int | float) or not (
        math.isfinite(r) and 0.1 <= r <= 20.0
    )):
        raise ValueError(f"ring_size_mm = {r!r} is not allowed: a number in [0.1, 20] mm")
    if isinstance(thin_elements, bool) or not isinstance(thin_elements, int) or not (
        1 <= thin_elements <= 6
    ):
        raise ValueError(f"thin_elements = {thin_elements!r} is not allowed: integer in [1, 6]")
    coil_path._check_segments(segments_per_turn)


def part_fae(kind: str, params: RobotGeometryParameters) -> FAEParameters:
    """The FAE a part is made of (a FAU is a one-layer FAE)."""
    if kind == "fau":
        return FAEParameters(fau=params.fae.fau, layers=1)
    return params.fae


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def geometry_parameters(kind: str, params: RobotGeometryParameters) -> dict[str, Any]:
    """The parameters a part depends on, as plain data (FAU: ``fau``; FAE: ``fae``; robot:
    the whole set)."""
    fae = part_fae(kind, params)
    if kind == "fau":
        return {"fau": _plain(fae.fau)}
    if kind == "fae":
        return {"fae": _plain(fae)}
    return {"robot_geometry": _plain(params)}


def input_hash(
    kind: str,
    analysis: str,
    params: RobotGeometryParameters,
    size_mm: float = DEFAULT_SIZE_MM,
    thin_elements: int = 2,
    ring_size_mm: float | None = None,
    segments_per_turn: int = coil_path.SEGMENTS_PER_TURN,
) -> str:
    """SHA-256 (hex) of everything the mesh depends on, for caching."""
    data = {
        "format": FORMAT_VERSION,
        "kind": kind,
        "analysis": analysis,
        "geometry": geometry_parameters(kind, params),
        "size_mm": float(size_mm),
        "thin_elements": int(thin_elements),
        "ring_size_mm": None if ring_size_mm is None else float(ring_size_mm),
        "segments_per_turn": int(segments_per_turn),
    }
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


# -- 3D -----------------------------------------------------------------------------------------


@dataclass
class _Frame:
    """One FAE's placement: axis at (x, y), rotated by ``phase`` about z (radians)."""

    x: float
    y: float
    phase: float


def _frames(kind: str, params: RobotGeometryParameters) -> list[_Frame]:
    if kind != "robot":
        return [_Frame(0.0, 0.0, 0.0)]
    R = params.robot.radius_mm
    return [_Frame(R * math.cos(phi), R * math.sin(phi), phi)
            for _, phi in sorted(params.fae_phase_angles_rad.items())]


def _sizes(fae: FAEParameters, size_mm: float, thin_elements: int) -> None:
    """Global size ``size_mm``, graded from the boundary meshes (the structured membrane
    faces); curvature sizing gives the inlet and channel bores ``BORE_ELEMENTS`` elements
    around."""
    import gmsh

    thin = fae.fau.expansion_wall_thickness_mm / thin_elements
    gmsh.option.setNumber("Mesh.MeshSizeMax", size_mm)
    gmsh.option.setNumber("Mesh.MeshSizeMin", thin / 2)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", BORE_ELEMENTS)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)


def _sector_planes(fae: FAEParameters) -> tuple[list[float], dict[int, int]]:
    """Local angles of the radial cut planes (the revolution seam, each rib's sector bounds,
    and enough between them for sectors of at most ``MAX_SECTOR_RAD``), and the sectors
    around a channel: sector index -> the layer j the channel feeds (FAUs below j carry its
    rib there)."""
    fau = fae.fau
    two_pi = 2 * math.pi
    seam = solids._seam_angle(fae) % two_pi
    fixed = [seam]
    ribs: list[float] = []
    if fae.layers > 1:
        r_in = fau.outer_radius_mm - fau.fold_depth_mm - fau.fold_wall_width_mm
        half = math.asin(min(1.0, (fae.rib_width_mm / 2 + RIB_MARGIN_MM) / r_in))
        for a in fae.channel_angles_deg:
            c = math.radians(a) % two_pi
            ribs.append(c)
            fixed += [(c - half) % two_pi, (c + half) % two_pi]
    fixed = sorted(set(round(a, 12) for a in fixed))
    planes: list[float] = []
    for i, a in enumerate(fixed):
        b = fixed[(i + 1) % len(fixed)] + (two_pi if i + 1 == len(fixed) else 0.0)
        n = max(1, math.ceil((b - a) / MAX_SECTOR_RAD - 1e-9))
        planes += [(a + (b - a) * k / n) % two_pi for k in range(n)]
    planes = sorted(planes)
    rib_sectors: dict[int, int] = {}
    for i, a in enumerate(planes):
        b = planes[(i + 1) % len(planes)] + (two_pi if i + 1 == len(planes) else 0.0)
        mid = 0.5 * (a + b)
        for j, c in enumerate(ribs, start=2):
            if abs((mid - c + math.pi) % two_pi - math.pi) < 1e-6:
                rib_sectors[i] = j
    return planes, rib_sectors


def _membrane_tools(fae: FAEParameters, frame: _Frame, planes: list[float],
                    rib_sectors: dict[int, int]) -> list[int]:
    """Cut faces (OCC surface tags) that split the fold membranes into hex-like pieces: a
    radial rectangle per plane and zone, an annular sector per fold level and sector (none
    in the rib sectors, whose rib is solid)."""
    import gmsh

    occ = gmsh.model.occ
    fau = fae.fau
    R, d, w = fau.outer_radius_mm, fau.fold_depth_mm, fau.fold_wall_width_mm
    r0, r1 = R - d - w - 0.3, R + 0.3
    tools: list[int] = []
    for k in range(1, fae.layers + 1):
        for z0, z1 in profile.fold_zone_z_mm(fau, k):
            for a in planes:
                rect = occ.addRectangle(r0, z0, 0.0, r1 - r0, z1 - z0)
                occ.rotate([(2, rect)], 0, 0, 0, 1, 0, 0, math.pi / 2)
                occ.rotate([(2, rect)], 0, 0, 0, 0, 0, 1, a)
                tools.append(rect)
            for r, z in profile._fold_outer(fau, z0):
                for i, a in enumerate(planes):
                    if rib_sectors.get(i, 0) > k:  # FAU k carries this channel's rib
                        continue
                    b = planes[(i + 1) % len(planes)] + (
                        2 * math.pi if i + 1 == len(planes) else 0.0)
                    p, q = occ.addPoint(r - w, 0, z), occ.addPoint(r + 0.3, 0, z)
                    line = occ.addLine(p, q)
                    out = occ.revolve([(1, line)], 0, 0, 0, 0, 0, 1, b - a)
                    face = next(t for dd, t in out if dd == 2)
                    occ.rotate([(2, face)], 0, 0, 0, 0, 0, 1, a)
                    occ.remove([(1, line)], recursive=True)
                    tools.append(face)
    moved = [(2, t) for t in tools]
    if frame.phase:
        occ.rotate(moved, 0, 0, 0, 0, 0, 1, frame.phase)
    if frame.x or frame.y:
        occ.translate(moved, frame.x, frame.y, 0)
    return tools




def _partition(tool_faces: list[int]) -> None:
    """Fragment the silicone with the cut faces and drop their parts outside it."""
    import gmsh

    occ = gmsh.model.occ
    vols = [(3, t) for _, t in gmsh.model.getEntities(3)]
    occ.fragment(vols, [(2, t) for t in tool_faces])
    occ.synchronize()
    for dim in (2, 1, 0):
        loose = [(dim, t) for _, t in gmsh.model.getEntities(dim)
                 if len(gmsh.model.getAdjacencies(dim, t)[0]) == 0]
        if loose:
            occ.remove(loose, recursive=False)
            occ.synchronize()


def _sector_span(planes: list[float], angle: float) -> float:
    for i, a in enumerate(planes):
        b = planes[(i + 1) % len(planes)] + (2 * math.pi if i + 1 == len(planes) else 0.0)
        if a <= angle < b or a <= angle + 2 * math.pi < b:
            return b - a
    return 2 * math.pi / len(planes)


def _local(p: np.ndarray, fr: _Frame) -> tuple[float, float, float]:
    """(r, z, angle) of a point in an FAE's frame."""
    x, y = p[0] - fr.x, p[1] - fr.y
    return math.hypot(x, y), float(p[2]), (math.atan2(y, x) - fr.phase) % (2 * math.pi)


def _ordered_corners(points: dict[int, np.ndarray], fr: _Frame) -> list[int] | None:
    """The 8 corner points of a membrane piece in one orientation for every piece: i from
    the inner to the outer flank, j up the flank, k counter-clockwise (gmsh's s0..s7)."""
    loc = {t: _local(p, fr) for t, p in points.items()}
    angles = sorted(loc, key=lambda t: loc[t][2])
    # the two angular ends; a piece never spans the angle 0 of its frame by more than a
    # sector, so unwrap around the first corner's angle
    a0 = loc[angles[0]][2]
    unwrapped = {t: (loc[t][2] - a0 + math.pi) % (2 * math.pi) - math.pi for t in loc}
    order = sorted(loc, key=lambda t: unwrapped[t])
    ends = [order[:4], order[4:]]
    out: list[int] = []
    for group in ends:
        low = sorted(group, key=lambda t: loc[t][1])[:2]
        high = sorted(group, key=lambda t: loc[t][1])[2:]
        if abs(loc[low[0]][1] - loc[low[1]][1]) > 1e-6:
            return None
        lo_in, lo_out = sorted(low, key=lambda t: loc[t][0])
        hi_in, hi_out = sorted(high, key=lambda t: loc[t][0])
        out += [lo_in, lo_out, hi_out, hi_in]
    return out


def _set_transfinite(
    fae: FAEParameters, frames: list[_Frame], planes: list[float], thin_elements: int,
    ring_size_mm: float,
) -> list[int]:
    """Transfinite constraints on every hex-like membrane piece; returns their volumes."""
    import gmsh

    fau = fae.fau
    R = fau.outer_radius_mm
    r_min = R - fau.fold_depth_mm - fau.fold_wall_width_mm - 1e-3
    flank = math.hypot(fau.fold_depth_mm, fau.fold_half_pitch_mm)
    along = max(2, math.ceil(flank / (2 * fau.expansion_wall_thickness_mm / thin_elements)))
    zones = [z for k in range(1, fae.layers + 1) for z in profile.fold_zone_z_mm(fau, k)]
    counts: dict[int, int] = {}
    pieces: list[tuple[int, list[int], list[int]]] = []
    for _, v in gmsh.model.getEntities(3):
        _, faces = gmsh.model.getAdjacencies(3, v)
        if len(faces) != 6:
            continue
        xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(3, v)
        if not any(zmin > z0 - 1e-6 and zmax < z1 + 1e-6 for z0, z1 in zones):
            continue
        fr = min(frames, key=lambda f: math.hypot(0.5 * (xmin + xmax) - f.x,
                                                  0.5 * (ymin + ymax) - f.y))
        corners = {t for _, t in gmsh.model.getBoundary([(3, v)], combined=False,
                                                         recursive=True)}
        curves: set[int] = set()
        ok = len(corners) == 8
        for f in faces:
            _, cs = gmsh.model.getAdjacencies(2, f)
            ok = ok and len(cs) == 4
            curves.update(int(c) for c in cs)
        if not ok or len(curves) != 12:
            continue
        local: dict[int, int] = {}
        for c in curves:
            lo, hi = gmsh.model.getParametrizationBounds(1, c)
            ends = np.array(gmsh.model.getValue(1, c, [lo[0], hi[0]])).reshape(2, 3)
            mid = np.array(gmsh.model.getValue(1, c, [0.5 * (lo[0] + hi[0])]))
            r_mid, _, ang = _local(mid, fr)
            if r_mid < r_min:
                ok = False
                break
            flat = abs(ends[1, 2] - ends[0, 2]) < 1e-6
            straight = np.linalg.norm(mid - ends.mean(axis=0)) < 1e-6
            r_ends = [_local(e, fr)[0] for e in ends]
            if straight:  # across the wall (horizontal) or along a flank
                local[c] = thin_elements + 1 if flat else along + 1
            elif flat and max(abs(r - r_mid) for r in r_ends) < 1e-6:  # an arc about the axis
                local[c] = max(1, math.ceil(_sector_span(planes, ang) * R / ring_size_mm)) + 1
            else:
                ok = False
                break
        if not ok:
            continue
        pts = {t: np.array(gmsh.model.getValue(0, t, [])) for t in corners}
        order = _ordered_corners(pts, fr)
        if order is None:
            continue
        counts.update(local)
        pieces.append((v, faces, order))
    for c, n in counts.items():
        gmsh.model.mesh.setTransfiniteCurve(c, n)
    for v, faces, order in pieces:
        for f in faces:
            gmsh.model.mesh.setTransfiniteSurface(f)
        gmsh.model.mesh.setTransfiniteVolume(v, order)
    return [v for v, _, _ in pieces]


def _mismatched_faces(volumes: list[int]) -> set[int]:
    """Faces of the transfinite volumes whose triangles are not faces of the volume's tets
    (gmsh splits each hex cell along fixed diagonals; the surface picks its own)."""
    import gmsh

    bad: set[int] = set()
    for v in volumes:
        _, etags, nodes = gmsh.model.mesh.getElements(3, v)
        t = np.asarray(nodes[0], dtype=np.int64).reshape(len(etags[0]), -1)[:, :4]
        faces = np.sort(np.vstack([t[:, [0, 1, 2]], t[:, [0, 1, 3]], t[:, [0, 2, 3]],
                                   t[:, [1, 2, 3]]]), axis=1)
        have = set(map(tuple, faces.tolist()))
        for f in gmsh.model.getAdjacencies(3, v)[1]:
            _, ftags, fn = gmsh.model.mesh.getElements(2, f)
            tri = np.asarray(fn[0], dtype=np.int64).reshape(len(ftags[0]), -1)[:, :3]
            tri = np.sort(tri, axis=1)
            if any(tuple(x) not in have for x in tri.tolist()):
                bad.add(int(f))
    return bad


def _face_point(face: int) -> tuple[np.ndarray, float]:
    """A point on a meshed face's CAD surface and the tolerance to test it with (mm).

    Mesh nodes are not always on the surface: straight-sided midside nodes and triangle
    centroids are off a curved face by the chordal error (0.2 mm across a 19 degree rib sector
    of the bellows, which once made outer faces pass for cavity walls), so the point is a
    node or centroid projected onto the face's surface."""
    import gmsh

    tags, coords, _ = gmsh.model.mesh.getNodes(2, face, includeBoundary=False)
    if len(tags):
        near = np.asarray(coords[:3], dtype=float)
    else:
        _, _, nodes = gmsh.model.mesh.getElements(2, face)
        near = np.mean([gmsh.model.mesh.getNode(int(n))[0] for n in nodes[0][:3]], axis=0)
    point, _ = gmsh.model.getClosestPoint(2, face, list(near))
    return np.asarray(point[:3], dtype=float), 1e-3


def _on_polyline(rz: np.ndarray, poly: np.ndarray, tol: float) -> bool:
    a, b = poly[:-1], poly[1:]
    ab = b - a
    u = np.clip(((rz - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-300), 0, 1)
    return bool(np.min(np.linalg.norm(a + u[:, None] * ab - rz, axis=1)) < tol)


def _classify_boundary(kind: str, fae: FAEParameters, frames: list[_Frame]) -> dict[str, list]:
    """Name the meshed boundary faces by where they lie (independent of the CAD tags): the
    plane z = 0 (``base``), z = H (``top``), the outer envelope (no group), a channel's bore
    (``cavity_..L{j}``, j > 1), else the cavity of the FAU at that height."""
    import gmsh

    fau, n = fae.fau, fae.layers
    H, h = fae.height_mm, fau.height_mm
    outer = next(sg.points for sg in profile.stack_segments(fau, n) if sg.name == "outer")
    groups: dict[str, list[int]] = {}
    for _, f in gmsh.model.getEntities(2):
        if len(gmsh.model.getAdjacencies(2, f)[0]) != 1:
            continue
        p, tol = _face_point(f)
        i, fr = min(enumerate(frames), key=lambda e: math.hypot(p[0] - e[1].x, p[1] - e[1].y))
        tag = f"E{i + 1}_" if kind == "robot" else ""
        x, y = p[0] - fr.x, p[1] - fr.y
        c, s_ = math.cos(-fr.phase), math.sin(-fr.phase)
        x, y = c * x - s_ * y, s_ * x + c * y  # local frame
        if abs(p[2]) < tol:
            name = "base"
        elif abs(p[2] - H) < tol:
            name = "top"
        elif _on_polyline(np.array([math.hypot(x, y), p[2]]), outer, tol):
            continue
        else:
            layer = min(n, max(1, math.floor(p[2] / h) + 1))
            for j in range(2, n + 1):
                a = math.radians(fae.channel_angles_deg[j - 2])
                cx, cy = fae.channel_radius_mm * math.cos(a), fae.channel_radius_mm * math.sin(a)
                if abs(math.hypot(x - cx, y - cy) - fae.channel_diameter_mm / 2) < tol:
                    layer = j
            name = f"cavity_{tag}L{layer}"
            groups.setdefault(name, []).append(f)
            continue
        groups.setdefault(f"{name}_E{i + 1}" if kind == "robot" else name, []).append(f)
    return groups


def _mesh_3d(kind: str, params: RobotGeometryParameters, fae: FAEParameters, size_mm: float,
             thin_elements: int, ring_size_mm: float, progress: Progress) -> str:
    """Build, partition, mesh and tag the silicone in the current gmsh session; return how
    the membranes were meshed."""
    import gmsh

    progress("mesh", 0, 4, "building the solid")
    if kind == "robot":
        built = solids.build_robot_model(params, coil=False, platforms=False)
    else:
        built = solids.build_fae_model(fae, kind=kind, coil=False)
    solids.require_clear_channels(built.channel_clearance)
    _drop_groups()
    frames = _frames(kind, params)
    planes, rib_sectors = _sector_planes(fae)
    tools: list[int] = []
    for fr in frames:
        tools += _membrane_tools(fae, fr, planes, rib_sectors)
    _partition(tools)
    pieces = _set_transfinite(fae, frames, planes, thin_elements, ring_size_mm)
    _sizes(fae, size_mm, thin_elements)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)
    progress("mesh", 1, 4, f"meshing (Delaunay 3D, {len(pieces)} structured membrane pieces)")
    # linear first: the diagonal check and re-mesh are cheap, then elevate to order 2
    gmsh.model.mesh.generate(3)
    bad = _mismatched_faces(pieces)
    if bad:
        for f in bad:
            gmsh.model.mesh.setTransfiniteSurface(f, "Right")
        gmsh.model.mesh.clear()
        gmsh.model.mesh.generate(3)
        bad = _mismatched_faces(pieces)
    if bad:
        raise RuntimeError(
            f"structured membrane pieces do not conform to their neighbours on {len(bad)} faces"
        )
    gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
    gmsh.model.mesh.setOrder(2)
    groups = _classify_boundary(kind, fae, frames)
    if kind == "robot":
        for name in ("base", "top"):
            groups[name] = sorted(s for i in (1, 2, 3) for s in groups.get(f"{name}_E{i}", []))
    _add_groups(3, groups)
    kept = _arc_midside_nodes(frames)
    return (f"structured ({len(pieces)} transfinite pieces); midside nodes on arcs about the "
            f"axis, {kept} elements kept straight")


def _arc_midside_nodes(frames: list[_Frame]) -> int:
    """Move the tetra10 midside nodes onto arcs about their FAE's axis
    (:mod:`geometry.arc_nodes`); return how many elements stay straight."""
    import gmsh

    tags, xyz, cells, _ = _quadratic_cells(3)
    axes = np.array([[f.x, f.y] for f in frames])
    nearest = membrane.nearest_axis(xyz[cells[:, :4]].mean(axis=1)[:, :2], axes)
    new, kept = arc_nodes.curved_midside_nodes(cells, xyz, axes, nearest)
    for i in np.flatnonzero(np.any(new != xyz, axis=1)):
        gmsh.model.mesh.setNode(int(tags[i]), new[i].tolist(), [])
    return kept


def _drop_groups() -> None:
    """Remove the builder's physical groups and their names (a stale name table entry
    otherwise renames the groups added afterwards)."""
    import gmsh

    for d, t in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(d, t)
        if name:
            gmsh.model.removePhysicalName(name)
    gmsh.model.removePhysicalGroups()


def _add_groups(dim: int, groups: dict[str, list[int]]) -> None:
    """``silicone`` and the boundary groups, the unions ``base``/``top`` of the robot last
    (higher tags: a reader keeping one tag per element keeps the per-FAE group)."""
    import gmsh

    vols = [t for _, t in gmsh.model.getEntities(dim)]
    gmsh.model.addPhysicalGroup(dim, vols, tag=1, name="silicone")
    split = any(k.startswith("base_E") for k in groups)
    ordered = sorted(groups, key=lambda k: (split and k in ("base", "top"), k))
    for tag, name in enumerate(ordered, start=1):
        gmsh.model.addPhysicalGroup(dim - 1, sorted(groups[name]), tag=tag, name=name)


def _add_coil(dim_cell: int, points: list[np.ndarray]) -> int:
    """A discrete gmsh entity holding the coil: 2-node lines (3D) or vertices (2D)."""
    import gmsh

    ent = gmsh.model.addDiscreteEntity(dim_cell)
    node0 = int(gmsh.model.mesh.getMaxNodeTag()) + 1
    elem0 = int(gmsh.model.mesh.getMaxElementTag()) + 1
    xyz = np.vstack(points)
    if xyz.shape[1] == 2:
        xyz = np.column_stack([xyz, np.zeros(len(xyz))])
    tags = np.arange(node0, node0 + len(xyz))
    gmsh.model.mesh.addNodes(dim_cell, ent, tags.tolist(), xyz.ravel().tolist())
    if dim_cell == 1:
        conn, start = [], 0
        for p in points:
            idx = tags[start:start + len(p)]
            conn.append(np.column_stack([idx[:-1], idx[1:]]))
            start += len(p)
        c = np.vstack(conn)
        etype = 1  # 2-node line
    else:
        c = tags[:, None]
        etype = 15  # point
    gmsh.model.mesh.addElementsByType(ent, etype, np.arange(elem0, elem0 + len(c)).tolist(),
                                      c.ravel().tolist())
    gmsh.model.addPhysicalGroup(dim_cell, [ent], name="coil")
    return len(c)


def _quadratic_cells(dim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(node tags, node coordinates (n, 3), quadratic cells as node indices (tetra10 or
    triangle6, gmsh order), the cells' raw node tags) of the current gmsh mesh."""
    import gmsh

    etype = mesh.TET10 if dim == 3 else mesh.TRI6
    tags, coords, _ = gmsh.model.mesh.getNodes()
    tags = tags.astype(np.int64)
    where = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    where[tags] = np.arange(len(tags))
    _, conn = gmsh.model.mesh.getElementsByType(etype)
    conn = np.asarray(conn, dtype=np.int64)
    cells = where[conn].reshape(-1, 10 if dim == 3 else 6)
    return tags, coords.reshape(-1, 3), cells, conn


def _collect(dim: int) -> tuple[int, int, np.ndarray, float]:
    """Nodes, elements, straight-corner coordinates and min scaled Jacobian of the mesh."""
    _, xyz, cells, conn = _quadratic_cells(dim)
    corners = xyz[:, :dim][cells[:, : dim + 1]]
    sj = mesh.scaled_jacobian(corners)
    return len(np.unique(conn)), len(cells), corners, float(sj.min())


def _group_counts() -> dict[str, int]:
    import gmsh

    out = {}
    for d, p in gmsh.model.getPhysicalGroups():
        n = 0
        for ent in gmsh.model.getEntitiesForPhysicalGroup(d, p):
            _, etags, _ = gmsh.model.mesh.getElements(d, ent)
            n += sum(len(e) for e in etags)
        out[gmsh.model.getPhysicalName(d, p)] = n
    return out


def build_fea_mesh(
    kind: str,
    analysis: str,
    params: RobotGeometryParameters,
    path: str | Path,
    size_mm: float = DEFAULT_SIZE_MM,
    thin_elements: int = 2,
    ring_size_mm: float | None = None,
    segments_per_turn: int = coil_path.SEGMENTS_PER_TURN,
    progress: Progress | None = None,
) -> FeaMeshReport:
    """Write the FEA mesh of a part (``kind`` fau/fae/robot, ``analysis`` 3d/axisymmetric)
    to ``path`` (``.msh``) and its sidecar ``path.with_suffix(".json")``.

    Args:
        params: the geometry (a FAU uses ``params.fae.fau``; the robot all of it).
        size_mm: global element size (mm).
        thin_elements: elements through the fold membranes' thickness.
        ring_size_mm: 3D membrane element length around the FAE axis at its outer radius
            (mm); default ``RING_FACTOR * size_mm``.
        segments_per_turn: coil polyline chords per turn (3D).
        progress: ``progress(stage, done, total, info)``, stage ``"mesh"``.
    """
    check_inputs(kind, analysis, size_mm, thin_elements, ring_size_mm, segments_per_turn)
    progress = progress or _quiet
    fae = part_fae(kind, params)
    path = Path(path)
    ring = RING_FACTOR * size_mm if ring_size_mm is None else float(ring_size_mm)
    digest = input_hash(kind, analysis, params, size_mm, thin_elements, ring_size_mm,
                        segments_per_turn)
    t_start = time.perf_counter()
    seconds: dict[str, float] = {}
    with solids.gmsh_session() as gmsh:
        if analysis == "3d":
            method = _mesh_3d(kind, params, fae, size_mm, thin_elements, ring, progress)
            dim = 3
        else:
            progress("mesh", 0, 4, "building the section")
            built = mesh.build_axisymmetric_model(fae, coil=False)
            mesh.apply_mesh_size(built, size_mm, thin_elements=thin_elements, dim=2)
            progress("mesh", 1, 4, "meshing (2D)")
            gmsh.option.setNumber("Mesh.Algorithm", 6)
            gmsh.option.setNumber("Mesh.ElementOrder", 2)
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
            gmsh.model.mesh.generate(2)
            method = "size field (2D)"
            dim = 2
        seconds["mesh"] = time.perf_counter() - t_start
        progress("mesh", 2, 4, "measuring")
        nodes, elements, corners, min_sj = _collect(dim)
        centres = [(f.x, f.y, f.phase) for f in _frames(kind, params)]
        rib_half = 0.0
        if dim == 3 and fae.layers > 1:
            fau = fae.fau
            r_in = fau.outer_radius_mm - fau.fold_depth_mm - fau.fold_wall_width_mm
            rib_half = math.asin(min(1.0, (fae.rib_width_mm / 2 + RIB_MARGIN_MM) / r_in))
        depths = membrane.membrane_depths(corners, fae, centres, rib_half)
        through = membrane.elements_through(depths, fae.fau.expansion_wall_thickness_mm)
        progress("mesh", 3, 4, "writing")
        if dim == 3:
            lines = coil_path.coil_polylines(kind, params, segments_per_turn)
            coil_cells = _add_coil(1, lines)
            coil_len = sum(coil_path.polyline_length_mm(p) for p in lines)
        else:
            pts = coil_path.coil_points_rz(fae)
            coil_cells = _add_coil(0, [pts])
            coil_len = float(np.sum(2 * math.pi * pts[:, 0]))  # closed rings
        groups = _group_counts()
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        gmsh.option.setNumber("Mesh.Binary", 0)
        path.parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(path))
    seconds["total"] = time.perf_counter() - t_start
    report = FeaMeshReport(
        path=str(path), sidecar=str(path.with_suffix(".json")), kind=kind, analysis=analysis,
        input_hash=digest, nodes=nodes, elements=elements,
        element_type="tetra10" if dim == 3 else "triangle6", groups=groups,
        coil_cells=coil_cells, coil_length_mm=coil_len, min_scaled_jacobian=min_sj,
        membrane_method=method, membrane_elements_through=through, seconds=seconds,
    )
    write_sidecar(report, params, size_mm, thin_elements, ring, segments_per_turn)
    progress("mesh", 4, 4, f"{elements} elements")
    return report


def write_sidecar(
    report: FeaMeshReport,
    params: RobotGeometryParameters,
    size_mm: float,
    thin_elements: int,
    ring_size_mm: float,
    segments_per_turn: int,
) -> Path:
    """The JSON sidecar ``<stem>.json`` beside the mesh (see docs/fea-meshes.md)."""
    fae = part_fae(report.kind, params)
    fau = fae.fau
    n_fae = 3 if report.kind == "robot" else 1
    data = {
        "format": FORMAT_VERSION,
        "mesh_file": Path(report.path).name,
        "kind": report.kind,
        "analysis": report.analysis,
        "input_hash": report.input_hash,
        "geometry": geometry_parameters(report.kind, params),
        "mesh_settings": {"size_mm": size_mm, "thin_elements": thin_elements,
                          "ring_size_mm": ring_size_mm,
                          "coil_segments_per_turn": segments_per_turn},
        "wire_diameter_mm": fau.wire_diameter_mm,
        "coil_diameter_mm": fau.coil_diameter_mm,
        "coil_pitch_mm": fau.coil_pitch_mm,
        "coil_turns_per_fau": fau.coil_turns,
        "coils": n_fae * fae.layers,
        "coil_cells": report.coil_cells,
        "coil_length_mm": report.coil_length_mm,
        "groups": report.groups,
        "element_type": report.element_type,
        "elements": report.elements,
        "nodes": report.nodes,
        "min_scaled_jacobian": report.min_scaled_jacobian,
        "membrane_thickness_mm": fau.expansion_wall_thickness_mm,
        "membrane_method": report.membrane_method,
        "membrane_elements_through": report.membrane_elements_through,
        "seconds": report.seconds,
    }
    out = Path(report.sidecar)
    out.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    return out


def read_sidecar(path: str | Path) -> dict[str, Any]:
    """The sidecar of a mesh (``mesh.msh`` -> ``mesh.json``)."""
    return json.loads(Path(path).with_suffix(".json").read_text(encoding="utf-8"))
