"""Three pneumatic channels: proportional pressure regulator + vent valve, first-order each.

Per channel, with regulator command ``u = gain * duty * full_scale_kpa`` and the vent valve
open (``v = 1``) or closed (``v = 0``)::

    dp/dt = (u - p) / tau_valve - v * p / tau_vent

With piecewise-constant inputs this is integrated exactly between HAL calls,
``p(t + dt) = p_eq + (p - p_eq) exp(-dt / tau)`` with ``1/tau = 1/tau_valve + v/tau_vent``
and ``p_eq = u tau / tau_valve``, so the result does not depend on how often the firmware
looks. A stuck valve (fault injection) drives ``u`` to the full scale whatever the duty.
"""

from __future__ import annotations

import math


class PneumaticChannel:
    """State of one channel; pressures in kPa (gauge), times in seconds."""

    def __init__(
        self,
        tau_valve_s: float = 0.05,
        tau_vent_s: float = 0.02,
        full_scale_kpa: float = 100.0,
        gain: float = 1.0,
    ) -> None:
        if not (tau_valve_s > 0 and tau_vent_s > 0 and full_scale_kpa > 0 and 0 < gain <= 1):
            raise ValueError(
                f"tau_valve_s = {tau_valve_s}, tau_vent_s = {tau_vent_s}, full_scale_kpa = "
                f"{full_scale_kpa}, gain = {gain} is not allowed: need > 0 and gain in (0, 1]"
            )
        self.tau_valve_s = tau_valve_s
        self.tau_vent_s = tau_vent_s
        self.full_scale_kpa = full_scale_kpa
        self.gain = gain
        self.pressure_kpa = 0.0
        self.duty = 0.0
        self.vent_open = True
        self.stuck_open = False
        self.peak_kpa = 0.0

    def advance(self, dt_s: float) -> None:
        """Integrate exactly over ``dt_s`` with the present inputs."""
        if dt_s <= 0:
            return
        duty = 1.0 if self.stuck_open else min(max(self.duty, 0.0), 1.0)
        u = self.gain * duty * self.full_scale_kpa
        rate = 1.0 / self.tau_valve_s + (1.0 / self.tau_vent_s if self.vent_open else 0.0)
        p_eq = u / (self.tau_valve_s * rate)
        p0 = self.pressure_kpa
        self.pressure_kpa = p_eq + (p0 - p_eq) * math.exp(-dt_s * rate)
        # First-order: the extreme over the interval is at one of its ends.
        self.peak_kpa = max(self.peak_kpa, self.pressure_kpa)
