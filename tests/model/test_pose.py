"""Constant-curvature, torsion-free platform pose; independent geometric checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from model.kinematics import AZIMUTHS_RAD, lengths_from_attitude
from model.pose import attitude_from_position, platform_pose

R = 38.0
attitudes = (st.floats(-math.pi, math.pi), st.floats(0.0, 2.5), st.floats(100.0, 200.0))


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rotate_about_axis(point, axis_point, axis, angle):
    """Rodrigues rotation of ``point`` about the line through ``axis_point`` along ``axis``."""
    v = point - axis_point
    k = axis / np.linalg.norm(axis)
    return axis_point + (
        v * math.cos(angle)
        + np.cross(k, v) * math.sin(angle)
        + k * np.dot(k, v) * (1 - math.cos(angle))
    )


@settings(deadline=None, max_examples=150)
@given(*attitudes)
def test_rotation_orthonormal_det_one_and_equal_to_rz_ry_rz(theta, alpha, length):
    _, rot = platform_pose(theta, alpha, length)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(rot) - 1.0) < 1e-12
    np.testing.assert_allclose(rot, rz(theta) @ ry(alpha) @ rz(-theta), atol=1e-13)


@settings(deadline=None, max_examples=150)
@given(st.floats(-math.pi, math.pi), st.floats(1e-3, 1.4), st.floats(100.0, 200.0))
def test_attachment_points_end_concentric_arcs_of_lengths_eqs_1_to_3(theta, alpha, length):
    position, rot = platform_pose(theta, alpha, length)
    expected_lengths = lengths_from_attitude(theta, alpha, length, R)
    rho = length / alpha
    centre = rho * np.array([math.cos(theta), math.sin(theta), 0.0])
    binormal = np.array([-math.sin(theta), math.cos(theta), 0.0])
    for i, azimuth in enumerate(AZIMUTHS_RAD):
        base = R * np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
        end = position + rot @ base  # the same point in the platform frame
        # The arc of angle alpha with this chord has length chord * (alpha/2) / sin(alpha/2).
        chord = np.linalg.norm(end - base)
        arc = chord * (alpha / 2) / math.sin(alpha / 2)
        assert arc == pytest.approx(expected_lengths[i], rel=1e-10, abs=1e-9)
        # ... and the end is the base point turned by alpha about the common bend axis.
        np.testing.assert_allclose(
            end, rotate_about_axis(base, centre, binormal, alpha), atol=1e-9
        )
    # The end tangent of the centre line is the platform normal.
    tangent = np.array([math.sin(alpha) * math.cos(theta), math.sin(alpha) * math.sin(theta),
                        math.cos(alpha)])
    np.testing.assert_allclose(rot[:, 2], tangent, atol=1e-13)


def test_torsion_free_rotation_axis_is_horizontal():
    _, rot = platform_pose(0.7, 0.9, 120.0)
    # Axis of a rotation matrix from its antisymmetric part.
    axis = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    assert abs(axis[2]) < 1e-14
    assert math.atan2(axis[1], axis[0]) == pytest.approx(0.7 + math.pi / 2)


def test_straight_limit_is_exact():
    position, rot = platform_pose(1.234, 0.0, 95.0)
    np.testing.assert_array_equal(position, [0.0, 0.0, 95.0])
    np.testing.assert_array_equal(rot, np.eye(3))
    position, rot = platform_pose(1.234, 1e-9, 95.0)
    np.testing.assert_allclose(position, [0.0, 0.0, 95.0], atol=1e-7)


def test_quarter_circle_position():
    length = 100.0
    position, _ = platform_pose(0.0, math.pi / 2, length)
    rho = length / (math.pi / 2)
    np.testing.assert_allclose(position, [rho, 0.0, rho], atol=1e-12)


@settings(deadline=None, max_examples=150)
@given(st.floats(-math.pi, math.pi), st.floats(1e-3, 3.0), st.floats(10.0, 200.0))
def test_attitude_from_position_inverts_pose(theta, alpha, length):
    position, _ = platform_pose(theta, alpha, length)
    t, a, s = attitude_from_position(position)
    assert abs(math.remainder(float(t) - theta, 2 * math.pi)) < 1e-9
    assert float(a) == pytest.approx(alpha, abs=1e-9)
    assert float(s) == pytest.approx(length, rel=1e-12)


def test_attitude_from_position_on_axis_and_bad_input():
    t, a, s = attitude_from_position([0.0, 0.0, 80.0])
    assert (float(t), float(a), float(s)) == (0.0, 0.0, 80.0)
    with pytest.raises(ValueError, match=r"position_mm = \(0.0, 0.0, -5.0\) is not allowed"):
        attitude_from_position([0.0, 0.0, -5.0])
    with pytest.raises(ValueError, match=r"position_mm with shape"):
        attitude_from_position([1.0, 2.0])


def test_pose_bad_input_and_batch():
    with pytest.raises(ValueError, match=r"alpha_rad = -1.0 is not allowed"):
        platform_pose(0.0, -1.0, 10.0)
    with pytest.raises(ValueError, match=r"length_mm = -10.0 is not allowed"):
        platform_pose(0.0, 1.0, -10.0)
    position, rot = platform_pose(np.zeros((2, 3)), 0.5, 100.0)
    assert position.shape == (2, 3, 3) and rot.shape == (2, 3, 3, 3)


def _arc_lengths_of_attachment_points(rot, position, alpha):
    """Arc length (alpha, chord) from each base attachment point to its platform image."""
    arcs = []
    for azimuth in AZIMUTHS_RAD:
        base = R * np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
        chord = np.linalg.norm(position + rot @ base - base)
        arcs.append(chord * (alpha / 2) / math.sin(alpha / 2))
    return np.array(arcs)


@pytest.mark.parametrize("theta", [0.7, -1.3, 2.5])
def test_rz_ry_without_the_trailing_rz_is_not_torsion_free(theta):
    """Why ``Rz(theta) Ry(alpha) Rz(-theta)``: the shorter ``Rz(theta) Ry(alpha)`` has the same
    platform normal but twists the platform by theta about it, so its attachment points no
    longer end arcs of the lengths of eqs. (1)-(3)."""
    alpha, length = 0.8, 120.0
    position, rot = platform_pose(theta, alpha, length)
    expected = lengths_from_attitude(theta, alpha, length, R)
    np.testing.assert_allclose(_arc_lengths_of_attachment_points(rot, position, alpha),
                               expected, rtol=1e-10)
    twisted = rz(theta) @ ry(alpha)
    np.testing.assert_allclose(twisted[:, 2], rot[:, 2], atol=1e-13)  # same normal ...
    wrong = _arc_lengths_of_attachment_points(twisted, position, alpha)
    assert np.abs(wrong - expected).max() > 1.0  # ... but arcs off by more than 1 mm
    # The twist is theta about the platform normal: twisted = rot @ Rz(theta).
    np.testing.assert_allclose(twisted, rot @ rz(theta), atol=1e-13)
