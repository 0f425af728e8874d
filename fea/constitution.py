"""Constitutive law: Yeoh isochoric energy plus a volumetric part, vectorized over points.

All functions take the deformation gradient ``F`` with shape ``(..., 3, 3)`` (any leading
shape, typically ``(elements, quadrature points)``; 2D analyses embed F in 3D: plane strain
``F33 = 1``, axisymmetric ``F33 = 1 + u_r / R``) and material parameters broadcastable to the
leading shape. Stress is the first Piola-Kirchhoff ``P = dW/dF`` (MPa) and the tangent
``A[..., i, J, k, L] = dP_iJ / dF_kL`` (MPa), major-symmetric.

Energy (paper section V, Yeoh ref. [29]), with ``I1bar = J^(-2/3) tr(F^T F)``::

    W = C10 (I1bar-3) + C20 (I1bar-3)^2 + C30 (I1bar-3)^3  +  U(J)

* displacement formulation: ``U(J) = K/2 (J-1)^2``;
* mixed u/p (Perturbed Lagrangian): ``U`` is replaced by ``-p (J-1) - p^2 / (2K)`` with the
  hydrostatic pressure ``p`` (positive in compression, Cauchy ``sigma = dev - p I``) as an
  independent field; stationarity in p gives ``p = -K (J-1) = -U'(J)``, and ``1/K = 0``
  enforces ``J = 1`` exactly (incompressible).

The stiff spring-coil material (``LinearElasticMaterial``) is used as a compressible
neo-Hooke solid ``W = mu/2 (I1bar-3) + K/2 (J-1)^2`` (Yeoh with C10 = mu/2, C20 = C30 = 0),
whose small-strain limit is isotropic linear elasticity with the given E and nu.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fea.materials import LinearElasticMaterial, Material, YeohMaterial


@dataclass(frozen=True)
class MaterialFields:
    """Per-element Yeoh parameters (MPa); ``inv_bulk = 1/K`` (0 for incompressible)."""

    c10: np.ndarray
    c20: np.ndarray
    c30: np.ndarray
    inv_bulk: np.ndarray

    @property
    def incompressible(self) -> np.ndarray:
        return self.inv_bulk == 0.0

    def at_points(self) -> MaterialFields:
        """View with a trailing axis so parameters broadcast over (elements, points)."""
        return MaterialFields(*(a[:, None] for a in (self.c10, self.c20, self.c30, self.inv_bulk)))


def yeoh_parameters(material: Material) -> tuple[float, float, float, float]:
    """(C10, C20, C30, 1/K) in MPa of a material; LinearElasticMaterial -> neo-Hooke."""
    if isinstance(material, YeohMaterial):
        k = material.bulk_modulus_mpa
        inv_k = 0.0 if k is None else 1.0 / k
        return material.c10_mpa, material.c20_mpa, material.c30_mpa, inv_k
    if isinstance(material, LinearElasticMaterial):
        return 0.5 * material.shear_modulus_mpa, 0.0, 0.0, 1.0 / material.bulk_modulus_mpa
    raise ValueError(
        f"materials value {material!r} is not allowed: must be a YeohMaterial or "
        "LinearElasticMaterial"
    )


def material_fields(
    materials: dict[str, Material], subdomains: dict[str, np.ndarray], n_elements: int
) -> MaterialFields:
    """Per-element parameter arrays from ``{subdomain name or "*": material}``.

    ``"*"`` covers every element not named by another key. Raises ValueError for unknown
    subdomain names, overlapping subdomains, or elements without a material.
    """
    if not materials:
        raise ValueError("materials = {} is not allowed: give at least one material ('*': ...)")
    params = np.full((4, n_elements), np.nan)
    if "*" in materials:
        params[:] = np.array(yeoh_parameters(materials["*"]))[:, None]
    assigned = np.zeros(n_elements, dtype=bool)
    for name, material in materials.items():
        if name == "*":
            continue
        if name not in subdomains:
            raise ValueError(
                f"materials key {name!r} is not allowed: not a subdomain of the region "
                f"(available: {sorted(subdomains)} or '*')"
            )
        elements = np.asarray(subdomains[name], dtype=np.int64)
        if elements.size and (elements.min() < 0 or elements.max() >= n_elements):
            raise ValueError(
                f"subdomains[{name!r}] has element indices outside 0..{n_elements - 1}"
            )
        if assigned[elements].any():
            raise ValueError(
                f"materials key {name!r} is not allowed: its subdomain overlaps another one"
            )
        assigned[elements] = True
        params[:, elements] = np.array(yeoh_parameters(material))[:, None]
    missing = np.flatnonzero(np.isnan(params[0]))
    if missing.size:
        raise ValueError(
            f"materials = {sorted(materials)} is not allowed: {missing.size} elements (first: "
            f"{missing[0]}) have no material; add a '*' entry"
        )
    return MaterialFields(*params)


def invariants(F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J = det F, H = F^-T and I1 = tr(F^T F), for F of shape (..., 3, 3).

    H = cof(F) / J from the explicit 3x3 cofactors (6x faster than ``np.linalg.inv`` on
    (elements, points) stacks; agrees to 1e-15); J <= 0 gives a non-finite or flipped H, which
    the callers reject before using it.
    """
    f = [[F[..., i, j] for j in range(3)] for i in range(3)]
    cof = np.empty_like(F)
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            cof[..., i, j] = f[i1][j1] * f[i2][j2] - f[i1][j2] * f[i2][j1]
    J = f[0][0] * cof[..., 0, 0] + f[0][1] * cof[..., 0, 1] + f[0][2] * cof[..., 0, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        H = cof / J[..., None, None]
    I1 = np.einsum("...ij,...ij->...", F, F)
    return J, H, I1


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(a ⊗ b)_iJkL = a_iJ b_kL."""
    return a[..., :, :, None, None] * b[..., None, None, :, :]


def _cross_outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(a ⊙ b)_iJkL = a_iL b_kJ (the derivative of F^-T: dH_iJ/dF_kL = -H_iL H_kJ)."""
    return a[..., :, None, None, :] * np.swapaxes(b, -1, -2)[..., None, :, :, None]


@dataclass
class Tangent:
    """dP/dF in the structured form every term of this energy has (no 81-component array):

    ``A = ff F⊗F + fh (F⊗H + H⊗F) + hh H⊗H + ii I⊠I + hxh H⊙H``

    with (I⊠I)_iJkL = d_ik d_JL and (H⊙H)_iJkL = H_iL H_kJ. Coefficients have the leading
    (point) shape; ``fea.forms.element_stiffness`` contracts each term with its own cheap
    pattern (a 2x2 quadratic form in vc(F), vc(H), a gradient Gram matrix, spatial gradients).
    """

    F: np.ndarray
    H: np.ndarray
    ff: np.ndarray
    fh: np.ndarray
    hh: np.ndarray
    ii: np.ndarray
    hxh: np.ndarray

    def full(self) -> np.ndarray:
        """The 4th-order tensor A[..., i, J, k, L] (for tests and small problems)."""
        c = lambda a: np.asarray(a)[..., None, None, None, None]  # noqa: E731
        eye = np.eye(3)
        ii = np.einsum("ik,JL->iJkL", eye, eye)
        F, H = self.F, self.H
        return (
            c(self.ff) * _outer(F, F)
            + c(self.fh) * (_outer(F, H) + _outer(H, F))
            + c(self.hh) * _outer(H, H)
            + c(self.ii) * ii
            + c(self.hxh) * _cross_outer(H, H)
        )

    def add(self, hh: np.ndarray, hxh: np.ndarray) -> Tangent:
        """A copy with extra H⊗H and H⊙H coefficients (volumetric / pressure terms)."""
        return Tangent(self.F, self.H, self.ff, self.fh, self.hh + hh, self.ii, self.hxh + hxh)


def yeoh_isochoric(
    F: np.ndarray,
    c10: np.ndarray | float,
    c20: np.ndarray | float,
    c30: np.ndarray | float,
    tangent: bool = True,
    kinematics: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, Tangent | None]:
    """Isochoric Yeoh energy W (MPa), stress P and tangent (or None).

    dI1bar/dF = D = J^-2/3 (2F - 2/3 I1 H); d2I1bar/dF2 = J^-2/3 [2 I⊠I - 4/3 (F⊗H + H⊗F)
    + 4/9 I1 H⊗H + 2/3 I1 H⊙H]; A = W'' D⊗D + W' d2I1bar/dF2, where D⊗D = a^2 F⊗F +
    ab (F⊗H + H⊗F) + b^2 H⊗H with D = a F + b H.
    """
    J, H, I1 = invariants(F) if kinematics is None else kinematics
    jm23 = np.cbrt(J) ** -2
    x = jm23 * I1 - 3.0
    W = (c10 + (c20 + c30 * x) * x) * x
    W1 = c10 + (2.0 * c20 + 3.0 * c30 * x) * x
    D = jm23[..., None, None] * (2.0 * F - (2.0 / 3.0) * I1[..., None, None] * H)
    P = np.asarray(W1)[..., None, None] * D
    if not tangent:
        return W, P, None
    W11 = 2.0 * c20 + 6.0 * c30 * x
    s = W1 * jm23
    a, b = 2.0 * jm23, -(2.0 / 3.0) * I1 * jm23  # D = a F + b H
    return W, P, Tangent(
        F, H, W11 * a * a, W11 * a * b - (4.0 / 3.0) * s,
        W11 * b * b + (4.0 / 9.0) * I1 * s, 2.0 * s, (2.0 / 3.0) * I1 * s,
    )


def volumetric_penalty(
    F: np.ndarray,
    bulk: np.ndarray | float,
    kinematics: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """U = K/2 (J-1)^2 (MPa), P = K (J-1) J H, and the tangent's (hh, hxh) coefficients.

    dP/dF = K (2J-1) J H⊗H - K (J-1) J H⊙H.
    """
    J, H, _ = invariants(F) if kinematics is None else kinematics
    dU = bulk * (J - 1.0)
    U = 0.5 * dU * (J - 1.0)
    P = (dU * J)[..., None, None] * H
    return U, P, ((bulk * J + dU) * J, -dU * J)


def pressure_coupling(
    F: np.ndarray,
    p: np.ndarray,
    kinematics: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray], np.ndarray]:
    """Mixed-formulation terms of the energy ``-p (J-1)``.

    Returns (J, P = -p J H, (hh, hxh) of dP/dF = -p J (H⊗H - H⊙H) at fixed p, dP/dp = -J H).
    """
    J, H, _ = invariants(F) if kinematics is None else kinematics
    JH = J[..., None, None] * H
    P = -p[..., None, None] * JH
    return J, P, (-p * J, p * J), -JH


def small_strain_moduli(material: Material) -> tuple[float, float]:
    """Small-strain (shear modulus mu0 = 2 C10, bulk modulus K or inf) in MPa."""
    c10, _, _, inv_k = yeoh_parameters(material)
    return 2.0 * c10, (math.inf if inv_k == 0.0 else 1.0 / inv_k)
