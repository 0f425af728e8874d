"""The case file's ``[[rigid_body]]`` tables (spec) and their per-step output rows.

    [[rigid_body]]
    name = "platform_moving"
    boundary = "platform_top"          # or boundaries = ["bond_1", "bond_2", "bond_3"]
    reference_point_mm = [0.0, 0.0, 60.0]
    mode = "free"                      # "free" | "fixed" | "rotation" | "pose"
    # mode = "rotation": rotation = {axis = [0, 1, 0], angle_deg = 15}   (translation free)
    # mode = "pose":     pose = {alpha_deg = 15, theta_deg = 90, translation_mm = [0, 0, 0]}
    # free / rotation: optional external load force_n = [...], moment_nmm = [...]
    # axisymmetric: sliding = true ties only u_z (a frictionless plate; default bonded, u_r = 0)

``pose`` uses the model's tilt convention R = Rz(theta) Ry(alpha) Rz(-theta) (tilt alpha of
the body's z axis towards azimuth theta). Angles are in degrees here and radians in the core
(``fea.rigid_body.RigidBody``); the conversion happens only in ``to_core``. Axisymmetric
bodies move only axially (``translation_mm = [0, dz, 0]``, x = r, y = z), plane-strain ones in
the plane with a rotation about z.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator
from pydantic_core import PydanticCustomError

from fea.load_path import LoadPath
from fea.rigid_body import RigidBody, RigidBodyState
from fea.rotation import axis_angle, tilt_angles

Finite = Annotated[float, Field(allow_inf_nan=False)]
Vector = Annotated[list[Finite], Field(min_length=3, max_length=3)]


def _fail(why: str) -> PydanticCustomError:
    return PydanticCustomError("rigid_body", "{why}", {"why": why})


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RotationTable(_Strict):
    axis: Vector
    angle_deg: Annotated[float, Field(ge=-180, le=180)]

    @field_validator("axis")
    @classmethod
    def _nonzero(cls, v: list[float]) -> list[float]:
        if math.hypot(*v) == 0.0:
            raise _fail("must be a non-zero vector")
        return v


class PoseTable(_Strict):
    alpha_deg: Annotated[float, Field(ge=0, le=180)] = 0.0
    theta_deg: Annotated[float, Field(ge=-360, le=360)] = 0.0
    translation_mm: Vector = [0.0, 0.0, 0.0]


class RigidBodySpec(_Strict):
    """One ``[[rigid_body]]`` table (module doc)."""

    name: Annotated[str, Field(min_length=1)]
    boundary: str | None = None
    boundaries: Annotated[list[str] | None, Field(validate_default=True, min_length=1)] = None
    reference_point_mm: Vector = [0.0, 0.0, 0.0]
    mode: Literal["free", "fixed", "rotation", "pose"] = "free"
    rotation: Annotated[RotationTable | None, Field(validate_default=True)] = None
    pose: Annotated[PoseTable | None, Field(validate_default=True)] = None
    force_n: Annotated[Vector | None, Field(validate_default=True)] = None
    moment_nmm: Annotated[Vector | None, Field(validate_default=True)] = None
    sliding: Annotated[bool, Field(strict=True)] = False  # axisymmetric: u_r free

    @field_validator("boundaries")
    @classmethod
    def _one_of_boundary_keys(cls, v: list[str] | None, info: ValidationInfo) -> list[str] | None:
        if "boundary" not in info.data:
            return v  # boundary itself failed and is reported
        given = info.data["boundary"]
        if (given is None) == (v is None):
            raise _fail("give exactly one of boundary and boundaries")
        return v

    @field_validator("rotation", "pose")
    @classmethod
    def _table_for_mode(cls, v: RotationTable | PoseTable | None, info: ValidationInfo):
        key, mode = info.field_name, info.data.get("mode")
        if mode == key and v is None:
            raise _fail(f"required for mode = {key!r}")
        if mode is not None and mode != key and v is not None:
            hint = "; a pose uses pose" if key == "rotation" else ""
            raise _fail(f"only for mode = {key!r} (mode = {mode!r}{hint})")
        return v

    @field_validator("force_n", "moment_nmm")
    @classmethod
    def _load_for_mode(cls, v: list[float] | None, info: ValidationInfo):
        mode = info.data.get("mode")
        if v is not None and mode in ("fixed", "pose"):
            raise _fail(f"a load is only for mode = 'free' or 'rotation' (mode = {mode!r})")
        return v

    @property
    def boundary_names(self) -> tuple[str, ...]:
        return (self.boundary,) if self.boundary is not None else tuple(self.boundaries or ())

    def to_core(self, path: LoadPath | None = None,
                holds: tuple[tuple[float, float], ...] = ()) -> RigidBody:
        """The solver's body (degrees -> radians here only); ``path``: its load path and
        ``holds`` its held intervals (``fea.case_stages``)."""
        rotation = np.zeros(3)
        translation = np.zeros(3)
        if self.rotation is not None:
            axis = np.asarray(self.rotation.axis, dtype=float)
            rotation = math.radians(self.rotation.angle_deg) * axis / np.linalg.norm(axis)
        if self.pose is not None:
            alpha, theta = math.radians(self.pose.alpha_deg), math.radians(self.pose.theta_deg)
            rotation = alpha * np.array([-math.sin(theta), math.cos(theta), 0.0])
            translation = np.asarray(self.pose.translation_mm, dtype=float)
        zero = (0.0, 0.0, 0.0)
        return RigidBody(
            name=self.name,
            boundaries=self.boundary_names,
            reference_point_mm=tuple(float(v) for v in self.reference_point_mm),
            mode=self.mode,
            rotation_vector_rad=tuple(float(v) for v in rotation),
            translation_mm=tuple(float(v) for v in translation),
            force_n=tuple(self.force_n) if self.force_n is not None else zero,
            moment_nmm=tuple(self.moment_nmm) if self.moment_nmm is not None else zero,
            sliding=self.sliding,
            path=path,
            holds=holds,
        )


#: the axial (elongation) component of the mesh coordinates per analysis
AXIAL = {"3d": 2, "plane_strain": 1, "axisymmetric": 1}


def state_row(state: RigidBodyState) -> dict[str, Any]:
    """One body's pose and reaction as a JSON-ready row (mm, degrees, N, N*mm)."""
    axis, angle = axis_angle(state.rotation)
    alpha, theta = tilt_angles(state.rotation)
    return {
        "translation_mm": [float(v) for v in state.translation_mm],
        "rotation_matrix": np.asarray(state.rotation).tolist(),
        "axis": [float(v) for v in axis],
        "angle_deg": math.degrees(angle),
        "alpha_deg": math.degrees(alpha),
        "theta_deg": math.degrees(theta),
        "reference_point_mm": [float(v) for v in state.reference_point_mm],
        "force_n": [float(v) for v in state.force_n],
        "moment_nmm": [float(v) for v in state.moment_nmm],
        "held": state.held,
    }


def rigid_step_fields(states: dict[str, RigidBodyState]) -> dict[str, Any]:
    """The step row's ``rigid_bodies`` table (``elongation_mm`` is ``fea.run.elongation``'s)."""
    if not states:
        return {}
    return {"rigid_bodies": {k: state_row(v) for k, v in states.items()}}
