"""Experiment protocols of the paper's section VI, as plans executed by a run engine.

Kept apart in the Bluesky manner: a *plan* (:mod:`.plans`) is a plain list of set-points
with dwell times, built and validated before anything is connected; the *device* is the
``hardware.host.Rig``; the *engine* (:mod:`.engine`) executes a plan on a device, records
into the run database, shows progress and live status, and resumes an interrupted run
from its last completed point (:mod:`.runner` wires the three together).

Group numbers at the user's edge are the paper's FAE groups 1, 2, 3; group ``g`` is
device channel ``g - 1``.
"""

from hardware.protocols.plans import PROTOCOLS, PlanParameters, PlanPoint, build_plan

__all__ = ["PROTOCOLS", "PlanParameters", "PlanPoint", "build_plan"]
