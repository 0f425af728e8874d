"""A case file's ``[part]`` table: the FAU, the FAE or the robot, meshed for the FEA on demand.

::

    [part]
    kind = "fae"               # "fau" | "fae" | "robot"
    analysis = "3d"            # "3d" | "axisymmetric" (not for the robot)
    config = "geometry.toml"   # optional geometry TOML, relative to the case file
    size_mm = 3.0              # optional global element size (mm)
    thin_elements = 2          # optional elements through the fold membranes
    ring_size_mm = 4.0         # optional 3D membrane element length around the axis (mm)
    coil_segments_per_turn = 36
    [part.fau]                 # optional: FAU parameters over the config (or the defaults)
    fold_depth_mm = 1.2
    [part.fae]                 # optional: FAE parameters, likewise

:func:`resolve_part` turns such a case into one ``fea`` reads: it builds the FEA mesh with
:func:`geometry.fea_mesh.build_fea_mesh` (or reuses the one in the cache directory whose
sidecar carries the same input hash) and replaces ``[part]`` by
``[geometry] kind = "mesh", file = ..., analysis = ...``. The mesh contract (groups, coil,
sidecar) is in docs/fea-meshes.md.
"""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from geometry import fea_mesh
from geometry.parameters import DEFAULT_GEOMETRY, RobotGeometryParameters
from geometry.spec import GeometrySpec
from validation.edge import errors, files

Progress = Callable[..., None]


class PartSpec(BaseModel):
    """The ``[part]`` table (lengths in mm)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["fau", "fae", "robot"]
    analysis: Literal["3d", "axisymmetric"]
    config: str | None = None
    size_mm: Annotated[float, Field(ge=0.2, le=20.0, allow_inf_nan=False)] = (
        fea_mesh.DEFAULT_SIZE_MM
    )
    thin_elements: Annotated[int, Field(ge=1, le=6, strict=True)] = 2
    #: 3D membranes' element length around the FAE axis at the outer radius (mm); None:
    #: ``geometry.fea_mesh.RING_FACTOR * size_mm``.
    ring_size_mm: Annotated[float | None, Field(ge=0.1, le=20.0, allow_inf_nan=False)] = None
    coil_segments_per_turn: Annotated[int, Field(ge=8, le=720, strict=True)] = 36
    #: Geometry tables merged key by key over the ``config`` TOML's (or the defaults), so a
    #: study can vary ``part.fau.fold_depth_mm``; validated by ``geometry.parameters``.
    fau: dict[str, Any] | None = None
    fae: dict[str, Any] | None = None

    @field_validator("analysis")
    @classmethod
    def _robot_is_3d(cls, value: str, info: ValidationInfo) -> str:
        if info.data.get("kind") == "robot" and value != "3d":
            raise ValueError("the robot has no axisymmetric model; use '3d'")
        return value


def pasoro_cache(name: str) -> Path:
    """``$XDG_CACHE_HOME/pasoro/NAME`` (default ``~/.cache/pasoro/NAME``)."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "pasoro" / name


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/pasoro/meshes`` (default ``~/.cache/pasoro/meshes``)."""
    return pasoro_cache("meshes")


def part_parameters(spec: PartSpec, base_dir: Path) -> RobotGeometryParameters:
    """The geometry of a part: its ``config`` TOML (relative to ``base_dir``) or the defaults,
    with the ``fau``/``fae`` tables of ``[part]`` merged over them key by key."""
    if spec.config is None and spec.fau is None and spec.fae is None:
        return DEFAULT_GEOMETRY
    data: dict[str, Any] = {}
    if spec.config is not None:
        path = Path(spec.config)
        if not path.is_absolute():
            path = base_dir / path
        data = files.read_toml("part.config", path)
    for section in ("fau", "fae"):
        table = getattr(spec, section)
        if table:
            base = data.get(section, {})
            data[section] = {**(base if isinstance(base, dict) else {}), **table}
    try:
        return errors.validate(GeometrySpec, data).parameters()
    except ValueError as exc:
        where = f"part.config = {spec.config!r}" if spec.config is not None else "part"
        raise ValueError(f"{where}: {exc}") from None


def _cached(msh: Path, digest: str) -> dict[str, Any] | None:
    side = msh.with_suffix(".json")
    if not (msh.is_file() and side.is_file()):
        return None
    try:
        data = json.loads(side.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if data.get("input_hash") == digest else None


def resolve_part(
    case: dict[str, Any],
    base_dir: str | os.PathLike,
    cache_dir: str | os.PathLike | None = None,
    progress: Progress | None = None,
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """Replace a case's ``[part]`` by the FEA mesh it describes.

    Args:
        case: the case file's tables (not modified).
        base_dir: where relative paths of the case resolve (the case file's folder).
        cache_dir: where meshes are kept, named by input hash (default
            :func:`default_cache_dir`).
        progress: ``progress(stage, done, total, info)``, passed to the mesher.

    Returns:
        ``(case, mesh)``: a copy of the case with ``geometry = {kind = "mesh", file,
        analysis}`` instead of ``part``, and the mesh's sidecar data plus ``path``, ``cached``
        (True when an existing mesh was reused). A case without ``[part]`` comes back
        unchanged with ``None``.

    Raises:
        ValueError: a bad ``[part]`` table or geometry file, naming the key.
    """
    if "part" not in case:
        return case, None
    if "geometry" in case:
        raise ValueError("geometry is not allowed together with part: [part] makes the mesh")
    spec = errors.validate(PartSpec, case["part"], prefix="part")
    base = Path(base_dir)
    params = part_parameters(spec, base)
    digest = fea_mesh.input_hash(spec.kind, spec.analysis, params, size_mm=spec.size_mm,
                                 thin_elements=spec.thin_elements,
                                 ring_size_mm=spec.ring_size_mm,
                                 segments_per_turn=spec.coil_segments_per_turn)
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    files.output_dir("cache directory", cache)
    msh = cache / f"{spec.kind}_{spec.analysis}_{digest[:16]}.msh"
    data = _cached(msh, digest)
    cached = data is not None
    if data is None:
        # write under a private name, then move into place: a stopped run leaves no half mesh
        tmp = cache / f".{msh.stem}.{os.getpid()}.msh"
        report = fea_mesh.build_fea_mesh(
            spec.kind, spec.analysis, params, tmp, size_mm=spec.size_mm,
            thin_elements=spec.thin_elements, ring_size_mm=spec.ring_size_mm,
            segments_per_turn=spec.coil_segments_per_turn, progress=progress,
        )
        data = json.loads(Path(report.sidecar).read_text(encoding="utf-8"))
        data["mesh_file"] = msh.name
        msh.with_suffix(".json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, msh)
        Path(report.sidecar).unlink(missing_ok=True)
    out = copy.deepcopy({k: v for k, v in case.items() if k != "part"})
    out["geometry"] = {"kind": "mesh", "file": str(msh), "analysis": spec.analysis}
    return out, {**data, "path": str(msh), "sidecar": str(msh.with_suffix(".json")),
                 "cached": cached}
