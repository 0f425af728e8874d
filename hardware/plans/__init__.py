"""Experiment protocols of the paper's section VI, as plans executed by a run engine.

Kept apart in the Bluesky manner: a *plan* (:mod:`.plans`) is a plain list of set-points
with dwell times, built and validated before anything is connected; the *device* is the
``hardware.host.Rig``; the *engine* (:mod:`.engine`) executes a plan on a device and emits
the run's documents (start, descriptor, event, stop: :mod:`.documents`), to which the
recorder subscribes; it reports progress through a callback and resumes an interrupted run
from its last completed point (:mod:`.runner` wires them together).

Group numbers at the user's edge are the paper's FAE groups 1, 2, 3; group ``g`` is
device channel ``g - 1``.
"""

from hardware.plans.plans import PROTOCOLS, PlanParameters, PlanPoint, build_plan

__all__ = ["PROTOCOLS", "PlanParameters", "PlanPoint", "build_plan"]
