"""The physics of a solve as data: region, materials, supports, loads, formulation.

No behaviour lives here (``fea.solve`` solves, ``fea.job`` holds the job controls: load
steps, tolerances, linear solver, output), so every solver module may import these types
without a cycle. Units: mm, N, MPa (= N/mm^2), rad. Loads and prescribed displacements are
ramped linearly with a load factor from 0 to 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from fea.contact import Contact
from fea.embedded import Reinforcement
from fea.load_path import LoadPath
from fea.materials import Material
from fea.rigid_body import RigidBody

if TYPE_CHECKING:  # scikit-fem is imported by the solver itself, so `import fea` stays fast
    import skfem

    from fea.job import Job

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
    # lower-dimensional groups not meshed in the host (embedded wires, fea.embedded):
    # name -> (points (dim, m), line cells (k, 2 | 3)), and name -> points (dim, n)
    lines: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    points: dict[str, np.ndarray] = field(default_factory=dict)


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
    path: LoadPath | None = None  # (load factor, fraction) knots (fea.load_path); None: linear


@dataclass
class VolumeControl:
    """Prescribe the cavity volume enclosed by ``boundary`` (ramped from the undeformed volume
    V0 to ``target_volume_mm3``, or to ``target_volume_ratio * V0``: give one); the cavity
    pressure becomes an unknown (so an inflation can pass a pressure maximum)."""

    boundary: str
    target_volume_mm3: float | None = None
    target_volume_ratio: float | None = None


@dataclass
class Problem:
    """What is solved: the physics and its discretisation, no job controls (``fea.job.Job``)."""

    region: Region
    materials: dict[str, Material]  # subdomain name -> material; "*" means all elements
    constraints: list[Fixed | Rotation] = field(default_factory=list)
    loads: list[Pressure] = field(default_factory=list)
    volume_control: VolumeControl | None = None
    reinforcements: list[Reinforcement] = field(default_factory=list)  # embedded wires
    # auto: mixed if any material is incompressible
    formulation: Literal["auto", "mixed", "displacement"] = "auto"
    # cell quadrature intorder (None: 2 for tets = 4 points, 4 for triangles); tets with
    # curved interior edges pass the patch test exactly only with >= 3 (use 5: scikit-fem's
    # 3 and 4 rules have negative weights)
    quadrature_order: int | None = None
    rigid_bodies: list[RigidBody] = field(default_factory=list)  # fea.rigid_body
    contacts: list[Contact] = field(default_factory=list)  # self-contact (fea.contact)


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
    extra: dict[str, Any] = field(default_factory=dict)  # per-step data of add-ons (rigid...)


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
    job: Job | None = None  # the job controls it was solved with
