"""TOML case files (fea.case): the shipped examples load, bad keys are named."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest

import fea
from fea.case import build_materials
from fea.materials import LinearElasticMaterial, YeohMaterial
from validation.cli.fea import case_from_dict as parse_case
from validation.cli.fea import load_case

EXAMPLES = Path(fea.__file__).parent / "examples"


@pytest.fixture
def cylinder() -> dict:
    return tomllib.loads((EXAMPLES / "thick_cylinder.toml").read_text())


@pytest.mark.parametrize("name", ["thick_cylinder", "thick_sphere", "block_uniaxial"])
def test_examples_load(name):
    case = load_case(EXAMPLES / f"{name}.toml")
    assert case.geometry.kind in ("thick_cylinder", "thick_sphere", "block")
    material = build_materials(case.material, ["silicone"])["*"]
    assert isinstance(material, YeohMaterial) and material.incompressible


def test_issue_example_verbatim(tmp_path):
    # the issue's own example case (12.5 kPa placeholder, size 0.5 mm) is a valid case file
    text = """
[geometry]  # kind = "thick_cylinder" | "thick_sphere" | "block" | "mesh"
kind = "thick_cylinder"
inner_radius_mm = 5.0
outer_radius_mm = 10.0
[mesh]
size_mm = 0.5
order = 2
[material]
model = "yeoh"
c10_mpa = 0.011
c20_mpa = 0.0002
incompressible = true   # or bulk_modulus_mpa = ...
[load]
cavity_pressure_kpa = 12.5   # final value
steps = 10                   # initial number of load steps
"""
    path = tmp_path / "issue.toml"
    path.write_text(text)
    case = load_case(path)
    assert case.load.cavity_pressure_kpa == 12.5 and case.mesh.size_mm == 0.5


def _error(data: dict) -> str:
    with pytest.raises(ValueError) as info:
        parse_case(data)
    return str(info.value)


@pytest.mark.parametrize(
    "edit,message",
    [
        (lambda d: d["material"].update(c10_mpa=-1),
         "material.c10_mpa = -1 is not allowed: must be > 0"),
        (lambda d: d["material"].update(c10=1), "material.c10 is not allowed: unknown key"),
        (lambda d: d["material"].update(bulk_modulus_mpa=1.0),
         "material.bulk_modulus_mpa = 1.0 is not allowed"),
        (lambda d: d["material"].pop("incompressible"), "material.incompressible is missing"),
        (lambda d: d["mesh"].update(order=3), "mesh.order = 3 is not allowed"),
        (lambda d: d["mesh"].update(size_mm=7.0), "mesh.size_mm = 7.0 is not allowed"),
        (lambda d: d["mesh"].update(size_mm=0), "mesh.size_mm = 0 is not allowed: must be > 0"),
        (lambda d: d["mesh"].update(layout="polar"), "mesh.layout = 'polar' is not allowed"),
        (lambda d: d["geometry"].update(kind="thick_sphere") or d["mesh"].update(
            layout="mapped"), "mesh.layout = 'mapped' is not allowed: only for geometry.kind"),
        (lambda d: d["geometry"].update(outer_radius_mm=4.0),
         "geometry.outer_radius_mm = 4.0 is not allowed"),
        (lambda d: d["geometry"].update(kind="torus"), "geometry.kind = 'torus' is not allowed"),
        (lambda d: d["geometry"].update(lengths_mm=[1, 1]), "geometry.lengths_mm"),
        (lambda d: d["load"].update(steps=0), "load.steps = 0 is not allowed: must be >= 1"),
        (lambda d: d["load"].update(steps=2.5), "load.steps = 2.5 is not allowed"),
        (lambda d: d["load"].pop("cavity_pressure_kpa"), "load.cavity_pressure_kpa is missing"),
        (lambda d: d["load"].update(cavity_pressure_kpa="high"),
         "load.cavity_pressure_kpa = 'high' is not allowed: must be a number"),
        (lambda d: d["load"].update(mode="uniaxial"), "load.mode = 'uniaxial' is not allowed"),
        (lambda d: d.update(constraint=[{"boundary": "x0"}]), "constraint = [...] is not allowed"),
        (lambda d: d.update(extra={}), "extra is not allowed: unknown key"),
        (lambda d: d.pop("mesh"), "mesh is missing"),
        (lambda d: d.pop("material"), "material is missing"),
        (lambda d: d.update(solver={"tolerance": 1.0}), "solver.tolerance = 1.0 is not allowed"),
        (lambda d: d.update(solver={"linear_solver": "mumps"}), "solver.linear_solver = 'mumps'"),
        (lambda d: d.update(output={"png": "yes"}), "output.png = 'yes' is not allowed"),
        (lambda d: d["material"].update(name="ecoflex_00-30"),
         "material.c10_mpa = 0.011 is not allowed: not allowed together with name"),
        (lambda d: d["material"].update(
            subdomain={"coil": {"model": "linear_elastic", "youngs_modulus_mpa": -3}}),
         "material.subdomain.coil.youngs_modulus_mpa = -3 is not allowed: must be > 0"),
    ],
)
def test_bad_values_name_the_key(cylinder, edit, message):
    data = copy.deepcopy(cylinder)
    edit(data)
    assert message in _error(data)


def test_block_rules():
    base = tomllib.loads((EXAMPLES / "block_uniaxial.toml").read_text())
    data = copy.deepcopy(base)
    data["geometry"]["lengths_mm"] = [1.0, 1.0]
    assert "load.mode = 'uniaxial' is not allowed" in _error(data)
    data["load"]["mode"] = "pure_shear"
    assert parse_case(data).block_lengths_mm == (1.0, 1.0)
    data = copy.deepcopy(base)
    data["load"]["stretch"] = 0.0
    assert "load.stretch = 0.0 is not allowed: must be > 0.2" in _error(data)
    data = copy.deepcopy(base)
    del data["load"]["stretch"]
    assert "load.stretch is missing" in _error(data)


def test_mesh_case_with_cavities_constraints_and_subdomains(tmp_path):
    data = {
        "geometry": {"kind": "mesh", "file": "robot.msh"},
        "material": {
            "name": "ecoflex_00-30",
            "subdomain": {"coil": {"model": "linear_elastic", "youngs_modulus_mpa": 2e5}},
        },
        "load": {"cavity": [{"boundary": "cavity_L1", "pressure_kpa": 20.0},
                            {"boundary": "cavity_E2_L1", "pressure_kpa": 5.0}]},
        "constraint": [
            {"boundary": "base"},
            {"kind": "rotation", "boundary": "top", "axis": [1, 0, 0],
             "point_mm": [0, 0, 40], "angle_deg": 10},
        ],
    }
    case = parse_case(data, base_dir=tmp_path)
    assert case.mesh_file == (tmp_path / "robot.msh").resolve()
    assert [c.kind for c in case.constraint] == ["fixed", "rotation"]
    assert case.constraint[0].components is None  # all components of the analysis
    materials = build_materials(case.material, ["coil", "silicone"])
    assert isinstance(materials["coil"], LinearElasticMaterial)
    assert isinstance(materials["silicone"], YeohMaterial)
    assert materials["silicone"].c10_mpa > 0
    with pytest.raises(ValueError, match=r"material\.subdomain\.coil is not allowed"):
        build_materials(case.material, ["silicone"])
    bad = copy.deepcopy(data)
    bad["constraint"][1]["axis"] = [0, 0, 0]
    assert "constraint[1].axis = [0.0, 0.0, 0.0] is not allowed" in _error(bad)
    bad = copy.deepcopy(data)
    bad["load"]["cavity_pressure_kpa"] = 3.0
    assert "load.cavity_pressure_kpa = 3.0 is not allowed" in _error(bad)
    bad = copy.deepcopy(data)
    bad["material"]["name"] = "unobtainium"
    with pytest.raises(ValueError, match=r"material\.name = 'unobtainium' is not allowed"):
        build_materials(parse_case(bad).material, ["silicone"])


def test_file_errors(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_case(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[geometry\nkind=1")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_case(bad)
