"""Total-Lagrangian hyperelastic FEA on scikit-fem: Yeoh silicone, mixed u/p, follower pressure.

Knows nothing of robots, meshers or the command line: it solves tagged meshes (``geometry``
writes them; ``fea.mesh_io`` reads them). The physics is a :class:`Problem`, the job
controls a :class:`Job`, and :func:`solve` runs one on the other. Units: mm, N, MPa, s, rad.
"""

from fea.embedded import Reinforcement
from fea.job import Job
from fea.pressure import enclosed_volume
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
)
from fea.solve import solve

__all__ = [
    "Analysis",
    "Fixed",
    "Job",
    "Pressure",
    "Problem",
    "Region",
    "Reinforcement",
    "Rotation",
    "Solution",
    "StepResult",
    "VolumeControl",
    "enclosed_volume",
    "solve",
]
