"""FEA meshes: the group contract, the embedded coil against the analytic helix, the membrane
resolution, conformity, the robot's bonding-face areas, the meshio round trip, the sidecar."""

from __future__ import annotations

import json
import math
from pathlib import Path

import meshio
import numpy as np
import pytest

from geometry import coil_path, fea_mesh, membrane
from geometry.parameters import DEFAULT_GEOMETRY, FAEParameters, FAUParameters
from geometry.spec import parameters_from_dict

G = DEFAULT_GEOMETRY
FAU = G.fae.fau


def _read(path):
    return meshio.read(path, file_format="gmsh")


def _cells(m, name, cell_type):
    blocks = m.cell_sets_dict[name]
    return m.cells_dict[cell_type][blocks[cell_type]]


@pytest.fixture(scope="module")
def fau3d(tmp_path_factory):
    path = tmp_path_factory.mktemp("fau3d") / "fau.msh"
    stages = []
    report = fea_mesh.build_fea_mesh("fau", "3d", G, path,
                                     progress=lambda *a: stages.append(a))
    return report, _read(path), stages


@pytest.fixture(scope="module", params=["fau", "fae"])
def axisym(request, tmp_path_factory):
    path = tmp_path_factory.mktemp("axi") / f"{request.param}.msh"
    report = fea_mesh.build_fea_mesh(request.param, "axisymmetric", G, path, size_mm=1.5)
    return request.param, report, _read(path)


#: A robot of one-FAU elements: the assembly, its tags and bonding faces at a third of the
#: default robot's CAD work (the default robot is measured in docs/fea-meshes.md).
ROBOT1 = parameters_from_dict({"fae": {"layers": 1}})


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    # coarse (one element through the membranes): for the tags and the bonding areas only
    path = tmp_path_factory.mktemp("robot") / "robot.msh"
    report = fea_mesh.build_fea_mesh("robot", "3d", ROBOT1, path, size_mm=8.0,
                                     thin_elements=1)
    return report, _read(path)


def test_fau_3d_groups_silicone_only_and_progress(fau3d):
    report, m, stages = fau3d
    assert set(m.cell_sets_dict) - {"gmsh:bounding_entities"} == {
        "silicone", "cavity_L1", "base", "top", "coil"}
    assert set(m.cells_dict) == {"tetra10", "triangle6", "line"}
    assert len(_cells(m, "silicone", "tetra10")) == report.elements == len(m.cells_dict["tetra10"])
    assert stages[-1][:3] == ("mesh", 4, 4)
    side = json.loads(Path(report.sidecar).read_text())
    assert side["input_hash"] == fea_mesh.input_hash("fau", "3d", G)
    assert side["wire_diameter_mm"] == FAU.wire_diameter_mm
    assert side["coil_turns_per_fau"] == pytest.approx(FAU.coil_turns)
    assert side["elements"] == report.elements and side["nodes"] == report.nodes
    assert set(side["groups"]) == {"silicone", "cavity_L1", "base", "top", "coil"}


def test_fau_3d_silicone_volume_is_the_envelope_minus_the_air(fau3d):
    """No wire hole: the tets fill the revolved silicone outline (Pappus, exact for the
    straight profile): the corner tetrahedra up to the chordal error of the faceted circles
    (< 1 %), the quadratic ones with arc midside nodes to 2e-4; a hole for the wire would
    remove 2.4 %."""
    from geometry import profile
    from geometry.arc_nodes import volume_mm3

    _, m, _ = fau3d
    x = m.points[m.cells_dict["tetra10"][:, :4]]
    vol = np.abs(np.linalg.det(x[:, 1:] - x[:, :1])).sum() / 6
    exact = profile.pappus_volume_mm3(profile.silicone_outline(FAU))
    assert vol == pytest.approx(exact, rel=0.01)
    # the quadratic elements, midside nodes on arcs (meshio's VTK order back to gmsh's)
    x10 = m.points[m.cells_dict["tetra10"][:, [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]]]
    assert volume_mm3(x10) == pytest.approx(exact, rel=2e-4)
    assert math.pi * (FAU.wire_diameter_mm / 2) ** 2 * coil_path.helix_length_mm(FAU) > \
        0.02 * exact


def test_fau_3d_mesh_is_conforming(fau3d):
    """Every face on the boundary of the tet mesh is tagged or lies on the outer envelope: a
    crack (non-matching faces inside) would leave untagged inner faces."""
    from geometry import profile

    _, m, _ = fau3d
    t = m.cells_dict["tetra10"][:, :4]
    faces = np.sort(np.vstack([t[:, [0, 1, 2]], t[:, [0, 1, 3]], t[:, [0, 2, 3]],
                               t[:, [1, 2, 3]]]), axis=1)
    uniq, count = np.unique(faces, axis=0, return_counts=True)
    boundary = uniq[count == 1]
    assert (count <= 2).all()
    tagged = np.vstack([np.sort(_cells(m, n, "triangle6")[:, :3], axis=1)
                        for n in ("cavity_L1", "base", "top")])
    key = lambda f: f[:, 0] * 10**12 + f[:, 1] * 10**6 + f[:, 2]  # noqa: E731
    is_tagged = np.isin(key(boundary), key(tagged))
    outer = next(s.points for s in profile.stack_segments(FAU) if s.name == "outer")
    rest = boundary[~is_tagged]
    p = m.points[rest]  # (k, 3, 3)
    rz = np.stack([np.hypot(p[..., 0], p[..., 1]), p[..., 2]], axis=-1).reshape(-1, 2)
    a, b = outer[:-1], outer[1:]
    ab = b - a
    u = np.clip(((rz[:, None] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
    dist = np.linalg.norm(a + u[..., None] * ab - rz[:, None], axis=-1).min(axis=1)
    assert dist.max() < 1e-3
    assert len(tagged) == len(np.unique(key(tagged)))


def test_fau_3d_coil_polyline_follows_the_helix(fau3d):
    _, m, _ = fau3d
    lines = _cells(m, "coil", "line")
    p = m.points[lines]
    length = np.linalg.norm(p[:, 1] - p[:, 0], axis=1).sum()
    rc, pitch = FAU.coil_diameter_mm / 2, FAU.coil_pitch_mm
    z0 = FAU.plate_thickness_mm + FAU.expansion_zone_height_mm + FAU.wire_diameter_mm / 2 \
        + FAU.min_wall_mm
    z1 = FAU.height_mm - z0
    turns = (z1 - z0) / pitch
    helix = turns * math.hypot(2 * math.pi * rc, pitch)
    assert length <= helix
    assert length == pytest.approx(helix, rel=5e-3)
    v = m.points[np.unique(lines)]
    assert np.hypot(v[:, 0], v[:, 1]) == pytest.approx(rc, abs=1e-9)
    theta = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
    assert v[:, 2] == pytest.approx(z0 + pitch * (theta - theta[0]) / (2 * math.pi), abs=1e-9)
    assert v[:, 2].min() == pytest.approx(z0) and v[:, 2].max() == pytest.approx(z1)


def test_fau_3d_two_elements_through_the_membrane(fau3d):
    """Measured on the mesh read back: the median element spans half the wall, and the
    elements that span the whole wall alone are a small share (Delaunay partly ignores the
    size field; measured ~1 %)."""
    report, m, _ = fau3d
    x = m.points[m.cells_dict["tetra10"][:, :4]]
    depth = membrane.membrane_depths(x, FAEParameters(fau=FAU, layers=1))
    stats = membrane.elements_through(depth, FAU.expansion_wall_thickness_mm)
    assert stats["elements"] > 5000
    assert stats["median"] >= 1.8
    assert stats["spanning_share"] < 0.03
    assert report.membrane_elements_through["median"] == pytest.approx(stats["median"])


def test_membrane_measure_against_a_structured_wall():
    """Triangles of a structured (r, z) strip over one flank with n rows through the wall:
    every element spans t / n, so the measure gives exactly n."""
    fae = FAEParameters(fau=FAU, layers=1)
    a, b = membrane._flanks(fae)[0]
    u = (b - a) / np.linalg.norm(b - a)
    nrm = np.array([u[1], -u[0]])
    nrm = -nrm if nrm[0] > 0 else nrm  # into the silicone (towards the axis)
    t = FAU.expansion_wall_thickness_mm
    for rows in (1, 2, 3):
        s = np.linspace(0.0, 1.0, 11)[:, None, None] * (b - a)
        d = np.linspace(0.0, t, rows + 1)[None, :, None] * nrm
        grid = a + s + d  # (11, rows + 1, 2)
        tris = []
        for i in range(10):
            for j in range(rows):
                tris += [[grid[i, j], grid[i + 1, j], grid[i, j + 1]],
                         [grid[i + 1, j], grid[i + 1, j + 1], grid[i, j + 1]]]
        stats = membrane.elements_through(membrane.membrane_depths(np.array(tris), fae), t)
        assert stats["min"] == pytest.approx(rows) and stats["median"] == pytest.approx(rows)
        assert stats["spanning_share"] == (1.0 if rows == 1 else 0.0)


def test_axisymmetric_groups_and_coil_points(axisym):
    kind, report, m = axisym
    layers = 1 if kind == "fau" else 3
    names = set(m.cell_sets_dict) - {"gmsh:bounding_entities"}
    assert names == {"silicone", "base", "top", "axis", "coil"} | {
        f"cavity_L{j}" for j in range(1, layers + 1)}
    assert set(m.cells_dict) == {"triangle6", "line3", "vertex"}
    pts = m.points[_cells(m, "coil", "vertex")[:, 0]]
    # independent reference: one section per turn from the lowest castable height
    z0 = FAU.plate_thickness_mm + FAU.expansion_zone_height_mm + FAU.wire_diameter_mm / 2 \
        + FAU.min_wall_mm
    n_turn = math.floor((FAU.height_mm - 2 * z0) / FAU.coil_pitch_mm + 1e-9) + 1
    expect = [(FAU.coil_diameter_mm / 2, k * FAU.height_mm + z0 + i * FAU.coil_pitch_mm)
              for k in range(layers) for i in range(n_turn)]
    assert pts[:, :2] == pytest.approx(np.array(expect), abs=1e-12)
    assert np.all(pts[:, 2] == 0.0)
    x = m.points[m.cells_dict["triangle6"][:, :3], :2]
    depth = membrane.membrane_depths(x, FAEParameters(fau=FAU, layers=layers))
    stats = membrane.elements_through(depth, FAU.expansion_wall_thickness_mm)
    assert stats["spanning_share"] == 0.0 and stats["median"] >= 2.0
    assert report.element_type == "triangle6"


def test_robot_groups_and_bonding_face_areas(robot):
    report, m = robot
    names = set(m.cell_sets_dict) - {"gmsh:bounding_entities"}
    expect = {"silicone", "base", "top", "coil"}
    expect |= {f"{s}_E{i}" for s in ("base", "top") for i in (1, 2, 3)}
    expect |= {f"cavity_E{i}_L1" for i in (1, 2, 3)}
    assert names == expect
    fae = ROBOT1.fae
    R, rin, rch = FAU.outer_radius_mm, FAU.inlet_diameter_mm / 2, fae.channel_diameter_mm / 2
    h = 8.0  # inscribed polygons: area ratio >= sin(th)/th, th = 2 asin(h / 2R) per chord
    th = 2 * math.asin(h / (2 * R))
    low = math.sin(th) / th
    Rr = ROBOT1.robot.radius_mm
    def area(name):
        tri = m.points[_cells(m, name, "triangle6")[:, :3]]
        return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]),
                                    axis=1).sum(), tri.reshape(-1, 3)
    for i, phi in ROBOT1.fae_phase_angles_rad.items():
        top, pts = area(f"top_E{i}")
        assert low * math.pi * R**2 <= top <= math.pi * R**2
        assert np.allclose(pts[:, 2], fae.height_mm)
        centre = np.array([Rr * math.cos(phi), Rr * math.sin(phi)])
        assert np.hypot(*(pts[:, :2] - centre).T).max() <= R + 1e-6
        base, pts = area(f"base_E{i}")
        holes = math.pi * (rin**2 + (fae.layers - 1) * rch**2)
        assert low * math.pi * R**2 - holes <= base <= math.pi * R**2 - low * holes
        assert np.allclose(pts[:, 2], 0.0)
        assert np.hypot(*(pts[:, :2] - centre).T).max() <= R + 1e-6
    assert area("top")[0] == pytest.approx(sum(area(f"top_E{i}")[0] for i in (1, 2, 3)))
    lines = _cells(m, "coil", "line")
    p = m.points[lines]
    length = np.linalg.norm(p[:, 1] - p[:, 0], axis=1).sum()
    assert length == pytest.approx(3 * coil_path.helix_length_mm(FAU), rel=5e-3)
    # each FAE's coil is centred on its own axis (radius R, the FAE's phase)
    v = m.points[np.unique(lines)]
    axes = np.array([[Rr * math.cos(p), Rr * math.sin(p)] for p in
                     ROBOT1.fae_phase_angles_rad.values()])
    d = np.linalg.norm(v[:, None, :2] - axes[None], axis=2).min(axis=1)
    assert d == pytest.approx(FAU.coil_diameter_mm / 2, abs=1e-9)
    side = json.loads(Path(report.sidecar).read_text())
    assert side["coils"] == 3 and side["kind"] == "robot"


def test_robot_physical_tags_keep_the_per_fae_group_first(robot):
    """meshio (and a reader of ``gmsh:physical``) keeps one tag per element: the first,
    which is the per-FAE group, not the union."""
    _, m = robot
    names = {(int(v[0]), int(v[1])): k for k, v in m.field_data.items()}
    for block, tags in zip(m.cells, m.cell_data["gmsh:physical"], strict=True):
        if block.type == "triangle6":
            assert {names[(int(t), 2)] for t in np.unique(tags)} <= {
                f"{s}_E{i}" for s in ("base", "top") for i in (1, 2, 3)} | {
                f"cavity_E{i}_L1" for i in (1, 2, 3)}


def test_helix_chord_ratio_closed_form():
    fau = FAUParameters()
    p = coil_path.helix_polyline(fau, 0.0, 36)
    assert coil_path.polyline_length_mm(p) / coil_path.helix_length_mm(fau) == pytest.approx(
        coil_path.chord_length_ratio(fau, 36), rel=1e-12)
    assert 1 - coil_path.chord_length_ratio(fau, 36) < 5e-3


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"kind": "fea"}, r"kind = 'fea' is not allowed"),
    ({"analysis": "2d"}, r"analysis = '2d' is not allowed"),
    ({"kind": "robot", "analysis": "axisymmetric"}, r"not allowed for kind = 'robot'"),
    ({"size_mm": 0.0}, r"size_mm = 0.0 is not allowed"),
    ({"thin_elements": 0}, r"thin_elements = 0 is not allowed"),
    ({"segments_per_turn": 4}, r"segments_per_turn = 4 is not allowed"),
])
def test_bad_inputs_are_refused_before_meshing(tmp_path, kwargs, match):
    args = {"kind": "fau", "analysis": "3d", "size_mm": 3.0, "thin_elements": 2,
            "segments_per_turn": 36, **kwargs}
    with pytest.raises(ValueError, match=match):
        fea_mesh.build_fea_mesh(args.pop("kind"), args.pop("analysis"), G,
                                tmp_path / "x.msh", **args)
    assert not (tmp_path / "x.msh").exists()


def test_fae_3d_channel_walls_belong_to_the_cavity_they_feed(tmp_path):
    """Below its own FAU, cavity j's walls are the bore of channel j (layer j > 1), at the
    channel radius from its axis; every facet is on a cavity, the base, the top or the
    outer envelope (conforming, see the FAU test)."""
    fae = G.fae
    path = tmp_path / "fae.msh"
    fea_mesh.build_fea_mesh("fae", "3d", G, path, size_mm=6.0, thin_elements=1)
    m = _read(path)
    assert set(m.cell_sets_dict) - {"gmsh:bounding_entities"} == {
        "silicone", "base", "top", "coil", "cavity_L1", "cavity_L2", "cavity_L3"}
    h = fae.fau.height_mm
    for j in (2, 3):
        a = math.radians(fae.channel_angles_deg[j - 2])
        axis = fae.channel_radius_mm * np.array([math.cos(a), math.sin(a)])
        nodes = m.points[np.unique(_cells(m, f"cavity_L{j}", "triangle6")[:, :3])]
        below = nodes[nodes[:, 2] < (j - 1) * h - 1e-9]
        assert len(below) > 20
        r = np.linalg.norm(below[:, :2] - axis, axis=1)
        assert r == pytest.approx(fae.channel_diameter_mm / 2, abs=1e-6)
    low = m.points[np.unique(_cells(m, "cavity_L1", "triangle6")[:, :3])]
    assert low[:, 2].max() <= h - fae.fau.plate_thickness_mm + 1e-9
    for j in (1, 2, 3):
        tri = _cells(m, f"cavity_L{j}", "triangle6")[:, :3]
        # a closed wall but for its inlet on the base: an edge used by one facet only lies on
        # z = 0 (an outer facet taken for a cavity wall leaves a rim elsewhere; the pressure
        # load is then wrong and its stiffness unsymmetric)
        edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]]), axis=1)
        unique, count = np.unique(edges, axis=0, return_counts=True)
        rim = m.points[np.unique(unique[count == 1])]
        assert len(rim) > 0 and np.abs(rim[:, 2]).max() < 1e-9, f"cavity_L{j}"
        # the cavity is inside the bellows' valleys (r < 14.06 mm), its channel bores too
        r = np.hypot(*m.points[np.unique(tri)][:, :2].T)
        assert r.max() < fae.fau.outer_radius_mm - fae.fau.fold_depth_mm, f"cavity_L{j}"
