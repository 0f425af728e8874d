"""Closed-form thick cylinder / sphere inflation (fea.closed_form) against independent results.

References: Lamé's linear-elastic thick-walled solutions at nu = 1/2 (small-strain slope),
the thin-wall membrane limit, and the neo-Hookean (C20 = C30 = 0) closed-form integrals
p = mu [ln(la/lb) + (lb^-2 - la^-2)/2] (cylinder) and p = 2 mu [1/lb + 1/(4 lb^4) - 1/la
- 1/(4 la^4)] (sphere), derived by the substitution d(ln lambda) = (1 - lambda^n) dr / r.
"""

from __future__ import annotations

import math

import pytest

from fea.closed_form import (
    YeohCoefficients,
    deformed_radius,
    inner_pressure,
    inner_stretch,
    lame_small_strain_slope,
)

A, B = 5.0, 10.0
YEOH = YeohCoefficients(0.011, 0.0002)


def lame_inner_displacement(shape: str, p: float, E: float, nu: float) -> float:
    """u(a) of a linear-elastic thick cylinder (plane strain) / sphere under inner pressure p.

    Cylinder: u(r) = (1+nu) p a^2 / (E (b^2-a^2)) [(1-2nu) r + b^2 / r].
    Sphere:   u(r) = p a^3 / (2 E (b^3-a^3)) [2 (1-2nu) r + (1+nu) b^3 / r^2].
    """
    a, b = A, B
    if shape == "cylinder":
        return (1 + nu) * p * a**2 / (E * (b**2 - a**2)) * ((1 - 2 * nu) * a + b**2 / a)
    return p * a**3 / (2 * E * (b**3 - a**3)) * (2 * (1 - 2 * nu) * a + (1 + nu) * b**3 / a**2)


@pytest.mark.parametrize("shape", ["cylinder", "sphere"])
def test_small_strain_limit_matches_lame(shape):
    mu = 2 * YEOH.c10_mpa
    eps = 1e-6
    slope = (inner_pressure(shape, 1 + eps, YEOH, A, B)
             - inner_pressure(shape, 1 - eps, YEOH, A, B)) / (2 * eps)
    # Lamé at nu -> 1/2 (E = 3 mu): dp/d(lambda_a) = A p / u(a)
    p = 1e-3
    lame = A * p / lame_inner_displacement(shape, p, 3 * mu, 0.5 - 1e-12)
    assert slope == pytest.approx(lame, rel=1e-6)
    assert lame_small_strain_slope(shape, mu, A, B) == pytest.approx(lame, rel=1e-9)


@pytest.mark.parametrize("shape,n", [("cylinder", 1), ("sphere", 2)])
def test_thin_wall_membrane_limit(shape, n):
    # thin wall t << A: hoop stress sigma = p A / (n t); strain = sigma (1-nu)/E... at nu=1/2
    # incompressible membrane: cylinder (plane strain) p = 4 mu t eps / A, sphere 12 mu t eps / A
    a, t = 100.0, 0.01
    mu = 2 * YEOH.c10_mpa
    eps = 1e-7
    p = inner_pressure(shape, 1 + eps, YEOH, a, a + t)
    expected = (4.0 if shape == "cylinder" else 12.0) * mu * t * eps / a
    assert p == pytest.approx(expected, rel=2e-4)


@pytest.mark.parametrize("la", [1.1, 1.5, 2.5])
def test_neo_hooke_cylinder_exact(la):
    mu = 0.02
    mat = YeohCoefficients(mu / 2)
    lb = deformed_radius("cylinder", B, A, la) / B
    exact = mu * (math.log(la / lb) + 0.5 * (lb**-2 - la**-2))
    assert inner_pressure("cylinder", la, mat, A, B) == pytest.approx(exact, rel=1e-12)


@pytest.mark.parametrize("la", [1.1, 1.5, 2.5])
def test_neo_hooke_sphere_exact(la):
    mu = 0.02
    mat = YeohCoefficients(mu / 2)
    lb = deformed_radius("sphere", B, A, la) / B
    exact = 2 * mu * (1 / lb + 0.25 * lb**-4 - 1 / la - 0.25 * la**-4)
    assert inner_pressure("sphere", la, mat, A, B) == pytest.approx(exact, rel=1e-12)


def test_incompressibility_of_deformed_radii():
    la = 1.5
    b = deformed_radius("cylinder", B, A, la)
    assert b**2 - (la * A) ** 2 == pytest.approx(B**2 - A**2, rel=1e-14)
    b = deformed_radius("sphere", B, A, la)
    assert b**3 - (la * A) ** 3 == pytest.approx(B**3 - A**3, rel=1e-14)


@pytest.mark.parametrize(
    "shape,la",
    [("cylinder", 0.8), ("cylinder", 1.01), ("cylinder", 1.5), ("cylinder", 3.0),
     ("sphere", 0.8), ("sphere", 1.01), ("sphere", 1.5), ("sphere", 1.9)],
)
def test_inverse_round_trip(shape, la):
    p = inner_pressure(shape, la, YEOH, A, B)
    assert inner_stretch(shape, p, YEOH, A, B) == pytest.approx(la, abs=1e-12)


def test_sphere_pressure_maximum_first_branch():
    # this Yeoh sphere has a pressure maximum near lambda_a = 2 (~19.06 kPa): 17 kPa is
    # reached twice; inner_stretch returns the first (stable, pressure-controlled) root
    p_max = max(inner_pressure("sphere", 1.9 + 0.01 * i, YEOH, A, B) for i in range(21))
    assert inner_pressure("sphere", 3.0, YEOH, A, B) < p_max
    p = inner_pressure("sphere", 2.8, YEOH, A, B)
    first = inner_stretch("sphere", p, YEOH, A, B)
    assert first < 2.0
    assert inner_pressure("sphere", first, YEOH, A, B) == pytest.approx(p, rel=1e-12)


def test_example_pressures():
    # the example case files' pressures give an inner stretch near 1.5 (the issue's 12.5 kPa
    # placeholder gives 1.88 (cylinder) and 1.26 (sphere))
    assert inner_pressure("cylinder", 1.5, YEOH, A, B) * 1e3 == pytest.approx(9.530036, abs=1e-6)
    assert inner_pressure("sphere", 1.5, YEOH, A, B) * 1e3 == pytest.approx(17.008665, abs=1e-6)
    assert inner_stretch("cylinder", 0.0125, YEOH, A, B) == pytest.approx(1.88184, abs=1e-5)
    assert inner_stretch("sphere", 0.0125, YEOH, A, B) == pytest.approx(1.25936, abs=1e-5)


def test_yeoh_c20_stiffens():
    soft = inner_pressure("sphere", 2.0, YeohCoefficients(0.011), A, B)
    stiff = inner_pressure("sphere", 2.0, YEOH, A, B)
    assert stiff > soft


@pytest.mark.parametrize(
    "kwargs,key",
    [
        ({"inner_radius_mm": -1.0, "outer_radius_mm": 10.0}, "inner_radius_mm"),
        ({"inner_radius_mm": 5.0, "outer_radius_mm": 5.0}, "outer_radius_mm"),
    ],
)
def test_bad_radii_name_the_parameter(kwargs, key):
    with pytest.raises(ValueError, match=key):
        inner_pressure("cylinder", 1.2, YEOH, **kwargs)


def test_unreachable_pressure_is_an_error():
    # a neo-Hookean sphere has a pressure maximum (~ 2 mu (1 - ...)); far above it: no root
    with pytest.raises(ValueError, match="pressure_mpa"):
        inner_stretch("sphere", 1.0, YeohCoefficients(0.011), A, B)
