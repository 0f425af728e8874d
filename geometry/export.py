"""Binary STL of every solid from the meshed gmsh model, via trimesh (mm).

Each physical volume group (``silicone``, ``coil``, ``platform_*``) becomes one STL: the
faces of its tetrahedra (corner nodes) that belong to one tetrahedron only, oriented outward.
Watertightness is checked by trimesh, not assumed: a non-conformal mesh would leave
unmatched interior faces and an open or non-manifold surface. :func:`build_outputs` is the
whole ``pasoro geometry build`` of one solid (solids, meshes, STL, preview).
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any

import numpy as np

from geometry.mesh import MeshSettings
from geometry.parameters import FAEParameters, ParameterError, RobotGeometryParameters
from geometry.progress import Progress, heartbeat, quiet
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
    params: RobotGeometryParameters,
    what: str,
    out_dir: str | Path,
    settings: MeshSettings | None = None,
    *,
    preview: bool = True,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Build one of ``fau`` / ``fae`` / ``robot``: solids, STL, tetra10 mesh, (FAU/FAE) the
    axisymmetric triangle6 mesh, and (``preview``) a PNG, all in ``out_dir``; return the
    report. Volumes in mm^3, areas in mm^2.

    The tetra10 count is estimated first (:mod:`geometry.mesh_budget`): beyond
    ``settings.max_elements`` a ``ParameterError`` names the setting, before any CAD work.
    ``progress`` gets ``("build <what>", step, steps, stage name)``, also every second while
    gmsh meshes.
    """
    from geometry import mesh_budget

    if what not in ("fau", "fae", "robot"):
        raise ParameterError("what", what, "one of fau, fae, robot")
    m = settings if settings is not None else MeshSettings()
    estimate = mesh_budget.check_element_budget(params, what, m.size_mm, m.thin_elements,
                                                m.wire_elements, m.max_elements)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fae = FAEParameters(fau=params.fae.fau, layers=1) if what == "fau" else params.fae
    steps = ["CAD", "tetra10 mesh", "STL"]
    steps += ["axisymmetric mesh"] if what != "robot" else []
    steps += ["preview"] if preview else []
    report = progress or quiet
    result = _build(params, what, out, fae, m, preview, _Steps(report, f"build {what}", steps))
    result["mesh"]["estimated_elements"] = round(estimate.total)
    return result


class _Steps:
    """Numbered stages of one build for the progress callback; ``step(name)`` is a context
    that keeps a heartbeat while the stage's single gmsh call runs."""

    def __init__(self, progress: Progress, stage: str, names: list[str]) -> None:
        self.progress, self.stage, self.names = progress, stage, names

    def __call__(self, name: str) -> contextlib.AbstractContextManager[None]:
        index = self.names.index(name)
        return heartbeat(self.progress, self.stage, index, len(self.names), name)

    def finish(self) -> None:
        self.progress(self.stage, len(self.names), len(self.names), "done")


def _build(params: RobotGeometryParameters, what: str, out: Path, fae: FAEParameters,
           m: MeshSettings, preview: bool, step: _Steps) -> dict[str, Any]:
    from geometry import mesh, profile, solids

    fau = params.fae.fau
    with solids.gmsh_session():
        with step("CAD"):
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
        with step("tetra10 mesh"):
            thin = mesh.apply_mesh_size(built, m.size_mm, m.thin_elements,
                                        wire_elements=m.wire_elements)
            report = mesh.generate(built, 3, out / f"{what}.msh")
        with step("STL"):
            parts = export_stl(built, out, what)
        built_info = {
            "cavity_volumes_mm3": built.cavity_volumes_mm3,
            "channel_overlap_mm3": built.channel_clearance,
        }
    files = [report.path] + [p["path"] for p in parts]
    axisym = None
    if what in ("fau", "fae"):
        with step("axisymmetric mesh"), solids.gmsh_session():
            b2 = mesh.build_axisymmetric_model(fae)
            mesh.apply_mesh_size(b2, m.size_mm, m.thin_elements, dim=2)
            axisym = mesh.generate(b2, 2, out / f"{what}_axisym.msh").as_dict()
        files.append(axisym["path"])
    if preview:
        with step("preview"):
            files.append(render_preview_safe(parts, out / f"{what}.png"))
    step.finish()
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
        "mesh": {**report.as_dict(), "size_mm": m.size_mm, "thin_wall_size_mm": thin,
                 "wire_elements": m.wire_elements},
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
