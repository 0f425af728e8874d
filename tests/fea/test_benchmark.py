"""The benchmark's own pieces (fea.benchmark): peer set-up and helpers, at tiny sizes.

The full benchmark (fine meshes, timings) is ``python -m fea.benchmark``; here only what can be
checked against independent references: the quad9 quarter ring's cavity area (pi A^2 / 4),
the FElupe peer's Yeoh tangent (central differences of its stress), the FElupe cylinder
against the closed form at a coarse mesh, and the order fit on synthetic data.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fea.benchmark import (
    A_MM,
    cavity_area_quadratic_arc,
    exact_stretch,
    felupe_available,
    observed_order,
    yeoh_stress_tangent,
)


def test_observed_order_recovers_a_power_law():
    h = [1.0, 0.5, 0.25]
    assert observed_order(h, [3.0 * x**2.7 for x in h]) == pytest.approx(2.7, rel=1e-12)


def test_quadratic_arc_area_of_a_circle():
    # three-node arcs on a circle of radius A: the enclosed area converges to pi A^2 / 4
    theta = np.linspace(0.0, math.pi / 2, 2 * 16 + 1)
    pts = A_MM * np.column_stack([np.cos(theta), np.sin(theta)])
    assert cavity_area_quadratic_arc(pts) == pytest.approx(math.pi * A_MM**2 / 4, rel=1e-6)
    # exact for a straight chain: the triangle (0,0), (1,0), (0,1)
    chain = np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]])
    assert cavity_area_quadratic_arc(chain) == pytest.approx(0.5, rel=1e-14)


def test_peer_yeoh_tangent_is_the_derivative_of_its_stress():
    rng = np.random.default_rng(1)
    F = np.eye(3)[:, :, None, None] + 0.2 * rng.standard_normal((3, 3, 2, 1))
    A = yeoh_stress_tangent(F, True)
    eps = 1e-6
    for k in range(3):
        for L in range(3):
            dF = np.zeros_like(F)
            dF[k, L] = eps
            fd = (yeoh_stress_tangent(F + dF, False) - yeoh_stress_tangent(F - dF, False)) / (
                2 * eps
            )
            assert np.abs(fd - A[:, :, k, L]).max() < 1e-8


@pytest.mark.skipif(felupe_available() is not None, reason="FElupe (bench extra) not installed")
def test_felupe_peer_matches_closed_form_on_a_coarse_mesh():
    from fea.benchmark import felupe_cylinder

    result = felupe_cylinder(2, 4)
    assert result["inner_stretch"] == pytest.approx(exact_stretch("thick_cylinder", 9.53),
                                                    abs=1e-4)
