"""Meshes: tags, read-back into scikit-fem, tetra10 node order, thin walls, STL checks."""

from __future__ import annotations

import math

import meshio
import numpy as np
import pytest
import skfem
import trimesh

from geometry import export, membrane, mesh, profile, solids
from geometry.parameters import FAEParameters, FAUParameters

FAU = FAUParameters()
#: Smallest acceptable scaled Jacobian of a straight tetra (HXT meshes here reach ~0.03).
MIN_SJ = 0.01


def test_scaled_jacobian_closed_forms_and_vtk():
    """Regular simplex 1, right-corner tetra 1/sqrt(2), flat 0, mirrored -1; random tetras
    against VTK's (Verdict) scaled Jacobian, triangles against VTK's |SJ|."""
    import pyvista as pv

    regular = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    right = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    sj = mesh.scaled_jacobian(np.stack([regular[[0, 2, 1, 3]], right, flat, right[[0, 2, 1, 3]]]))
    assert sj == pytest.approx([1.0, 1 / math.sqrt(2), 0.0, -1 / math.sqrt(2)], abs=1e-12)
    tri = np.array([[[0, 0], [1, 0], [0.5, math.sqrt(3) / 2]], [[0, 0], [1, 0], [0, 1]]])
    assert mesh.scaled_jacobian(tri) == pytest.approx([1.0, 2 / math.sqrt(3) / math.sqrt(2)])
    rng = np.random.default_rng(3)
    x = rng.normal(size=(40, 4, 3))
    cells = np.hstack([np.full((40, 1), 4), np.arange(160).reshape(40, 4)]).ravel()
    grid = pv.UnstructuredGrid(cells, np.full(40, pv.CellType.TETRA), x.reshape(-1, 3))
    vtk = grid.cell_quality("scaled_jacobian")["scaled_jacobian"]
    assert mesh.scaled_jacobian(x) == pytest.approx(vtk, abs=1e-12)
    t = rng.normal(size=(30, 3, 2))
    cells = np.hstack([np.full((30, 1), 3), np.arange(90).reshape(30, 3)]).ravel()
    pts = np.column_stack([t.reshape(-1, 2), np.zeros(90)])
    grid = pv.UnstructuredGrid(cells, np.full(30, pv.CellType.TRIANGLE), pts)
    vtk = grid.cell_quality("scaled_jacobian")["scaled_jacobian"]
    assert np.abs(mesh.scaled_jacobian(t)) == pytest.approx(vtk, abs=1e-12)


@pytest.fixture(scope="module")
def fau3d(tmp_path_factory):
    out = tmp_path_factory.mktemp("fau3d")
    with solids.gmsh_session() as gmsh:
        built = solids.build_fau_model(FAU)
        thin = mesh.apply_mesh_size(built, 3.0, thin_elements=2)
        report = mesh.generate(built, 3, out / "fau.msh")
        parts = export.export_stl(built, out, "fau")
        # raw gmsh tetra10 connectivity and node coordinates, for the node-order check
        types, _, nodes = gmsh.model.mesh.getElements(3, built.volumes["silicone"][0])
        raw = np.asarray(nodes[list(types).index(mesh.TET10)], dtype=np.int64).reshape(-1, 10)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        xyz = dict(zip(tags.tolist(), coords.reshape(-1, 3), strict=True))
        raw_xyz = np.array([[xyz[n] for n in el] for el in raw[:200]])
    return {"out": out, "report": report, "parts": parts, "raw_xyz": raw_xyz, "thin": thin,
            "sk": mesh.read_skfem(out / "fau.msh")}


def test_fau_mesh_report(fau3d):
    r = fau3d["report"]
    assert r.element_type == "tetra10" and r.elements > 1000 and r.nodes > r.elements
    # scaled Jacobian of the straight tetra: no inverted or flat (sliver) element
    assert MIN_SJ <= r.min_scaled_jacobian <= 1.0
    assert 0.0 < r.min_sicn <= 1.0
    assert {"silicone", "coil", "cavity_L1", "base", "top"} <= set(r.groups)
    assert fau3d["thin"] == pytest.approx(FAU.expansion_wall_thickness_mm / 2)


def test_every_stl_is_watertight_and_volumes_match(fau3d):
    parts = {p["name"]: p for p in fau3d["parts"]}
    for p in parts.values():
        tm = trimesh.load(p["path"])
        assert tm.is_watertight and tm.is_winding_consistent
        assert tm.volume > 0
    # linear facets: chordal error; the coil (12 facets per circle) is resolved worst
    assert parts["silicone"]["volume_mm3"] == pytest.approx(
        profile.silicone_volume_mm3(FAU), rel=0.01
    )
    coil = profile.coil_volume_mm3(FAU)
    assert parts["coil"]["volume_mm3"] == pytest.approx(coil, rel=0.05)
    n = mesh.WIRE_ELEMENTS  # inscribed facets lose volume: between the n-gon and the circle
    ngon = n / (2 * math.pi) * math.sin(2 * math.pi / n)
    assert 0.98 * ngon * coil <= parts["coil"]["volume_mm3"] < coil
    # the report's meshed coil volume (sum of tetra volumes) is the STL's (divergence theorem)
    assert fau3d["report"].volumes_mm3["coil"] == pytest.approx(parts["coil"]["volume_mm3"],
                                                                rel=1e-9)


def test_gmsh_tetra10_order_differs_from_skfem(fau3d):
    x = fau3d["raw_xyz"]
    mid = lambda i, j: 0.5 * (x[:, i] + x[:, j])  # noqa: E731
    # gmsh: node 8 on edge (2, 3), node 9 on edge (1, 3) ...
    assert np.allclose(x[:, 8], mid(2, 3)) and np.allclose(x[:, 9], mid(1, 3))
    # ... scikit-fem/VTK expect edge (1, 3) at 8 and (2, 3) at 9: they differ
    assert not np.allclose(x[:, 8], mid(1, 3))


def test_read_back_into_skfem_with_tags(fau3d):
    path = fau3d["out"] / "fau.msh"
    m = meshio.read(path)
    assert "tetra10" in m.cells_dict
    sk = fau3d["sk"]
    assert isinstance(sk, skfem.MeshTet2)
    assert set(sk.subdomains) == {"silicone", "coil"}
    assert {"cavity_L1", "base", "top"} <= set(sk.boundaries)
    nsub = sum(len(v) for v in sk.subdomains.values())
    assert nsub == sk.t.shape[1] == fau3d["report"].elements
    # edge dofs sit at the midpoints of the edges scikit-fem expects (straight-sided P2)
    nv = int(sk.t.max()) + 1  # vertex dofs first, then one dof per edge
    e = sk.edges
    assert sk.doflocs.shape[1] == nv + e.shape[1]
    edge_dofs = sk.doflocs[:, nv + np.arange(e.shape[1])]
    assert np.allclose(edge_dofs, 0.5 * (sk.doflocs[:, e[0]] + sk.doflocs[:, e[1]]))
    # tagged areas from the facets against the analytic values
    def area(name):
        f = sk.facets[:, sk.boundaries[name]]
        a, b, c = (sk.p[:, f[i]] for i in range(3))
        return 0.5 * np.linalg.norm(np.cross((b - a).T, (c - a).T), axis=1).sum()

    R, rin = FAU.outer_radius_mm, FAU.inlet_diameter_mm / 2
    assert area("top") == pytest.approx(math.pi * R * R, rel=0.02)
    assert area("base") == pytest.approx(math.pi * (R * R - rin * rin), rel=0.02)
    assert area("cavity_L1") == pytest.approx(profile.cavity_surface_area_mm2(FAU), rel=0.02)
    # every tagged boundary facet is on the outer boundary of the mesh
    assert np.isin(sk.boundaries["cavity_L1"], sk.boundary_facets()).all()


def _membrane_depths(sk, fau):
    """Depth below the outer flank (along its inward normal) of the corners of every tetra
    in a fold flank's middle: ``(count of flanks, (4, k) depths)``.

    The membrane is the silicone between an outer flank (a straight (r, z) segment of the V
    folds) and the parallel inner flank ``t`` further in. A tetra is in it if its centroid
    lies over the middle 60 % of a flank and all its corners at depths in [0, t] (which
    leaves out the plate and side-wall junctions, where silicone goes deeper).
    """
    R, t = fau.outer_radius_mm, fau.expansion_wall_thickness_mm
    outline = profile.silicone_outline(fau)
    flanks = [
        (a, b) for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True)
        if abs(a[0] - b[0]) > 1e-9 and abs(a[1] - b[1]) > 1e-9 and min(a[0], b[0]) > R - 2 * t
        and max(a[0], b[0]) >= R - 1e-9
    ]
    x = sk.p[:, sk.t]  # (3, 4, nel) corners
    rz = np.stack([np.hypot(x[0], x[1]), x[2]])  # (2, 4, nel) in the (r, z) half-plane
    c = rz.mean(axis=1)
    depths = []
    for a, b in flanks:
        u = (b - a) / np.linalg.norm(b - a)
        n = np.array([u[1], -u[0]])
        if n[0] > 0:  # inward normal (towards smaller r)
            n = -n
        along = ((c - a[:, None]) * u[:, None]).sum(axis=0) / np.linalg.norm(b - a)
        depth = np.einsum("i,ijk->jk", n, rz - a[:, None, None])  # (4, nel)
        tol = 1e-3 * t
        sel = (along > 0.2) & (along < 0.8) & (depth.min(axis=0) > -tol)
        sel &= depth.max(axis=0) < t + tol
        depths.append(depth[:, sel])
    return len(flanks), np.concatenate(depths, axis=1)


def test_two_quadratic_elements_through_the_membrane_in_3d(fau3d):
    """Membrane tetras on the coarse FAU mesh (size 3 mm, thin size t/2): their extent along
    the membrane normal is ~t/2, so a normal line crosses ~2 elements; the tetras touching
    both faces (one element through) are counted: HXT does not honour the t/2 size field
    everywhere (measured 1-3 % of the membrane tetras; ``thin_elements=3`` removes them)."""
    count, depth = _membrane_depths(fau3d["sk"], FAU)
    t = FAU.expansion_wall_thickness_mm
    assert count == 4 * FAU.fold_count  # 2 flanks per fold, 2 zones
    assert depth.shape[1] > 2000
    extent = np.ptp(depth, axis=0)
    assert np.median(extent) < 0.6 * t
    through = (depth.min(axis=0) < 0.05 * t) & (depth.max(axis=0) > 0.95 * t)
    assert through.mean() < 0.05


@pytest.fixture(scope="module", params=[1, 3])
def axisym(request, tmp_path_factory):
    fae = FAEParameters(layers=request.param)
    out = tmp_path_factory.mktemp("axi")
    with solids.gmsh_session():
        built = mesh.build_axisymmetric_model(fae)
        mesh.apply_mesh_size(built, 2.0, dim=2)
        report = mesh.generate(built, 2, out / "axi.msh")
    return fae, report, mesh.read_skfem(out / "axi.msh")


def _facet_pappus_area(sk, name):
    f = sk.facets[:, sk.boundaries[name]]
    a, b = sk.p[:, f[0]], sk.p[:, f[1]]
    return float(np.sum(2 * math.pi * 0.5 * (a[0] + b[0]) * np.linalg.norm(b - a, axis=0)))


def test_axisymmetric_tags_and_pappus_areas(axisym):
    fae, report, sk = axisym
    n = fae.layers
    assert isinstance(sk, skfem.MeshTri2) and report.element_type == "triangle6"
    assert MIN_SJ <= report.min_scaled_jacobian <= 1.0
    assert set(sk.subdomains) == {"silicone", "coil"}
    assert {f"cavity_L{j}" for j in range(1, n + 1)} | {"base", "top", "axis"} <= set(
        sk.boundaries
    )
    # straight segments are meshed exactly: Pappus areas of the tagged facets are exact
    for j in range(1, n + 1):
        expected = profile.cavity_surface_area_mm2(fae.fau, n, j)
        assert _facet_pappus_area(sk, f"cavity_L{j}") == pytest.approx(expected, rel=1e-9)
    R, rin = 15.0, fae.fau.inlet_diameter_mm / 2
    assert _facet_pappus_area(sk, "top") == pytest.approx(math.pi * R * R, rel=1e-9)
    assert _facet_pappus_area(sk, "base") == pytest.approx(math.pi * (R * R - rin * rin))
    assert np.allclose(sk.p[0, np.unique(sk.facets[:, sk.boundaries["axis"]])], 0.0)


def test_axisymmetric_volume_and_thin_wall_resolution(axisym):
    fae, _, sk = axisym
    fau, n = fae.fau, fae.layers
    p = sk.p[:, sk.t]  # (2, 3, nel) corners
    area = 0.5 * np.abs((p[0, 1] - p[0, 0]) * (p[1, 2] - p[1, 0])
                        - (p[0, 2] - p[0, 0]) * (p[1, 1] - p[1, 0]))
    rc = p[0].mean(axis=0)
    sil = sk.subdomains["silicone"]
    vol = float(np.sum(2 * math.pi * rc[sil] * area[sil]))
    expected = profile.pappus_volume_mm3(profile.silicone_outline(fau, n))
    expected -= len(profile.coil_sections(fau, n)) * 2 * math.pi * (fau.coil_diameter_mm / 2) * (
        math.pi * (fau.wire_diameter_mm / 2) ** 2
    )
    assert vol == pytest.approx(expected, rel=0.01)
    # >= 2 quadratic elements through the membrane, measured through the wall (not by edge
    # length: an oblique edge is longer than its depth): no element spans it alone, and every
    # membrane element's depth extent is <= t / 2 within the mesher's 25 % size tolerance
    corners = np.moveaxis(p, 2, 0).transpose(0, 2, 1)  # (nel, 3 corners, (r, z))
    through = membrane.elements_through(membrane.membrane_depths(corners, fae),
                                        fau.expansion_wall_thickness_mm)
    assert through["elements"] > 50
    assert through["spanning_share"] == 0.0
    assert through["min"] >= 2.0 / 1.25


def test_bad_mesh_size_is_rejected_before_meshing():
    with pytest.raises(ValueError, match=r"size_mm = 0 is not allowed: a number in \(0, 50\]"):
        mesh.check_size(0)
    with pytest.raises(ValueError, match="size_mm = inf"):
        mesh.MeshSettings(size_mm=float("inf"))
    with pytest.raises(ValueError, match=r"wire_elements = 2 is not allowed: integer in \[3, 24\]"):
        mesh.MeshSettings(wire_elements=2)


def test_fae_coarse_mesh_stl_and_tags(tmp_path):
    # coarse (one element through the membrane) to stay fast; ribs and channels included
    fae = FAEParameters()
    with solids.gmsh_session():
        built = solids.build_fae_model(fae)
        cad = solids.physical_volume_mm3(built, "silicone")
        # 5 elements around the wire (not the default 12): a third of the elements
        mesh.apply_mesh_size(built, 5.0, thin_elements=1, wire_elements=5)
        report = mesh.generate(built, 3, tmp_path / "fae.msh")
        parts = {p["name"]: p for p in export.export_stl(built, tmp_path, "fae")}
    assert MIN_SJ <= report.min_scaled_jacobian <= 1.0
    for p in parts.values():
        tm = trimesh.load(p["path"])
        assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0
    # silicone STL = CAD silicone + the coil volume the facets miss
    missing = 3 * profile.coil_volume_mm3(fae.fau) - parts["coil"]["volume_mm3"]
    assert missing > 0
    assert parts["silicone"]["volume_mm3"] == pytest.approx(cad + missing, rel=0.005)
    sk = mesh.read_skfem(tmp_path / "fae.msh")
    assert {"cavity_L1", "cavity_L2", "cavity_L3", "base", "top"} <= set(sk.boundaries)
