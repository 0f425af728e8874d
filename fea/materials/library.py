"""The material library: Yeoh fits of soft-robotics silicones and steel, with provenance.

The numbers live in ``fea/materials/data/library.json`` (written by
:mod:`fea.materials.build_library` from the CSVs shipped next to it, with the fit's range,
R^2, point count and source file); this module only reads them.

>>> get_material("ecoflex-00-30").c10_mpa  # doctest: +SKIP
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from fea.materials.spec import LinearElasticMaterial, Material, YeohMaterial

LIBRARY_RESOURCE = "library.json"


@cache
def _entries() -> dict[str, dict[str, Any]]:
    text = resources.files("fea.materials").joinpath("data", LIBRARY_RESOURCE).read_text("utf-8")
    return json.loads(text)


def normalize_name(name: str) -> str:
    """Library key for ``name``: lower case, spaces and underscores as hyphens."""
    return "-".join(str(name).strip().lower().replace("_", " ").split())


def available_materials() -> tuple[str, ...]:
    """Names accepted by :func:`get_material`."""
    return tuple(_entries())


def library_entry(name: str) -> dict[str, Any]:
    """The stored entry for ``name`` (coefficients, source, licence, fit metadata), a copy."""
    key = normalize_name(name)
    entries = _entries()
    if key not in entries:
        raise ValueError(
            f"material = {name!r} is not allowed: the library has {', '.join(entries)}"
        )
    return json.loads(json.dumps(entries[key]))


def get_material(name: str) -> Material:
    """The material ``name`` of the library as a parameter object for the solver.

    Yeoh entries come back incompressible (``bulk_modulus_mpa=None``, mixed u/p); use
    ``dataclasses.replace(material, bulk_modulus_mpa=K)`` for a compressible run.
    """
    entry = library_entry(name)
    key = normalize_name(name)
    if entry["model"] == "yeoh":
        return YeohMaterial(
            entry["c10_mpa"],
            entry["c20_mpa"],
            entry["c30_mpa"],
            bulk_modulus_mpa=entry["bulk_modulus_mpa"],
            name=key,
        )
    return LinearElasticMaterial(entry["youngs_modulus_mpa"], entry["poisson_ratio"], name=key)


def source_data_path(name: str) -> Path:
    """Path of the shipped test-data CSV a library entry was fitted to (Yeoh entries only)."""
    entry = library_entry(name)
    if "source_file" not in entry:
        raise ValueError(f"material = {name!r} is not allowed: it has no shipped test data")
    return Path(str(resources.files("fea.materials").joinpath("data", entry["source_file"])))
