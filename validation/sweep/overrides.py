"""A design point's parameter values applied to the base case (a dict of TOML tables).

Keys are dotted paths into the case (``part.fau.fold_depth_mm``, ``load.steps``). One key is
not a case key but a study convenience: ``material.stiffness_scale`` multiplies every Yeoh
coefficient (and a finite bulk modulus) of the case's material, which is then written out
explicitly, so the point's case stays a plain case file.
"""

from __future__ import annotations

import copy
from typing import Any

from fea.materials import YeohMaterial
from fea.materials.library import get_material

STIFFNESS_SCALE = "material.stiffness_scale"


def _set(tree: dict[str, Any], dotted: str, value: Any) -> None:
    *parents, leaf = dotted.split(".")
    node = tree
    for i, name in enumerate(parents):
        child = node.setdefault(name, {})
        if not isinstance(child, dict):
            where = ".".join(parents[: i + 1])
            raise ValueError(f"parameter key {dotted!r} is not allowed: {where} is not a table")
        node = child
    node[leaf] = value


def scaled_material(material: dict[str, Any], scale: float) -> dict[str, Any]:
    """The ``[material]`` table with every Yeoh coefficient multiplied by ``scale``."""
    if not scale > 0:
        raise ValueError(f"{STIFFNESS_SCALE} = {scale!r} is not allowed: must be > 0")
    if material.get("subdomain"):
        raise ValueError(f"{STIFFNESS_SCALE} is not allowed with [material.subdomain.*] tables")
    if material.get("name") is not None:
        base = get_material(str(material["name"]))
        if not isinstance(base, YeohMaterial):
            raise ValueError(f"{STIFFNESS_SCALE} is not allowed: material.name = "
                             f"{material['name']!r} is not a Yeoh material")
        out: dict[str, Any] = {
            "model": "yeoh",
            "c10_mpa": base.c10_mpa * scale,
            "c20_mpa": base.c20_mpa * scale,
            "c30_mpa": base.c30_mpa * scale,
        }
        bulk = material.get("bulk_modulus_mpa", base.bulk_modulus_mpa)
        if material.get("incompressible") or bulk is None:
            out["incompressible"] = True
        else:
            out["bulk_modulus_mpa"] = float(bulk) * scale
        return out
    if material.get("model") != "yeoh":
        raise ValueError(f"{STIFFNESS_SCALE} is not allowed: needs a Yeoh material")
    out = dict(material)
    for key in ("c10_mpa", "c20_mpa", "c30_mpa", "bulk_modulus_mpa"):
        if out.get(key) is not None:
            out[key] = float(out[key]) * scale
    return out


def apply(case: dict[str, Any], params: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``case`` with the point's values set (the stiffness scale applied last)."""
    out = copy.deepcopy(case)
    for key, value in params.items():
        if key != STIFFNESS_SCALE:
            _set(out, key, value)
    if STIFFNESS_SCALE in params:
        out["material"] = scaled_material(dict(out.get("material", {})),
                                          float(params[STIFFNESS_SCALE]))
    return out
