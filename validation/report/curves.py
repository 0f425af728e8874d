"""The report's data: curves of one quantity from the four sources, and their comparisons.

A :class:`Curve` is one source's values of one quantity (x and y in the units its
:class:`Quantity` names: the report speaks the lab's kPa, mm, degrees and N). A
:class:`Comparison` holds the metrics of one curve against a reference on the x-range where
both are defined (:func:`compare`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: The four sources of every quantity (issue 12), in legend order.
SOURCES = {
    "model_paper": "model, paper's law",
    "model_fea": "model, FEA-fitted law",
    "fea": "FEA",
    "experiment": "experiment (paper)",
    "rig": "experiment (rig run)",
    "simulated_rig": "simulated rig",
}


@dataclass
class Curve:
    """One source's values of a quantity.

    source: a key of :data:`SOURCES`.
    label: legend text (names the source and, for a family, the series).
    series: which member of a family of curves (e.g. ``"hold 10 kPa"``); ``""`` for one.
    x, y: values in the quantity's units; ``kind`` ``"line"`` or ``"points"``.
    provenance: where the numbers come from (equation, case file, run id, page of the paper).
    valid: the x-range (lo, hi) on which the source claims validity (a law's fit range).
    """

    source: str
    label: str
    x: np.ndarray
    y: np.ndarray
    provenance: str
    series: str = ""
    kind: str = "line"
    valid: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ValueError(f"source = {self.source!r} is not allowed: one of {list(SOURCES)}")
        self.x = np.asarray(self.x, dtype=float).ravel()
        self.y = np.asarray(self.y, dtype=float).ravel()
        if self.x.shape != self.y.shape or self.x.size == 0:
            raise ValueError(
                f"curve {self.label!r}: x has {self.x.size} values, y {self.y.size}; need "
                "equal, non-zero counts"
            )
        if self.valid is None:
            self.valid = (float(np.min(self.x)), float(np.max(self.x)))

    def as_dict(self) -> dict[str, Any]:
        return {"source": self.source, "label": self.label, "series": self.series,
                "kind": self.kind, "provenance": self.provenance,
                "valid_range": list(self.valid), "x": self.x.tolist(), "y": self.y.tolist()}


@dataclass
class Claim:
    """A single published number: ``value`` of the quantity at ``x`` (e.g. 60 deg)."""

    label: str
    x: float | None
    value: float
    provenance: str
    series: str = ""

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class Comparison:
    """Metrics of ``curve`` against ``reference`` on ``x_range`` (units of the quantity).

    rmse: root-mean-square difference; max_abs: largest |difference|; percent_of_range:
    rmse as a percentage of the reference's span of y on the range; points: evaluations.
    """

    quantity: str
    series: str
    reference: str
    curve: str
    x_range: tuple[float, float] | None
    rmse: float | None
    max_abs: float | None
    percent_of_range: float | None
    points: int
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        out = dict(self.__dict__)
        out["x_range"] = None if self.x_range is None else list(self.x_range)
        return out


@dataclass
class Quantity:
    """One plotted quantity: its axes, curves, published claims and why a source is missing."""

    key: str
    title: str
    x_label: str
    y_label: str
    curves: list[Curve] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    missing: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    comparisons: list[Comparison] = field(default_factory=list)

    def add(self, curve: Curve | None) -> None:
        if curve is not None:
            self.curves.append(curve)

    def as_dict(self) -> dict[str, Any]:
        return {
            "key": self.key, "title": self.title, "x_label": self.x_label,
            "y_label": self.y_label, "curves": [c.as_dict() for c in self.curves],
            "claims": [c.as_dict() for c in self.claims], "missing": dict(self.missing),
            "notes": list(self.notes), "comparisons": [c.as_dict() for c in self.comparisons],
        }


def _monotone(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted by x, duplicate x averaged (``numpy.interp`` needs increasing x)."""
    order = np.argsort(x, kind="stable")
    xs, ys = x[order], y[order]
    ux, inverse = np.unique(xs, return_inverse=True)
    uy = np.bincount(inverse, weights=ys) / np.bincount(inverse)
    return ux, uy


def compare(reference: Curve, curve: Curve, quantity: str = "", samples: int = 101) -> Comparison:
    """RMSE, max |difference| and RMSE as % of the reference's range, on the common x-range.

    The range is the overlap of both curves' data spans and validity ranges. Both curves are
    linearly interpolated at the curve's own x inside the overlap when it is a point set
    (measurements are compared where they were taken), else on ``samples`` equal steps.
    """
    xr, yr = _monotone(reference.x, reference.y)
    xc, yc = _monotone(curve.x, curve.y)
    lo = max(xr[0], xc[0], reference.valid[0], curve.valid[0])
    hi = min(xr[-1], xc[-1], reference.valid[1], curve.valid[1])
    base = Comparison(quantity, curve.series, reference.label, curve.label, None, None, None,
                      None, 0)
    if not hi >= lo:
        base.note = "no common x-range"
        return base
    if curve.kind == "points" or hi == lo:
        grid = xc[(xc >= lo - 1e-12) & (xc <= hi + 1e-12)]
    else:
        grid = np.linspace(lo, hi, samples)
    if grid.size == 0:
        base.note = "no points of the curve inside the common x-range"
        return base
    diff = np.interp(grid, xc, yc) - np.interp(grid, xr, yr)
    ref_on = np.interp(np.linspace(lo, hi, samples), xr, yr)
    span = float(np.max(ref_on) - np.min(ref_on))
    rmse = float(math.sqrt(np.mean(diff**2)))
    # a reference that is constant to round-off (theta of a one-group bend) has no range
    flat = span <= 1e-9 * max(float(np.max(np.abs(ref_on))), 1.0)
    percent = None if flat else 100.0 * rmse / span
    return Comparison(quantity, curve.series, reference.label, curve.label,
                      (float(lo), float(hi)), rmse, float(np.max(np.abs(diff))), percent,
                      int(grid.size), "reference is constant: no % of range" if flat else "")


#: Which source is the reference of a quantity's comparisons, first available wins:
#: measurements first, then the closed-form model under the paper's law.
REFERENCE_ORDER = ("rig", "experiment", "model_paper")


def comparisons(quantity: Quantity) -> list[Comparison]:
    """Every curve against its series' reference (see :data:`REFERENCE_ORDER`)."""
    out: list[Comparison] = []
    series = sorted({c.series for c in quantity.curves})
    for s in series:
        members = [c for c in quantity.curves if c.series == s]
        reference = next((c for src in REFERENCE_ORDER for c in members if c.source == src),
                         None)
        if reference is None:
            continue
        for c in members:
            if c is not reference:
                out.append(compare(reference, c, quantity.key))
    return out


def claim_comparisons(quantity: Quantity) -> list[Comparison]:
    """Each curve of a claim's series against the claim, at the claim's x (one point)."""
    out: list[Comparison] = []
    for claim in quantity.claims:
        if claim.x is None:
            continue
        for c in quantity.curves:
            if c.series != claim.series or c.source in ("experiment",):
                continue
            xc, yc = _monotone(c.x, c.y)
            lo, hi = max(xc[0], c.valid[0]), min(xc[-1], c.valid[1])
            if not lo - 1e-9 <= claim.x <= hi + 1e-9:
                out.append(Comparison(quantity.key, c.series, claim.label, c.label, None, None,
                                      None, None, 0, f"x = {claim.x:g} outside the curve"))
                continue
            d = abs(float(np.interp(claim.x, xc, yc)) - claim.value)
            out.append(Comparison(quantity.key, c.series, claim.label, c.label,
                                  (claim.x, claim.x), d, d, 100.0 * d / abs(claim.value)
                                  if claim.value else None, 1,
                                  "against a published claim (% of the claimed value)"))
    return out
