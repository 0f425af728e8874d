"""``pasoro verify``: the verification catalogue (core in :mod:`validation.verify.core`).

Groups by source: ``fea_closed_forms``, ``tangents``, ``materials``, ``model_identities``,
``rig_loop``, ``fea_vs_model``; every call into ``fea`` is in ``fea_adapter``.
"""

from validation.verify.core import Check, Measurement, Outcome, Skip, run_check, run_checks

__all__ = ["Check", "Measurement", "Outcome", "Skip", "run_check", "run_checks"]
