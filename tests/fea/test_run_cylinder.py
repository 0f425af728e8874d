"""Plane-strain thick cylinder inflation against the closed form (issue 5 item 8).

On the DEFAULT mesh of the shipped example the inner stretch must be within 0.1 % of
(stretch - 1) of the incompressible closed form at a stretch near 1.5; under refinement
(3 sizes) the observed order of the inner-stretch error must exceed 1.5 (P2 displacements:
the cavity volume is a functional of the solution, measured ~4 here).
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
from validation.cli.fea import load_case
from validation.fea_run import run_case

EXAMPLE = Path(fea.__file__).parent / "examples" / "thick_cylinder.toml"


@pytest.fixture(scope="module")
def default_run():
    return run_case(load_case(EXAMPLE), None)


def test_default_mesh_within_one_permille(default_run):
    r = default_run
    assert r["converged"], r["message"]
    err = r["error_vs_closed_form"]
    assert err["closed_form"] == pytest.approx(1.5, abs=1e-3)
    assert err["rel_error_of_stretch_minus_1"] < 1e-3
    last = r["steps"][-1]
    assert last["load_factor"] == pytest.approx(1.0)
    assert last["pressure_kpa"]["inner"] == pytest.approx(9.53, rel=1e-12)
    assert last["inner_radius_mm"] == pytest.approx(5.0 * err["closed_form"], rel=2e-4)


def test_reactions_balance_the_pressure_resultant(default_run):
    # equilibrium of the quarter ring: the x0 (y0) support carries the x (y) resultant of the
    # follower pressure on the deformed inner quarter arc, p * a per unit thickness
    last = default_run["steps"][-1]
    pa = last["pressure_kpa"]["inner"] / 1000.0 * last["inner_radius_mm"]
    assert -last["reactions"]["x0"][0] == pytest.approx(pa, rel=1e-3)
    assert -last["reactions"]["y0"][1] == pytest.approx(pa, rel=1e-3)


def test_every_step_against_closed_form(default_run):
    from fea.closed_form import YeohCoefficients, inner_stretch

    mat = YeohCoefficients(0.011, 0.0002)
    for step in default_run["steps"]:
        exact = inner_stretch("cylinder", step["pressure_kpa"]["inner"] / 1000.0, mat, 5.0, 10.0)
        assert abs(step["inner_stretch"] - exact) < 1e-3 * (exact - 1.0)


def test_convergence_order_under_refinement():
    base = tomllib.loads(EXAMPLE.read_text())
    h, errors = [], []
    for size in (2.0, 1.4, 1.0):
        data = copy.deepcopy(base)
        data["mesh"]["size_mm"] = size
        data["load"]["steps"] = 5
        r = run_case(parse_case(data), None)
        h.append(math.sqrt(math.pi * (100 - 25) / 4 / r["elements"]))
        errors.append(r["error_vs_closed_form"]["abs_error"])
    assert errors[0] > errors[1] > errors[2]
    assert observed_order(h, errors) > 1.5


def test_cavity_area_equals_the_area_under_the_deformed_quadratic_arc():
    # inner_radius_mm rests on the solver's cavity volume; recompute it independently as
    # 1/2 integral (x dy - y dx) along the deformed P2 inner arc (nodes ordered by angle)
    import numpy as np

    from fea import Job, solve
    from fea.benchmark import cavity_area_quadratic_arc
    from fea.run import build_problem
    from validation.fea_run import case_region as build_region

    data = tomllib.loads(EXAMPLE.read_text())
    data["mesh"]["size_mm"] = 2.0
    data["load"]["steps"] = 3
    case = parse_case(data)
    region = build_region(case)
    solution = solve(build_problem(case, region), Job(steps=case.load.steps))
    step = solution.steps[-1]
    mesh = region.mesh
    nodes = np.unique(mesh.dofs.get_facet_dofs(region.boundaries["inner"]).flatten())
    X = mesh.doflocs[:, nodes]
    order = np.argsort(np.arctan2(X[1], X[0]))
    u = step.u.reshape(-1, 2)  # vector P2 DOFs interleave components per node
    x = (X + u[nodes].T)[:, order].T
    assert cavity_area_quadratic_arc(x) == pytest.approx(step.cavity_volumes_mm3["inner"],
                                                         rel=1e-10)


def test_mapped_polar_grid_against_closed_form():
    # the structured (r, theta) grid with mapped mid-edge nodes (the benchmark's mesh): 3 x 6
    # cells (210 DOFs) reach 1e-5 of the closed-form stretch, and radial refinement helps
    base = tomllib.loads(EXAMPLE.read_text())
    errors, dofs = [], []
    for size in (2.5, 2.0, 1.6):  # 2 x 5, 3 x 6, 4 x 8 cells
        data = copy.deepcopy(base)
        data["mesh"].update(size_mm=size, layout="mapped")
        data["load"]["steps"] = 5
        r = run_case(parse_case(data), None)
        assert r["converged"], r["message"]
        errors.append(r["error_vs_closed_form"]["abs_error"])
        dofs.append(r["dofs"])
    assert dofs == [128, 210, 351]
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 1e-5 and errors[2] < 5e-6
