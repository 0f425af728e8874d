"""Embedded wires through the mesh file and the case file: ``read_msh`` keeps line and point
groups (their nodes are not nodes of the volume cells), ``[[reinforcement]]`` validates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fea.case_reinforcement import build_reinforcements
from fea.mesh_io import read_msh
from validation.cli.fea import case_from_dict as parse_case


def _write_box_with_wire(path, order: int) -> None:
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        occ = gmsh.model.occ
        box = occ.addBox(0, 0, 0, 2, 2, 2)
        a, b = occ.addPoint(0.3, 0.7, 0.5), occ.addPoint(1.6, 1.1, 1.4)
        wire = occ.addLine(a, b)  # not embedded: its nodes are not tet nodes
        lone = occ.addPoint(1.0, 1.0, 1.0)
        occ.synchronize()
        gmsh.model.addPhysicalGroup(3, [box], name="silicone")
        gmsh.model.addPhysicalGroup(1, [wire], name="coil")
        gmsh.model.addPhysicalGroup(0, [lone], name="probe")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.7)
        gmsh.model.mesh.setSize([(0, a), (0, b)], 0.2)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


@pytest.mark.parametrize("order", [1, 2])
def test_read_msh_keeps_line_and_point_groups(tmp_path, order):
    path = tmp_path / "box.msh"
    _write_box_with_wire(path, order)
    region = read_msh(path, analysis="3d")
    pts, cells = region.lines["coil"]
    assert cells.shape[1] == (2 if order == 1 else 3)
    assert pts.shape[0] == 3 and cells.max() == pts.shape[1] - 1
    # the cells' ends chain from (0.3, 0.7, 0.5) to (1.6, 1.1, 1.4): total length
    ends = pts[:, cells[:, :2]]
    length = np.linalg.norm(ends[:, :, 1] - ends[:, :, 0], axis=0).sum()
    assert length == pytest.approx(math.dist((0.3, 0.7, 0.5), (1.6, 1.1, 1.4)), rel=1e-12)
    assert np.allclose(region.points["probe"], [[1.0], [1.0], [1.0]])
    assert set(region.subdomains) == {"silicone"}


def _case(reinforcement):
    return {
        "geometry": {"kind": "mesh", "file": "fau.msh", "analysis": "axisymmetric"},
        "material": {"name": "dragon-skin-10-medium"},
        "load": {"cavity": [{"boundary": "cavity_L1", "pressure_kpa": 45.0}]},
        "constraint": [{"boundary": "base"}],
        "reinforcement": [reinforcement],
    }


@pytest.mark.parametrize(("table", "message"), [
    ({"group": "coil", "diameter_mm": -1.0, "material": "steel"},
     r"reinforcement\[0\]\.diameter_mm = -1.0 is not allowed: must be > 0"),
    ({"group": "coil", "diameter_mm": 1.0},
     r"reinforcement\[0\]\.youngs_modulus_mpa = None is not allowed: required unless"),
    ({"group": "coil", "diameter_mm": 1.0, "material": "steel", "youngs_modulus_mpa": 1.0},
     r"reinforcement\[0\]\.youngs_modulus_mpa = 1.0 is not allowed: give either material or"),
    ({"group": "coil", "diameter_mm": 1.0, "material": "ecoflex-00-30"},
     r"reinforcement\[0\]\.material = 'ecoflex-00-30' is not allowed: must be a linear-elastic"),
    ({"group": "coil", "diameter_mm": 1.0, "material": "steel", "area_mm2": 1.0},
     r"reinforcement\[0\]\.area_mm2 is not allowed: unknown key"),
])
def test_reinforcement_table_errors_name_the_key(table, message):
    with pytest.raises(ValueError, match=message):
        parse_case(_case(table))


def test_reinforcement_table_builds_the_core_wire():
    from types import SimpleNamespace

    region = SimpleNamespace(analysis="axisymmetric", lines={},
                             points={"coil": np.array([[13.25], [9.0]])})

    case = parse_case(_case({"group": "coil", "diameter_mm": 1.0, "material": "steel"}))
    (rf,) = build_reinforcements(case.reinforcement, region)
    assert rf.area_mm2 == pytest.approx(math.pi / 4)
    assert rf.youngs_modulus_mpa == 2.0e5
    assert rf.section_radius_mm == 0.5
    case = parse_case(_case({"group": "wire", "diameter_mm": 1.0, "youngs_modulus_mpa": 3e3}))
    with pytest.raises(ValueError, match=r"reinforcement\[0\]\.group = 'wire' is not allowed"):
        build_reinforcements(case.reinforcement, region)


def _write_axisym_tube(path, a, b, s, rc, h) -> None:
    """A tube section a < r < b, 0 < z < s (x = r, y = z) with the ring centre (rc, s/2) as a
    point group ``coil`` that is not a mesh node."""
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        geo = gmsh.model.geo
        p = [geo.addPoint(x, y, 0, h) for x, y in ((a, 0), (b, 0), (b, s), (a, s))]
        lines = [geo.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
        surface = geo.addPlaneSurface([geo.addCurveLoop(lines)])
        ring = geo.addPoint(rc, s / 2 + 0.1 * h, 0)
        geo.synchronize()
        gmsh.model.addPhysicalGroup(2, [surface], name="tube")
        for name, line in (("z0", lines[0]), ("z1", lines[2]), ("inner", lines[3])):
            gmsh.model.addPhysicalGroup(1, [line], name=name)
        gmsh.model.addPhysicalGroup(0, [ring], name="coil")
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(2)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


def test_case_file_with_reinforcement_runs_end_to_end(tmp_path, capsys):
    """``pasoro fea run`` on an axisymmetric tube with a [[reinforcement]] ring: the cavity
    volume's mean radius matches the composite Lame closed form (rings every s mm)."""
    import json

    from tests.fea.test_embedded import lame_ring_tube
    from validation.cli import run

    a, b, s, rc, E = 5.0, 10.0, 0.5, 7.5, 0.3
    _write_axisym_tube(tmp_path / "tube.msh", a, b, s, rc, 0.5)
    EA = 5.5 * s * 0.3
    d = math.sqrt(4 * (EA / 1000.0) / math.pi)  # E_w = 1000 MPa
    (tmp_path / "tube.toml").write_text(f"""
[geometry]
kind = "mesh"
file = "tube.msh"
analysis = "axisymmetric"
[material]
model = "linear_elastic"
youngs_modulus_mpa = {E}
poisson_ratio = 0.3
[load]
steps = 1
[[load.cavity]]
boundary = "inner"
pressure_kpa = 0.03
[[constraint]]
boundary = "z0"
components = ["z"]
[[constraint]]
boundary = "z1"
components = ["z"]
[[reinforcement]]
group = "coil"
diameter_mm = {d!r}
youngs_modulus_mpa = 1000.0
""")
    code = run(["fea", "run", str(tmp_path / "tube.toml"), "--out", str(tmp_path / "o"),
                "--json", "--no-progress"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0, result["message"]
    volume = result["steps"][-1]["cavity_volumes_mm3"]["inner"]
    ua = math.sqrt(volume / (math.pi * s)) - a
    p = 0.03e-3
    free = lame_ring_tube(a, b, rc, E, 0.3, p, 0.0)
    ref = lame_ring_tube(a, b, rc, E, 0.3, p, EA / (rc * rc * s))
    assert ref < 0.7 * free
    assert ua == pytest.approx(ref, rel=0.02)
