"""Closed-form homogeneous deformations of an incompressible Yeoh solid.

Strain energy (paper section V, ref. [29]; incompressible so ``I1bar = I1``)::

    W(I1) = C10 (I1 - 3) + C20 (I1 - 3)^2 + C30 (I1 - 3)^3
    W1 = dW/dI1 = C10 + 2 C20 (I1 - 3) + 3 C30 (I1 - 3)^2

Three standard test modes, each a path of principal stretches ``(l1, l2, l3)`` with
``l1 l2 l3 = 1`` parametrised by the stretch ``l`` in the loading direction:

=============  ======================  =================  ==========================
mode           principal stretches     I1                 nominal stress P(l)
=============  ======================  =================  ==========================
uniaxial       (l, l^-1/2, l^-1/2)     l^2 + 2/l          2 (l - l^-2) W1
equibiaxial    (l, l, l^-2)            2 l^2 + l^-4       2 (l - l^-5) W1
pure_shear     (l, 1, 1/l)             l^2 + 1 + l^-2     2 (l - l^-3) W1
=============  ======================  =================  ==========================

``P`` is the first Piola (nominal, engineering) stress: force per undeformed area, in the
loading direction, with the other loaded faces traction free (uniaxial, pure shear: the
``l2 = 1`` direction carries a stress that does no work). Derivation: the work per reference
volume along the path is ``dW = n P dl`` with ``n`` loaded directions (1, 2, 1), so
``P = (1/n) dW/dl = (1/n) W1 dI1/dl``; e.g. equibiaxial ``dI1/dl = 4 (l - l^-5)`` and ``n = 2``.
Small-strain limits (``l = 1 + e``): ``P = 6 C10 e`` (uniaxial, so Young's modulus ``E = 6 C10
= 3 mu0``), ``12 C10 e`` (equibiaxial, ``E/(1-nu) = 2E``), ``8 C10 e`` (pure shear,
``E/(1-nu^2) = 4E/3``), all with ``nu = 1/2``.

Every function is vectorised over ``stretch``; stresses are in MPa when the coefficients are.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: The test modes, with the exponent ``m`` of the nominal stress factor ``2 (l - l^-m)`` and
#: the number of loaded directions ``n`` that share the work (``dW/dl = n P``).
MODES: dict[str, tuple[int, int]] = {
    "uniaxial": (2, 1),
    "equibiaxial": (5, 2),
    "pure_shear": (3, 1),
}

#: Yeoh orders supported: 1 (neo-Hooke), 2 (the paper's model), 3.
ORDERS = (1, 2, 3)


def check_mode(mode: str, name: str = "mode") -> str:
    """Return ``mode`` if it is one of :data:`MODES`, else raise a ValueError naming ``name``."""
    if mode not in MODES:
        raise ValueError(f"{name} = {mode!r} is not allowed: one of {', '.join(MODES)}")
    return mode


def _stretch_array(stretch: ArrayLike) -> NDArray[np.float64]:
    lam = np.asarray(stretch, dtype=float)
    if not np.all(np.isfinite(lam)) or np.any(lam <= 0.0):
        bad = lam[~(np.isfinite(lam) & (lam > 0.0))].ravel()[0]
        raise ValueError(f"stretch = {float(bad)!r} is not allowed: must be finite and > 0")
    return lam


def principal_stretches(mode: str, stretch: ArrayLike) -> NDArray[np.float64]:
    """Principal stretches ``(..., 3)`` of the isochoric path ``mode`` at ``stretch``."""
    check_mode(mode)
    lam = _stretch_array(stretch)
    one = np.ones_like(lam)
    if mode == "uniaxial":
        cols = (lam, lam**-0.5, lam**-0.5)
    elif mode == "equibiaxial":
        cols = (lam, lam, lam**-2.0)
    else:
        cols = (lam, one, 1.0 / lam)
    return np.stack(cols, axis=-1)


def first_invariant(mode: str, stretch: ArrayLike) -> NDArray[np.float64]:
    """``I1 = sum of squared principal stretches`` along the path ``mode``."""
    return np.sum(principal_stretches(mode, stretch) ** 2, axis=-1)


def _coefficients(c10: float, c20: float, c30: float) -> NDArray[np.float64]:
    return np.array([c10, c20, c30], dtype=float)


def strain_energy(
    mode: str, stretch: ArrayLike, c10: float, c20: float = 0.0, c30: float = 0.0
) -> NDArray[np.float64]:
    """Yeoh strain energy density ``W`` (MPa = mJ/mm^3) along the path ``mode``."""
    x = first_invariant(mode, stretch) - 3.0
    c = _coefficients(c10, c20, c30)
    return c[0] * x + c[1] * x**2 + c[2] * x**3


def energy_derivatives(
    i1: ArrayLike, c10: float, c20: float = 0.0, c30: float = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(W1, W11)``: first and second derivatives of the Yeoh ``W`` with respect to ``I1``."""
    x = np.asarray(i1, dtype=float) - 3.0
    w1 = c10 + 2.0 * c20 * x + 3.0 * c30 * x**2
    w11 = 2.0 * c20 + 6.0 * c30 * x + 0.0 * x
    return w1, w11


def nominal_stress_basis(mode: str, stretch: ArrayLike, order: int = 3) -> NDArray[np.float64]:
    """Design matrix ``B (..., order)`` with ``P = B @ (C10, C20, C30)[:order]``.

    Column ``k`` (1-based) is ``2 (l - l^-m) k (I1 - 3)^(k-1)``: the nominal stress is linear
    in the Yeoh coefficients, which is why fitting is an ordinary linear least-squares problem.
    """
    if order not in ORDERS:
        raise ValueError(f"order = {order!r} is not allowed: one of {ORDERS}")
    check_mode(mode)
    lam = _stretch_array(stretch)
    m, _ = MODES[mode]
    factor = 2.0 * (lam - lam ** (-float(m)))
    x = first_invariant(mode, lam) - 3.0
    return np.stack([factor * k * x ** (k - 1) for k in range(1, order + 1)], axis=-1)


def nominal_stress(
    mode: str, stretch: ArrayLike, c10: float, c20: float = 0.0, c30: float = 0.0
) -> NDArray[np.float64]:
    """Nominal (first Piola, engineering) stress ``P`` (MPa) in the loading direction."""
    return nominal_stress_basis(mode, stretch, 3) @ _coefficients(c10, c20, c30)


def cauchy_stress(
    mode: str, stretch: ArrayLike, c10: float, c20: float = 0.0, c30: float = 0.0
) -> NDArray[np.float64]:
    """True (Cauchy) stress ``sigma = l P`` (MPa) in the loading direction (``J = 1``)."""
    return np.asarray(stretch, dtype=float) * nominal_stress(mode, stretch, c10, c20, c30)


def nominal_tangent(
    mode: str, stretch: ArrayLike, c10: float, c20: float = 0.0, c30: float = 0.0
) -> NDArray[np.float64]:
    """``dP/dl`` (MPa) along the path ``mode``, analytic.

    ``P = f W1`` with ``f = 2 (l - l^-m)``, so ``dP/dl = f' W1 + f W11 dI1/dl`` and
    ``dI1/dl = n f`` (``n`` loaded directions, see the module docstring).
    """
    check_mode(mode)
    lam = _stretch_array(stretch)
    m, n = MODES[mode]
    f = 2.0 * (lam - lam ** (-float(m)))
    df = 2.0 * (1.0 + m * lam ** (-float(m) - 1.0))
    w1, w11 = energy_derivatives(first_invariant(mode, lam), c10, c20, c30)
    return df * w1 + f * w11 * n * f
