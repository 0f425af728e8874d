"""Total-Lagrangian hyperelastic FEA on scikit-fem: Yeoh silicone, mixed u/p, follower pressure.

Knows nothing of robots in its core: it reads tagged meshes (``geometry`` writes them) or
builds its own verification geometries. Units: mm, N, MPa (= N/mm^2), s.
"""

from fea.problem import (
    Analysis,
    Fixed,
    Pressure,
    Problem,
    Region,
    Rotation,
    Solution,
    StepResult,
    VolumeControl,
    enclosed_volume,
    solve,
)

__all__ = [
    "Analysis",
    "Fixed",
    "Pressure",
    "Problem",
    "Region",
    "Rotation",
    "Solution",
    "StepResult",
    "VolumeControl",
    "enclosed_volume",
    "solve",
]
