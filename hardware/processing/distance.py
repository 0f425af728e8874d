"""Ultrasonic distance: drop-out rejection and the central length L of the robot.

Geometry (documented default; the paper only says the sensor sits on the moving end): the
sensor is at the moving platform's centre and looks along the platform's inward normal at
the fixed platform's plane. For the constant-curvature pose of ``model.pose`` the centre
is at height ``h = L sin(alpha)/alpha`` and the beam meets the base plane after
``d = h / cos(alpha)``, so

    L = (d - offset) * cos(alpha) * alpha / sin(alpha),     (alpha < 90 deg)

with ``offset`` the sensor's reading minus the true beam length (from a calibration at a
known straight length). At alpha = 0 this is ``L = d - offset``.
"""

from __future__ import annotations

import math
from collections import deque


def central_length_mm(distance_mm: float, alpha_rad: float, offset_mm: float = 0.0) -> float:
    """Central length L (mm) from the beam distance (mm) and the bending angle (rad)."""
    if not math.isfinite(distance_mm) or not math.isfinite(alpha_rad):
        return math.nan
    if not 0.0 <= alpha_rad < 0.5 * math.pi:
        raise ValueError(f"alpha_rad = {alpha_rad} is not allowed: 0 <= alpha < pi/2")
    height_over_cos = distance_mm - offset_mm
    ratio = 1.0 if alpha_rad < 1e-9 else alpha_rad / math.sin(alpha_rad)
    return height_over_cos * math.cos(alpha_rad) * ratio


class DistanceFilter:
    """Reject ultrasonic drop-outs; return the last good distance (mm) or NaN before any.

    A reading is a drop-out if it is non-finite, outside ``[min_mm, max_mm]`` (a missed echo
    reads 0 or the timeout range), or jumps more than ``max_jump_mm`` from the median of the
    last ``window`` good readings. ``relock`` consecutive rejected readings that agree among
    themselves within ``max_jump_mm`` are taken as a real fast move and accepted. The last
    good value is held for at most ``max_hold`` consecutive rejected readings; after that
    (a failed sensor, not a drop-out) the output is NaN until a good reading arrives.
    """

    def __init__(
        self,
        min_mm: float = 20.0,
        max_mm: float = 400.0,
        max_jump_mm: float = 15.0,
        window: int = 5,
        relock: int = 5,
        max_hold: int = 20,
    ) -> None:
        if not 0 <= min_mm < max_mm:
            raise ValueError(f"min_mm, max_mm = {min_mm}, {max_mm} is not allowed: 0 <= min < max")
        if max_jump_mm <= 0 or window < 1 or relock < 2 or max_hold < 0:
            raise ValueError(
                f"max_jump_mm = {max_jump_mm}, window = {window}, relock = {relock}, "
                f"max_hold = {max_hold} is not allowed: max_jump_mm > 0, window >= 1, "
                "relock >= 2, max_hold >= 0"
            )
        self.max_hold = max_hold
        self._held = 0
        self.min_mm, self.max_mm, self.max_jump_mm = float(min_mm), float(max_mm), max_jump_mm
        self.good: deque[float] = deque(maxlen=window)
        self.pending: list[float] = []
        self.relock = relock
        self.rejected = 0
        self.accepted = 0

    def _median(self) -> float:
        s = sorted(self.good)
        n = len(s)
        return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])

    def update(self, distance_mm: float) -> float:
        d = float(distance_mm)
        in_range = math.isfinite(d) and self.min_mm <= d <= self.max_mm
        if in_range and (not self.good or abs(d - self._median()) <= self.max_jump_mm):
            self.good.append(d)
            self.pending.clear()
            self.accepted += 1
            self._held = 0
            return d
        self.rejected += 1
        self._held += 1
        if in_range:
            if self.pending and abs(d - self.pending[-1]) > self.max_jump_mm:
                self.pending.clear()
            self.pending.append(d)
            if len(self.pending) >= self.relock:
                self.good.clear()
                self.good.extend(self.pending)
                self.pending.clear()
                self._held = 0
                return d
        if not self.good or self._held > self.max_hold:
            return math.nan
        return self.good[-1]
