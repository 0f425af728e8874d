"""Automatic stabilization of unstable load steps: viscous pseudo-forces, as Abaqus'
``*STATIC, STABILIZE``.

A load step that a fold buckling through (a snap, a wrinkle) stops is retried with a viscous
force on the free displacement dofs,

    f_v = c M (u - u_n) / dt,        K -> K + (c / dt) M,

with ``M`` the unit-density lumped mass (``M_aa = integral phi_a . phi_a dV``, mm^3), ``u_n``
the last converged state and ``dt`` the step's load-factor increment. ``c`` is set once, from
the first converged step, so that the energy the force would have dissipated in it,
``c du^T M du / dt``, is ``fraction`` of that step's work ``|du . f_int|`` (Abaqus' default
fraction is 2e-4). The tangent gains a positive diagonal where the structure's has a zero or
negative eigenvalue, so Newton converges through the instability.

A converged stabilized state carries the viscous force, so it is then polished: a few
Newton iterations without it from that state. A polished step is an exact equilibrium; an
unpolished one is kept with its viscous force and dissipated energy reported beside the
step's work, as Abaqus reports ALLSD against ALLIE.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import skfem
from skfem.helpers import dot

#: Newton iterations of the undamped polish of a stabilized state.
POLISH_ITERATIONS = 8


def lumped_mass(basis_u: skfem.CellBasis) -> np.ndarray:
    """``integral phi_a . phi_a dV`` per displacement dof (mm^3): the diagonal of the
    unit-density consistent mass matrix, positive for P2 elements (row sums are not)."""

    @skfem.LinearForm
    def diagonal(v, w):
        return dot(v, v)

    return np.asarray(diagonal.assemble(basis_u))


@dataclass
class Stabilization:
    """Viscous pseudo-forces ``f_v = c m (x - x_n) / dt`` on the dofs where ``mass`` > 0."""

    mass: np.ndarray  # (n,) lumped mass (mm^3), zero off the free displacement dofs
    fraction: float  # dissipated energy / step work of the first step
    c: float = 0.0  # N / mm^4 per unit load factor; set by calibrate(), raised by the solver
    c0: float = 0.0  # the calibrated value
    x_n: np.ndarray | None = None
    dt: float = 1.0

    @property
    def active(self) -> bool:
        return self.x_n is not None

    @property
    def ready(self) -> bool:
        return self.c > 0.0

    def calibrate(self, dx: np.ndarray, work: float, dt: float) -> None:
        """Set ``c`` from the first converged step (increment ``dx``, work N*mm, ``dt``)."""
        viscous = float(self.mass @ (dx * dx)) / dt
        if viscous > 0.0 and work > 0.0:
            self.c = self.c0 = self.fraction * work / viscous

    def start(self, x_n: np.ndarray, dt: float) -> None:
        self.x_n, self.dt = x_n.copy(), dt

    def stop(self) -> None:
        self.x_n = None

    def diagonal(self) -> np.ndarray:
        """(c / dt) m: the tangent's added diagonal (N/mm)."""
        return (self.c / self.dt) * self.mass

    def force(self, x: np.ndarray) -> np.ndarray:
        """f_v (N) at state x; zero when not active."""
        if self.x_n is None:
            return np.zeros_like(self.mass)
        return self.diagonal() * (x - self.x_n)

    def dissipated(self, x: np.ndarray) -> float:
        """f_v . (x - x_n) (N*mm): the energy the viscous force took in the step."""
        return float(self.force(x) @ (x - self.x_n)) if self.x_n is not None else 0.0


def add_diagonal(A, d: np.ndarray, positions: np.ndarray, rows: np.ndarray):
    """``A + diag(d)`` on A's own structure (the same ``indptr`` object, so a direct solver
    keeps its analysis); ``positions``/``rows`` from :func:`diagonal_positions`."""
    import scipy.sparse as sp

    data = A.data.copy()
    data[positions] += d[rows]
    m = sp.csr_matrix((data, A.indices, A.indptr), shape=A.shape)
    m.has_sorted_indices = True
    return m


def diagonal_positions(A) -> tuple[np.ndarray, np.ndarray]:
    """(positions in ``A.data``, their rows) of A's stored diagonal entries."""
    rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
    positions = np.flatnonzero(A.indices == rows)
    return positions, rows[positions]
