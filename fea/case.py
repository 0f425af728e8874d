"""TOML case files for ``pasoro fea run``, validated with pydantic.

A case file alone defines a run (units at this edge: mm, kPa, degrees)::

    [geometry]          # kind = "thick_cylinder" | "thick_sphere" | "block" | "mesh"
    kind = "thick_cylinder"
    inner_radius_mm = 5.0
    outer_radius_mm = 10.0
    [mesh]              # built-in geometries only
    size_mm = 1.0
    order = 2
    layout = "unstructured"  # or "mapped" (thick_cylinder: structured polar grid)
    [material]          # model = "yeoh" (c10_mpa, c20_mpa, c30_mpa) | "linear_elastic",
    model = "yeoh"      # or name = "<library entry>"; incompressible = true or bulk_modulus_mpa
    c10_mpa = 0.011
    c20_mpa = 0.0002
    incompressible = true
    [load]
    cavity_pressure_kpa = 9.53   # final value (thick_cylinder / thick_sphere: on "inner")
    steps = 10                   # initial number of load steps
    [load.volume_control]        # optional: prescribe a cavity's volume instead
    boundary = "inner"           # its pressure becomes an unknown (passes a balloon limit)
    target_volume_ratio = 3.0    # final / undeformed volume (or target_volume_mm3)
    [solver]            # optional
    formulation = "auto"
    [output]            # optional
    vtu = true
    png = true

``block``: ``lengths_mm = [Lx, Ly, Lz]`` (or ``[Lx, Ly]``: plane strain), and in ``[load]``
``mode = "uniaxial" | "equibiaxial" | "pure_shear"`` with ``stretch`` (the stretch of x, or of
x and y for equibiaxial, applied through prescribed displacements of the faces).
``mesh``: ``file = "robot.msh"`` (relative to the case file), ``analysis = "3d" |
"plane_strain" | "axisymmetric"``; loads are ``[[load.cavity]]`` tables (``boundary``,
``pressure_kpa``) and supports ``[[constraint]]`` tables (``kind = "fixed"`` with
``boundary``, ``components`` (default: all; 3D ``x y z``, plane strain ``x y``, axisymmetric
``r z``), ``displacement_mm``; or ``kind =
"rotation"`` with ``boundary``, ``axis``, ``point_mm``, ``angle_deg``); per-subdomain
materials as ``[material.subdomain.<name>]`` tables overriding ``[material]``.

This is the spec: it validates a dict (the edge reads the file: ``validation.edge.files``)
and raises ``pydantic.ValidationError``; the edge turns it into one line naming the key, e.g.
``material.c10_mpa = -1 is not allowed: must be > 0``. Pressures are given in kPa here and
leave the spec in MPa (``pressure_mpa`` properties), the solver's unit.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator

from fea.case_contact import ContactSpec
from fea.case_reinforcement import ReinforcementSpec
from fea.case_rigid import RigidBodySpec
from fea.case_stages import StageSpec, check_stages
from fea.materials import LinearElasticMaterial, Material, YeohMaterial

GeometryKind = Literal["thick_cylinder", "thick_sphere", "block", "mesh"]
#: Displacement component names per analysis (axisymmetric: x = r, y = z).
COMPONENTS: dict[str, dict[str, int]] = {
    "3d": {"x": 0, "y": 1, "z": 2},
    "plane_strain": {"x": 0, "y": 1},
    "axisymmetric": {"r": 0, "z": 1, "x": 0, "y": 1},
}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class GeometrySpec(_Strict):
    kind: GeometryKind
    inner_radius_mm: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    outer_radius_mm: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    lengths_mm: list[Annotated[float, Field(gt=0, allow_inf_nan=False)]] | None = None
    file: str | None = None
    analysis: Literal["3d", "plane_strain", "axisymmetric"] | None = None

    @model_validator(mode="after")
    def _keys_of_kind(self) -> GeometrySpec:
        allowed = {
            "thick_cylinder": {"inner_radius_mm", "outer_radius_mm"},
            "thick_sphere": {"inner_radius_mm", "outer_radius_mm"},
            "block": {"lengths_mm"},
            "mesh": {"file", "analysis"},
        }[self.kind]
        required = {
            "thick_cylinder": {"inner_radius_mm", "outer_radius_mm"},
            "thick_sphere": {"inner_radius_mm", "outer_radius_mm"},
            "block": set(),
            "mesh": {"file"},
        }[self.kind]
        for key in ("inner_radius_mm", "outer_radius_mm", "lengths_mm", "file", "analysis"):
            value = getattr(self, key)
            if value is not None and key not in allowed:
                raise _KeyError(key, value, f"not a key of geometry.kind = {self.kind!r}")
            if value is None and key in required:
                raise _KeyError(key, None, f"required for geometry.kind = {self.kind!r}")
        radial = self.kind in ("thick_cylinder", "thick_sphere")
        if radial and not self.outer_radius_mm > self.inner_radius_mm:
            raise _KeyError(
                "outer_radius_mm",
                self.outer_radius_mm,
                f"must be > geometry.inner_radius_mm = {self.inner_radius_mm}",
            )
        if self.lengths_mm is not None and len(self.lengths_mm) not in (2, 3):
            raise _KeyError("lengths_mm", self.lengths_mm, "give 2 (plane strain) or 3 lengths")
        return self


class MeshSpec(_Strict):
    size_mm: Annotated[float, Field(gt=0, allow_inf_nan=False)]
    order: Literal[1, 2] = 2
    layout: Literal["unstructured", "mapped"] = "unstructured"  # mapped: thick_cylinder only


class MaterialSpec(_Strict):
    model: Literal["yeoh", "linear_elastic"] | None = None
    name: str | None = None
    c10_mpa: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    c20_mpa: Annotated[float, Field(allow_inf_nan=False)] | None = None
    c30_mpa: Annotated[float, Field(allow_inf_nan=False)] | None = None
    incompressible: Annotated[bool, Field(strict=True)] | None = None
    bulk_modulus_mpa: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    youngs_modulus_mpa: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    poisson_ratio: Annotated[float, Field(gt=-1, lt=0.5)] | None = None
    subdomain: dict[str, MaterialSpec] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> MaterialSpec:
        coefficients = ("c10_mpa", "c20_mpa", "c30_mpa")
        elastic = ("youngs_modulus_mpa", "poisson_ratio")
        if self.name is not None:
            for key in (*coefficients, *elastic, "model"):
                if getattr(self, key) is not None:
                    raise _KeyError(key, getattr(self, key), "not allowed together with name")
        elif self.model is None:
            raise _KeyError("model", None, "give model = 'yeoh' | 'linear_elastic' or a name")
        elif self.model == "yeoh":
            if self.c10_mpa is None:
                raise _KeyError("c10_mpa", None, "required for model = 'yeoh'")
            for key in elastic:
                if getattr(self, key) is not None:
                    raise _KeyError(key, getattr(self, key), "not a key of model = 'yeoh'")
            if self.incompressible is None and self.bulk_modulus_mpa is None:
                raise _KeyError(
                    "incompressible", None, "give incompressible = true or bulk_modulus_mpa"
                )
        else:
            if self.youngs_modulus_mpa is None:
                raise _KeyError("youngs_modulus_mpa", None, "required for 'linear_elastic'")
            for key in (*coefficients, "incompressible", "bulk_modulus_mpa"):
                if getattr(self, key) is not None:
                    raise _KeyError(key, getattr(self, key), "not a key of 'linear_elastic'")
        if self.incompressible and self.bulk_modulus_mpa is not None:
            raise _KeyError(
                "bulk_modulus_mpa", self.bulk_modulus_mpa, "not allowed with incompressible = true"
            )
        if self.incompressible is False and self.bulk_modulus_mpa is None and self.name is None:
            raise _KeyError("bulk_modulus_mpa", None, "required with incompressible = false")
        return self


class CavityLoad(_Strict):
    boundary: str
    pressure_kpa: Annotated[float, Field(allow_inf_nan=False)]

    @property
    def pressure_mpa(self) -> float:
        return self.pressure_kpa / 1000.0


class VolumeControlSpec(_Strict):
    """``[load.volume_control]``: the cavity's final volume, as a ratio to its undeformed
    volume or in mm^3 (one of the two); its pressure becomes an unknown."""

    boundary: str | None = None  # default "inner" for thick_cylinder / thick_sphere
    target_volume_ratio: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    target_volume_mm3: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None

    @model_validator(mode="after")
    def _one_target(self) -> VolumeControlSpec:
        if (self.target_volume_ratio is None) == (self.target_volume_mm3 is None):
            raise _KeyError("target_volume_ratio", self.target_volume_ratio,
                            "give exactly one of target_volume_ratio and target_volume_mm3")
        return self


class LoadSpec(_Strict):
    cavity_pressure_kpa: Annotated[float, Field(allow_inf_nan=False)] | None = None
    cavity: list[CavityLoad] | None = None
    volume_control: VolumeControlSpec | None = None
    mode: Literal["uniaxial", "equibiaxial", "pure_shear"] | None = None
    stretch: Annotated[float, Field(gt=0.2, lt=10.0)] | None = None
    steps: Annotated[int, Field(ge=1, le=10000)] = 10
    stage: list[StageSpec] | None = None  # multi-stage loads (fea.case_stages)

    @property
    def cavity_pressure_mpa(self) -> float | None:
        """The built-in geometries' cavity pressure in MPa (None if not given)."""
        return None if self.cavity_pressure_kpa is None else self.cavity_pressure_kpa / 1000.0


class FixedConstraint(_Strict):
    kind: Literal["fixed"] = "fixed"
    boundary: str
    components: list[Literal["x", "y", "z", "r"]] | None = None  # None: all of the analysis
    displacement_mm: Annotated[float, Field(allow_inf_nan=False)] = 0.0


class RotationConstraint(_Strict):
    kind: Literal["rotation"]
    boundary: str
    axis: Annotated[list[float], Field(min_length=3, max_length=3)]
    point_mm: Annotated[list[float], Field(min_length=3, max_length=3)]
    angle_deg: Annotated[float, Field(ge=-180, le=180)]

    @property
    def angle_rad(self) -> float:
        return math.radians(self.angle_deg)

    @model_validator(mode="after")
    def _axis_nonzero(self) -> RotationConstraint:
        if math.hypot(*self.axis) == 0.0:
            raise _KeyError("axis", self.axis, "must be a non-zero vector")
        return self


class SolverSpec(_Strict):
    formulation: Literal["auto", "mixed", "displacement"] = "auto"
    max_newton_iterations: Annotated[int, Field(ge=1, le=200)] = 25
    tolerance: Annotated[float, Field(gt=0, lt=1e-2)] = 1e-8
    linear_solver: Literal["auto", "pardiso", "superlu"] = "auto"
    reuse_factorization: Literal["auto", "always", "never"] = "never"
    stabilize: Annotated[float, Field(ge=0, lt=0.1)] = 0.0


StrictBool = Annotated[bool, Field(strict=True)]


class OutputSpec(_Strict):
    vtu: StrictBool = True
    png: StrictBool = True
    every_step: StrictBool = True


class Case(_Strict):
    """A validated case file; :attr:`base_dir` is the case file's folder (mesh files are
    relative to it)."""

    geometry: GeometrySpec
    mesh: MeshSpec | None = None
    material: MaterialSpec
    load: LoadSpec
    constraint: list[Annotated[FixedConstraint | RotationConstraint, Field(discriminator="kind")]]
    solver: SolverSpec = SolverSpec()
    output: OutputSpec = OutputSpec()
    rigid_body: list[RigidBodySpec] = []  # fea.case_rigid
    reinforcement: list[ReinforcementSpec] = []  # embedded wires (fea.case_reinforcement)
    contact: list[ContactSpec] = []  # self-contact (fea.case_contact)
    _base_dir: str = PrivateAttr(".")

    @property
    def base_dir(self) -> str:
        return self._base_dir

    @model_validator(mode="after")
    def _stages(self) -> Case:
        check_stages(self.load, [rb.name for rb in self.rigid_body],  # fea.case_stages
                     [rb.name for rb in self.rigid_body if rb.mode == "free"])
        return self

    @model_validator(mode="after")
    def _sections_of_kind(self) -> Case:
        kind = self.geometry.kind
        vc = self.load.volume_control
        if kind == "mesh":
            if self.mesh is not None:
                raise _KeyError("mesh", "{...}", "the mesh comes from geometry.file", section="")
            if self.load.cavity_pressure_kpa is not None:
                raise _KeyError(
                    "cavity_pressure_kpa",
                    self.load.cavity_pressure_kpa,
                    "use [[load.cavity]] tables (boundary, pressure_kpa) for a mesh",
                    section="load",
                )
            if not self.load.cavity and not self.constraint and vc is None:
                raise _KeyError("cavity", None, "a mesh case needs [[load.cavity]]", "load")
        else:
            if self.mesh is None:
                raise _KeyError("mesh", None, "required for built-in geometries", section="")
            if self.constraint:
                raise _KeyError(
                    "constraint",
                    "[...]",
                    f"geometry.kind = {kind!r} sets its own symmetry supports",
                    section="",
                )
            if self.load.cavity is not None:
                raise _KeyError("cavity", "[...]", "only for geometry.kind = 'mesh'", "load")
        if vc is not None:
            if kind == "block":
                raise _KeyError("volume_control", "{...}", "not for 'block'", "load")
            if kind == "mesh" and vc.boundary is None:
                raise _KeyError("boundary", None, "required for geometry.kind = 'mesh'",
                                "load.volume_control")
            if kind != "mesh" and vc.boundary not in (None, "inner"):
                raise _KeyError("boundary", vc.boundary, f"{kind} controls 'inner' only",
                                "load.volume_control")
            if kind != "mesh" and self.load.cavity_pressure_kpa is not None:
                raise _KeyError("cavity_pressure_kpa", self.load.cavity_pressure_kpa,
                                "not together with [load.volume_control] (the same cavity)",
                                "load")
            loaded = [c.boundary for c in self.load.cavity or []]
            if vc.boundary in loaded:
                raise _KeyError("boundary", vc.boundary, "it also has a [[load.cavity]] "
                                "pressure", "load.volume_control")
        if (kind in ("thick_cylinder", "thick_sphere") and self.load.cavity_pressure_kpa is None
                and vc is None):
            raise _KeyError("cavity_pressure_kpa", None, f"required for {kind}", "load")
        if kind != "block":
            for key in ("mode", "stretch"):
                if getattr(self.load, key) is not None:
                    raise _KeyError(key, getattr(self.load, key), "only for 'block'", "load")
        if kind == "block":
            for key in ("mode", "stretch"):
                if getattr(self.load, key) is None:
                    raise _KeyError(key, None, "required for geometry.kind = 'block'", "load")
            if self.load.cavity_pressure_kpa is not None:
                raise _KeyError("cavity_pressure_kpa", self.load.cavity_pressure_kpa,
                                "not for 'block' (use mode and stretch)", "load")
            if len(self.block_lengths_mm) == 2 and self.load.mode != "pure_shear":
                raise _KeyError(
                    "mode",
                    self.load.mode,
                    "a plane-strain (2-length) block allows only 'pure_shear' (lambda_z = 1)",
                    "load",
                )
        if self.mesh is not None and self.mesh.layout == "mapped" and kind != "thick_cylinder":
            raise _KeyError("layout", self.mesh.layout, "only for geometry.kind = "
                            "'thick_cylinder'", "mesh")
        if self.mesh is not None and kind != "block":
            wall = self.geometry.outer_radius_mm - self.geometry.inner_radius_mm
            if self.mesh.size_mm > wall:
                raise _KeyError(
                    "size_mm", self.mesh.size_mm, f"must be <= the wall thickness {wall:g} mm",
                    "mesh",
                )
        if kind == "block" and self.mesh.size_mm > min(self.block_lengths_mm):
            raise _KeyError(
                "size_mm", self.mesh.size_mm,
                f"must be <= the smallest block length {min(self.block_lengths_mm):g} mm", "mesh",
            )
        return self

    @property
    def block_lengths_mm(self) -> tuple[float, ...]:
        return tuple(self.geometry.lengths_mm or (1.0, 1.0, 1.0))

    @property
    def mesh_file(self) -> Path:
        return (Path(self.base_dir) / str(self.geometry.file)).resolve()


class _KeyError(ValueError):
    """A validation failure that knows its key: ``loc`` is the key's path, relative to the
    table that raised it or, with ``absolute``, to the case file's root; ``value`` the value
    given (None: missing). The edge (``validation.edge.errors``) reads these attributes."""

    def __init__(self, key: str, value: Any, why: str, section: str | None = None) -> None:
        self.loc = tuple(f"{section}.{key}".split(".")) if section else (key,)
        self.absolute = section is not None
        self.value = value
        self.why = why
        super().__init__(why)


def parse_case(data: dict[str, Any], base_dir: str | Path = ".") -> Case:
    """Validate a case given as a dict (the parsed TOML); raises ``pydantic.ValidationError``.

    ``base_dir``: the folder a ``geometry.file`` is relative to (the case file's folder).
    """
    data = dict(data)
    constraints = data.get("constraint", [])
    if isinstance(constraints, list):  # kind defaults to "fixed" (pydantic needs the tag)
        constraints = [
            {"kind": "fixed", **c} if isinstance(c, dict) else c for c in constraints
        ]
    data["constraint"] = constraints
    case = Case.model_validate(data)
    case._base_dir = str(base_dir)
    return case


def build_material(spec: MaterialSpec) -> Material:
    """The solver's material object for one ``[material]`` table (library entry or explicit)."""
    from dataclasses import replace

    if spec.name is not None:
        from fea.materials.library import get_material

        try:
            material = get_material(spec.name)
        except ValueError as exc:
            raise ValueError(f"material.name = {spec.name!r} is not allowed: {exc}") from None
        if isinstance(material, YeohMaterial):
            if spec.incompressible:
                material = replace(material, bulk_modulus_mpa=None)
            if spec.bulk_modulus_mpa is not None:
                material = replace(material, bulk_modulus_mpa=spec.bulk_modulus_mpa)
        return material
    if spec.model == "yeoh":
        return YeohMaterial(
            c10_mpa=float(spec.c10_mpa),
            c20_mpa=float(spec.c20_mpa or 0.0),
            c30_mpa=float(spec.c30_mpa or 0.0),
            bulk_modulus_mpa=spec.bulk_modulus_mpa,
        )
    return LinearElasticMaterial(
        youngs_modulus_mpa=float(spec.youngs_modulus_mpa),
        poisson_ratio=0.3 if spec.poisson_ratio is None else float(spec.poisson_ratio),
    )


def build_materials(spec: MaterialSpec, subdomain_names: list[str]) -> dict[str, Material]:
    """Subdomain -> material: ``{"*": default}`` unless ``[material.subdomain.X]`` overrides."""
    default = build_material(spec)
    if not spec.subdomain:
        return {"*": default}
    unknown = sorted(set(spec.subdomain) - set(subdomain_names))
    if unknown:
        raise ValueError(
            f"material.subdomain.{unknown[0]} is not allowed: the mesh has subdomains "
            f"{sorted(subdomain_names)}"
        )
    return {
        name: build_material(spec.subdomain[name]) if name in spec.subdomain else default
        for name in subdomain_names
    }
