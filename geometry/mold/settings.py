"""Process settings of a mold set, validated before any boolean work (units: mm, deg C).

Every field carries its unit in its name. :func:`MoldSettings.validate` raises
``ValueError`` naming the field, its value and the allowed range; the check against a
particular cast (keys fitting in the mold margin etc.) is :func:`check_fits`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields

from geometry.printability import CORE_MATERIALS, FDM_MIN_WALL_MM, MOLD_MATERIALS


@dataclass(frozen=True)
class MoldSettings:
    """Geometry and material choices of the printed molds and the wax cores.

    Defaults: FDM clearance 0.2 mm between sliding printed parts (keys), 8 mm of mold
    material around the cast, 3 mm registration pins, a 6 mm pour sprue and 2 mm vents.
    """

    clearance_mm: float = 0.2
    mold_margin_mm: float = 8.0
    key_diameter_mm: float = 3.0
    key_length_mm: float = 3.0
    sprue_diameter_mm: float = 6.0
    vent_diameter_mm: float = 2.0
    core_print_length_mm: float = 4.0
    coil_seat_width_mm: float = 2.6
    min_wall_mm: float = FDM_MIN_WALL_MM
    mold_material: str = "PLA"
    core_mold_material: str = "PLA"
    core_material: str = "casting_wax"
    segments: int = 96

    def validate(self) -> MoldSettings:
        """Raise ``ValueError`` for the first impossible or unprintable setting; return self."""
        _range("clearance_mm", self.clearance_mm, 0.0, 1.0, low_open=True)
        _range("min_wall_mm", self.min_wall_mm, FDM_MIN_WALL_MM, 20.0)
        _range("mold_margin_mm", self.mold_margin_mm, 2.0 * self.min_wall_mm, 50.0)
        _range("key_diameter_mm", self.key_diameter_mm, 1.5, 20.0)
        _range("key_length_mm", self.key_length_mm, 1.0, 20.0)
        _range("sprue_diameter_mm", self.sprue_diameter_mm, 2.0, 20.0)
        _range("vent_diameter_mm", self.vent_diameter_mm, 0.8, 10.0)
        _range("core_print_length_mm", self.core_print_length_mm, 1.0, 30.0)
        _range("coil_seat_width_mm", self.coil_seat_width_mm, 2.0 * self.min_wall_mm + 0.2, 10.0)
        if not isinstance(self.segments, int) or not 24 <= self.segments <= 512:
            raise ValueError(f"segments = {self.segments!r} is not allowed: an integer 24..512")
        for name, table in (
            ("mold_material", MOLD_MATERIALS),
            ("core_mold_material", MOLD_MATERIALS),
            ("core_material", CORE_MATERIALS),
        ):
            value = getattr(self, name)
            if value not in table:
                raise ValueError(
                    f"{name} = {value!r} is not allowed: one of {', '.join(sorted(table))}"
                )
        # A key socket needs printable walls on both sides inside the mold margin.
        need = self.key_diameter_mm + 2.0 * self.clearance_mm + 2.0 * self.min_wall_mm
        if need > self.mold_margin_mm:
            raise ValueError(
                f"key_diameter_mm = {self.key_diameter_mm} is not allowed with "
                f"mold_margin_mm = {self.mold_margin_mm}: need key_diameter_mm + "
                f"2*clearance_mm + 2*min_wall_mm <= mold_margin_mm ({need:.2f} > "
                f"{self.mold_margin_mm})"
            )
        if self.key_length_mm + self.clearance_mm + self.min_wall_mm > self.mold_margin_mm:
            raise ValueError(
                f"key_length_mm = {self.key_length_mm} is not allowed: key_length_mm + "
                f"clearance_mm + min_wall_mm must be <= mold_margin_mm = {self.mold_margin_mm}"
            )
        if self.core_print_length_mm + self.min_wall_mm > self.mold_margin_mm:
            raise ValueError(
                f"core_print_length_mm = {self.core_print_length_mm} is not allowed: "
                f"core_print_length_mm + min_wall_mm must be <= mold_margin_mm = "
                f"{self.mold_margin_mm}"
            )
        return self

    @classmethod
    def from_mapping(cls, data: dict, labels: dict[str, str] | None = None) -> MoldSettings:
        """Settings from a TOML table (``[mold]``); unknown keys are errors naming the key.

        ``labels`` maps a field to the name the user gave it by (a CLI flag such as
        ``--clearance-mm``): validation errors then name that instead of the field.
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(
                f"[mold] {unknown[0]} is not allowed: known keys are {', '.join(sorted(known))}"
            )
        try:
            return cls(**data).validate()
        except ValueError as exc:
            raise ValueError(relabel(str(exc), labels or {})) from None


def relabel(message: str, labels: dict[str, str]) -> str:
    """``message`` with every whole-word field name in ``labels`` replaced by its label."""
    for name, label in labels.items():
        message = re.sub(rf"(?<![\w-]){re.escape(name)}\b", label, message)
    return message


def _range(name: str, value: float, low: float, high: float, *, low_open: bool = False) -> None:
    """Raise ``ValueError`` unless ``low <= value <= high`` (``low < value`` if open)."""
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    ok = ok and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} = {value!r} is not allowed: {bracket}{low:g}, {high:g}] mm")
