"""Binary STL of every solid from the meshed gmsh model, via trimesh (mm).

Each physical volume group (``silicone``, ``coil``, ``platform_*``) becomes one STL: the
faces of its tetrahedra (corner nodes) that belong to one tetrahedron only, oriented outward.
Watertightness is checked by trimesh, not assumed: a non-conformal mesh would leave
unmatched interior faces and an open or non-manifold surface.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from geometry.solids import BuiltModel


def boundary_triangles(volumes: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) and outward triangles (M, 3) bounding the tetrahedra of gmsh volumes.

    Faces of the tetrahedra (corner nodes) that occur once are the boundary; each is oriented
    away from its tetrahedron's fourth vertex. (The surface elements' own orientation was not
    consistent across gmsh surfaces in the robot: trimesh reported inconsistent winding.)
    """
    import gmsh

    tets = []
    for v in volumes:
        types, _, nodes = gmsh.model.mesh.getElements(3, v)
        for t, nd in zip(types, nodes, strict=True):
            npe = gmsh.model.mesh.getElementProperties(t)[3]
            tets.append(np.asarray(nd, dtype=np.int64).reshape(-1, npe)[:, :4])
    tet = np.vstack(tets)
    local = np.array([[1, 2, 3, 0], [0, 2, 3, 1], [0, 1, 3, 2], [0, 1, 2, 3]])
    faces = tet[:, local[:, :3]].reshape(-1, 3)
    opposite = tet[:, local[:, 3]].reshape(-1)
    _, first, count = np.unique(np.sort(faces, axis=1), axis=0, return_index=True,
                                return_counts=True)
    keep = first[count == 1]
    faces, opposite = faces[keep], opposite[keep]
    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    xyz = coords.reshape(-1, 3)
    a, b, c, o = (xyz[index[x]] for x in (faces[:, 0], faces[:, 1], faces[:, 2], opposite))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), o - a) > 0
    faces[inward] = faces[inward][:, ::-1]
    used, inverse = np.unique(index[faces], return_inverse=True)
    return xyz[used], inverse.reshape(-1, 3)


def export_stl(built: BuiltModel, out_dir: str | Path, prefix: str) -> list[dict[str, Any]]:
    """Write ``<prefix>_<group>.stl`` (binary) per physical volume; report each part."""
    import trimesh

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parts = []
    for name, vols in built.volumes.items():
        pts, tris = boundary_triangles(vols)
        tm = trimesh.Trimesh(pts, tris, process=True)
        path = out / f"{prefix}_{name}.stl"
        tm.export(path, file_type="stl")
        parts.append(
            {
                "name": name,
                "path": str(path),
                "watertight": bool(tm.is_watertight),
                "volume_mm3": float(tm.volume),
                "triangles": len(tm.faces),
            }
        )
    return parts


def build_outputs(
    params: Any,
    what: str,
    out_dir: str | Path,
    size_mm: float | None = None,
    thin_elements: int = 2,
    preview: bool = True,
    wire_elements: int | None = None,
) -> dict[str, Any]:
    """Build one of ``fau`` / ``fae`` / ``robot``: solids, STL, tetra10 mesh, (FAU/FAE) the
    axisymmetric triangle6 mesh, and a PNG preview, all in ``out_dir``; return the report.

    ``params`` is a :class:`geometry.parameters.RobotGeometryParameters`. Volumes in mm^3,
    areas in mm^2.
    """
    from geometry import mesh
    from geometry.parameters import FAEParameters

    size = mesh._check_size(mesh.DEFAULT_SIZE_MM if size_mm is None else size_mm)
    if what not in ("fau", "fae", "robot"):
        raise ValueError(f"--what = {what!r} is not allowed: one of fau, fae, robot, all")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fau = params.fae.fau
    fae = FAEParameters(fau=fau, layers=1) if what == "fau" else params.fae
    with Stages(f"geometry build {what}", 5 if what != "robot" else 4, "CAD") as stage:
        wire = mesh.WIRE_ELEMENTS if wire_elements is None else wire_elements
        result = _build(params, what, out, fae, size, (thin_elements, wire), preview, stage)
    return result


class Stages:
    """A rich progress bar on stderr, one step per stage (CAD, mesh, STL, ...); calling it
    finishes the current stage and names the next. Shared by ``build`` and ``mold``."""

    def __init__(self, label: str, total: int, first: str) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
        )

        self.progress = Progress(
            TextColumn(f"{label}: {{task.description}}"), BarColumn(),
            MofNCompleteColumn(), TimeElapsedColumn(), console=Console(stderr=True),
            transient=True,
        )
        self.task = self.progress.add_task(first, total=total)

    def __enter__(self) -> Stages:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def __call__(self, next_description: str) -> None:
        self.progress.update(self.task, advance=1, description=next_description)

    def add(self, steps: int) -> None:
        """Add ``steps`` to the total (stages whose count is known only later)."""
        total = self.progress.tasks[0].total or 0
        self.progress.update(self.task, total=total + steps)


def _build(params: Any, what: str, out: Path, fae: Any, size: float,
           resolution: tuple[int, int], preview: bool, stage: Stages) -> dict[str, Any]:
    """``resolution``: (elements through the thin walls, elements around the wire)."""
    from geometry import mesh, profile, solids

    thin_elements, wire_elements = resolution

    fau = params.fae.fau
    with solids.gmsh_session():
        if what == "fau":
            built = solids.build_fau_model(fau)
        elif what == "fae":
            built = solids.build_fae_model(fae)
        else:
            built = solids.build_robot_model(params)
        solids.require_clear_channels(built.channel_clearance)
        cad = {
            "silicone_volume_mm3": solids.physical_volume_mm3(built, "silicone"),
            "coil_volume_mm3": solids.physical_volume_mm3(built, "coil"),
            "cavity_areas_mm2": {
                k: solids.physical_area_mm2(built, k)
                for k in built.surfaces if k.startswith("cavity_")
            },
        }
        stage("tetra10 mesh")
        thin = mesh.apply_mesh_size(built, size, thin_elements, wire_elements=wire_elements)
        report = mesh.generate(built, 3, out / f"{what}.msh")
        stage("STL")
        parts = export_stl(built, out, what)
        built_info = {
            "volumes": sorted(built.volumes),
            "surfaces": sorted(built.surfaces),
            "cavity_volumes_mm3": built.cavity_volumes_mm3,
            "channel_overlap_mm3": built.channel_clearance,
        }
    files = [report.path] + [p["path"] for p in parts]
    axisym = None
    if what in ("fau", "fae"):
        stage("axisymmetric mesh")
        with solids.gmsh_session():
            b2 = mesh.build_axisymmetric_model(fae)
            mesh.apply_mesh_size(b2, size, thin_elements, dim=2)
            axisym = mesh.generate(b2, 2, out / f"{what}_axisym.msh").as_dict()
        files.append(axisym["path"])
    stage("preview")
    if preview:
        files.append(render_preview_safe(parts, out / f"{what}.png"))
    stage("done")
    layers = fae.layers if what != "robot" else params.fae.layers
    n_fae = 3 if what == "robot" else 1
    interfaces = n_fae * (layers - 1)
    pappus = n_fae * profile.silicone_volume_mm3(fau, layers)
    return {
        "what": what,
        "files": files,
        "silicone_volume_mm3": cad["silicone_volume_mm3"],
        "silicone_volume_pappus_mm3": pappus,
        "coil_volume_mm3": cad["coil_volume_mm3"],
        "meshed_coil_volume_mm3": report.volumes_mm3.get("coil"),
        "cavity_volume_mm3": profile.cavity_volume_mm3(fau),
        "cavity_volumes_mm3": built_info["cavity_volumes_mm3"],
        "cavity_areas_mm2": cad["cavity_areas_mm2"],
        "pressurized_diameter_mm": fau.pressurized_diameter_mm,
        "bonding_area_mm2": profile.plane_connection_area_mm2(fau),
        "ring_connection_area_mm2": profile.ring_connection_area_mm2(fau),
        "bonding_area_ratio": profile.plane_connection_area_mm2(fau)
        / profile.ring_connection_area_mm2(fau),
        "plane_connections": interfaces,
        "channel_overlap_mm3": built_info["channel_overlap_mm3"],
        "mesh": {**report.as_dict(), "size_mm": size, "thin_wall_size_mm": thin,
                 "wire_elements": wire_elements},
        "axisymmetric_mesh": axisym,
        "parts": parts,
    }


def render_preview_safe(parts: list[dict[str, Any]], path: Path) -> str:
    """Render the preview; a failing renderer is a run failure with a clear message."""
    from geometry.preview import render_preview

    try:
        return render_preview(parts, path)
    except Exception as exc:  # VTK raises many types; report one clear line
        raise RuntimeError(f"preview rendering failed ({type(exc).__name__}: {exc})") from exc
