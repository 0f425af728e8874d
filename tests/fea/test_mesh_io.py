"""Reading tagged gmsh meshes into a Region (fea.mesh_io).

The fixture is made by gmsh in the test: two fused boxes (volumes ``silicone`` and ``coil``,
conformal interface) with faces ``base``, ``top`` and ``cavity_L1``, meshed as tetra10. The
checks are independent: the mid-edge nodes must sit at the midpoints of scikit-fem's local edges
(straight edges), tagged facets must be the ones gmsh reports (counts and coordinates), and
gmsh's raw node order must NOT match scikit-fem's without the documented swap.
"""

from __future__ import annotations

import numpy as np
import pytest
import skfem
from skfem.refdom import RefTet

from fea.mesh_io import GMSH_TO_SKFEM, read_msh, skfem_cells_from_gmsh
from geometry.solids import gmsh_session


def _two_boxes(path, order=2):
    """Box [0,2]x[0,1]x[0,1] split at x = 1 into silicone (x<1) and coil (x>1); returns counts."""
    with gmsh_session() as gmsh:
        occ = gmsh.model.occ
        gmsh.model.add("fixture")
        a = occ.addBox(0, 0, 0, 1, 1, 1)
        b = occ.addBox(1, 0, 0, 1, 1, 1)
        occ.fragment([(3, a)], [(3, b)])
        occ.synchronize()
        faces = {"base": [], "top": [], "cavity_L1": []}
        for _, tag in gmsh.model.getEntities(2):
            _, y0, z0, x1, _, z1 = gmsh.model.getBoundingBox(2, tag)
            if z1 < 1e-6:
                faces["base"].append(tag)
            elif z0 > 1 - 1e-6:
                faces["top"].append(tag)
            elif y0 > 1 - 1e-6 and x1 < 1 + 1e-6:
                faces["cavity_L1"].append(tag)
        for name, tags in faces.items():
            gmsh.model.addPhysicalGroup(2, tags, name=name)
        gmsh.model.addPhysicalGroup(3, [a], name="silicone")
        gmsh.model.addPhysicalGroup(3, [b], name="coil")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.5)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        counts = {}
        for name, tags in faces.items():
            counts[name] = sum(
                len(gmsh.model.mesh.getElements(2, t)[1][0]) for t in tags
            )
        for name, tag in (("silicone", a), ("coil", b)):
            counts[name] = len(gmsh.model.mesh.getElements(3, tag)[1][0])
        # raw gmsh-API tetra10 connectivity and node coordinates, for the permutation test
        etype = gmsh.model.mesh.getElementType("tetrahedron", order)
        _, nodes = gmsh.model.mesh.getElementsByType(etype)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        xyz = np.zeros((int(tags.max()) + 1, 3))
        xyz[tags.astype(int)] = coords.reshape(-1, 3)
        raw = (nodes.reshape(-1, 10 if order == 2 else 4).astype(int), xyz)
        gmsh.write(str(path))
    return counts, raw


@pytest.fixture(scope="module")
def fixture(tmp_path_factory):
    path = tmp_path_factory.mktemp("msh") / "two_boxes.msh"
    counts, raw = _two_boxes(path)
    return read_msh(path), counts, raw


def _edge_midpoint_offset(mesh, cells_xyz=None):
    """Max distance of every element's mid-edge DOF from its scikit-fem edge's midpoint."""
    ed = mesh.dofs.element_dofs
    off = 0.0
    for k, (i, j) in enumerate(RefTet.edges):
        mid = 0.5 * (mesh.doflocs[:, mesh.t[i]] + mesh.doflocs[:, mesh.t[j]])
        off = max(off, float(np.abs(mesh.doflocs[:, ed[4 + k]] - mid).max()))
    return off


def test_tetra10_becomes_meshtet2_with_skfem_edge_order(fixture):
    region, _, _ = fixture
    assert isinstance(region.mesh, skfem.MeshTet2)
    assert region.analysis == "3d"
    assert _edge_midpoint_offset(region.mesh) < 1e-12


def test_raw_gmsh_order_needs_the_swap(fixture):
    _, _, (cells, xyz) = fixture
    edges = RefTet.edges  # scikit-fem's local edge order

    def offsets(c):
        return [
            float(np.abs(xyz[c[:, 4 + k]] - 0.5 * (xyz[c[:, i]] + xyz[c[:, j]])).max())
            for k, (i, j) in enumerate(edges)
        ]

    raw = offsets(cells)
    assert max(raw[:4]) < 1e-12  # the first four mid-edge nodes agree
    assert min(raw[4:]) > 1e-3  # gmsh's nodes 8 and 9 are swapped w.r.t. scikit-fem
    assert max(offsets(skfem_cells_from_gmsh("tetra10", cells))) < 1e-12
    assert GMSH_TO_SKFEM["tetra10"][8:] == [9, 8]


def test_subdomains_by_name(fixture):
    region, counts, _ = fixture
    assert set(region.subdomains) == {"silicone", "coil"}
    for name in ("silicone", "coil"):
        assert len(region.subdomains[name]) == counts[name]
    centers = region.mesh.p[:, region.mesh.t].mean(axis=1)
    assert np.all(centers[0, region.subdomains["silicone"]] < 1.0)
    assert np.all(centers[0, region.subdomains["coil"]] > 1.0)
    total = len(region.subdomains["silicone"]) + len(region.subdomains["coil"])
    assert total == region.mesh.t.shape[1]


def test_boundaries_by_vertices(fixture):
    region, counts, _ = fixture
    m = region.mesh
    assert set(region.boundaries) == {"base", "top", "cavity_L1"}
    for name in ("base", "top", "cavity_L1"):
        assert len(region.boundaries[name]) == counts[name]
    z = m.p[2, m.facets[:, region.boundaries["base"]]]
    assert np.all(np.abs(z) < 1e-12)
    z = m.p[2, m.facets[:, region.boundaries["top"]]]
    assert np.all(np.abs(z - 1) < 1e-12)
    xyz = m.p[:, m.facets[:, region.boundaries["cavity_L1"]]]
    assert np.all(np.abs(xyz[1] - 1) < 1e-12) and np.all(xyz[0] <= 1 + 1e-12)
    # tagged outer faces are boundary facets of the mesh
    assert np.isin(region.boundaries["base"], m.boundary_facets()).all()


def test_curved_facets_are_found_by_vertices_where_midpoints_miss(tmp_path):
    from geometry.verification import thick_sphere

    region = read_msh(thick_sphere(tmp_path / "s.msh", 5.0, 10.0, size_mm=2.5))
    m = region.mesh
    inner = region.boundaries["inner"]
    r_vertices = np.linalg.norm(m.p[:, m.facets[:, inner]], axis=0)
    assert np.allclose(r_vertices, 5.0, atol=1e-9)
    # the straight facets' midpoints lie inside the sphere: a midpoint test at r = A misses
    r_mid = np.linalg.norm(m.p[:, m.facets[:, inner]].mean(axis=1), axis=0)
    assert r_mid.max() < 5.0 - 1e-2
    # all boundary facets with three vertices on r = A are tagged, and nothing else
    r_all = np.linalg.norm(m.p[:, m.facets[:, m.boundary_facets()]], axis=0)
    on_inner = m.boundary_facets()[np.all(np.abs(r_all - 5.0) < 1e-9, axis=0)]
    assert np.array_equal(np.sort(on_inner), np.sort(inner))


def test_triangle6_quarter_ring(tmp_path):
    from geometry.verification import thick_cylinder

    region = read_msh(thick_cylinder(tmp_path / "c.msh", 5.0, 10.0, size_mm=1.0))
    m = region.mesh
    assert isinstance(m, skfem.MeshTri2)
    assert region.analysis == "plane_strain"
    for name, radius in (("inner", 5.0), ("outer", 10.0)):
        f = region.boundaries[name]
        r = np.linalg.norm(m.p[:, m.facets[:, f]], axis=0)
        assert np.allclose(r, radius, atol=1e-9)
        # mid-edge nodes of the curved facets are ON the circle (gmsh projects them)
        mid = m.doflocs[:, m.dofs.get_facet_dofs(f).flatten()]
        assert np.allclose(np.linalg.norm(mid, axis=0), radius, atol=1e-9)
    assert np.allclose(m.p[0, m.facets[:, region.boundaries["x0"]]], 0.0, atol=1e-12)
    # the quarter ring's area from the mesh matches pi (B^2 - A^2) / 4 to the P2 geometry error
    basis = skfem.CellBasis(m, skfem.ElementTriP2(), intorder=4)
    area = float(basis.dx.sum())
    assert area == pytest.approx(np.pi * 75 / 4, rel=1e-5)


def test_axisymmetric_and_bad_analysis(tmp_path):
    from geometry.verification import block

    path = block(tmp_path / "b.msh", (1.0, 2.0), size_mm=0.5)
    assert read_msh(path, analysis="axisymmetric").analysis == "axisymmetric"
    with pytest.raises(ValueError, match="analysis = '3d' is not allowed"):
        read_msh(path, analysis="3d")


def test_missing_file_and_no_volume_cells(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        read_msh(tmp_path / "nope.msh")
    import meshio

    lines = meshio.Mesh(np.array([[0.0, 0, 0], [1, 0, 0]]), [("line", [[0, 1]])])
    lines.write(tmp_path / "lines.msh", file_format="gmsh")
    with pytest.raises(ValueError, match="no tetra10/tetra/triangle6/triangle cells"):
        read_msh(tmp_path / "lines.msh")


def test_linear_tetra(tmp_path):
    path = tmp_path / "lin.msh"
    counts, _ = _two_boxes(path, order=1)
    region = read_msh(path)
    assert isinstance(region.mesh, skfem.MeshTet1)
    assert len(region.boundaries["base"]) == counts["base"]
