"""A closed-end thick tube with a rigid cap under internal pressure, against Rivlin's
closed-end solution (``fea.closed_form_tube``), and that solution against its own limits.

The FE model is axisymmetric: the wall A <= r <= B, 0 <= z <= L on a roller (u_z = 0) at
z = 0, its end z = L tied to a rigid cap that slides radially (``sliding``: only the axial
displacement is tied, a frictionless plate), so the state is the uniform one of the closed
form.
The cavity's deformed radius comes from its volume, a = sqrt(V / (pi lambda_z L)).
"""

import math

import numpy as np
import pytest
import skfem
from scipy.integrate import quad

from fea.closed_form import YeohCoefficients
from fea.closed_form_tube import closed_tube, pressure_at
from fea.job import Job
from fea.materials import YeohMaterial
from fea.pressure import enclosed_volume
from fea.problem import Fixed, Pressure, Problem, Region
from fea.rigid_body import RigidBody
from fea.solve import solve
from tests.fea._core_meshes import tag_facets

A, B, L = 5.0, 10.0, 10.0
COEF = YeohCoefficients(0.011, 0.0002, 0.0)
MATERIAL = YeohMaterial(0.011, 0.0002, 0.0)


def _tube(nr: int = 6, nz: int = 2) -> Region:
    lin = skfem.MeshTri.init_tensor(np.linspace(A, B, nr + 1), np.linspace(0.0, L, nz + 1))
    mesh = skfem.MeshTri2.from_mesh(lin)
    tol = 1e-9
    boundaries = {
        "inner": tag_facets(mesh, lambda x: np.abs(x[0] - A) < tol),
        "outer": tag_facets(mesh, lambda x: np.abs(x[0] - B) < tol),
        "bottom": tag_facets(mesh, lambda x: np.abs(x[1]) < tol),
        "top": tag_facets(mesh, lambda x: np.abs(x[1] - L) < tol),
    }
    return Region(mesh, boundaries, {}, "axisymmetric")


def test_rivlin_small_strain_limits():
    """Lame, nu = 1/2: dp/d lambda_a = 2 mu (1 - A^2/B^2) and no first-order axial strain."""
    mu = 2.0 * COEF.c10_mpa
    h = 1e-5
    slope = pressure_at(1.0 + h, COEF, A, B) / h
    assert slope == pytest.approx(2.0 * mu * (1.0 - (A / B) ** 2), rel=1e-4)
    small = closed_tube(1e-6, COEF, A, B)
    assert abs(small.axial_stretch - 1.0) < 1e-3 * (small.inner_stretch - 1.0)


def test_rivlin_axial_force_by_direct_integration():
    """N = 2 pi integral sigma_zz r dr, with sigma_rr integrated from the radial equation,
    equals p pi a^2 (the closed form uses the integrated-by-parts condition instead)."""
    s = closed_tube(0.008, COEF, A, B)
    la, lz = s.inner_stretch, s.axial_stretch
    a = la * A
    b = math.sqrt(a * a + (B * B - A * A) / lz)

    def stretches(r):
        R = math.sqrt(A * A + lz * (r * r - a * a))
        lt = r / R
        return lt, 1.0 / (lt * lz)

    def w1(r):
        lt, lr = stretches(r)
        return COEF.w1(lt * lt + lr * lr + lz * lz)

    def diff(r):
        lt, lr = stretches(r)
        return 2.0 * w1(r) * (lt * lt - lr * lr)

    def s_rr(r):
        return -quad(lambda q: diff(q) / q, r, b, epsrel=1e-12)[0]

    def s_zz(r):
        _, lr = stretches(r)
        return s_rr(r) + 2.0 * w1(r) * (lz * lz - lr * lr)

    assert s_rr(a) == pytest.approx(-0.008, rel=1e-9)
    force = quad(lambda r: 2.0 * math.pi * s_zz(r) * r, a, b, epsrel=1e-10)[0]
    assert force == pytest.approx(s.axial_force_n, rel=1e-8)


def _solve(body: RigidBody, p: float):
    region = _tube()
    problem = Problem(region, {"*": MATERIAL}, [Fixed("bottom", (1,))], [Pressure("inner", p)],
                      rigid_bodies=[body])
    sol = solve(problem, Job(steps=4))
    assert sol.converged, sol.message
    return sol, region


@pytest.mark.parametrize("p", [0.005, 0.01])
def test_prescribed_cap_reaction_balances_the_cap_pressure(p):
    """Cap held at Rivlin's lambda_z: its reaction is p pi a^2 with the FE a, and a matches."""
    ref = closed_tube(p, COEF, A, B)
    body = RigidBody("cap", ("top",), (0.0, L, 0.0), "pose",
                     translation_mm=(0.0, (ref.axial_stretch - 1.0) * L, 0.0), sliding=True)
    sol, region = _solve(body, p)
    last = sol.steps[-1]
    state = last.extra["rigid_bodies"]["cap"]
    V = enclosed_volume(region, "inner", last.u, sol.basis_u)
    a = math.sqrt(V / (math.pi * ref.axial_stretch * L))
    assert a / A == pytest.approx(ref.inner_stretch, rel=1e-5)
    assert state.force_n[1] == pytest.approx(p * math.pi * a * a, rel=2e-4)
    assert state.translation_mm[1] == pytest.approx((ref.axial_stretch - 1.0) * L, rel=1e-12)


def test_free_cap_under_the_cap_load_reaches_rivlin_stretch():
    """Cap free, loaded by Rivlin's p pi a^2: the FE axial and inner stretches match, and the
    free body's reaction vanishes."""
    p = 0.01
    ref = closed_tube(p, COEF, A, B)
    body = RigidBody("cap", ("top",), (0.0, L, 0.0), "free",
                     force_n=(0.0, ref.axial_force_n, 0.0), sliding=True)
    sol, region = _solve(body, p)
    last = sol.steps[-1]
    state = last.extra["rigid_bodies"]["cap"]
    lam_z = 1.0 + state.translation_mm[1] / L
    assert lam_z - 1.0 == pytest.approx(ref.axial_stretch - 1.0, rel=1e-3)
    V = enclosed_volume(region, "inner", last.u, sol.basis_u)
    assert math.sqrt(V / (math.pi * lam_z * L)) / A == pytest.approx(ref.inner_stretch, rel=1e-5)
    assert abs(state.force_n[1]) < 1e-6 * ref.axial_force_n
    # the cap is rigid: every tied node moved axially by the same amount
    top = np.unique(sol.basis_u.get_dofs(region.boundaries["top"]).all())
    uz = last.u[top[top % 2 == 1]]
    assert np.ptp(uz) < 1e-12 * L


def test_bonded_cap_holds_the_tube_end_radially():
    """Without ``sliding`` the cap is bonded (u_r = 0 on its nodes, as a 3D rigid body moving
    along the axis): the end cannot expand while the wall away from it does."""
    p = 0.01
    ref = closed_tube(p, COEF, A, B)
    body = RigidBody("cap", ("top",), (0.0, L, 0.0), "free",
                     force_n=(0.0, ref.axial_force_n, 0.0))
    sol, region = _solve(body, p)
    last = sol.steps[-1]
    top = np.unique(sol.basis_u.get_dofs(region.boundaries["top"]).all())
    assert np.all(last.u[top[top % 2 == 0]] == 0.0)
    assert last.extra["rigid_bodies"]["cap"].translation_mm[1] > 0.0
    ratio = enclosed_volume(region, "inner", last.u, sol.basis_u) / (math.pi * A * A * L)
    assert ratio > 1.5  # the wall inflated (Rivlin: lambda_a^2 lambda_z = 2.56)


def test_volume_controlled_tube_with_a_posed_cap_reaches_rivlin_pressure():
    """The cavity volume and the cap's lambda_z prescribed at Rivlin's state for p: the
    pressure (now an unknown) comes out as p and the cap carries p pi a^2."""
    from fea.problem import VolumeControl

    p = 0.008
    ref = closed_tube(p, COEF, A, B)
    volume = math.pi * ref.inner_radius_mm**2 * ref.axial_stretch * L
    body = RigidBody("cap", ("top",), (0.0, L, 0.0), "pose",
                     translation_mm=(0.0, (ref.axial_stretch - 1.0) * L, 0.0), sliding=True)
    problem = Problem(_tube(), {"*": MATERIAL}, [Fixed("bottom", (1,))],
                      volume_control=VolumeControl("inner", target_volume_mm3=volume),
                      rigid_bodies=[body])
    sol = solve(problem, Job(steps=4))
    assert sol.converged, sol.message
    last = sol.steps[-1]
    assert last.pressures_mpa["inner"] == pytest.approx(p, rel=2e-4)
    force = last.extra["rigid_bodies"]["cap"].force_n[1]
    assert force == pytest.approx(ref.axial_force_n, rel=2e-4)
