"""Follower pressure and enclosed volume: divergence-theorem identities on deformed meshes,
load resultants, and inflation against closed forms derived here."""

import numpy as np
import pytest
import skfem
from scipy.integrate import quad

from fea import Fixed, Job, Pressure, Problem, Region, enclosed_volume, solve
from fea.forms import deformation_gradient
from fea.materials import YeohMaterial
from fea.system import System
from tests.fea._core_meshes import ring_region

C10, C20 = 0.011, 0.0002


def _ball_region() -> Region:
    """Unit ball of MeshTet2 with the boundary mid-edge nodes projected onto the sphere."""
    lin = skfem.MeshTet.init_ball(2)
    mesh = skfem.MeshTet2.from_mesh(lin)
    p = mesh.doflocs.copy()
    on_surface = np.unique(skfem.CellBasis(mesh, skfem.ElementTetP2()).get_dofs(
        mesh.boundary_facets()).all())
    p[:, on_surface] /= np.linalg.norm(p[:, on_surface], axis=0)
    mesh = skfem.MeshTet2(p, mesh.t)
    return Region(mesh, {"surface": mesh.boundary_facets()}, {}, "3d")


def _random_state(system: System, amplitude: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    u = amplitude * rng.standard_normal(system.n_u)
    u[system.dirichlet.dofs] = 0.0
    return u


def _deformed_volume(system: System, u: np.ndarray) -> float:
    """integral J dV over the mesh (2 pi R weighted in axisymmetry) = deformed volume."""
    J = np.linalg.det(deformation_gradient(system.cell, u))
    return float(np.sum(J * system.cell.weight))


def test_ball_enclosed_volume_identity_and_sphere_volume():
    region = _ball_region()
    # the cell integral of J of curved tets is exact from quadrature order 3 (5: positive weights)
    s = System(Problem(region, {"*": YeohMaterial(C10, C20, bulk_modulus_mpa=1.0)},
                       quadrature_order=5))
    v0 = enclosed_volume(region, "surface", None, s.basis_u)
    # solid's normal points out of the ball: the "cavity" formula gives minus its volume
    assert -v0 == pytest.approx(_deformed_volume(s, np.zeros(s.n_u)), rel=1e-12)
    assert -v0 == pytest.approx(4 * np.pi / 3, rel=2e-3)
    u = _random_state(s, 0.005)
    assert -enclosed_volume(region, "surface", u, s.basis_u) == pytest.approx(
        _deformed_volume(s, u), rel=1e-12)


@pytest.mark.parametrize(("analysis", "sym"), [("plane_strain", (("x0", 0), ("y0", 1))),
                                                ("axisymmetric", (("axis", 0), ("z0", 1)))])
def test_ring_volumes_close_with_symmetry_planes(analysis, sym):
    """mesh volume = V(inner) - V(outer cavity formula) on deformed states that keep the
    symmetry lines; the undeformed cavity is pi a^2 / 4 (quarter disc) or 2/3 pi a^3."""
    a, b = 5.0, 10.0
    region = ring_region(a, b, 3, 12, analysis)
    cons = [Fixed(name, (c,)) for name, c in sym]
    s = System(Problem(region, {"*": YeohMaterial(C10, C20, bulk_modulus_mpa=1.0)}, cons))
    exact = np.pi * a**2 / 4 if analysis == "plane_strain" else 2 * np.pi * a**3 / 3
    v_inner = enclosed_volume(region, "inner", None, s.basis_u)
    assert v_inner == pytest.approx(exact, rel=1e-5)
    for u in (np.zeros(s.n_u), _random_state(s, 0.1)):
        vi = enclosed_volume(region, "inner", u, s.basis_u)
        vo = enclosed_volume(region, "outer", u, s.basis_u)
        assert -vo - vi == pytest.approx(_deformed_volume(s, u), rel=1e-12)


def test_pressure_load_resultants():
    """Closed surface: integral n da = 0; open arc from (a, 0) to (0, a): -(a, a) exactly."""
    region = _ball_region()
    s = System(Problem(region, {"*": YeohMaterial(C10, bulk_modulus_mpa=1.0)},
                       loads=[Pressure("surface", 1.0)]))
    u = _random_state(s, 0.005)
    ev = s.evaluate(u, 1.0, False)
    f_ext = -(ev.residual - s.evaluate(u, 0.0, False).residual)  # -p f_p with p = 1
    force = np.array([f_ext[c::3].sum() for c in range(3)])
    assert np.abs(force).max() < 1e-13
    ring = ring_region(5.0, 10.0, 2, 5, "plane_strain")
    s2 = System(Problem(ring, {"*": YeohMaterial(C10, bulk_modulus_mpa=1.0)},
                        loads=[Pressure("inner", 1.0)]))
    u2 = np.zeros(s2.n_u)
    f2 = s2.evaluate(u2, 0.0, False).residual - s2.evaluate(u2, 1.0, False).residual
    # residual = f_int + p f_p, so the difference is -f_p; traction -p n points outwards
    assert np.allclose([f2[0::2].sum(), f2[1::2].sum()], [5.0, 5.0], rtol=1e-12)


def _sphere_pressure(la: float, A: float, B: float, c10: float, c20: float) -> float:
    """Incompressible Yeoh thick sphere: p = integral_a^b 4 W1 (l^2 - l^-4) / r dr with
    l = r / R, R^3 = r^3 - a^3 + A^3 (radial equilibrium, sigma_tt - sigma_rr = 2 W1 (l^2 -
    l^-4), I1 = 2 l^2 + l^-4)."""
    a = la * A
    b = (B**3 + a**3 - A**3) ** (1 / 3)

    def f(r):
        lam = r / (r**3 - a**3 + A**3) ** (1 / 3)
        I1 = 2 * lam**2 + lam**-4
        return 4 * (c10 + 2 * c20 * (I1 - 3)) * (lam**2 - lam**-4) / r

    return quad(f, a, b, epsabs=0, epsrel=1e-12, limit=200)[0]


def test_sphere_closed_form_small_strain_limit():
    """Lame, incompressible: p = 4 mu (u_a / a) (1 - a^3 / b^3), mu = 2 C10."""
    eps = 1e-5
    p = _sphere_pressure(1 + eps, 5.0, 10.0, C10, C20)
    assert p == pytest.approx(4 * 2 * C10 * eps * (1 - 1 / 8), rel=1e-4)


def test_axisymmetric_sphere_inflation_matches_closed_form():
    A, B, la = 5.0, 10.0, 1.5
    p_final = _sphere_pressure(la, A, B, C10, C20)
    region = ring_region(A, B, 4, 8, "axisymmetric")
    problem = Problem(region, {"*": YeohMaterial(C10, C20)},
                      [Fixed("axis", (0,)), Fixed("z0", (1,))], [Pressure("inner", p_final)])
    sol = solve(problem, Job(steps=4))
    assert sol.converged, sol.message
    assert sol.linear_solver.endswith("(symmetric indefinite)") or sol.linear_solver == "superlu"
    for step in sol.steps:
        v = step.cavity_volumes_mm3["inner"]
        la_fe = (3 * v / (2 * np.pi)) ** (1 / 3) / A  # hemisphere volume 2/3 pi a^3
        la_ref = la_of_p(step.pressures_mpa["inner"], A, B)
        assert abs(la_fe - la_ref) < 1e-3 * (la_ref - 1)
    assert sol.steps[-1].pressures_mpa["inner"] == pytest.approx(p_final, rel=1e-15)


def la_of_p(p: float, A: float, B: float) -> float:
    from scipy.optimize import brentq

    return brentq(lambda la: _sphere_pressure(la, A, B, C10, C20) - p, 1.0 + 1e-6, 3.0,
                  xtol=1e-14)


def test_plane_strain_cylinder_inflation_matches_closed_form():
    """p = integral_a^b 2 W1 (l^2 - l^-2) / r dr, l = r/R, R^2 = r^2 - a^2 + A^2."""
    A, B, la = 5.0, 10.0, 1.5
    a = la * A
    b = np.sqrt(B**2 + a**2 - A**2)

    def f(r):
        lam = r / np.sqrt(r * r - a * a + A * A)
        I1 = lam**2 + lam**-2 + 1
        return 2 * (C10 + 2 * C20 * (I1 - 3)) * (lam**2 - lam**-2) / r

    p = quad(f, a, b, epsabs=0, epsrel=1e-13)[0]
    region = ring_region(A, B, 4, 8, "plane_strain")
    sol = solve(Problem(region, {"*": YeohMaterial(C10, C20)},
                        [Fixed("x0", (0,)), Fixed("y0", (1,))], [Pressure("inner", p)]),
                Job(steps=4))
    assert sol.converged, sol.message
    la_fe = np.sqrt(4 * sol.steps[-1].cavity_volumes_mm3["inner"] / np.pi) / A
    assert abs(la_fe - la) < 1e-4 * (la - 1)
