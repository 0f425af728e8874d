"""The parameters a calibration may fit: dotted case keys with bounds (mm, -).

Chosen from what the paper leaves open (it names neither its silicone nor its dimensions):
the silicone's stiffness (``material.stiffness_scale``: a factor on every Yeoh coefficient of
the case's silicone, so it covers the choice of silicone within one family) and the thin
expansion zone that makes the FAU extensible (membrane thickness, fold depth, zone height).
``fold_count`` is an integer: it is not fitted by the continuous search (choose it by a sweep).
Why these and not others: docs/calibration.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class FreeParameter:
    """A fitted key with its bounds; ``log`` searches it on a log scale (a factor)."""

    key: str
    low: float
    high: float
    log: bool = False

    def to_unit(self, value: float) -> float:
        if self.log:
            span = math.log(self.high) - math.log(self.low)
            return (math.log(value) - math.log(self.low)) / span
        return (value - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        u = min(max(u, 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)


FREE_PARAMETERS: dict[str, FreeParameter] = {
    p.key: p
    for p in (
        FreeParameter("material.stiffness_scale", 0.25, 8.0, log=True),
        FreeParameter("material.hardening_scale", 0.25, 40.0, log=True),
        FreeParameter("part.fau.expansion_wall_thickness_mm", 1.0, 2.4),
        FreeParameter("part.fau.fold_depth_mm", 0.5, 2.5),
        FreeParameter("part.fau.expansion_zone_height_mm", 3.0, 7.0),
    )
}


def free_parameters(keys: list[str],
                    table: dict[str, FreeParameter] | None = None) -> list[FreeParameter]:
    """The :class:`FreeParameter` of each key (``ValueError`` naming an unknown key)."""
    table = FREE_PARAMETERS if table is None else table
    if not keys:
        raise ValueError("params is empty: give at least one key")
    out = []
    for key in keys:
        if key not in table:
            raise ValueError(f"params key {key!r} is not allowed: allowed keys are "
                             f"{', '.join(table)}")
        if table[key] in out:
            raise ValueError(f"params key {key!r} is given twice")
        out.append(table[key])
    return out
