"""The spring coil's wire centre line, for the FEA's embedded reinforcement (all in mm).

The solids (:mod:`geometry.solids`) sweep the wire along the helix
``(rc cos t, rc sin t, z_base + z0 + pitch t / 2 pi)``, ``t`` in ``[0, 2 pi turns]``, one coil
per FAU (``z_base = (layer - 1) * height_mm``); in the robot each FAE's coils are rotated by
the FAE's phase angle and moved onto radius R, as :func:`geometry.solids.build_robot_model`
places them. This module gives the same curve as polylines whose vertices lie on the exact
helix, and the axisymmetric model's wire-section centres.

* :func:`helix_polyline`: one FAU's coil, ``segments_per_turn`` chords per turn;
* :func:`coil_polylines`: every coil of a FAU, an FAE or the robot (list of ``(N, 3)``);
* :func:`polyline_length_mm` and :func:`helix_length_mm` (the closed form, turns *
  sqrt((pi Dc)^2 + pitch^2), equal to :func:`geometry.profile.coil_length_mm`);
* :func:`chord_length_ratio`: the polyline/helix length ratio of a uniform chord split,
  ``n sqrt(4 rc^2 sin^2(dt/2) + (p dt / 2 pi)^2) / L`` (exact for the circle part).
"""

from __future__ import annotations

import math

import numpy as np

from geometry import profile
from geometry.parameters import FAEParameters, FAUParameters, RobotGeometryParameters

#: Chords per coil turn: 36 keeps the polyline within 0.13 % of the helix length.
SEGMENTS_PER_TURN = 36


def _check_segments(segments_per_turn: int) -> int:
    if isinstance(segments_per_turn, bool) or not isinstance(segments_per_turn, int) or not (
        8 <= segments_per_turn <= 720
    ):
        raise ValueError(
            f"segments_per_turn = {segments_per_turn!r} is not allowed: integer in [8, 720]"
        )
    return segments_per_turn


def helix_polyline(
    fau: FAUParameters, z_base_mm: float = 0.0, segments_per_turn: int = SEGMENTS_PER_TURN
) -> np.ndarray:
    """Vertices ``(N, 3)`` of one FAU's wire centre line (start at angle 0, on the x axis)."""
    n_turn = _check_segments(segments_per_turn)
    rc, pitch = fau.coil_diameter_mm / 2, fau.coil_pitch_mm
    z0, _ = fau.coil_z_range_mm
    turns = fau.coil_turns
    n = max(math.ceil(turns * n_turn), 2)
    t = np.linspace(0.0, 2 * math.pi * turns, n + 1)
    return np.column_stack(
        [rc * np.cos(t), rc * np.sin(t), z_base_mm + z0 + pitch * t / (2 * math.pi)]
    )


def _place(points: np.ndarray, angle_rad: float, x: float, y: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    out = points.copy()
    out[:, 0] = c * points[:, 0] - s * points[:, 1] + x
    out[:, 1] = s * points[:, 0] + c * points[:, 1] + y
    return out


def coil_polylines(
    kind: str,
    params: RobotGeometryParameters,
    segments_per_turn: int = SEGMENTS_PER_TURN,
) -> list[np.ndarray]:
    """Every coil's centre line: ``kind`` ``"fau"`` (1), ``"fae"`` (``layers``) or
    ``"robot"`` (3 * layers, FAE 1's coils first, then FAE 2's and FAE 3's)."""
    fae = params.fae
    fau = fae.fau
    if kind == "fau":
        return [helix_polyline(fau, 0.0, segments_per_turn)]
    stack = [helix_polyline(fau, k * fau.height_mm, segments_per_turn) for k in range(fae.layers)]
    if kind == "fae":
        return stack
    if kind != "robot":
        raise ValueError(f"kind = {kind!r} is not allowed: 'fau', 'fae' or 'robot'")
    R = params.robot.radius_mm
    out: list[np.ndarray] = []
    for _, phi in sorted(params.fae_phase_angles_rad.items()):
        out += [_place(p, phi, R * math.cos(phi), R * math.sin(phi)) for p in stack]
    return out


def coil_points_rz(fae: FAEParameters) -> np.ndarray:
    """Wire-section centres ``(K, 2)`` (r, z) of the axisymmetric model (closed rings)."""
    return profile.coil_sections(fae.fau, fae.layers)


def polyline_length_mm(points: np.ndarray) -> float:
    """Length of an open polyline ``(N, 3)``."""
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def helix_length_mm(fau: FAUParameters) -> float:
    """Closed-form length of one FAU's helix: turns * sqrt((pi Dc)^2 + pitch^2)."""
    return fau.coil_turns * math.hypot(math.pi * fau.coil_diameter_mm, fau.coil_pitch_mm)


def chord_length_ratio(fau: FAUParameters, segments_per_turn: int = SEGMENTS_PER_TURN) -> float:
    """Polyline / helix length for uniform chords (the helix is a curve of constant speed)."""
    turns = fau.coil_turns
    n = max(math.ceil(turns * _check_segments(segments_per_turn)), 2)
    dt = 2 * math.pi * turns / n
    rc, p = fau.coil_diameter_mm / 2, fau.coil_pitch_mm
    chord = math.hypot(2 * rc * math.sin(dt / 2), p * dt / (2 * math.pi))
    return n * chord / helix_length_mm(fau)
