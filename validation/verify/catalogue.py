"""The whole catalogue, grouped by source, and the one entry point the edge calls."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from validation.verify import (
    fea_closed_forms,
    fea_vs_model,
    materials,
    model_identities,
    rig_loop,
    tangents,
)
from validation.verify.core import Check, Level, run_checks, select

#: Checks added by callers (tests inject a failing one here); empty in normal use.
EXTRA: list[Check] = []


def all_checks(results_dir: str | Path | None = None) -> list[Check]:
    """Every check of every group, in report order (quick and full)."""
    return [
        *fea_closed_forms.checks(),
        *tangents.checks(),
        *materials.checks(),
        *model_identities.checks(),
        *rig_loop.checks(),
        *fea_vs_model.checks(results_dir),
        *EXTRA,
    ]


def verify(level: Level = "quick", only: list[str] | None = None,
           results_dir: str | Path | None = None,
           progress: Callable[..., None] | None = None) -> dict:
    """Run the selected checks; the summary dict (``checks``, ``passed``, ``failed``, ...)."""
    chosen = select(all_checks(results_dir), level, only)
    if not chosen:
        raise ValueError(f"only = {only!r} matches no check of level {level!r}")
    summary = run_checks(chosen, progress)
    summary["level"] = level
    return summary
