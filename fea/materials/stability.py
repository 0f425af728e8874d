"""Drucker stability check of an incompressible Yeoh material over a stretch range.

Two criteria, evaluated along the three homogeneous test paths of
:mod:`fea.materials.homogeneous` (uniaxial, equibiaxial, pure shear) for every stretch in
``[stretch_min, stretch_max]`` (tension for ``l > 1``, compression for ``l < 1``):

``tangent``
    the nominal stress rises with the stretch, ``dP/dl > 0`` (no load maximum along the path).

``drucker``
    the incremental work is positive for the full 3D tangent, the check Abaqus applies to
    hyperelastic fits: ``d(tau) : d(eps) > 0`` for every isochoric increment of the logarithmic
    strain ``eps`` (``tr d(eps) = 0``), ``tau`` the Kirchhoff stress. For an isotropic
    ``W(I1)`` in the principal frame (``tau_i = 2 l_i^2 W1 - p``) the normal block is::

        D_ij = d tau_i / d eps_j = 4 W1 l_i^2 delta_ij + 4 W11 l_i^2 l_j^2

    (the pressure ``p`` does no work on an isochoric increment), and the shear block, from
    ``(tau_i - tau_j) / (eps_i - eps_j) = 2 W1 (l_i^2 - l_j^2) / ln(l_i / l_j)``, is positive
    iff ``W1 > 0``. So the criterion is: ``W1 > 0`` and ``D`` positive definite on the plane
    ``sum d(eps_i) = 0``. Along the uniaxial direction ``d(eps) = (1, -1/2, -1/2)`` the quadratic
    form equals ``d sigma / d ln l`` of the uniaxial Cauchy stress (a test checks this).

The first unstable stretch reported per mode and criterion is the one nearest to ``l = 1``
on each side (tension, compression), located on a grid and refined by bisection.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fea.materials.homogeneous import (
    MODES,
    energy_derivatives,
    nominal_tangent,
    principal_stretches,
)

CRITERIA = ("tangent", "drucker")

#: Basis of the isochoric plane ``sum d(eps_i) = 0`` (columns).
_ISOCHORIC = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])


def drucker_margin(
    mode: str, stretch: ArrayLike, c10: float, c20: float = 0.0, c30: float = 0.0
) -> NDArray[np.float64]:
    """Smallest stiffness of the 3D incremental work ``d tau : d eps`` (MPa) along ``mode``.

    The minimum of ``W1`` (scaled as the shear block at equal stretches, ``4 W1 l_max^2``) and
    the smallest eigenvalue of ``D`` on the isochoric plane, normalised by ``T^T T``; positive
    means Drucker stable. Only its sign and zero crossing matter.
    """
    lam = principal_stretches(mode, stretch)
    sq = lam**2
    w1, w11 = energy_derivatives(np.sum(sq, axis=-1), c10, c20, c30)
    D = 4.0 * w1[..., None, None] * (sq[..., :, None] * np.eye(3)) + 4.0 * w11[..., None, None] * (
        sq[..., :, None] * sq[..., None, :]
    )
    Q = np.einsum("ia,...ij,jb->...ab", _ISOCHORIC, D, _ISOCHORIC)
    # Generalised eigenproblem Q v = mu (T^T T) v, so mu is a stiffness in MPa.
    gram = _ISOCHORIC.T @ _ISOCHORIC
    L = np.linalg.cholesky(gram)
    Linv = np.linalg.inv(L)
    sym = Linv @ Q @ Linv.T
    normal = np.linalg.eigvalsh(sym)[..., 0]
    shear = 4.0 * w1 * np.max(sq, axis=-1)
    return np.minimum(normal, shear)


def _margin_function(
    criterion: str, mode: str, c10: float, c20: float, c30: float
) -> Callable[[ArrayLike], NDArray[np.float64]]:
    if criterion == "tangent":
        return lambda lam: nominal_tangent(mode, lam, c10, c20, c30)
    return lambda lam: drucker_margin(mode, lam, c10, c20, c30)


@dataclass(frozen=True)
class UnstablePoint:
    """Where a criterion first fails along a mode (the stretch nearest to 1 on one side)."""

    mode: str
    criterion: str
    stretch: float
    side: str  # "tension" or "compression"

    def describe(self) -> str:
        return (
            f"{self.criterion} criterion fails in {self.mode} {self.side} "
            f"at stretch {self.stretch:.6g}"
        )


@dataclass(frozen=True)
class StabilityReport:
    """Outcome of :func:`check_stability`: stable over the range, or the first failures."""

    stretch_min: float
    stretch_max: float
    unstable: tuple[UnstablePoint, ...]
    name: str = "material"

    @property
    def stable(self) -> bool:
        return not self.unstable

    def first_unstable(self, mode: str, criterion: str = "drucker") -> float | None:
        """The failing stretch nearest to 1 (either side) for ``mode``/``criterion``, or None."""
        hits = [u.stretch for u in self.unstable if u.mode == mode and u.criterion == criterion]
        return min(hits, key=lambda s: abs(math.log(s)), default=None)

    def raise_if_unstable(self, criterion: str = "drucker") -> None:
        """Raise a ValueError naming the material, mode and stretch of the first failure."""
        hits = [u for u in self.unstable if u.criterion == criterion]
        if hits:
            worst = min(hits, key=lambda u: abs(math.log(u.stretch)))
            raise ValueError(
                f"material = {self.name!r} is not allowed over stretch "
                f"[{self.stretch_min:g}, {self.stretch_max:g}]: {worst.describe()}"
            )

    def as_dict(self) -> dict:
        return {
            "stable": self.stable,
            "stretch_range": [self.stretch_min, self.stretch_max],
            "unstable": [
                {"mode": u.mode, "criterion": u.criterion, "side": u.side, "stretch": u.stretch}
                for u in self.unstable
            ],
        }


def _check_range(stretch_min: float, stretch_max: float) -> None:
    for name, value in (("stretch_min", stretch_min), ("stretch_max", stretch_max)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} = {value!r} is not allowed: must be a finite number > 0")
    if not stretch_min < stretch_max:
        raise ValueError(
            f"stretch_min = {stretch_min!r} is not allowed: must be < stretch_max = {stretch_max!r}"
        )


def _first_failure(
    margin: Callable[[ArrayLike], NDArray[np.float64]], start: float, end: float, points: int
) -> float | None:
    """First stretch from ``start`` towards ``end`` where ``margin <= 0``, refined by bisection."""
    grid = np.exp(np.linspace(math.log(start), math.log(end), points))
    values = margin(grid)
    bad = np.nonzero(values <= 0.0)[0]
    if bad.size == 0:
        return None
    i = int(bad[0])
    if i == 0:
        return float(grid[0])
    good, fail = float(grid[i - 1]), float(grid[i])
    for _ in range(60):
        mid = math.sqrt(good * fail)
        if margin(np.array([mid]))[0] <= 0.0:
            fail = mid
        else:
            good = mid
    return fail


def check_stability(
    c10: float,
    c20: float = 0.0,
    c30: float = 0.0,
    stretch_min: float = 0.5,
    stretch_max: float = 3.0,
    points: int = 2001,
    name: str = "material",
) -> StabilityReport:
    """Check the ``tangent`` and ``drucker`` criteria for all modes over the stretch range.

    Args:
        c10, c20, c30: Yeoh coefficients (MPa).
        stretch_min, stretch_max: the loading-direction stretch range (-), ``0 < min < max``;
            the range need not contain 1 (then only the side it lies on is scanned, from the
            end nearest to 1).
        points: grid points per side before bisection (>= 10).
        name: the material's label, used in error messages.
    """
    _check_range(stretch_min, stretch_max)
    if not (isinstance(points, int) and points >= 10):
        raise ValueError(f"points = {points!r} is not allowed: an integer >= 10")
    sides = []
    if stretch_max > 1.0:
        sides.append(("tension", max(stretch_min, 1.0), stretch_max))
    if stretch_min < 1.0:
        sides.append(("compression", min(stretch_max, 1.0), stretch_min))
    found = []
    for mode in MODES:
        for criterion in CRITERIA:
            margin = _margin_function(criterion, mode, c10, c20, c30)
            for side, start, end in sides:
                hit = _first_failure(margin, start, end, points)
                if hit is not None:
                    found.append(UnstablePoint(mode, criterion, hit, side))
    return StabilityReport(float(stretch_min), float(stretch_max), tuple(found), name)
