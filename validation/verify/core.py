"""The verification catalogue's core: a :class:`Check`, its :class:`Outcome`, and the runner.

A check measures one number against an independent reference (a closed form, finite
differences, an independent library, published data) and compares it with its tolerance. It
never prints; :func:`run_checks` reports through the package-wide progress callback
``progress(stage, done, total, info)`` and returns plain dicts for the edge to render.
"""

from __future__ import annotations

import fnmatch
import math
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Literal

#: Kinds of independent reference a check compares with ("commanded": what a rig was told
#: to do; "model": another model, for comparisons that report a difference and its range).
REFERENCES: tuple[str, ...] = ("closed form", "finite differences", "independent library",
                               "published data", "conservation law", "round trip",
                               "commanded", "model")
Level = Literal["quick", "full"]
Status = Literal["passed", "failed", "skipped", "error"]


class Skip(Exception):  # noqa: N818 (a verdict, not an error)
    """Raised by a measurement whose inputs are absent (reported as skipped, never passed)."""


@dataclass(frozen=True)
class Measurement:
    """What a check's function returns: the measured value and, optionally, details.

    value: the compared number (same unit as the check's tolerance).
    valid_range: where the comparison holds (e.g. "0-40 kPa"), for checks that state one.
    details: extra numbers worth reporting (JSON-ready).
    """

    value: float
    valid_range: str = ""
    details: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Check:
    """One entry of the catalogue.

    name: dotted, ``group.case.quantity`` (``--only`` globs match it).
    verifies: what is verified, in a sentence.
    reference: the kind of independent reference (:data:`REFERENCES`).
    tolerance: the largest allowed ``value`` (with ``compare="<="``) or the smallest
        (``">="``), in ``unit``.
    measure: computes the :class:`Measurement`; may raise :class:`Skip`.
    level: ``"quick"`` runs in both modes, ``"full"`` only with ``--full``.
    """

    name: str
    verifies: str
    reference: str
    tolerance: float
    measure: Callable[[], Measurement]
    unit: str = ""
    compare: Literal["<=", ">="] = "<="
    level: Level = "quick"

    def __post_init__(self) -> None:
        if self.reference not in REFERENCES:
            raise ValueError(f"reference = {self.reference!r} is not allowed: one of "
                             f"{REFERENCES}")
        if not math.isfinite(self.tolerance):
            raise ValueError(f"tolerance = {self.tolerance!r} is not allowed: must be finite")

    def accepts(self, value: float) -> bool:
        """Whether ``value`` is within tolerance (NaN never is)."""
        if not math.isfinite(value):
            return False
        return value <= self.tolerance if self.compare == "<=" else value >= self.tolerance


@dataclass(frozen=True)
class Outcome:
    """A check's result: its description, the measured value, and the verdict."""

    check: Check
    status: Status
    value: float | None
    wall_s: float
    valid_range: str = ""
    details: dict = field(default_factory=dict)
    message: str = ""

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def as_dict(self) -> dict:
        """JSON-ready row (``passed`` is False for skipped and errored checks)."""
        c = self.check
        row = {
            "name": c.name, "verifies": c.verifies, "reference": c.reference,
            "tolerance": c.tolerance, "compare": c.compare, "unit": c.unit,
            "value": self.value, "passed": self.passed, "status": self.status,
            "level": c.level, "wall_s": self.wall_s,
        }
        if self.valid_range:
            row["valid_range"] = self.valid_range
        if self.details:
            row["details"] = self.details
        if self.message:
            row["message"] = self.message
        return row


def run_check(check: Check) -> Outcome:
    """Measure ``check`` and judge it; an exception is an ``error`` outcome with its reason."""
    start = time.perf_counter()
    try:
        m = check.measure()
    except Skip as why:
        return Outcome(check, "skipped", None, time.perf_counter() - start, message=str(why))
    except Exception as exc:  # a check that cannot run is reported, the catalogue goes on
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return Outcome(check, "error", None, time.perf_counter() - start,
                       message=f"{type(exc).__name__}: {exc} ({where.filename}:{where.lineno})")
    value = float(m.value)
    status: Status = "passed" if check.accepts(value) else "failed"
    return Outcome(check, status, value, time.perf_counter() - start, m.valid_range,
                   dict(m.details))


def select(checks: Iterable[Check], level: Level = "quick",
           only: Sequence[str] | None = None) -> list[Check]:
    """The checks of ``level`` (``full`` includes ``quick``) whose name matches any glob."""
    chosen = [c for c in checks if level == "full" or c.level == "quick"]
    if only:
        chosen = [c for c in chosen if any(fnmatch.fnmatchcase(c.name, p) for p in only)]
    return chosen


def run_checks(checks: Sequence[Check],
               progress: Callable[..., None] | None = None) -> dict:
    """Run ``checks`` in order; the summary the command prints (``checks``, counts, wall_s)."""
    names = [c.name for c in checks]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"check names must be unique: {duplicated}")
    start = time.perf_counter()
    outcomes = []
    for k, check in enumerate(checks):
        if progress is not None:
            progress("verify", k, len(checks), check.name)
        outcomes.append(run_check(check))
    if progress is not None:
        progress("verify", len(checks), len(checks), "done")
    rows = [o.as_dict() for o in outcomes]
    count = {s: sum(o.status == s for o in outcomes) for s in ("passed", "failed", "skipped",
                                                                "error")}
    return {
        "checks": rows,
        "total": len(rows),
        "passed": count["passed"],
        "failed": count["failed"] + count["error"],
        "skipped": count["skipped"],
        "errors": count["error"],
        "wall_s": time.perf_counter() - start,
    }
