"""Printed molds and wax cores for casting FAUs and FAEs (paper section VI.A).

``build_for(params, what, settings)`` builds the mold set of an FAU, an FAE or the robot's
three FAEs (one FAE set, quantity 3), see :mod:`geometry.mold.moldset` for the parts and checks.
"""

from __future__ import annotations

from geometry.mold.from_profile import fae_cast, fau_cast
from geometry.mold.moldset import MoldSet, build_mold_set, export_mold_set, render_exploded
from geometry.mold.settings import MoldSettings
from geometry.parameters import ParameterError, RobotGeometryParameters
from geometry.progress import Progress, heartbeat, quiet

#: What ``build_for`` can make a mold set for, and how many casts a full build needs.
WHAT = {"fau": 1, "fae": 1, "robot": 3}


def build_for(params: RobotGeometryParameters, what: str, settings: MoldSettings,
              progress: Progress | None = None) -> MoldSet:
    """Mold set of the FAU, the FAE, or the robot (the FAE set, three casts) of ``params``;
    ``progress("mold build", 0, 1, what)`` every second while the booleans run."""
    if what not in WHAT:
        raise ParameterError("what", what, f"one of {', '.join(WHAT)}")
    settings.validate()
    with heartbeat(progress or quiet, "mold build", 0, 1, what):
        cast = (fau_cast(params.fae.fau, settings) if what == "fau"
                else fae_cast(params.fae, settings))
        mold_set = build_mold_set(cast, settings, quantity=WHAT[what])
    (progress or quiet)("mold build", 1, 1, what)
    return mold_set


__all__ = [
    "WHAT",
    "MoldSet",
    "MoldSettings",
    "build_for",
    "build_mold_set",
    "export_mold_set",
    "render_exploded",
]
