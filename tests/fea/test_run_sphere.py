"""Thick sphere (3D octant, tetra10) inflation against the closed form (issue 5 item 8).

The default example mesh (1.25 mm) must give the inner stretch within 0.1 % of
(stretch - 1) near 1.5 (17 kPa, close to this sphere's pressure maximum at ~19.06 kPa, where
the stretch is most sensitive); three sizes give the observed order (> 1.5 asserted).
"""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import pytest

import fea
from fea.benchmark import observed_order
from validation.cli.fea import case_from_dict as parse_case
from validation.fea_run import run_case

EXAMPLE = Path(fea.__file__).parent / "examples" / "thick_sphere.toml"


@pytest.fixture(scope="module")
def study():
    base = tomllib.loads(EXAMPLE.read_text())
    runs = {}
    for size in (2.0, 1.5, base["mesh"]["size_mm"]):
        data = copy.deepcopy(base)
        data["mesh"]["size_mm"] = size
        runs[size] = run_case(parse_case(data), None)
    return base, runs


def test_default_mesh_within_one_permille(study):
    base, runs = study
    r = runs[base["mesh"]["size_mm"]]
    assert r["converged"], r["message"]
    err = r["error_vs_closed_form"]
    assert err["closed_form"] == pytest.approx(1.5, abs=1e-3)
    assert err["rel_error_of_stretch_minus_1"] < 1e-3
    last = r["steps"][-1]
    assert last["pressure_kpa"]["inner"] == pytest.approx(17.0, rel=1e-12)
    # octant: the z0 support carries the z resultant of p on the deformed inner octant,
    # p * pi a^2 / 4
    pz = last["pressure_kpa"]["inner"] / 1000.0 * math.pi * last["inner_radius_mm"] ** 2 / 4
    assert -last["reactions"]["z0"][2] == pytest.approx(pz, rel=2e-3)


def test_convergence_order(study):
    _, runs = study
    measure = math.pi * (1000 - 125) / 6
    sizes = sorted(runs, reverse=True)
    h = [(measure / runs[s]["elements"]) ** (1 / 3) for s in sizes]
    errors = [runs[s]["error_vs_closed_form"]["abs_error"] for s in sizes]
    assert errors[0] > errors[-1]
    assert observed_order(h, errors) > 1.5


def test_axisymmetric_sphere_from_a_quarter_ring_mesh(tmp_path):
    # the same sphere as an axisymmetric mesh case: the quarter ring in the (r, z) plane,
    # u_r = 0 on the axis (x0), u_z = 0 on the equator (y0); the cavity volume of the full
    # ring is the half sphere, V = 2/3 pi a^3
    from fea.closed_form import YeohCoefficients, inner_stretch
    from geometry.verification import thick_cylinder

    thick_cylinder(tmp_path / "ring.msh", 5.0, 10.0, size_mm=1.0)
    case = parse_case(
        {
            "geometry": {"kind": "mesh", "file": "ring.msh", "analysis": "axisymmetric"},
            "material": {"model": "yeoh", "c10_mpa": 0.011, "c20_mpa": 0.0002,
                         "incompressible": True},
            "load": {"steps": 5, "cavity": [{"boundary": "inner", "pressure_kpa": 17.0}]},
            "constraint": [{"boundary": "x0", "components": ["r"]},
                           {"boundary": "y0", "components": ["z"]}],
        },
        base_dir=tmp_path,
    )
    r = run_case(case, None)
    assert r["converged"], r["message"]
    last = r["steps"][-1]
    a = (3 * last["cavity_volumes_mm3"]["inner"] / (2 * math.pi)) ** (1 / 3)
    exact = inner_stretch("sphere", 0.017, YeohCoefficients(0.011, 0.0002), 5.0, 10.0)
    assert abs(a / 5.0 - exact) < 1e-3 * (exact - 1)
    # the equator carries the z resultant of p on the inner half sphere, p pi a^2
    assert -last["reactions"]["y0"][1] == pytest.approx(0.017 * math.pi * a**2, rel=1e-3)
