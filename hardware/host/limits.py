"""Host-side safety limit: refuse set-points above the configured maximum, before sending."""

from __future__ import annotations

import math
from collections.abc import Sequence


def check_setpoints(targets_kpa: Sequence[float], max_kpa: float) -> tuple[float, float, float]:
    """Validated set-points (kPa) of channels 0-2; ``ValueError`` names channel, value, limit.

    The host never clamps silently: a set-point outside ``[0, max_kpa]`` is an error. The
    firmware clamps and latches again (defence in depth, PROTOCOL.md section 4).
    """
    if len(targets_kpa) != 3:
        raise ValueError(f"set-point count = {len(targets_kpa)} is not allowed: need 3 channels")
    out = []
    for channel, value in enumerate(targets_kpa):
        v = float(value)
        if not math.isfinite(v) or v < 0.0 or v > max_kpa:
            raise ValueError(
                f"set-point of channel {channel} = {value} kPa is not allowed: "
                f"0 to {max_kpa:g} kPa (the configured maximum)"
            )
        out.append(v)
    return (out[0], out[1], out[2])
