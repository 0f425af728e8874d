"""The blocked-force fixture of the paper's Figs. 21-24 on the simulated rig.

In the experiment the robot is bent by the base pressures, the moving platform is fixed where
it stands, and the three thin-film sensors between the FAEs and the fixture read the forces of
the pressure increments that follow. :class:`FixtureResponse` wraps a free response
(``ModelResponse`` or ``TableResponse``) the same way:

- until the true pressures first sit within ``engage_kpa`` of ``base_kpa`` on every channel,
  the plate moves as the free response says and presses on nothing (0 N);
- from then on the plate stays at the free response's attitude at ``base_kpa``, and FAE i
  presses sensor i with eq. (20)'s normal force of its increment over the base,
  ``F_1i = dP_i (pi D^2 / 4) cos(alpha)`` (``model.statics.normal_force_per_pressure``).
  Their sum is eq. (21)'s F_1. A thin-film sensor reads compression only, so a channel below
  its base gives 0 N, not a pull.

The paper does not say where its sensors sat; one per FAE, on its axis, is this module's
reading (docs/rig.md).
"""

from __future__ import annotations

import math

import numpy as np

from hardware.simulator.response import Response

#: The plate is fixed once every channel's true pressure is this close to the base (kPa).
ENGAGE_KPA = 0.5


class FixtureResponse:
    """A free response with the plate fixed at its attitude for ``base_kpa`` (kPa, 3)."""

    def __init__(self, free, base_kpa, diameter_mm: float | None = None,
                 engage_kpa: float = ENGAGE_KPA) -> None:
        base = np.asarray(base_kpa, dtype=float)
        if base.shape != (3,) or not np.all(np.isfinite(base)) or np.any(base < 0):
            raise ValueError(f"fixture_base_kpa = {list(np.atleast_1d(base))} is not allowed: "
                             "three finite pressures >= 0 kPa")
        if base.max() <= engage_kpa:
            raise ValueError(f"fixture_base_kpa = {base.tolist()} is not allowed: at least one "
                             f"pressure > {engage_kpa:g} kPa bends the robot before the plate "
                             "is fixed")
        if diameter_mm is None:
            from model.parameters import DEFAULT_PARAMETERS

            diameter_mm = DEFAULT_PARAMETERS.fae_diameter_mm
        self.free = free
        self.base_kpa = base
        self.diameter_mm = float(diameter_mm)
        self.engage_kpa = float(engage_kpa)
        self.fixed: Response | None = None
        self.source = (f"{getattr(free, 'source', 'model.chain')}, plate fixed at the attitude "
                       f"of {base.tolist()} kPa")

    def forces_n(self, pressures_kpa) -> tuple[float, float, float]:
        """Sensor forces (N) at ``pressures_kpa`` once the plate is fixed (eq. (20))."""
        from model.statics import normal_force_per_pressure

        per_mpa = float(normal_force_per_pressure(self.fixed.alpha_rad, self.diameter_mm))
        dp_mpa = (np.asarray(pressures_kpa, dtype=float) - self.base_kpa) / 1000.0
        f = np.maximum(dp_mpa * per_mpa, 0.0)
        return (float(f[0]), float(f[1]), float(f[2]))

    def evaluate(self, pressures_kpa) -> Response:
        p = np.asarray(pressures_kpa, dtype=float)
        if self.fixed is None:
            free = self.free.evaluate(p)
            if np.all(np.abs(p - self.base_kpa) <= self.engage_kpa):
                self.fixed = self.free.evaluate(self.base_kpa)
            return Response(free.alpha_rad, free.theta_rad, free.length_mm, (0.0, 0.0, 0.0))
        a = self.fixed
        return Response(a.alpha_rad, a.theta_rad, a.length_mm, self.forces_n(p))

    @property
    def fixed_alpha_deg(self) -> float | None:
        return None if self.fixed is None else math.degrees(self.fixed.alpha_rad)
