"""Drucker / tangent stability checks against independent computations.

References: the Hessian of the strain energy in logarithmic principal strains by finite
differences (the Drucker criterion's definition), the uniaxial Cauchy stress's slope by finite
differences, and the state-invariance of the Drucker criterion (uniaxial compression at ``l``
is the same state as equibiaxial tension at ``l^-1/2``; pure shear at ``l`` and ``1/l``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fea.materials import YeohMaterial
from fea.materials.homogeneous import cauchy_stress, nominal_tangent, principal_stretches
from fea.materials.stability import check_stability, drucker_margin

UNSTABLE = (0.1, -0.01, 0.0)  # C20 < 0: softening, loses stability at moderate stretch


def _energy_of_log_strains(eps: np.ndarray, c: tuple) -> float:
    x = float(np.sum(np.exp(2.0 * eps))) - 3.0
    return c[0] * x + c[1] * x**2 + c[2] * x**3


def _fd_min_isochoric_stiffness(mode: str, stretch: float, c: tuple) -> float:
    """Smallest eigenvalue of the FD Hessian d2W/deps_i deps_j on the plane sum(deps) = 0."""
    e0 = np.log(principal_stretches(mode, stretch))
    h = 1e-4
    H = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            ei, ej = np.eye(3)[i] * h, np.eye(3)[j] * h
            H[i, j] = (
                _energy_of_log_strains(e0 + ei + ej, c)
                - _energy_of_log_strains(e0 + ei - ej, c)
                - _energy_of_log_strains(e0 - ei + ej, c)
                + _energy_of_log_strains(e0 - ei - ej, c)
            ) / (4 * h * h)
    # Orthonormal basis of the isochoric plane.
    T = np.array([[1, -1, 0], [1, 1, -2]], dtype=float).T
    T /= np.linalg.norm(T, axis=0)
    return float(np.linalg.eigvalsh(T.T @ H @ T)[0])


@pytest.mark.parametrize("mode", ["uniaxial", "equibiaxial", "pure_shear"])
@pytest.mark.parametrize("stretch", [0.5, 0.8, 1.2, 1.6, 2.2, 3.0])
def test_drucker_margin_sign_matches_energy_hessian(mode: str, stretch: float) -> None:
    margin = float(drucker_margin(mode, stretch, *UNSTABLE)[()])
    reference = _fd_min_isochoric_stiffness(mode, stretch, UNSTABLE)
    assert abs(reference) > 1e-6  # the sample points are away from the boundary
    assert math.copysign(1.0, margin) == math.copysign(1.0, reference)


def test_uniaxial_quadratic_form_is_cauchy_slope() -> None:
    """Along d(eps) = (1, -1/2, -1/2) the Drucker form is d sigma / d ln l (uniaxial)."""
    c = (0.05, 0.004, -0.0001)
    for lam in (0.6, 1.0, 1.7, 2.5):
        e0 = np.log(principal_stretches("uniaxial", lam))
        d = np.array([1.0, -0.5, -0.5])
        h = 1e-4
        form = (
            _energy_of_log_strains(e0 + h * d, c)
            - 2 * _energy_of_log_strains(e0, c)
            + _energy_of_log_strains(e0 - h * d, c)
        ) / h**2
        slope = (
            cauchy_stress("uniaxial", lam * math.exp(h), *c)
            - cauchy_stress("uniaxial", lam * math.exp(-h), *c)
        ) / (2 * h)
        assert form == pytest.approx(float(slope), rel=1e-5)


def test_neo_hooke_and_stiffening_yeoh_are_stable() -> None:
    assert check_stability(0.1, 0.0, 0.0, 0.1, 10.0).stable
    assert check_stability(0.01, 0.001, 1e-5, 0.2, 8.0).stable


def test_drucker_failure_is_a_property_of_the_state() -> None:
    report = check_stability(*UNSTABLE, stretch_min=0.2, stretch_max=5.0)
    assert not report.stable
    by = {(u.mode, u.criterion, u.side): u.stretch for u in report.unstable}
    uc = by[("uniaxial", "drucker", "compression")]
    eb = by[("equibiaxial", "drucker", "tension")]
    assert eb == pytest.approx(uc**-0.5, rel=1e-9)
    assert by[("pure_shear", "drucker", "compression")] == pytest.approx(
        1.0 / by[("pure_shear", "drucker", "tension")], rel=1e-9
    )
    assert by[("equibiaxial", "drucker", "compression")] == pytest.approx(
        by[("uniaxial", "drucker", "tension")] ** -0.5, rel=1e-9
    )


def test_tangent_failure_is_a_load_maximum() -> None:
    report = check_stability(*UNSTABLE, stretch_min=1.0, stretch_max=5.0)
    lam = report.first_unstable("uniaxial", "tangent")
    assert lam is not None
    # dP/dl changes sign there (the load maximum of the uniaxial test).
    assert nominal_tangent("uniaxial", lam * (1 - 1e-6), *UNSTABLE) > 0
    assert nominal_tangent("uniaxial", lam * (1 + 1e-6), *UNSTABLE) <= 0
    # and the Drucker loss in uniaxial tension comes later: P may fall while sigma still rises.
    assert report.first_unstable("uniaxial", "drucker") > lam


def test_range_not_containing_one_and_raise() -> None:
    report = check_stability(*UNSTABLE, stretch_min=2.5, stretch_max=3.0)
    assert report.first_unstable("uniaxial", "drucker") == pytest.approx(2.5)  # already unstable
    material = YeohMaterial(*UNSTABLE, name="soft")
    with pytest.raises(
        ValueError, match=r"material = 'soft'.*equibiaxial compression at stretch 0\.70"
    ):
        material.check_stability(0.5, 3.0).raise_if_unstable()
    YeohMaterial(0.1, 0.01).check_stability(0.3, 4.0).raise_if_unstable()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"stretch_min": 0.0, "stretch_max": 2.0}, "stretch_min = 0.0"),
        ({"stretch_min": 1.5, "stretch_max": 1.2}, "stretch_min = 1.5 is not allowed: must be <"),
        ({"stretch_min": 0.5, "stretch_max": math.inf}, "stretch_max = inf"),
        ({"stretch_min": 0.5, "stretch_max": 2.0, "points": 3}, "points = 3"),
    ],
)
def test_bad_ranges(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        check_stability(0.1, **kwargs)
