"""Post-processing of a :class:`fea.problem.Solution`: nodal fields, VTU/PVD files, JSON, PNG.

Per converged step: displacement (mm), hydrostatic pressure (MPa, positive in compression;
the mixed formulation's P1 field, or ``-K (J-1)`` for the displacement formulation), J = det F,
Cauchy stress (MPa, 9 components row-major) and von Mises stress (MPa), all as values at the
quadratic mesh's nodes (vertices + mid-edge nodes), so ParaView reads them on ``tetra10`` /
``triangle6`` cells. Stresses live at quadrature points; they reach the nodes by an L2
projection onto the continuous P2 (P1 for linear meshes) space, with a quadrature of order
2p that integrates the mass matrix exactly on straight elements (tetrahedra: order 4;
DESIGN.md's negative weights are harmless here: the projection only needs that exactness).

Files: ``step_###.vtu`` per converged step, written as the step converges (:class:`StepWriter`;
meshio, VTK quadratic cells; scikit-fem's P2 node order is VTK's, see ``fea.mesh_io``),
``results.pvd`` (ParaView time series, time = load factor, rewritten with each step),
``summary.json`` (:func:`write_summary`, atomically replaced) and ``deformed.png``
(:func:`render_png`: deformed shape colored by von Mises; matplotlib in 2D, pyvista
off-screen in 3D).

The field functions take any object with ``problem``, ``basis_u`` and ``basis_p`` (a
:class:`fea.problem.Solution`, or the writer's own view while the solve runs).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fea.problem import Problem, Solution, StepResult

#: meshio cell type of each scikit-fem mesh class name.
_CELL_TYPES = {"MeshTet2": "tetra10", "MeshTet1": "tetra", "MeshTri2": "triangle6",
               "MeshTri1": "triangle"}


@dataclass
class NodalProjector:
    """L2 projection of quadrature-point values onto the continuous scalar space of the mesh.

    Built once per solution: the scalar basis (same polynomial order as the displacement), its
    vector twin at the same quadrature points (to evaluate grad u there), and the mass matrix.
    """

    basis_s: Any
    basis_v: Any
    basis_p: Any | None
    mass: Any
    diag: np.ndarray

    @classmethod
    def for_solution(cls, solution: Solution | _View) -> NodalProjector:
        import skfem

        mesh = solution.basis_u.mesh
        vector_elem = solution.basis_u.elem
        scalar_elem = getattr(vector_elem, "elem", vector_elem)
        intorder = 2 * _order(scalar_elem)
        basis_v = skfem.CellBasis(mesh, vector_elem, intorder=intorder)
        basis_s = basis_v.with_element(scalar_elem)
        basis_p = None
        if solution.basis_p is not None:
            basis_p = basis_v.with_element(solution.basis_p.elem)

        @skfem.BilinearForm
        def mass(u, v, _):
            return u * v

        M = mass.assemble(basis_s).tocsr()
        return cls(basis_s, basis_v, basis_p, M, M.diagonal())

    def project(self, values_qp: np.ndarray) -> np.ndarray:
        """Nodal values (one per scalar DOF = mesh node) of quadrature values (elems, points)."""
        import skfem
        from scipy.sparse.linalg import LinearOperator, cg

        @skfem.LinearForm
        def load(v, w):
            return w["f"] * v

        rhs = load.assemble(self.basis_s, f=values_qp)
        precond = LinearOperator(self.mass.shape, matvec=lambda x: x / self.diag)
        x, info = cg(self.mass, rhs, rtol=1e-12, atol=0.0, maxiter=2000, M=precond)
        if info != 0:
            raise RuntimeError(f"L2 projection to nodes did not converge (cg info {info})")
        return x


def _order(elem) -> int:
    name = type(elem).__name__
    return 2 if name.endswith("P2") else 1


def cauchy_stress(
    solution: Solution, projector: NodalProjector, step: StepResult
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sigma (elems, points, 3, 3) MPa, J, hydrostatic pressure p) at quadrature points.

    sigma = P_iso F^T / J - p I, with P_iso the isochoric Yeoh stress of ``fea.constitution``
    and p (positive in compression) the mixed formulation's pressure field, or
    p = -K (J-1) = -U'(J) in the displacement formulation (U = K/2 (J-1)^2).
    """
    from fea.constitution import invariants, material_fields, yeoh_isochoric
    from fea.forms import deformation_gradient, point_data

    region = solution.problem.region
    F = deformation_gradient(point_data(projector.basis_v, region.analysis), step.u)
    kin = invariants(F)
    J = kin[0]
    mat = material_fields(
        solution.problem.materials, region.subdomains, region.mesh.t.shape[1]
    ).at_points()
    P_iso = yeoh_isochoric(F, mat.c10, mat.c20, mat.c30, tangent=False, kinematics=kin)[1]
    if step.p is not None and projector.basis_p is not None:
        p = np.asarray(projector.basis_p.interpolate(step.p))
    else:
        inv_k = np.broadcast_to(mat.inv_bulk, J.shape)
        bulk = np.divide(1.0, inv_k, out=np.zeros_like(J), where=inv_k > 0)
        p = -bulk * (J - 1.0)
    sigma = np.einsum("...iJ,...kJ->...ik", P_iso, F) / J[..., None, None]
    sigma = sigma - p[..., None, None] * np.eye(3)
    return sigma, J, p


def von_mises(sigma: np.ndarray) -> np.ndarray:
    """sqrt(3/2 s:s) with s the deviator of sigma (..., 3, 3)."""
    s = sigma - np.trace(sigma, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) / 3.0
    return np.sqrt(1.5 * np.einsum("...ij,...ij->...", s, s))


def nodal_fields(
    solution: Solution, projector: NodalProjector, step: StepResult
) -> dict[str, np.ndarray]:
    """Point data for one step (arrays with one row per mesh node)."""
    sigma, J, p = cauchy_stress(solution, projector, step)
    n = projector.basis_s.N
    components = [c for c, _ in solution.basis_u.split(step.u)]
    u = np.zeros((n, 3))
    for i, comp in enumerate(components):
        u[:, i] = comp
    stress = np.zeros((n, 3, 3))
    for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)):
        stress[:, i, j] = projector.project(sigma[..., i, j])
        stress[:, j, i] = stress[:, i, j]
    return {
        "displacement_mm": u,
        "pressure_mpa": projector.project(p),
        "J": projector.project(J),
        "cauchy_stress_mpa": stress.reshape(n, 9),
        "von_mises_mpa": von_mises(stress),
    }


def to_meshio(solution: Solution, point_data: dict[str, np.ndarray]):
    """A meshio mesh on the undeformed nodes with VTK-ordered quadratic cells."""
    import meshio

    mesh = solution.basis_u.mesh
    points = np.zeros((mesh.doflocs.shape[1], 3))
    points[:, : mesh.doflocs.shape[0]] = mesh.doflocs.T
    cell_type = _CELL_TYPES[type(mesh).__name__]
    quadratic = cell_type in ("tetra10", "triangle6")  # nodes = P2 DOFs, in VTK order
    cells = np.asarray(mesh.dofs.element_dofs.T if quadratic else mesh.t.T)
    return meshio.Mesh(points, [(cell_type, cells)], point_data=point_data)


def _write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    lines += [f'    <DataSet timestep="{t:.9g}" part="0" file="{f}"/>' for t, f in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines), encoding="utf-8")


def render_png(vtu_path: Path, png_path: Path, dim: int) -> Path:
    """Picture (1000 x 800 px) of the deformed shape colored by von Mises: 2D meshes with
    matplotlib (cheap: no VTK import or GL context), 3D ones off-screen with pyvista."""
    if dim == 2:
        return _render_png_2d(vtu_path, png_path)
    return _render_png_3d(vtu_path, png_path)


def _render_png_2d(vtu_path: Path, png_path: Path) -> Path:
    """Deformed triangles (each P2 triangle drawn as its four corner/mid-node sub-triangles,
    Gouraud-shaded von Mises) over the undeformed outline, with matplotlib's Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import meshio
    from matplotlib.tri import Triangulation

    mesh = meshio.read(vtu_path)
    X = mesh.points[:, :2]
    x = X + mesh.point_data["displacement_mm"][:, :2]
    vm = mesh.point_data["von_mises_mpa"]
    cells = mesh.cells[0]
    t = np.asarray(cells.data)
    if cells.type == "triangle6":  # corners 0 1 2, mid-nodes 3 (0-1), 4 (1-2), 5 (2-0)
        t = np.concatenate([t[:, [0, 3, 5]], t[:, [3, 1, 4]], t[:, [5, 4, 2]],
                            t[:, [3, 4, 5]]])
    fig, ax = plt.subplots(figsize=(10, 8), dpi=100)
    shaded = ax.tripcolor(Triangulation(x[:, 0], x[:, 1], t), vm, shading="gouraud",
                          cmap="viridis")
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    unique, count = np.unique(edges, axis=0, return_counts=True)
    outline = unique[count == 1]  # boundary edges belong to one triangle
    ax.plot(X[outline.T, 0], X[outline.T, 1], color="grey", lw=0.8, alpha=0.6)
    fig.colorbar(shaded, ax=ax, label="von Mises (MPa)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("deformed (grey: undeformed outline)", fontsize=10)
    fig.savefig(png_path, format="png")
    plt.close(fig)
    return png_path


def _render_png_3d(vtu_path: Path, png_path: Path) -> Path:
    """Off-screen picture of the deformed shape colored by von Mises (pyvista).

    VTK's warnings (the "bad X server connection" of a headless host) are switched off for
    the render and stderr's file descriptor is muted while the window exists: VTK prints
    some of them from C++ straight to fd 2, past any Python-level redirect.
    """
    import pyvista as pv
    import vtk

    vtk.vtkObject.GlobalWarningDisplayOff()
    grid = pv.read(str(vtu_path))
    warped = grid.warp_by_vector("displacement_mm", factor=1.0)
    surface = warped.extract_surface(algorithm="dataset_surface", nonlinear_subdivision=3)
    with _MutedStderr():
        plotter = pv.Plotter(off_screen=True, window_size=(1000, 800))
        plotter.add_mesh(
            surface,
            scalars="von_mises_mpa",
            cmap="viridis",
            show_edges=False,
            scalar_bar_args={"title": "von Mises (MPa)"},
        )
        outline = grid.extract_surface(algorithm="dataset_surface").extract_feature_edges()
        plotter.add_mesh(outline, color="grey", line_width=1, opacity=0.5)
        # from the negative octant: the symmetry planes (cut faces) show the through-wall
        # gradient, which the outer surface alone would hide
        plotter.view_vector((-1.0, -1.3, -0.8), viewup=(0.0, 0.0, 1.0))
        plotter.add_text("deformed (grey: undeformed edges)", font_size=10)
        plotter.screenshot(str(png_path))
        plotter.close()
    return png_path


class _MutedStderr:
    """Point file descriptor 2 at /dev/null for the block (C++ libraries write there)."""

    def __enter__(self) -> None:
        import sys

        sys.stderr.flush()
        self._saved = os.dup(2)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)

    def __exit__(self, *exc: object) -> None:
        os.dup2(self._saved, 2)
        os.close(self._saved)


@dataclass
class _View:
    """What the field functions need of a solution, available before the solve ends."""

    problem: Problem
    basis_u: Any
    basis_p: Any | None


class StepWriter:
    """Writes each converged step's VTU (and the PVD series) as soon as it converges.

    ``every_step=False`` keeps only the newest VTU (the previous one is removed). The files
    written so far are in :attr:`files`.
    """

    def __init__(self, problem: Problem, basis_u: Any, basis_p: Any | None,
                 out_dir: str | Path, every_step: bool = True,
                 progress: Callable[..., None] | None = None) -> None:
        self.view = _View(problem, basis_u, basis_p)
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.every_step = every_step
        self.progress = progress
        self._projector: NodalProjector | None = None
        self.entries: list[tuple[float, str]] = []
        self.count = 0

    def write(self, step: StepResult) -> Path:
        """Write ``step`` as ``step_###.vtu`` (### counts converged steps from 1)."""
        if self._projector is None:
            self._projector = NodalProjector.for_solution(self.view)
        self.count += 1
        name = f"step_{self.count:03d}.vtu"
        path = self.out / name
        tmp = path.with_name(f".{name}.tmp.vtu")
        to_meshio(self.view, nodal_fields(self.view, self._projector, step)).write(tmp)
        os.replace(tmp, path)  # a stopped run never leaves a half-written step
        if not self.every_step and self.entries:
            (self.out / self.entries[-1][1]).unlink(missing_ok=True)
            self.entries = []
        self.entries.append((step.load_factor, name))
        _write_pvd(self.out / "results.pvd", self.entries)
        if self.progress is not None:
            self.progress("vtu", self.count, None, name)
        return path

    @property
    def files(self) -> list[str]:
        names = [str(self.out / name) for _, name in self.entries]
        return [*names, str(self.out / "results.pvd")] if names else []

    @property
    def last(self) -> Path | None:
        return self.out / self.entries[-1][1] if self.entries else None


def write_summary(path: Path, summary: dict[str, Any]) -> None:
    """The run's summary as strict JSON (numpy values converted, non-finite -> null), replaced
    atomically so a reader (or a stopped run) never sees half a file."""
    clean = {k: v for k, v in summary.items() if not k.startswith("_")}
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(_jsonable(clean), indent=2), encoding="utf-8")
    os.replace(tmp, path)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
