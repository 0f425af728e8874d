"""Read tagged gmsh meshes (``.msh`` via meshio) into a :class:`fea.problem.Region`.

Quadratic cells become scikit-fem's quadratic meshes (``tetra10`` -> ``MeshTet2``,
``triangle6`` -> ``MeshTri2``); linear cells become ``MeshTet1`` / ``MeshTri1``.

Node order (DESIGN.md pitfall): gmsh numbers the last two mid-edge nodes of a ``tetra10`` the
other way round from scikit-fem (gmsh nodes 8, 9 sit on edges (2,3), (1,3); scikit-fem's
local edges are (0,1), (1,2), (0,2), (0,3), (1,3), (2,3)). meshio >= 5 already swaps them when
it reads a ``.msh`` (it converts gmsh to VTK order, and VTK's quadratic tetrahedron has
scikit-fem's edge order), so meshio cells need no permutation; arrays taken straight from
the gmsh API do (:data:`GMSH_TO_SKFEM`). ``tests/fea/test_mesh_io.py`` checks both.

Physical groups (meshio ``field_data`` + ``cell_data["gmsh:physical"]``) of the mesh's
dimension become subdomains (element indices); groups one dimension lower become boundaries
(facet indices into ``mesh.facets``), matched by the facets' VERTICES, never by midpoints
(a curved quadratic facet's straight-facet midpoint can miss the tagged surface). Lower
groups (3D line groups, point groups) go to ``Region.lines`` / ``Region.points`` with their own
coordinates: the embedded wires of ``fea.embedded``.

Names follow the geometry package's contract: boundaries ``cavity_L1``..,
``cavity_E{i}_L{j}``, ``base``, ``top``, ``axis``; volumes ``silicone``, ``coil``,
``platform_fixed``, ``platform_moving`` (plus the verification geometries' own names).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fea.problem import Analysis, Region

#: Column permutation taking gmsh-API node order to scikit-fem's, per meshio cell type.
GMSH_TO_SKFEM: dict[str, list[int]] = {
    "tetra10": [0, 1, 2, 3, 4, 5, 6, 7, 9, 8],
    "triangle6": [0, 1, 2, 3, 4, 5],
    "tetra": [0, 1, 2, 3],
    "triangle": [0, 1, 2],
}

#: Volume cell type -> (boundary cell type, number of corner nodes of a cell, of a facet).
_CELL_KINDS: dict[str, tuple[str, int, int]] = {
    "tetra10": ("triangle6", 4, 3),
    "tetra": ("triangle", 4, 3),
    "triangle6": ("line3", 3, 2),
    "triangle": ("line", 3, 2),
}


def _mesh_class(cell_type: str):
    import skfem

    return {
        "tetra10": skfem.MeshTet2,
        "tetra": skfem.MeshTet1,
        "triangle6": skfem.MeshTri2,
        "triangle": skfem.MeshTri1,
    }[cell_type]


def _gather(mesh_io, cell_type: str) -> tuple[np.ndarray, np.ndarray]:
    """All cells of one type (meshio may split them into blocks) with their physical tags."""
    blocks, tags = [], []
    physical = mesh_io.cell_data.get("gmsh:physical")
    for i, block in enumerate(mesh_io.cells):
        if block.type != cell_type:
            continue
        blocks.append(np.asarray(block.data, dtype=np.int64))
        if physical is not None:
            tags.append(np.asarray(physical[i], dtype=np.int64))
        else:
            tags.append(np.zeros(len(block.data), dtype=np.int64))
    if not blocks:
        return np.zeros((0, 0), dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.vstack(blocks), np.concatenate(tags)


def _facet_keys(corners: np.ndarray, n_vertices: int) -> np.ndarray:
    """One int64 per facet from its sorted vertex indices (rows of ``corners``)."""
    s = np.sort(corners, axis=1).astype(np.int64)
    if float(n_vertices) ** s.shape[1] >= 2.0**62:
        raise ValueError(f"mesh has {n_vertices} vertices: too many for facet matching")
    key = np.zeros(len(s), dtype=np.int64)
    for col in range(s.shape[1]):
        key = key * n_vertices + s[:, col]
    return key


def region_from_meshio(
    mesh_io, analysis: Analysis | None = None, source: str = "mesh"
) -> Region:
    """Build a :class:`Region` from a ``meshio.Mesh`` read from a gmsh file.

    Args:
        mesh_io: the meshio mesh (points in mm, gmsh physical groups in ``field_data``).
        analysis: ``"3d"`` for tetrahedra; ``"plane_strain"`` (default for triangles) or
            ``"axisymmetric"`` (x = r, y = z) for triangles.
        source: a label (the file name) for error messages.
    """
    cell_type = next(
        (t for t in ("tetra10", "tetra", "triangle6", "triangle") if t in mesh_io.cells_dict),
        None,
    )
    if cell_type is None:
        found = sorted(mesh_io.cells_dict)
        raise ValueError(
            f"{source}: no tetra10/tetra/triangle6/triangle cells (found {found}); mesh "
            "the volume (3D) or the surface (2D) and save its physical group"
        )
    facet_type, n_corner, n_facet_corner = _CELL_KINDS[cell_type]
    dim = 3 if cell_type.startswith("tetra") else 2
    if analysis is None:
        analysis = "3d" if dim == 3 else "plane_strain"
    if (dim == 3) != (analysis == "3d"):
        raise ValueError(
            f"analysis = {analysis!r} is not allowed for {source}: a {dim}D mesh needs "
            + ("'3d'" if dim == 3 else "'plane_strain' or 'axisymmetric'")
        )

    cells, cell_tags = _gather(mesh_io, cell_type)
    points = np.asarray(mesh_io.points, dtype=np.float64)[:, :dim]
    if dim == 2 and mesh_io.points.shape[1] == 3 and np.ptp(mesh_io.points[:, 2]) > 1e-12:
        raise ValueError(f"{source}: a 2D mesh must lie in the plane z = const")

    # Compact numbering: gmsh files may carry nodes no cell uses.
    used, inverse = np.unique(cells, return_inverse=True)
    t = inverse.reshape(cells.shape).T.astype(np.int64)
    mesh = _mesh_class(cell_type)(np.ascontiguousarray(points[used].T), t)

    # scikit-fem renumbers the vertices (corner nodes first, in sorted order of the compact
    # numbering): the same np.unique over the corner rows gives the map old -> vertex index.
    corner_nodes = np.unique(t[:n_corner])
    vertex_of_compact = np.full(len(used), -1, dtype=np.int64)
    vertex_of_compact[corner_nodes] = np.arange(len(corner_nodes))
    compact_of_original = np.full(int(cells.max()) + 1, -1, dtype=np.int64)
    compact_of_original[used] = np.arange(len(used))

    # gmsh numbers physical groups per dimension: key the names by (tag, dimension).
    names = {(int(v[0]), int(v[1])): str(k) for k, v in mesh_io.field_data.items()}
    subdomains: dict[str, np.ndarray] = {}
    for tag in np.unique(cell_tags):
        name = names.get((int(tag), dim), f"tag_{int(tag)}")
        subdomains[name] = np.nonzero(cell_tags == tag)[0].astype(np.int64)

    boundaries: dict[str, np.ndarray] = {}
    facets, facet_tags = _gather(mesh_io, facet_type)
    if len(facets):
        corners = compact_of_original[facets[:, :n_facet_corner]]
        if (corners < 0).any():
            raise ValueError(f"{source}: a tagged boundary facet uses nodes of no volume cell")
        corners = vertex_of_compact[corners]
        if (corners < 0).any():
            raise ValueError(f"{source}: a tagged facet's corner is not a cell corner")
        n_vertices = mesh.p.shape[1]
        mesh_keys = _facet_keys(mesh.facets.T, n_vertices)
        order = np.argsort(mesh_keys)
        tagged_keys = _facet_keys(corners, n_vertices)
        pos = np.searchsorted(mesh_keys[order], tagged_keys)
        pos = np.minimum(pos, len(order) - 1)
        found = mesh_keys[order][pos] == tagged_keys
        if not found.all():
            raise ValueError(
                f"{source}: {int((~found).sum())} tagged boundary facets are not facets of "
                "the volume mesh (non-conforming tags?)"
            )
        facet_index = order[pos]
        for tag in np.unique(facet_tags):
            name = names.get((int(tag), dim - 1), f"tag_{int(tag)}")
            boundaries[name] = np.unique(facet_index[facet_tags == tag])
    lines, points = _embedded_groups(mesh_io, names, dim)
    return Region(mesh=mesh, boundaries=boundaries, subdomains=subdomains, analysis=analysis,
                  lines=lines, points=points)


def _embedded_groups(mesh_io, names: dict, dim: int) -> tuple[dict, dict]:
    """Groups below the boundaries' dimension, kept with their own coordinates (their nodes
    need not be nodes of the volume cells): 3D line groups (``line`` / ``line3`` cells ->
    ``(points (3, m), cells)``) and point groups (``vertex`` cells -> ``(dim, n)``)."""
    xyz = np.asarray(mesh_io.points, dtype=np.float64)[:, :dim]
    lines: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    points: dict[str, np.ndarray] = {}
    kinds = (("line", "line3") if dim == 3 else ()) + ("vertex",)
    for kind in kinds:
        cells, tags = _gather(mesh_io, kind)
        for tag in np.unique(tags) if len(cells) else ():
            group_dim = 0 if kind == "vertex" else 1
            name = names.get((int(tag), group_dim), f"tag_{int(tag)}")
            sel = cells[tags == tag]
            used, inverse = np.unique(sel, return_inverse=True)
            if kind == "vertex":
                points[name] = np.ascontiguousarray(xyz[used].T)
            else:
                lines[name] = (np.ascontiguousarray(xyz[used].T), inverse.reshape(sel.shape))
    return lines, points


def read_msh(path: str | Path, analysis: Analysis | None = None) -> Region:
    """Read a gmsh ``.msh`` file (any version meshio reads) into a :class:`Region`."""
    import meshio

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"mesh file = {str(path)!r} is not allowed: no such file")
    try:
        # Name the format: ".msh" is ambiguous to meshio (ansys first), which prints to stdout.
        fmt = "gmsh" if path.suffix.lower() == ".msh" else None
        mesh_io = meshio.read(path, file_format=fmt)
    except Exception as exc:  # meshio raises many types; report one clear line
        raise ValueError(f"mesh file = {str(path)!r} could not be read: {exc}") from exc
    return region_from_meshio(mesh_io, analysis=analysis, source=path.name)


def skfem_cells_from_gmsh(cell_type: str, node_tags: np.ndarray) -> np.ndarray:
    """Reorder cells taken from the gmsh API (rows = cells, gmsh node order) to scikit-fem's."""
    return np.asarray(node_tags)[:, GMSH_TO_SKFEM[cell_type]]
