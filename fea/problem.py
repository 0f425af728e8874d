"""The solver's public API: problem definition dataclasses, ``solve`` and ``enclosed_volume``.

This module is the contract between the solver core and the case files (``fea.case`` /
``fea.run``). Units: mm, N, MPa (= N/mm^2). Loads and prescribed displacements are ramped
linearly with a load factor from 0 to 1 (see ``fea.newton`` for the load stepping).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from fea.materials import Material
from fea.rigid_body import RigidBody

if TYPE_CHECKING:  # scikit-fem is imported by the solver itself, so `import fea` stays fast
    import skfem

Analysis = Literal["3d", "plane_strain", "axisymmetric"]


@dataclass
class Region:
    """A tagged mesh as the solver sees it.

    mesh: ``skfem.MeshTri2`` / ``MeshTet2`` (quadratic geometry, preferred) or ``MeshTri`` /
    ``MeshTet``. Axisymmetric: x = r, y = z (axis at x = 0).
    """

    mesh: skfem.Mesh
    boundaries: dict[str, np.ndarray]  # name -> facet indices (into mesh.facets)
    subdomains: dict[str, np.ndarray]  # name -> element indices
    analysis: Analysis = "3d"


@dataclass
class Fixed:
    """u_c = load_factor * value_mm on the boundary's nodes for each component c in components.

    Components: 0 = x/r, 1 = y/z, 2 = z. Symmetry plane x = 0: ``Fixed("x0", (0,))``.
    """

    boundary: str
    components: tuple[int, ...]
    value_mm: float = 0.0


@dataclass
class Rotation:
    """Rigid rotation of a face about an axis through a point, angle ramped with the load factor.

    Used to hold a platform at a bending angle and read the reaction. All three displacement
    components of the boundary's nodes are prescribed: u = (R(t*angle) - I)(X - point).
    """

    boundary: str
    axis: tuple[float, float, float]
    point_mm: tuple[float, float, float]
    angle_rad: float


@dataclass
class Pressure:
    """Follower pressure on the deformed surface of ``boundary`` (a cavity wall).

    Traction t = -p n da on the current configuration, with n the outward normal of the solid,
    so p > 0 inflates the cavity. ``pressure_mpa`` is the final value (scaled by the load
    factor).
    """

    boundary: str
    pressure_mpa: float


@dataclass
class VolumeControl:
    """Prescribe the cavity volume enclosed by ``boundary`` (ramped from the initial to
    ``target_volume_mm3``); the cavity pressure becomes an unknown (so an inflation can pass a
    pressure maximum)."""

    boundary: str
    target_volume_mm3: float


@dataclass
class Problem:
    region: Region
    materials: dict[str, Material]  # subdomain name -> material; "*" means all elements
    constraints: list[Fixed | Rotation] = field(default_factory=list)
    loads: list[Pressure] = field(default_factory=list)
    volume_control: VolumeControl | None = None
    # auto: mixed if any material is incompressible
    formulation: Literal["auto", "mixed", "displacement"] = "auto"
    steps: int = 10  # initial number of equal load steps
    max_newton_iterations: int = 25
    tolerance: float = 1e-8  # relative to the load's scale (||f_ext|| of the step)
    linear_solver: Literal["auto", "pardiso", "superlu"] = "auto"
    # extension of the contract: cell quadrature intorder (None: 2 for tets = 4 points, 4 for
    # triangles); tets with curved interior edges pass the patch test exactly only with >= 3
    # (use 5: scikit-fem's 3 and 4 rules have negative weights)
    quadrature_order: int | None = None
    rigid_bodies: list[RigidBody] = field(default_factory=list)  # fea.rigid_body


@dataclass
class StepResult:
    load_factor: float
    pressures_mpa: dict[str, float]  # per loaded boundary (incl. the volume-control unknown)
    newton_iterations: int
    residual_norms: list[float]  # relative, per iteration
    cavity_volumes_mm3: dict[str, float]  # enclosed volume per pressure/volume boundary
    reactions: dict[str, np.ndarray]  # per constrained boundary: force (N), moment (N*mm)
    u: np.ndarray  # displacement dofs (copy)
    p: np.ndarray | None  # pressure dofs (mixed) or None
    rigid_bodies: dict = field(default_factory=dict)  # name -> fea.rigid_body.RigidBodyState


@dataclass
class Solution:
    problem: Problem
    basis_u: skfem.CellBasis  # vector P2 basis
    basis_p: skfem.CellBasis | None  # P1 basis (mixed) or None
    steps: list[StepResult]  # converged steps only, in order
    converged: bool  # reached load factor 1
    message: str  # why it stopped (failure reason, or "converged")
    linear_solver: str  # e.g. "pardiso (symmetric indefinite)" / "superlu"
    dofs: int
    wall_s: float
    timings: dict[str, float]  # "assembly_s", "linear_solve_s", "residual_s", per whole solve
    newton_iterations_total: int


def solve(
    problem: Problem,
    *,
    progress: bool = True,
    on_step: Callable[[StepResult], None] | None = None,
) -> Solution:
    """Solve ``problem`` by Newton-Raphson with adaptive load stepping (see ``fea.newton``).

    Never raises on a failed solve: returns ``converged=False`` with ``message`` and the
    converged steps. Bad problem definitions raise ``ValueError`` before any assembly.
    """
    from fea.newton import solve_problem

    return solve_problem(problem, progress=progress, on_step=on_step)


def enclosed_volume(
    region: Region, boundary: str, u: np.ndarray | None, basis_u: skfem.CellBasis
) -> float:
    """Volume (mm^3) enclosed by a boundary surface on the deformed configuration x = X + u
    (``u=None``: undeformed), by the divergence theorem with n the solid's outward normal (so
    the cavity's outward normal is -n):

    * 3D: V = -1/3 integral x . n da, closed by symmetry planes through the origin;
    * plane strain: A = -1/2 integral x . n da (mm^2 per unit thickness), closed by symmetry
      lines through the origin;
    * axisymmetric (full 360 degrees): V = -integral pi r^2 n_r ds over the meridian, closed by
      the axis and any planes z = const.

    The closing planes contribute nothing (x . n = 0, resp. n_r = 0 or r = 0 there). Tested on
    a ball, a quarter disc and a hemisphere, and against integral J dV on deformed meshes.
    """
    from fea.pressure import cavity_volume

    return cavity_volume(region, boundary, u, basis_u)
