"""The geometry TOML tables and the flag sets of ``pasoro geometry build/mold`` as pydantic models.

One idiom for every input: a spec validates types and unknown keys (``extra = "forbid"``),
then builds the core objects, whose ``__post_init__`` / ``validate`` hold the invariants and
raise :class:`geometry.parameters.ParameterError` naming their own field. The spec maps that
field back to the key the value came from (``outer_diameter_mm`` -> ``fau.outer_diameter_mm``,
``platform_thickness_mm`` -> ``platform.thickness_mm``) and re-raises it as a
``pydantic.ValidationError`` located there, so the edge formats every error in one place
(``validation.edge.errors``) and shows a flag instead of the key when a flag gave the value
(:data:`BUILD_OVERRIDES`, :data:`MOLD_OVERRIDES`, :func:`with_overrides`).

Specs take dicts; they never read files (the one TOML reader is ``validation.edge.files``).
The file format is that of ``geometry/examples/fau.toml``: tables ``[fau]``, ``[fae]``,
``[robot]``, ``[platform]``, ``[mesh]``, ``[mold]``, every key optional. Lengths in mm and
angles in degrees, as in the core dataclasses (``channel_angles_deg`` stays in degrees there).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from geometry.mesh import MeshSettings
from geometry.mesh_budget import ElementEstimate, check_element_budget
from geometry.mold.settings import MoldSettings
from geometry.parameters import (
    FAEParameters,
    FAUParameters,
    ParameterError,
    RobotGeometryParameters,
)
from model.parameters import RobotParameters

#: A finite number (an int is taken as a float; bool and strings are refused).
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
#: An integer (a float such as 2.0 or 2.5 is refused).
Integer = Annotated[int, Field(strict=True)]
Text = Annotated[str, Field(strict=True)]


def _default(cls: type, name: str) -> Any:
    """The core dataclass's default of ``name``: one source for every default."""
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    def given(self) -> dict[str, Any]:
        """The keys the file (or a flag) set, as keyword arguments of the core object."""
        return self.model_dump(exclude_unset=True)


class FauTable(_Table):
    """``[fau]``: :class:`geometry.parameters.FAUParameters` fields, mm."""

    outer_diameter_mm: Number = _default(FAUParameters, "outer_diameter_mm")
    height_mm: Number = _default(FAUParameters, "height_mm")
    plate_thickness_mm: Number = _default(FAUParameters, "plate_thickness_mm")
    side_wall_thickness_mm: Number = _default(FAUParameters, "side_wall_thickness_mm")
    expansion_zone_height_mm: Number = _default(FAUParameters, "expansion_zone_height_mm")
    expansion_wall_thickness_mm: Number = _default(FAUParameters, "expansion_wall_thickness_mm")
    fold_count: Integer = _default(FAUParameters, "fold_count")
    fold_depth_mm: Number = _default(FAUParameters, "fold_depth_mm")
    wire_diameter_mm: Number = _default(FAUParameters, "wire_diameter_mm")
    coil_diameter_mm: Number = _default(FAUParameters, "coil_diameter_mm")
    coil_pitch_mm: Number = _default(FAUParameters, "coil_pitch_mm")
    inlet_diameter_mm: Number = _default(FAUParameters, "inlet_diameter_mm")
    min_wall_mm: Number = _default(FAUParameters, "min_wall_mm")


class FaeTable(_Table):
    """``[fae]``: :class:`geometry.parameters.FAEParameters` fields except ``fau``."""

    layers: Integer = _default(FAEParameters, "layers")
    channel_diameter_mm: Number = _default(FAEParameters, "channel_diameter_mm")
    channel_radius_mm: Number | None = None
    channel_angles_deg: tuple[Number, ...] | None = None
    rib_width_mm: Number | None = None


class RobotTable(_Table):
    """``[robot]``: ``radius_mm`` and the model's FAE values, which default to those the FAE
    implies (rest length = layers * height, diameter = FAU outer diameter)."""

    radius_mm: Number = _default(RobotParameters, "radius_mm")
    fae_rest_length_mm: Number | None = None
    faus_per_fae: Integer | None = None
    fae_diameter_mm: Number | None = None


class PlatformTable(_Table):
    """``[platform]``: the platforms' ``thickness_mm`` and ``diameter_mm``."""

    thickness_mm: Number = _default(RobotGeometryParameters, "platform_thickness_mm")
    diameter_mm: Number | None = None


class MeshTable(_Table):
    """``[mesh]``: :class:`geometry.mesh.MeshSettings` fields."""

    size_mm: Number = _default(MeshSettings, "size_mm")
    thin_elements: Integer = _default(MeshSettings, "thin_elements")
    wire_elements: Integer = _default(MeshSettings, "wire_elements")
    max_elements: Integer = _default(MeshSettings, "max_elements")


class MoldTable(_Table):
    """``[mold]``: :class:`geometry.mold.settings.MoldSettings` fields (mm, materials)."""

    clearance_mm: Number = _default(MoldSettings, "clearance_mm")
    mold_margin_mm: Number = _default(MoldSettings, "mold_margin_mm")
    key_diameter_mm: Number = _default(MoldSettings, "key_diameter_mm")
    key_length_mm: Number = _default(MoldSettings, "key_length_mm")
    sprue_diameter_mm: Number = _default(MoldSettings, "sprue_diameter_mm")
    vent_diameter_mm: Number = _default(MoldSettings, "vent_diameter_mm")
    core_print_length_mm: Number = _default(MoldSettings, "core_print_length_mm")
    coil_seat_width_mm: Number = _default(MoldSettings, "coil_seat_width_mm")
    min_wall_mm: Number = _default(MoldSettings, "min_wall_mm")
    mold_material: Text = _default(MoldSettings, "mold_material")
    core_mold_material: Text = _default(MoldSettings, "core_mold_material")
    core_material: Text = _default(MoldSettings, "core_material")
    segments: Integer = _default(MoldSettings, "segments")


#: Core field -> (table, key) where it differs from the field's own name in its table.
_PLATFORM_KEYS = {"platform_thickness_mm": "thickness_mm", "platform_diameter_mm": "diameter_mm"}


def _key_of(table_hint: str, field: str) -> tuple[str, str]:
    """Where the core's ``field`` lives in the file: in the table being built if it has that
    key (``min_wall_mm`` is a ``[fau]`` and a ``[mold]`` key), else in the table that has it
    (``fold_depth_mm`` blamed by the FAE's channel check is a ``[fau]`` key)."""
    if field in _PLATFORM_KEYS:
        return "platform", _PLATFORM_KEYS[field]
    tables = {"fau": FauTable, "fae": FaeTable, "robot": RobotTable, "mesh": MeshTable,
              "mold": MoldTable}
    if field in tables[table_hint].model_fields:
        return table_hint, field
    for table in ("fau", "fae", "robot"):
        if field in tables[table].model_fields:
            return table, field
    return table_hint, field


def _model_error(message: str, given: Mapping[str, Any]) -> ValueError:
    """A ``model.parameters`` error as a ``ParameterError`` of the ``[robot]`` key it names."""
    field = message.split(" ", 1)[0]
    if field not in given:
        return ValueError(message)
    head = f"{field} = {given[field]!r} "
    reason = message.split("is not allowed: ", 1)[1] if "is not allowed: " in message else (
        message[len(head):] if message.startswith(head) else message)
    return ParameterError(field, given[field], reason)


def _located(exc: ValueError, table: str, title: str) -> ValidationError:
    """A core error as a ``ValidationError`` at the key it names (or at the table)."""
    if isinstance(exc, ParameterError):
        where, key = _key_of(table, exc.field)
        loc: tuple[str, ...] = (where, key)
        value, reason = exc.value, exc.reason
    else:  # an error without a field: blame the table
        loc, value, reason = (table,), "{...}", str(exc)
    return ValidationError.from_exception_data(
        title, [{"type": "value_error", "loc": loc, "input": value, "ctx": {"error": reason}}]
    )


def _with_allowed_keys(exc: ValidationError, top: type[BaseModel]) -> ValidationError:
    """An unknown key's error, listing the keys its table allows (typos are the usual cause)."""
    err = exc.errors(include_url=False)[0]
    if err["type"] != "extra_forbidden":
        return exc
    loc = tuple(err["loc"])
    model: Any = top
    for part in loc[:-1]:
        model = model.model_fields[part].annotation
    where = f"in [{'.'.join(map(str, loc[:-1]))}]" if len(loc) > 1 else "tables"
    allowed = ", ".join(model.model_fields)
    return ValidationError.from_exception_data(top.__name__, [{
        "type": "value_error", "loc": loc, "input": err.get("input"),
        "ctx": {"error": f"unknown key; allowed {where}: {allowed}"},
    }])


class GeometrySpec(BaseModel):
    """A whole geometry file: every table optional, unknown tables and keys refused.

    ``GeometrySpec.model_validate(data, context={"what": "fae"})`` also estimates the
    tetra10 count of that solid at the ``[mesh]`` sizes and refuses it beyond
    ``mesh.max_elements`` (``what`` None: no estimate, e.g. for ``mold``).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    fau: FauTable = FauTable()
    fae: FaeTable = FaeTable()
    robot: RobotTable = RobotTable()
    platform: PlatformTable = PlatformTable()
    mesh: MeshTable = MeshTable()
    mold: MoldTable = MoldTable()

    @classmethod
    def model_validate(cls, obj: Any, *, context: Any = None, **kwargs: Any) -> GeometrySpec:
        try:
            spec = super().model_validate(obj, context=context, **kwargs)
        except ValidationError as exc:
            raise _with_allowed_keys(exc, cls) from None
        spec.check((context or {}).get("what"))  # the invariants, located at their keys
        return spec

    def parameters(self) -> RobotGeometryParameters:
        """The validated core parameters (``ParameterError`` naming a core field)."""
        fau = FAUParameters(**self.fau.given())
        fae = FAEParameters(fau=fau, **self.fae.given())
        rob = {k: v for k, v in self.robot.given().items() if v is not None}
        rob.setdefault("faus_per_fae", fae.layers)
        rob.setdefault("fae_rest_length_mm", fae.height_mm)
        rob.setdefault("fae_diameter_mm", fau.outer_diameter_mm)
        try:
            robot = dataclasses.replace(RobotParameters(), **rob)
        except ValueError as exc:  # model's own check: its message starts "field = value"
            raise _model_error(str(exc), rob) from None
        plat = {f"platform_{k}": v for k, v in self.platform.given().items()}
        return RobotGeometryParameters(fae=fae, robot=robot, **plat)

    def mesh_settings(self) -> MeshSettings:
        return MeshSettings(**self.mesh.given())

    def mold_settings(self) -> MoldSettings:
        return MoldSettings(**self.mold.given()).validate()

    def element_estimate(self, what: str) -> ElementEstimate:
        """Estimated tetra10 count of ``what``; ``ParameterError`` beyond the limit."""
        m = self.mesh_settings()
        return check_element_budget(self.parameters(), what, m.size_mm, m.thin_elements,
                                    m.wire_elements, m.max_elements)

    def check(self, what: str | None = None) -> None:
        """Build every core object once; a core error becomes a located ``ValidationError``."""
        for table, build in (("fau", self.parameters), ("mesh", self.mesh_settings),
                             ("mold", self.mold_settings)):
            try:
                build()
            except ValueError as exc:
                raise _located(exc, table, type(self).__name__) from None
        if what is not None:
            try:
                self.element_estimate("fau" if what == "all" else what)
                if what == "all":
                    self.element_estimate("robot")  # the largest of the three
            except ParameterError as exc:
                raise _located(exc, "mesh", type(self).__name__) from None


class BuildFlags(BaseModel):
    """The flags of ``pasoro geometry build`` that are not file keys."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    what: Literal["fau", "fae", "robot", "all"] = "fau"
    png: bool = True


class MoldFlags(BaseModel):
    """The flags of ``pasoro geometry mold`` that are not file keys."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    what: Literal["fau", "fae", "robot"] = "fau"
    png: bool = True


#: Flags that override a file key, flag -> ``table.key``.
BUILD_OVERRIDES = {
    "--size-mm": "mesh.size_mm",
    "--thin-elements": "mesh.thin_elements",
    "--wire-elements": "mesh.wire_elements",
}
MOLD_OVERRIDES = {
    "--clearance-mm": "mold.clearance_mm",
    "--mold-margin-mm": "mold.mold_margin_mm",
    "--mold-material": "mold.mold_material",
    "--core-mold-material": "mold.core_mold_material",
    "--core-material": "mold.core_material",
}


def with_overrides(
    data: Mapping[str, Any], flags: Mapping[str, Any], table: Mapping[str, str]
) -> tuple[dict[str, Any], dict[str, str]]:
    """The file's tables with every given flag (value not None) written over its key, and
    the aliases ``{"mesh.size_mm": "--size-mm"}`` under which errors then name the flag."""
    merged = copy.deepcopy(dict(data))
    aliases: dict[str, str] = {}
    for flag, value in flags.items():
        if value is None:
            continue
        section, key = table[flag].split(".")
        target = merged.setdefault(section, {})
        if isinstance(target, dict):  # a non-table is refused by the spec, naming the table
            target[key] = value
            aliases[table[flag]] = flag
    return merged, aliases


def spec_from_dict(data: Mapping[str, Any], what: str | None = None) -> GeometrySpec:
    """``GeometrySpec`` of a file's tables (``pydantic.ValidationError`` naming the key)."""
    return GeometrySpec.model_validate(dict(data), context={"what": what})


def parameters_from_dict(data: Mapping[str, Any]) -> RobotGeometryParameters:
    """Validated core parameters from a file's tables (the TOML layout)."""
    return spec_from_dict(data).parameters()


DEFAULT_SPEC = GeometrySpec()
