"""The ``[[reinforcement]]`` tables of a case file: embedded wires (``fea.embedded``).

::

    [[reinforcement]]
    group = "coil"          # a line group (3D) or point group (axisymmetric) of the mesh
    diameter_mm = 1.0       # the wire's diameter: area pi d^2 / 4
    material = "steel"      # a linear-elastic library entry, or youngs_modulus_mpa = 2e5

Errors name the key, e.g. ``reinforcement[0].diameter_mm = -1 is not allowed: must be > 0``.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator
from pydantic_core import PydanticCustomError

from fea.embedded import Reinforcement


class ReinforcementSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    group: str
    diameter_mm: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)]
    material: str | None = None
    youngs_modulus_mpa: Annotated[float | None, Field(default=None, gt=0, allow_inf_nan=False,
                                                      validate_default=True)]

    @field_validator("material")
    @classmethod
    def _library_entry(cls, name: str | None) -> str | None:
        if name is None:
            return None
        from fea.materials.library import available_materials, library_entry

        try:
            entry = library_entry(name)
        except ValueError:
            entry = None
        if entry is None or entry["model"] != "linear_elastic":
            elastic = [m for m in available_materials()
                       if library_entry(m)["model"] == "linear_elastic"]
            raise PydanticCustomError(
                "reinforcement_material", "must be a linear-elastic library entry: {allowed}",
                {"allowed": ", ".join(elastic)})
        return name

    @field_validator("youngs_modulus_mpa")
    @classmethod
    def _one_modulus(cls, value: float | None, info: ValidationInfo) -> float | None:
        has_material = info.data.get("material") is not None
        if (value is None) == has_material or "material" not in info.data:
            return value
        raise PydanticCustomError(
            "reinforcement_modulus",
            "give either material or youngs_modulus_mpa" if value is not None
            else "required unless material is given", {})

    def youngs_modulus(self) -> float:
        """E (MPa) from the library entry or the table."""
        if self.material is not None:
            from fea.materials.library import library_entry

            return float(library_entry(self.material)["youngs_modulus_mpa"])
        return float(self.youngs_modulus_mpa)


def build_reinforcements(specs: list[ReinforcementSpec], region) -> list[Reinforcement]:
    """Core reinforcements for the case's tables; the group must be a line group (3D) or a
    point group (axisymmetric) of the mesh (ValueError naming ``reinforcement[i].group``)."""
    out = []
    for i, spec in enumerate(specs):
        groups = region.lines if region.analysis == "3d" else region.points
        kind = "line" if region.analysis == "3d" else "point"
        if region.analysis == "plane_strain":
            raise ValueError(f"reinforcement[{i}] is not allowed: a plane-strain analysis has "
                             "no embedded wires ('3d' or 'axisymmetric')")
        if spec.group not in groups:
            raise ValueError(
                f"reinforcement[{i}].group = {spec.group!r} is not allowed: the mesh's {kind} "
                f"groups are {sorted(groups)}")
        # axisymmetric sections are spread over the wire's perimeter (fea.embedded)
        radius = spec.diameter_mm / 2.0 if region.analysis == "axisymmetric" else 0.0
        out.append(Reinforcement(spec.group, math.pi * spec.diameter_mm**2 / 4.0,
                                 spec.youngs_modulus(), radius))
    return out
