"""Binary STL of every solid from the meshed gmsh model, via trimesh (mm).

Each physical volume group (``silicone``, ``coil``, ``platform_*``) becomes one STL: the
boundary triangles of its volumes (the corner nodes of the quadratic surface elements),
merged into a closed, consistently oriented surface. Watertightness is checked by trimesh,
not assumed: surfaces of neighbouring volumes only close if gmsh's meshes are conformal.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from geometry.solids import BuiltModel


def boundary_triangles(volumes: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) and triangles (M, 3) of the outer boundary of the given gmsh volumes."""
    import gmsh

    faces = gmsh.model.getBoundary([(3, v) for v in volumes], combined=True, oriented=True)
    tris: list[np.ndarray] = []
    for _, s in faces:
        types, _, nodes = gmsh.model.mesh.getElements(2, abs(s))
        for t, nd in zip(types, nodes, strict=True):
            npe = gmsh.model.mesh.getElementProperties(t)[3]
            conn = np.asarray(nd, dtype=np.int64).reshape(-1, npe)[:, :3]
            tris.append(conn[:, ::-1] if s < 0 else conn)
    conn = np.vstack(tris)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    used, inverse = np.unique(index[conn], return_inverse=True)
    pts = coords.reshape(-1, 3)[used]
    return pts, inverse.reshape(-1, 3)


def export_stl(built: BuiltModel, out_dir: str | Path, prefix: str) -> list[dict[str, Any]]:
    """Write ``<prefix>_<group>.stl`` (binary) per physical volume; report each part."""
    import trimesh

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parts = []
    for name, vols in built.volumes.items():
        pts, tris = boundary_triangles(vols)
        tm = trimesh.Trimesh(pts, tris, process=True)
        tm.fix_normals(multibody=True)
        path = out / f"{prefix}_{name}.stl"
        tm.export(path, file_type="stl")
        parts.append(
            {
                "name": name,
                "path": str(path),
                "watertight": bool(tm.is_watertight),
                "volume_mm3": float(tm.volume),
                "triangles": int(len(tm.faces)),
            }
        )
    return parts
