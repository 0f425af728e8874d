"""Cavity-volume control: the volume is prescribed, the cavity pressure is an extra unknown.

Bordered system (the pressure ``P`` is the last unknown):

    R_u = f_int(u) + sum_b p_b f_p,b(u) + P f_p,vc(u) = 0
    r_v = V_target(load factor) - V(u)                 = 0

with the Jacobian ``[[K + P K_p, f_p], [-dV/du, 0]]``. For a cavity closed by symmetry
planes ``-dV/du = f_p`` (``fea.pressure``), so the bordered matrix is symmetric; the volume row
carries the sign that makes it so. Because the pressure is an unknown, the load path can pass a
pressure maximum (a thin balloon's limit point) with the volume increasing monotonically.
The target is ramped linearly: ``V_target = V0 + t (V_final - V0)`` with V0 the undeformed
cavity volume.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VolumeRamp:
    """Linear volume ramp from the undeformed volume v0 to the target (mm^3)."""

    v0_mm3: float
    target_mm3: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.target_mm3) and self.target_mm3 > 0.0):
            raise ValueError(
                f"volume_control.target_volume_mm3 = {self.target_mm3!r} is not allowed: must "
                "be a finite number > 0"
            )
        if not self.v0_mm3 > 0.0:
            raise ValueError(
                f"volume_control.boundary encloses a volume of {self.v0_mm3:.6g} mm^3 in the "
                "undeformed state; it must be > 0 (is the boundary a cavity wall whose solid "
                "normal points into the cavity, closed by symmetry planes through the origin?)"
            )

    def target(self, load_factor: float) -> float:
        return self.v0_mm3 + load_factor * (self.target_mm3 - self.v0_mm3)


def border_values(load: np.ndarray, volume_gradient: np.ndarray) -> list[np.ndarray]:
    """Border blocks (``fea.system`` pattern order): f_p column, -dV/du row, zero corner."""
    return [load.reshape(-1), -volume_gradient.reshape(-1), np.zeros(1)]
