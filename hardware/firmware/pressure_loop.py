"""Pressure loop of one channel: slew-limited reference, PI with feed-forward, clamps.

The valve is a proportional pressure regulator (its output pressure follows ``duty`` times
its full scale), so the command is the reference plus a PI correction of the measured error.
Two hard limits are applied to the command itself, after the PI:

- it stays in ``[0, max_kpa]``: with a regulator whose gain is at most 1 and no overshoot
  the channel's pressure can then never exceed ``max_kpa``, whatever the targets;
- it changes by at most ``slew_kpa_per_s * dt`` per tick: a first-order valve (time
  constant tau) fed by such a command changes its pressure at most at
  ``slew * (1 + dt / tau)`` (the extra term is the zero-order hold of one tick: 2 % for
  dt = 1 ms, tau = 50 ms).

The integral only runs while the command is not held by a limit (conditional integration,
anti-windup). MicroPython-compatible.
"""


def _clamp(value, low, high):
    return low if value < low else high if value > high else value


class PressureLoop:
    """State of one channel's controller. Pressures kPa, ``dt_s`` seconds."""

    def __init__(self, config):
        self.cfg = config
        self.vented = True
        self.target_kpa = 0.0
        self.reference_kpa = 0.0
        self.command_kpa = 0.0
        self.integral_kpa = 0.0

    def set_target(self, target_kpa, measured_kpa):
        """New target (already clamped by the caller); leaving vent starts from ``measured``."""
        if self.vented:
            start = _clamp(measured_kpa, 0.0, self.cfg.max_kpa)
            self.reference_kpa = start
            self.command_kpa = start
            self.integral_kpa = 0.0
            self.vented = False
        self.target_kpa = target_kpa

    def vent(self):
        """Stop regulating: the caller opens the vent valve; command and target go to 0."""
        self.vented = True
        self.target_kpa = 0.0
        self.reference_kpa = 0.0
        self.command_kpa = 0.0
        self.integral_kpa = 0.0

    def update(self, measured_kpa, dt_s):
        """One control tick; returns the valve duty in [0, max_kpa / full scale]."""
        cfg = self.cfg
        if self.vented:
            return 0.0
        step = cfg.slew_kpa_per_s * dt_s
        self.reference_kpa += _clamp(self.target_kpa - self.reference_kpa, -step, step)
        error = self.reference_kpa - measured_kpa
        wanted = self.reference_kpa + cfg.kp * error + self.integral_kpa
        limited = _clamp(wanted, 0.0, cfg.max_kpa)
        limited = _clamp(limited, self.command_kpa - step, self.command_kpa + step)
        # Integrate only when the limits do not hold the command against the error's sign.
        if limited == wanted or (limited > wanted) == (error > 0):
            self.integral_kpa = _clamp(
                self.integral_kpa + cfg.ki_per_s * error * dt_s,
                -cfg.integral_limit_kpa,
                cfg.integral_limit_kpa,
            )
        self.command_kpa = limited
        return limited / cfg.valve_full_scale_kpa
