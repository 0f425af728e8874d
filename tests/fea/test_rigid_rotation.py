"""Finite-rotation helpers (``fea.rotation``) against the paper model's pose convention and
against first principles, and a rigid-body rotation of an unloaded block: zero strain, zero
reaction, an exactly rigid motion."""

import numpy as np
import pytest

from fea.constitution import invariants
from fea.forms import deformation_gradient
from fea.job import Job
from fea.materials import YeohMaterial
from fea.problem import Problem
from fea.rigid_body import RigidBody
from fea.rotation import (
    axis_angle,
    exp_map,
    left_jacobian,
    log_map,
    skew,
    tilt_angles,
    tilt_rotation,
)
from fea.solve import solve
from fea.system import System
from model.pose import platform_pose
from tests.fea._core_meshes import box_region


@pytest.mark.parametrize("alpha, theta", [(0.0, 0.0), (0.3, 0.0), (1.05, 2.1), (0.5, -2.5),
                                          (2.0, 3.0)])
def test_tilt_convention_matches_model_pose(alpha, theta):
    _, R_model = platform_pose(theta, alpha, 60.0)
    R = tilt_rotation(alpha, theta)
    assert np.allclose(R, R_model, atol=1e-14)
    a, t = tilt_angles(R_model)
    assert a == pytest.approx(alpha, abs=1e-12)
    if alpha > 0:
        assert np.angle(np.exp(1j * (t - theta))) == pytest.approx(0.0, abs=1e-12)


def test_exp_log_axis_angle_round_trip():
    rng = np.random.default_rng(0)
    for angle in (1e-9, 1e-3, 0.7, 2.5, np.pi - 1e-6):
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        R = exp_map(angle * axis)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        # Rodrigues: R x = cos a x + sin a (k x x) + (1 - cos a) (k . x) k
        x = rng.standard_normal(3)
        rod = (np.cos(angle) * x + np.sin(angle) * np.cross(axis, x)
               + (1 - np.cos(angle)) * (axis @ x) * axis)
        assert np.allclose(R @ x, rod, atol=1e-13)
        assert np.allclose(log_map(R), angle * axis, atol=1e-8 if angle > 3 else 1e-12)
        k, a = axis_angle(R)
        assert a == pytest.approx(angle, abs=1e-8)
        assert np.allclose(k, axis, atol=1e-6)


def test_left_jacobian_by_finite_differences():
    """dR R^T = [J_l(phi) dphi]x."""
    phi = np.array([0.4, -0.9, 0.6])
    J = left_jacobian(phi)
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        dR = (exp_map(phi + e) - exp_map(phi - e)) / (2 * h)
        W = dR @ exp_map(phi).T
        assert np.allclose(W, skew(J[:, k]), atol=1e-9)


def test_rigid_rotation_of_an_unloaded_block():
    """A face given a 60 degree pose: the block follows rigidly, stress and reaction vanish."""
    region = box_region(2)
    axis = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
    phi = np.deg2rad(60.0) * axis
    c = np.array([0.3, -0.2, 0.5])
    x_ref = np.array([0.5, 0.5, 0.0])
    body = RigidBody("base", ("z0",), tuple(x_ref), "pose", rotation_vector_rad=tuple(phi),
                     translation_mm=tuple(c))
    material = YeohMaterial(0.011, 0.0002, 0.0)
    problem = Problem(region, {"*": material}, rigid_bodies=[body])
    sol = solve(problem, Job(steps=3))
    assert sol.converged, sol.message
    last = sol.steps[-1]
    R = exp_map(phi)
    nodes = sol.basis_u.doflocs[:, ::3]  # dof = 3 node + component
    expected = c[:, None] + (R - np.eye(3)) @ (nodes - x_ref[:, None])
    assert np.allclose(last.u.reshape(-1, 3).T, expected, atol=1e-9)
    F = deformation_gradient(System(Problem(region, {"*": material})).cell, last.u)
    C = np.einsum("eqki,eqkj->eqij", F, F)
    assert np.allclose(C, np.eye(3), atol=1e-9)
    assert np.allclose(invariants(F)[0], 1.0, atol=1e-9)
    state = last.extra["rigid_bodies"]["base"]
    assert np.allclose(state.rotation, R, atol=1e-14)
    assert np.allclose(state.translation_mm, c, atol=1e-14)
    scale = 2 * material.c10_mpa * 1.0  # shear modulus * face area: the load scale
    assert np.linalg.norm(state.force_n) < 1e-8 * scale
    assert np.linalg.norm(state.moment_nmm) < 1e-8 * scale


def test_small_angle_ratios_have_no_cancellation():
    """exp_map and left_jacobian at tiny angles against the Taylor series (exact there)."""
    for angle in (1e-8, 1e-6, 1e-4, 0.049, 0.051):
        phi = angle * np.array([0.6, 0.0, 0.8])
        K = skew(phi)
        a2 = angle * angle
        R = np.eye(3) + (1 - a2 / 6 + a2 * a2 / 120) * K + (0.5 - a2 / 24 + a2 * a2 / 720) * K @ K
        J = np.eye(3) + (0.5 - a2 / 24 + a2 * a2 / 720) * K + (1 / 6 - a2 / 120) * K @ K
        assert np.allclose(exp_map(phi), R, rtol=0, atol=1e-16 + a2 ** 3)
        assert np.allclose(left_jacobian(phi) - np.eye(3), J - np.eye(3), rtol=1e-12,
                           atol=a2 ** 3)
