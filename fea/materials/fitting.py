"""Fit Yeoh coefficients to nominal stress data by ordinary (linear) least squares.

The incompressible Yeoh nominal stress of every homogeneous mode is linear in the
coefficients (:func:`fea.materials.homogeneous.nominal_stress_basis`)::

    P(l) = 2 (l - l^-m) [C10 + 2 C20 (I1 - 3) + 3 C30 (I1 - 3)^2]

so stacking the rows of all selected modes (uniaxial, and where present equibiaxial and pure
shear: Treloar's file has all three, fitted jointly) gives ``B c = P``, solved by
``numpy.linalg.lstsq`` (no optimiser, no starting guess, unique when ``B`` has full rank).
Rows are unweighted: the residual is in MPa, the same for every mode.

Only points with ``0 < strain <= strain_max`` (strain = ``l - 1``, engineering) are used.
``R^2 = 1 - SS_res / SS_tot`` with ``SS_tot = sum (P_i - mean P)^2`` over the points used
(the centred definition, although the model has no intercept).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fea.materials.homogeneous import MODES, ORDERS, nominal_stress, nominal_stress_basis
from fea.materials.spec import YeohMaterial
from fea.materials.testdata import TestData


@dataclass(frozen=True)
class YeohFit:
    """Result of :func:`fit_yeoh`; stresses in MPa."""

    c10_mpa: float
    c20_mpa: float
    c30_mpa: float
    order: int
    modes: tuple[str, ...]
    strain_max: float
    strain_range: tuple[float, float]  # smallest and largest strain actually used
    points: int
    points_per_mode: dict[str, int]
    r2: float
    r2_per_mode: dict[str, float]
    rmse_mpa: float
    max_abs_residual_mpa: float
    source: str
    #: Per mode: ``(stretch, data - fit)`` of the points used (MPa).
    residuals_mpa: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = field(
        default_factory=dict, repr=False, compare=False
    )

    @property
    def coefficients(self) -> tuple[float, float, float]:
        return (self.c10_mpa, self.c20_mpa, self.c30_mpa)

    def material(self, name: str = "", bulk_modulus_mpa: float | None = None) -> YeohMaterial:
        """The fitted :class:`YeohMaterial` (incompressible unless ``bulk_modulus_mpa``)."""
        return YeohMaterial(
            self.c10_mpa,
            self.c20_mpa,
            self.c30_mpa,
            bulk_modulus_mpa=bulk_modulus_mpa,
            name=name or self.source,
        )

    def as_dict(self) -> dict:
        return {
            "c10_mpa": self.c10_mpa,
            "c20_mpa": self.c20_mpa,
            "c30_mpa": self.c30_mpa,
            "order": self.order,
            "modes": list(self.modes),
            "strain_max": self.strain_max,
            "strain_range": list(self.strain_range),
            "points": self.points,
            "points_per_mode": dict(self.points_per_mode),
            "r2": self.r2,
            "r2_per_mode": dict(self.r2_per_mode),
            "rmse_mpa": self.rmse_mpa,
            "max_abs_residual_mpa": self.max_abs_residual_mpa,
            "source": self.source,
        }


def r_squared(observed: NDArray[np.float64], predicted: NDArray[np.float64]) -> float:
    """Coefficient of determination ``1 - SS_res / SS_tot`` (centred ``SS_tot``)."""
    observed = np.asarray(observed, dtype=float)
    ss_res = float(np.sum((observed - predicted) ** 2))
    ss_tot = float(np.sum((observed - observed.mean()) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0.0 else math.nan


def select_points(
    data: TestData, strain_max: float, modes: tuple[str, ...] | None = None
) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Per mode ``(stretch, nominal stress)`` with ``0 < strain <= strain_max``."""
    chosen = data.modes if modes is None else modes
    out = {}
    for mode in chosen:
        curve = data.curve(mode)
        keep = (curve.strain > 0.0) & (curve.strain <= strain_max)
        out[mode] = (curve.stretch[keep], curve.nominal_stress_mpa[keep])
    return out


def fit_yeoh(
    data: TestData,
    strain_max: float,
    order: int = 2,
    modes: tuple[str, ...] | None = None,
) -> YeohFit:
    """Fit C10, C20 (and C30 for ``order=3``; ``order=1`` is neo-Hooke) to ``data``.

    Args:
        data: test curves (:mod:`fea.materials.testdata`).
        strain_max: largest engineering strain used (-), > 0; points with
            ``0 < strain <= strain_max`` of every selected mode enter the fit.
        order: 1, 2 (the paper's second-order Yeoh) or 3.
        modes: modes to fit jointly (default: all in ``data``).

    Raises:
        ValueError: naming ``strain_max``, ``order`` or ``mode`` when the input cannot give a
            determined fit (fewer points than ``order + 1``, rank-deficient design).
    """
    if not (isinstance(strain_max, int | float) and math.isfinite(strain_max) and strain_max > 0):
        raise ValueError(f"strain_max = {strain_max!r} is not allowed: a finite number > 0")
    if order not in ORDERS:
        raise ValueError(f"order = {order!r} is not allowed: one of {ORDERS}")
    for mode in modes or ():
        if mode not in MODES:
            raise ValueError(f"mode = {mode!r} is not allowed: one of {', '.join(MODES)}")
        data.curve(mode)
    selected = select_points(data, strain_max, modes)
    n_points = sum(len(s) for s, _ in selected.values())
    if n_points < order + 1:
        smallest = min(float(np.min(c.strain[c.strain > 0], initial=np.inf)) for c in data.curves)
        raise ValueError(
            f"strain_max = {strain_max!r} is not allowed: it keeps {n_points} points of "
            f"{data.source} with 0 < strain <= strain_max, an order-{order} fit needs at least "
            f"{order + 1} (the smallest positive strain in the file is {smallest:.4g})"
        )
    B = np.vstack([nominal_stress_basis(m, s, order) for m, (s, _) in selected.items() if len(s)])
    y = np.concatenate([p for _, p in selected.values()])
    coef, _, rank, _ = np.linalg.lstsq(B, y, rcond=None)
    if rank < order:
        raise ValueError(
            f"order = {order} is not allowed for these points: the design matrix has rank {rank} "
            f"(raise strain_max = {strain_max!r} or lower the order)"
        )
    c = np.zeros(3)
    c[:order] = coef
    residual = y - B @ coef
    r2_mode, residual_mode = {}, {}
    for m, (s, p) in selected.items():
        residual_mode[m] = (s, p - nominal_stress(m, s, *c))
        if len(s) >= 2:
            r2_mode[m] = r_squared(p, nominal_stress(m, s, *c))
    strains = np.concatenate([s - 1.0 for s, _ in selected.values()])
    return YeohFit(
        c10_mpa=float(c[0]),
        c20_mpa=float(c[1]),
        c30_mpa=float(c[2]),
        order=order,
        modes=tuple(m for m, (s, _) in selected.items() if len(s)),
        strain_max=float(strain_max),
        strain_range=(float(strains.min()), float(strains.max())),
        points=int(n_points),
        points_per_mode={m: len(s) for m, (s, _) in selected.items()},
        r2=r_squared(y, B @ coef),
        r2_per_mode=r2_mode,
        rmse_mpa=float(np.sqrt(np.mean(residual**2))),
        max_abs_residual_mpa=float(np.max(np.abs(residual))),
        source=data.source,
        residuals_mpa=residual_mode,
    )


def plot_fit(fit: YeohFit, data: TestData, png: str | Path) -> Path:
    """Write a PNG of the data (all points, fitted range shaded) against the fitted curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    png = Path(png)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    colors = dict(zip(MODES, ("tab:blue", "tab:orange", "tab:green"), strict=True))
    strain_hi: dict[str, float] = {}
    for curve in data.curves:
        if curve.mode not in fit.modes:
            continue
        # Show the data a little beyond the fitted range, to see how the fit extrapolates.
        keep = curve.strain <= max(1.5 * fit.strain_max, fit.strain_range[1])
        strain_hi[curve.mode] = float(curve.strain[keep].max(initial=0.0))
        ax.plot(
            curve.strain[keep],
            curve.nominal_stress_mpa[keep],
            "o",
            ms=3,
            mfc="none",
            color=colors[curve.mode],
            label=f"{curve.mode} data",
        )
    for mode in fit.modes:
        strain = np.linspace(0.0, strain_hi[mode], 300)
        ax.plot(
            strain,
            nominal_stress(mode, 1.0 + strain, *fit.coefficients),
            "-",
            color=colors[mode],
            label=f"{mode} Yeoh fit",
        )
    ax.axvspan(0.0, fit.strain_range[1], color="0.9", zorder=0, label="fitted range")
    ax.set_xlabel("engineering strain (-)")
    ax.set_ylabel("nominal stress (MPa)")
    ax.set_title(
        f"{fit.source}: C10={fit.c10_mpa:.4g}, C20={fit.c20_mpa:.4g}, C30={fit.c30_mpa:.3g} MPa,"
        f" R²={fit.r2:.4f}",
        fontsize=8,
    )
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, format="png")  # exactly this path (no suffix appended)
    plt.close(fig)
    return png
