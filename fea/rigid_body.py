"""Rigid bodies as the solver sees them: the definition (data only) and the per-step state.

A rigid body ties the displacement of the nodes of one or more boundaries to a translation c
and a rotation R about a reference point X_ref, exactly for large rotations:

    u_i = c + (R - I)(X_i - X_ref).

Coordinates are the mesh's (axisymmetric: x = r, y = z). 3D bodies have 6 degrees of freedom;
plane-strain bodies the in-plane translation and the rotation about z (3); axisymmetric bodies
only the axial translation (1): their nodes keep u_r = 0 (a bonded plate, as a 3D body moving
along its axis), or, with ``sliding``, only their axial displacement is tied (a frictionless
plate). The solver (``fea.rigid``) eliminates the tied dofs in favour of the body's.

Modes: ``free`` (pose unknown, loaded by ``force_n`` / ``moment_nmm``), ``fixed`` (c = 0,
R = I), ``rotation`` (R prescribed, translation free), ``pose`` (R and c prescribed).
Prescribed values and loads are final values, ramped with the load factor (the rotation
vector linearly: a rotation about a fixed axis).

``holds`` (free bodies only): load-factor intervals ``(t0, t1)`` over which the body is held
at the pose it reached at t0, as Abaqus' ``*BOUNDARY, FIXED`` in a later step. This is the
paper's blocked-force fixture (Sec. V-C): bend the robot with one group, then fix the plate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from fea.load_path import LoadPath

RigidMode = Literal["free", "fixed", "rotation", "pose"]
Vector3 = tuple[float, float, float]


@dataclass
class RigidBody:
    """One rigid body (mm, rad, N, N*mm); see the module doc for the modes."""

    name: str
    boundaries: tuple[str, ...]
    reference_point_mm: Vector3 = (0.0, 0.0, 0.0)
    mode: RigidMode = "free"
    rotation_vector_rad: Vector3 = (0.0, 0.0, 0.0)  # final rotation (rotation, pose)
    translation_mm: Vector3 = (0.0, 0.0, 0.0)  # final translation (pose)
    force_n: Vector3 = (0.0, 0.0, 0.0)  # external load on the free dofs (free, rotation)
    moment_nmm: Vector3 = (0.0, 0.0, 0.0)  # about the reference point
    sliding: bool = False  # axisymmetric only: u_r of the tied nodes stays free
    path: LoadPath | None = None  # ramp of the prescribed motion and load (fea.load_path)
    holds: tuple[tuple[float, float], ...] = ()  # (t0, t1): held at its pose at t0 (free)


@dataclass
class RigidBodyState:
    """A body's pose and reaction at a converged state (mesh coordinates, mm, rad, N, N*mm).

    ``force_n`` / ``moment_nmm``: the force and moment (about the displaced reference point
    X_ref + c) that the body's support exerts through the body on the mesh, net of the
    body's external load: zero for a free body in equilibrium, the fixture's reaction for a
    prescribed one (the sign convention of ``fea.constraints.reactions``). 2D: plane strain
    per unit thickness; axisymmetric: the full ring's axial force (its radial forces have no
    resultant, so force_n[0] and the moment are 0).
    """

    translation_mm: np.ndarray  # (3,)
    rotation: np.ndarray  # (3, 3)
    rotation_vector_rad: np.ndarray  # (3,)
    reference_point_mm: np.ndarray  # (3,) displaced reference point X_ref + c
    force_n: np.ndarray  # (3,)
    moment_nmm: np.ndarray  # (3,)
    analysis: str = "3d"  # of the region: which translation component is axial
    held: bool = False  # held by a stage's fixture at this state (``RigidBody.holds``)
