"""Stress = dW/dF and tangent = dP/dF of the constitution against central finite differences."""

import numpy as np
import pytest

from fea.constitution import (
    Tangent,
    invariants,
    material_fields,
    pressure_coupling,
    volumetric_penalty,
    yeoh_isochoric,
)
from fea.materials import LinearElasticMaterial, YeohMaterial

RNG = np.random.default_rng(7)
C = (0.011, 0.0002, 1.5e-6)


def _random_F(n: int) -> np.ndarray:
    F = np.eye(3) + 0.3 * RNG.standard_normal((n, 3, 3))
    sign = np.sign(np.linalg.det(F))
    F[:, :, 0] *= sign[:, None]  # keep det F > 0
    return F


def _fd_gradient(fun, F: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of fun(F) (shape (n, ...)) with respect to F (n, 3, 3)."""
    out = []
    for k in range(3):
        for L in range(3):
            dF = np.zeros_like(F)
            dF[:, k, L] = h
            out.append((fun(F + dF) - fun(F - dF)) / (2 * h))
    d = np.stack(out, axis=-1)
    return d.reshape(*d.shape[:-1], 3, 3)


def test_yeoh_stress_is_energy_derivative():
    F = _random_F(20)
    _W, P, _ = yeoh_isochoric(F, *C, tangent=False)
    P_fd = _fd_gradient(lambda G: yeoh_isochoric(G, *C, tangent=False)[0], F)
    assert np.allclose(P, P_fd, rtol=1e-7, atol=1e-10 * np.abs(P).max())


def test_yeoh_tangent_is_stress_derivative():
    F = _random_F(20)
    A = yeoh_isochoric(F, *C)[2].full()
    A_fd = _fd_gradient(lambda G: yeoh_isochoric(G, *C, tangent=False)[1], F)
    assert np.abs(A - A_fd).max() < 1e-7 * np.abs(A).max()
    # hyperelastic tangent is major-symmetric
    assert np.allclose(A, np.einsum("niJkL->nkLiJ", A), atol=1e-13)


def _full(F: np.ndarray, hh: np.ndarray, hxh: np.ndarray) -> np.ndarray:
    """4th-order tensor hh H⊗H + hxh H⊙H."""
    _, H, _ = invariants(F)
    z = np.zeros(F.shape[0])
    return Tangent(F, H, z, z, hh, z, hxh).full()


def test_volumetric_penalty_and_pressure_coupling_derivatives():
    F = _random_F(10)
    K = 3.7
    _U, P, terms = volumetric_penalty(F, K)
    A = _full(F, *terms)
    assert np.allclose(P, _fd_gradient(lambda G: volumetric_penalty(G, K)[0], F), rtol=1e-6)
    assert np.allclose(A, _fd_gradient(lambda G: volumetric_penalty(G, K)[1], F), atol=1e-6)
    p = RNG.standard_normal(10)
    _J, Pp, terms, dPdp = pressure_coupling(F, p)
    Ap = _full(F, *terms)
    energy = lambda G: -p * (np.linalg.det(G) - 1.0)  # noqa: E731
    assert np.allclose(Pp, _fd_gradient(energy, F), atol=1e-8)
    assert np.allclose(Ap, _fd_gradient(lambda G: pressure_coupling(G, p)[1], F), atol=1e-7)
    assert np.allclose(dPdp, Pp / p[:, None, None])


def test_undeformed_state_is_stress_free_with_isotropic_small_strain_moduli():
    """At F = I: P = 0 and A = mu (I⊠I + I⊗~I) + (K - 2/3 mu) I⊗I, i.e. Lame with mu = 2 C10."""
    F = np.eye(3)[None]
    c10, K = 0.05, 2.0
    _, P, T = yeoh_isochoric(F, c10, 0.3, 0.1)
    _, Pv, terms = volumetric_penalty(F, K)
    A, Av = T.full(), _full(F, *terms)
    assert np.abs(P).max() < 1e-15 and np.abs(Pv).max() < 1e-15
    mu = 2 * c10
    eye = np.eye(3)
    lame = (
        mu * (np.einsum("ik,JL->iJkL", eye, eye) + np.einsum("iL,Jk->iJkL", eye, eye))
        + (K - 2 * mu / 3) * np.einsum("iJ,kL->iJkL", eye, eye)
    )
    assert np.allclose((A + Av)[0], lame, atol=1e-14)


def test_uniaxial_incompressible_nominal_stress_closed_form():
    """F = diag(l, l^-1/2, l^-1/2), lateral traction free: P11 = 2 (l - l^-2) W1."""
    lam = np.linspace(0.6, 3.0, 9)
    F = np.zeros((lam.size, 3, 3))
    F[:, 0, 0], F[:, 1, 1], F[:, 2, 2] = lam, lam**-0.5, lam**-0.5
    _, P, _ = yeoh_isochoric(F, *C, tangent=False)
    # hydrostatic pressure from the free lateral faces: sigma22 = 0
    # Cauchy = P F^T / J with J = 1: sigma22 = P22_iso F22 - p = 0
    p = P[:, 1, 1] * lam**-0.5
    P11 = P[:, 0, 0] - p / lam  # -p J F^-T, F^-T_11 = 1/l
    x = lam**2 + 2 / lam - 3
    W1 = C[0] + 2 * C[1] * x + 3 * C[2] * x**2
    assert np.allclose(P11, 2 * (lam - lam**-2) * W1, rtol=1e-12)


def test_material_fields_by_subdomain_and_errors():
    soft = YeohMaterial(0.01, 0.001, bulk_modulus_mpa=None)
    steel = LinearElasticMaterial(2.0e5, 0.3)
    sub = {"silicone": np.array([0, 1, 2]), "coil": np.array([3])}
    mf = material_fields({"silicone": soft, "coil": steel}, sub, 4)
    assert np.allclose(mf.c10, [0.01, 0.01, 0.01, 2.0e5 / 2.6 / 2])
    assert mf.incompressible.tolist() == [True, True, True, False]
    assert np.isclose(1 / mf.inv_bulk[3], 2.0e5 / (3 * (1 - 0.6)))
    mf = material_fields({"*": soft, "coil": steel}, sub, 5)
    assert mf.incompressible.tolist() == [True, True, True, False, True]
    with pytest.raises(ValueError, match=r"'spring'.*not a subdomain"):
        material_fields({"spring": steel}, sub, 4)
    with pytest.raises(ValueError, match="no material"):
        material_fields({"coil": steel}, sub, 4)
