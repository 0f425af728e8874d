"""Homogeneous block tests: FE nominal stress and mixed pressure against closed forms.

Closed forms (incompressible Yeoh, derived in fea/materials/homogeneous.py's docstring and
re-derived here): with W1 = C10 + 2 C20 (I1-3) + 3 C30 (I1-3)^2 and Cauchy
sigma = 2 W1 B - p' I (p' absorbing the deviatoric I1/3 term), the nominal stress along the
loading direction is P = 2 (l - l^-m) W1 with m = 2 (uniaxial), 5 (equibiaxial), 3 (pure
shear); the solver's hydrostatic pressure (sigma = 2 W1 (B - I1/3 I) - p I) follows from the
traction-free direction f: p = 2 W1 (l_f^2 - I1/3).
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from fea import Fixed, Job, Problem, solve
from fea.materials import YeohMaterial
from tests.fea._core_meshes import box_region

C10, C20, C30 = 0.011, 0.0002, 3.0e-6
MAT = YeohMaterial(C10, C20, C30)

MODES = {  # name: (exponent m, stretches(l), index of the traction-free direction)
    "uniaxial": (2, lambda l: (l, l**-0.5, l**-0.5), 2),
    "equibiaxial": (5, lambda l: (l, l, l**-2), 2),
    "pure_shear": (3, lambda l: (l, 1.0, 1.0 / l), 2),
}


def _closed_form(mode: str, lam: float, c10=C10, c20=C20, c30=C30) -> tuple[float, float]:
    """(nominal stress P11, hydrostatic pressure p) of the incompressible Yeoh solid."""
    m, stretches, free = MODES[mode]
    s = np.array(stretches(lam))
    I1 = float(np.sum(s**2))
    W1 = c10 + 2 * c20 * (I1 - 3) + 3 * c30 * (I1 - 3) ** 2
    return 2 * (lam - lam**-m) * W1, 2 * W1 * (s[free] ** 2 - I1 / 3)


def _block_problem(mode: str, lam: float, dim: int = 3, material=MAT, steps: int = 3):
    analysis = "3d" if dim == 3 else "plane_strain"
    region = box_region(2, dim, analysis)
    cons = [Fixed("x0", (0,)), Fixed("y0", (1,)), Fixed("x1", (0,), lam - 1.0)]
    if dim == 3:
        cons.append(Fixed("z0", (2,)))
    if mode == "equibiaxial":
        cons.append(Fixed("y1", (1,), lam - 1.0))
    if mode == "pure_shear" and dim == 3:
        cons.append(Fixed("y1", (1,)))  # l2 = 1; in plane strain l3 = 1 is built in
    return Problem(region, {"*": material}, cons), Job(steps=steps)


@pytest.mark.parametrize(
    ("mode", "lam"),
    [("uniaxial", 1.8), ("uniaxial", 0.7), ("equibiaxial", 1.4), ("pure_shear", 1.6)],
)
def test_block_nominal_stress_and_pressure_3d(mode, lam):
    sol = solve(*_block_problem(mode, lam))
    assert sol.converged, sol.message
    P_ref, p_ref = _closed_form(mode, lam)
    last = sol.steps[-1]
    P_fe = last.reactions["x1"][0]  # unit face area
    assert P_fe == pytest.approx(P_ref, rel=1e-6)
    # the mixed pressure field is uniform and equals the closed-form hydrostatic pressure
    assert np.allclose(last.p, p_ref, rtol=1e-6, atol=1e-9 * abs(P_ref))
    if mode == "equibiaxial":
        assert last.reactions["y1"][1] == pytest.approx(P_ref, rel=1e-6)
    # cross-check with the materials helper's closed forms
    from fea.materials.homogeneous import nominal_stress

    assert float(nominal_stress(mode, lam, C10, C20, C30)) == pytest.approx(P_ref, rel=1e-12)


def test_plane_strain_pure_shear():
    lam = 1.5
    sol = solve(*_block_problem("pure_shear", lam, dim=2))
    assert sol.converged, sol.message
    P_ref, _p_ref = _closed_form("pure_shear", lam)
    # plane strain: the traction-free direction is y (l^-1), the out-of-plane l3 = 1
    s_free = 1.0 / lam
    I1 = lam**2 + 1 + lam**-2
    W1 = C10 + 2 * C20 * (I1 - 3) + 3 * C30 * (I1 - 3) ** 2
    assert sol.steps[-1].reactions["x1"][0] == pytest.approx(P_ref, rel=1e-6)
    assert np.allclose(sol.steps[-1].p, 2 * W1 * (s_free**2 - I1 / 3), rtol=1e-6)


@pytest.mark.parametrize(("mode", "modulus"), [("uniaxial", 6), ("equibiaxial", 12),
                                               ("pure_shear", 8)])
def test_small_strain_limits(mode, modulus):
    """E = 6 C10 (uniaxial), E/(1-nu) = 12 C10, E/(1-nu^2) = 8 C10 with nu = 1/2."""
    eps = 1e-6
    sol = solve(*_block_problem(mode, 1 + eps, steps=1))
    assert sol.converged
    assert sol.steps[-1].reactions["x1"][0] / eps == pytest.approx(modulus * C10, rel=1e-4)


def test_compressible_uniaxial_against_scalar_energy():
    """Displacement formulation, W = W_iso(I1bar) + K/2 (J-1)^2, F = diag(l, s, s): the lateral
    stretch s solves dw/ds = 0 and P11 = dw/dl (scalar derivatives of the scalar energy)."""
    K = 0.2
    mat = YeohMaterial(C10, C20, C30, bulk_modulus_mpa=K)
    lam = 1.6

    def w(l, s):
        J = l * s * s
        x = J ** (-2 / 3) * (l * l + 2 * s * s) - 3
        return C10 * x + C20 * x**2 + C30 * x**3 + K / 2 * (J - 1) ** 2

    h = 1e-6
    s = brentq(lambda s: (w(lam, s + h) - w(lam, s - h)) / (2 * h), 0.5, 1.0, xtol=1e-15)
    P11 = (w(lam + h, s) - w(lam - h, s)) / (2 * h)
    sol = solve(*_block_problem("uniaxial", lam, material=mat))
    assert sol.converged and sol.steps[-1].p is None  # auto -> displacement formulation
    assert sol.steps[-1].reactions["x1"][0] == pytest.approx(P11, rel=1e-6)
    u = sol.steps[-1].u
    y_nodes = sol.basis_u.doflocs[1, 1::3]
    assert np.allclose(u[1::3], (s - 1) * y_nodes, atol=1e-9)


def test_linear_elastic_material_small_strain_limit():
    """The coil material (compressible neo-Hooke from E, nu): uniaxial P = E eps, lateral
    strain -nu eps, for small strain."""
    from fea.materials import LinearElasticMaterial

    E, nu, eps = 2.0e5, 0.3, 1e-6
    sol = solve(*_block_problem("uniaxial", 1 + eps, material=LinearElasticMaterial(E, nu),
                                steps=1))
    assert sol.converged, sol.message
    assert sol.steps[-1].reactions["x1"][0] / eps == pytest.approx(E, rel=1e-5)
    u, X = sol.steps[-1].u, sol.basis_u.doflocs
    lateral = u[1::3][X[1, 1::3] > 0.5] / X[1, 1::3][X[1, 1::3] > 0.5]
    assert np.allclose(lateral / eps, -nu, rtol=1e-5)


def test_two_materials_in_series_by_subdomain():
    """A bar of two compressible Yeoh halves in uniaxial strain F = diag(l_i, 1, 1): both carry
    the same nominal stress P = dw_i/dl and the lengths add up (scalar energies, brentq)."""
    region = box_region(2)
    mesh = region.mesh
    centroid_x = mesh.p[0, mesh.t].mean(axis=0)
    region.subdomains = {"soft": np.flatnonzero(centroid_x < 0.5),
                         "hard": np.flatnonzero(centroid_x > 0.5)}
    soft = YeohMaterial(0.011, 0.0002, 0.0, bulk_modulus_mpa=0.05)
    hard = YeohMaterial(0.05, 0.001, 0.0, bulk_modulus_mpa=0.3)
    total = 0.5
    cons = [Fixed("x0", (0,)), Fixed("x1", (0,), total), Fixed("y0", (1,)), Fixed("y1", (1,)),
            Fixed("z0", (2,)), Fixed("z1", (2,))]
    sol = solve(Problem(region, {"soft": soft, "hard": hard}, cons), Job(steps=3))
    assert sol.converged, sol.message

    def stress(m: YeohMaterial, lam: float, h: float = 1e-6) -> float:
        def w(l):
            x = l ** (-2 / 3) * (l * l + 2) - 3
            return (m.c10_mpa * x + m.c20_mpa * x**2
                    + m.bulk_modulus_mpa / 2 * (l - 1) ** 2)
        return (w(lam + h) - w(lam - h)) / (2 * h)

    def hard_stretch(P):
        return brentq(lambda l: stress(hard, l) - P, 1.0, 3.0, xtol=1e-15)

    lam_soft = brentq(lambda l: 0.5 * l + 0.5 * hard_stretch(stress(soft, l)) - (1 + total),
                      1.0, 3.0, xtol=1e-15)
    P = stress(soft, lam_soft)
    assert sol.steps[-1].reactions["x1"][0] == pytest.approx(P, rel=1e-6)
    u, X = sol.steps[-1].u, sol.basis_u.doflocs
    middle = np.flatnonzero((np.abs(X[0] - 0.5) < 1e-12) & (np.arange(u.size) % 3 == 0))
    assert np.allclose(u[middle], 0.5 * (lam_soft - 1), rtol=1e-6)
