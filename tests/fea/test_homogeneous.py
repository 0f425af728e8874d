"""Closed-form homogeneous Yeoh stresses against independent references.

References: (a) finite differences of the strain energy along each path (work conjugacy,
``dW/dl = n P`` with ``n`` loaded directions), (b) the 3D incompressible constitutive law
``sigma = -p I + 2 W1 B`` with the traction-free direction fixing ``p``, (c) small-strain
elasticity with ``nu = 1/2``.
"""

from __future__ import annotations

import numpy as np
import pytest

from fea.materials.homogeneous import (
    MODES,
    cauchy_stress,
    first_invariant,
    nominal_stress,
    nominal_tangent,
    principal_stretches,
    strain_energy,
)

COEFFS = [(0.011, 0.0002, 0.0), (0.1847, -1.465e-3, 4.02e-5), (0.05, 0.0, 0.0)]
STRETCH = np.array([0.45, 0.7, 0.95, 1.05, 1.3, 1.8, 2.5, 4.0])
LOADED_DIRECTIONS = {"uniaxial": 1, "equibiaxial": 2, "pure_shear": 1}


@pytest.mark.parametrize("coeffs", COEFFS)
@pytest.mark.parametrize("mode", list(MODES))
def test_nominal_stress_is_energy_derivative(mode: str, coeffs: tuple) -> None:
    h = 1e-6
    dW = (strain_energy(mode, STRETCH + h, *coeffs) - strain_energy(mode, STRETCH - h, *coeffs)) / (
        2 * h
    )
    P = nominal_stress(mode, STRETCH, *coeffs)
    np.testing.assert_allclose(LOADED_DIRECTIONS[mode] * P, dW, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("coeffs", COEFFS)
@pytest.mark.parametrize("mode", list(MODES))
def test_cauchy_stress_from_3d_law(mode: str, coeffs: tuple) -> None:
    """sigma_i = 2 W1 l_i^2 - p with p from the traction-free third direction."""
    lam = principal_stretches(mode, STRETCH)
    x = np.sum(lam**2, axis=-1) - 3.0
    c10, c20, c30 = coeffs
    w1 = c10 + 2 * c20 * x + 3 * c30 * x**2
    p = 2 * w1 * lam[:, 2] ** 2  # sigma_3 = 0 for all three modes
    sigma1 = 2 * w1 * lam[:, 0] ** 2 - p
    np.testing.assert_allclose(cauchy_stress(mode, STRETCH, *coeffs), sigma1, rtol=1e-12)
    np.testing.assert_allclose(nominal_stress(mode, STRETCH, *coeffs), sigma1 / STRETCH, rtol=1e-12)
    if mode == "equibiaxial":  # both in-plane directions carry the same stress
        np.testing.assert_allclose(2 * w1 * lam[:, 1] ** 2 - p, sigma1, rtol=1e-12)


@pytest.mark.parametrize(
    ("mode", "modulus_over_c10"),
    [("uniaxial", 6.0), ("equibiaxial", 12.0), ("pure_shear", 8.0)],
)
def test_small_strain_limits(mode: str, modulus_over_c10: float) -> None:
    """E = 6 C10 (= 3 mu0); biaxial E/(1-nu) = 2E; plane strain E/(1-nu^2) = 4E/3."""
    c10 = 0.02
    eps = 1e-7
    P = nominal_stress(mode, 1.0 + eps, c10, 0.3, -0.1)  # higher terms vanish at I1 = 3
    assert P / eps == pytest.approx(modulus_over_c10 * c10, rel=1e-5)
    E = 6.0 * c10
    assert {"uniaxial": E, "equibiaxial": 2 * E, "pure_shear": 4 * E / 3}[mode] == pytest.approx(
        modulus_over_c10 * c10
    )


@pytest.mark.parametrize("coeffs", COEFFS)
@pytest.mark.parametrize("mode", list(MODES))
def test_tangent_against_finite_differences(mode: str, coeffs: tuple) -> None:
    h = 1e-6
    fd = (
        nominal_stress(mode, STRETCH + h, *coeffs) - nominal_stress(mode, STRETCH - h, *coeffs)
    ) / (2 * h)
    np.testing.assert_allclose(nominal_tangent(mode, STRETCH, *coeffs), fd, rtol=1e-6, atol=1e-10)


@pytest.mark.parametrize("mode", list(MODES))
def test_isochoric_and_identity(mode: str) -> None:
    lam = principal_stretches(mode, STRETCH)
    np.testing.assert_allclose(np.prod(lam, axis=-1), 1.0, rtol=1e-14)
    assert first_invariant(mode, 1.0) == pytest.approx(3.0)
    assert nominal_stress(mode, 1.0, 0.1, 0.01, 0.001) == pytest.approx(0.0, abs=1e-15)


def test_vectorised_shapes() -> None:
    grid = np.linspace(0.8, 2.0, 12).reshape(3, 4)
    assert nominal_stress("uniaxial", grid, 0.1).shape == (3, 4)
    assert principal_stretches("pure_shear", grid).shape == (3, 4, 3)


def test_bad_input_names_the_parameter() -> None:
    with pytest.raises(ValueError, match="mode = 'shear'"):
        nominal_stress("shear", 1.2, 0.1)
    with pytest.raises(ValueError, match="stretch = "):
        nominal_stress("uniaxial", [1.2, -0.5], 0.1)
    with pytest.raises(ValueError, match="stretch = nan"):
        nominal_stress("uniaxial", np.nan, 0.1)
