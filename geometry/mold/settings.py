"""Process settings of a mold set, validated before any boolean work (units: mm, deg C).

Every field carries its unit in its name. :func:`MoldSettings.validate` raises
:class:`~geometry.parameters.ParameterError` naming the field, its value and the allowed
range (the ``[mold]`` table and its flags are :mod:`geometry.spec`); the check against a
particular cast (keys fitting in the mold margin etc.) is :func:`check_fits`.
"""

from __future__ import annotations

from dataclasses import dataclass

from geometry.parameters import ParameterError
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
            raise ParameterError("segments", self.segments, "an integer 24..512")
        for name, table in (
            ("mold_material", MOLD_MATERIALS),
            ("core_mold_material", MOLD_MATERIALS),
            ("core_material", CORE_MATERIALS),
        ):
            value = getattr(self, name)
            if value not in table:
                raise ParameterError(name, value, f"one of {', '.join(sorted(table))}")
        # A key socket needs printable walls on both sides inside the mold margin.
        need = self.key_diameter_mm + 2.0 * self.clearance_mm + 2.0 * self.min_wall_mm
        if need > self.mold_margin_mm:
            raise ParameterError(
                "key_diameter_mm", self.key_diameter_mm,
                f"with mold_margin_mm = {self.mold_margin_mm} need key_diameter_mm + "
                f"2*clearance_mm + 2*min_wall_mm <= mold_margin_mm ({need:.2f} > "
                f"{self.mold_margin_mm})",
            )
        if self.key_length_mm + self.clearance_mm + self.min_wall_mm > self.mold_margin_mm:
            raise ParameterError(
                "key_length_mm", self.key_length_mm,
                f"key_length_mm + clearance_mm + min_wall_mm must be <= mold_margin_mm = "
                f"{self.mold_margin_mm}",
            )
        if self.core_print_length_mm + self.min_wall_mm > self.mold_margin_mm:
            raise ParameterError(
                "core_print_length_mm", self.core_print_length_mm,
                f"core_print_length_mm + min_wall_mm must be <= mold_margin_mm = "
                f"{self.mold_margin_mm}",
            )
        return self


def _range(name: str, value: float, low: float, high: float, *, low_open: bool = False) -> None:
    """Raise ``ValueError`` unless ``low <= value <= high`` (``low < value`` if open)."""
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    ok = ok and (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ParameterError(name, value, f"{bracket}{low:g}, {high:g}] mm")
