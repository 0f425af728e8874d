"""Clocks for the simulated HAL: a virtual one for tests, the monotonic one for serving."""

from __future__ import annotations

import time


class VirtualClock:
    """Time that moves only when told to (deterministic tests). Microseconds, integer."""

    def __init__(self, start_us: int = 0) -> None:
        self._now_us = int(start_us)

    def now_us(self) -> int:
        return self._now_us

    def advance_us(self, delta_us: int) -> None:
        if delta_us < 0:
            raise ValueError(f"delta_us = {delta_us} is not allowed: time only moves forward")
        self._now_us += int(delta_us)


class MonotonicClock:
    """Wall-clock time (``time.monotonic_ns``) in integer microseconds since creation."""

    def __init__(self) -> None:
        self._t0 = time.monotonic_ns()

    def now_us(self) -> int:
        return (time.monotonic_ns() - self._t0) // 1000
