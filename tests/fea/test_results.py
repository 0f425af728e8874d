"""Result files and nodal fields (fea.results) checked against the closed-form thick cylinder.

Independent references: at the inner wall of the inflated incompressible Yeoh cylinder the
radial Cauchy stress is -p (the traction boundary condition), the stress differences are
sigma_i - sigma_j = 2 W1 (lambda_i^2 - lambda_j^2) with (lambda_r, lambda_t, lambda_z) =
(1/l, l, 1), J = 1, and the radial displacement is a - A. The files are read back with meshio.
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest

import fea
from fea.closed_form import YeohCoefficients, inner_stretch
from validation.cli.fea import case_from_dict as parse_case
from validation.fea_run import run_case

EXAMPLE = Path(fea.__file__).parent / "examples" / "thick_cylinder.toml"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("cyl")
    data = tomllib.loads(EXAMPLE.read_text())
    data["load"]["steps"] = 4
    return run_case(parse_case(data), out), out


def test_files_and_time_series(written):
    result, out = written
    n = len(result["steps"])
    for k in range(1, n + 1):
        assert (out / f"step_{k:03d}.vtu").is_file()
    tree = ET.parse(out / "results.pvd")
    entries = tree.getroot().findall("./Collection/DataSet")
    assert [e.get("file") for e in entries] == [f"step_{k:03d}.vtu" for k in range(1, n + 1)]
    assert float(entries[-1].get("timestep")) == pytest.approx(1.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["dofs"] == result["dofs"]
    assert summary["steps"][-1]["pressure_kpa"]["inner"] == pytest.approx(9.53)
    png = out / "deformed.png"
    assert "png_error" not in result  # CI installs the EGL/GL runtime (.ci/run)
    head = png.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert (width, height) == (1000, 800)


def test_vtu_quadratic_cells_and_fields(written):
    result, out = written
    mesh = meshio.read(out / f"step_{len(result['steps']):03d}.vtu")
    assert list(mesh.cells_dict) == ["triangle6"]
    cells = mesh.cells_dict["triangle6"]
    # VTK triangle6: node 3 on edge (0,1), 4 on (1,2), 5 on (2,0): within the arc sagitta
    for mid, (i, j) in zip((3, 4, 5), ((0, 1), (1, 2), (2, 0)), strict=True):
        gap = np.linalg.norm(mesh.points[cells[:, mid]] - 0.5 * (mesh.points[cells[:, i]]
                                                                 + mesh.points[cells[:, j]]),
                             axis=1)
        assert gap.max() < 0.05
    for key in ("displacement_mm", "pressure_mpa", "J", "cauchy_stress_mpa", "von_mises_mpa"):
        assert key in mesh.point_data
    assert mesh.point_data["cauchy_stress_mpa"].shape == (len(mesh.points), 9)


def _inner_wall_values(written):
    result, out = written
    mesh = meshio.read(out / f"step_{len(result['steps']):03d}.vtu")
    X = mesh.points[:, :2]
    R = np.linalg.norm(X, axis=1)
    inner = np.isclose(R, 5.0, atol=1e-9)
    n = X[inner] / R[inner, None]  # radial unit vector (hoop stretch keeps directions)
    sigma = mesh.point_data["cauchy_stress_mpa"][inner].reshape(-1, 3, 3)
    s_rr = np.einsum("ni,nij,nj->n", n, sigma[:, :2, :2], n)
    t = np.column_stack([-n[:, 1], n[:, 0]])
    s_tt = np.einsum("ni,nij,nj->n", t, sigma[:, :2, :2], t)
    u = mesh.point_data["displacement_mm"][inner, :2]
    u_r = np.einsum("ni,ni->n", u, n)
    return mesh, inner, s_rr, s_tt, sigma[:, 2, 2], u_r


def test_inner_wall_stresses_match_closed_form(written):
    mesh, inner, s_rr, s_tt, s_zz, u_r = _inner_wall_values(written)
    p = 9.53e-3
    lam = inner_stretch("cylinder", p, YeohCoefficients(0.011, 0.0002), 5.0, 10.0)
    i1 = lam**2 + lam**-2 + 1
    w1 = 0.011 + 2 * 0.0002 * (i1 - 3)
    assert np.mean(s_rr) == pytest.approx(-p, rel=0.03)
    assert np.mean(s_tt - s_rr) == pytest.approx(2 * w1 * (lam**2 - lam**-2), rel=0.02)
    assert np.mean(s_zz - s_rr) == pytest.approx(2 * w1 * (1 - lam**-2), rel=0.02)
    d = 2 * w1 * np.array([lam**2 - lam**-2, 1 - lam**2, lam**-2 - 1])
    vm_exact = math.sqrt(0.5 * float(np.sum(d**2)))
    assert np.mean(mesh.point_data["von_mises_mpa"][inner]) == pytest.approx(vm_exact, rel=0.02)
    assert np.mean(u_r) == pytest.approx(5.0 * (lam - 1), rel=1e-3)
    # P2/P1 enforces J = 1 weakly (orthogonal to P1, constants included): pointwise
    # deviations at the nodes, but the area integral of J - 1 vanishes (the VTU read back
    # into a scikit-fem mesh: also a round trip of the node order)
    assert np.abs(mesh.point_data["J"] - 1).max() < 2e-2
    import skfem

    from fea.mesh_io import region_from_meshio

    region = region_from_meshio(mesh)
    basis = skfem.CellBasis(region.mesh, skfem.ElementTriP2(), intorder=6)
    J = basis.interpolate(mesh.point_data["J"])
    area = float(basis.dx.sum())
    assert area == pytest.approx(math.pi * 75 / 4, rel=1e-4)
    assert abs(float(np.sum((np.asarray(J) - 1.0) * basis.dx))) / area < 1e-9  # seen 2e-13
    # hydrostatic pressure (positive in compression) = -tr(sigma)/3 on the wall
    p_hyd = -(3 * (-p) + 2 * w1 * (lam**2 - lam**-2) + 2 * w1 * (1 - lam**-2)) / 3
    assert np.mean(mesh.point_data["pressure_mpa"][inner]) == pytest.approx(p_hyd, rel=0.03)


def test_failed_solve_reports_why_and_writes_what_converged(tmp_path):
    # one Newton iteration per step cannot reach the relative tolerance 1e-8: the solver
    # cuts back to its limit and stops; the run reports it and still writes its summary
    data = tomllib.loads(EXAMPLE.read_text())
    data["mesh"]["size_mm"] = 2.0
    data["load"]["steps"] = 2
    data["solver"] = {"max_newton_iterations": 1}
    result = run_case(parse_case(copy.deepcopy(data)), tmp_path)
    assert result["converged"] is False
    assert result["_exit_code"] == 1
    assert "Newton" in result["message"]
    assert len(sorted(tmp_path.glob("step_*.vtu"))) == len(result["steps"])
    assert json.loads((tmp_path / "summary.json").read_text())["converged"] is False
