"""A case file's whole run: case -> region (meshed by ``geometry`` or read) -> ``fea`` solve.

``fea`` imports nothing of ours, so the built-in verification geometries (``thick_cylinder``,
``thick_sphere``, ``block``) are meshed here by ``geometry.verification`` into a ``.msh`` and
read back with ``fea.mesh_io.read_msh``, the reader every user mesh goes through; the solve,
the result rows and the files are ``fea.run.run_region``'s.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fea.case import Case
from fea.mesh_io import read_msh, region_from_meshio
from fea.problem import Region, StepResult
from fea.run import run_region
from geometry import verification


def build_region(kind: str, path: str | Path | None = None, layout: str = "unstructured",
                 **params: Any) -> Region:
    """Mesh the verification geometry ``kind`` (keyword parameters of its builder in
    ``geometry.verification``) and read it as the solver's region.

    ``path``: where to keep the ``.msh`` (default: a temporary file, deleted afterwards).
    ``layout``: ``"unstructured"`` (gmsh) or ``"mapped"`` (``thick_cylinder`` only: the
    structured polar grid, built in numpy).
    """
    builders = {"thick_cylinder": verification.thick_cylinder,
                "thick_sphere": verification.thick_sphere, "block": verification.block}
    if kind not in builders:
        raise ValueError(
            f"geometry.kind = {kind!r} is not allowed: must be one of {verification.KINDS}")
    if layout not in verification.LAYOUTS:
        raise ValueError(
            f"mesh.layout = {layout!r} is not allowed: must be one of {verification.LAYOUTS}")
    if layout == "mapped":
        if kind != "thick_cylinder":
            raise ValueError(f"mesh.layout = 'mapped' is not allowed for geometry.kind = "
                             f"{kind!r}: only for 'thick_cylinder'")
        return region_from_meshio(verification.thick_cylinder_mapped(path, **params),
                                  "plane_strain", source="mapped quarter ring")
    if path is not None:
        return read_msh(builders[kind](path, **params))
    with tempfile.TemporaryDirectory(prefix="pasoro-mesh-") as tmp:
        return read_msh(builders[kind](Path(tmp) / f"{kind}.msh", **params))


def case_region(case: Case, mesh_path: str | Path | None = None) -> Region:
    """The region of a case: its mesh file, or its built-in geometry meshed (kept at
    ``mesh_path`` if given)."""
    g = case.geometry
    if g.kind == "mesh":
        return read_msh(case.mesh_file, analysis=g.analysis)
    params: dict[str, Any] = {"size_mm": case.mesh.size_mm, "order": case.mesh.order,
                              "layout": case.mesh.layout}
    if g.kind == "block":
        params["lengths_mm"] = case.block_lengths_mm
    else:
        params["inner_radius_mm"] = g.inner_radius_mm
        params["outer_radius_mm"] = g.outer_radius_mm
    return build_region(g.kind, path=mesh_path, **params)


def run_case(
    case: Case,
    out_dir: str | Path | None,
    progress: Callable[..., None] | None = None,
    case_path: str | None = None,
    *,
    png: bool | None = None,
    on_step: Callable[[StepResult], None] | None = None,
) -> dict[str, Any]:
    """Mesh (or read) and solve ``case``; results in ``out_dir`` (None: numbers only).

    ``png``: None follows the case's ``output.png``; batch callers (verify, sweep) pass False.
    """
    start = time.perf_counter()
    mesh_path = None
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        if case.geometry.kind != "mesh":
            mesh_path = Path(out_dir) / "mesh.msh"
    if progress is not None:
        progress("mesh", 0, 1, case.geometry.kind)
    region = case_region(case, mesh_path)
    if progress is not None:
        progress("mesh", 1, 1, f"{region.mesh.nelements} elements")
    return run_region(
        case, region, out_dir, progress=progress, case_path=case_path, png=png,
        on_step=on_step, mesh_s=time.perf_counter() - start,
        files=[str(mesh_path)] if mesh_path else [],
    )
