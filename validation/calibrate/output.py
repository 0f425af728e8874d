"""What a calibration writes: the calibrated geometry and case (TOML), the result JSON, the plot.

The calibrated case is the base case with the fitted values: a stiffness scale becomes the
explicit Yeoh coefficients it implies (:func:`validation.sweep.overrides.scaled_material`),
the ``[part]`` geometry tables move into ``geometry.toml`` (every FAU field written out) and
``part.config`` points at it, so the case runs as a plain case file from the output folder.
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

from validation.calibrate.evaluate import Evaluation, apply_params
from validation.calibrate.target import Target


def _scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{value!r} cannot be written to TOML")
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    raise ValueError(f"{value!r} cannot be written to TOML")


def _is_table_list(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def dumps_toml(data: dict[str, Any], prefix: str = "") -> str:
    """TOML text of nested dicts of scalars, lists, tables and arrays of tables."""
    lines = [f"{k} = {_scalar(v)}" for k, v in data.items()
             if v is not None and not isinstance(v, dict) and not _is_table_list(v)]
    out = "\n".join(lines) + ("\n" if lines else "")
    for key, value in data.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out += f"\n[{name}]\n" + dumps_toml(value, name)
        elif _is_table_list(value):
            for item in value:
                out += f"\n[[{name}]]\n" + dumps_toml(item, name)
    return out


def calibrated_case(base_case: dict[str, Any], params: dict[str, float], base_dir: str,
                    geometry_file: str = "geometry.toml") -> tuple[dict[str, Any], dict | None]:
    """``(case, geometry)``: the case tables with ``params`` applied and, for a ``[part]``
    case, the geometry TOML tables (``[fau]`` every field, ``[fae]`` its layers)."""
    from validation.parts import PartSpec, part_parameters

    case = apply_params(base_case, params)
    if "part" not in case:
        return case, None
    part = dict(case["part"])
    spec = PartSpec(**part)
    geo = part_parameters(spec, Path(base_dir))
    fae = {"layers": geo.fae.layers, **(part.get("fae") or {})}
    geometry = {"fau": asdict(geo.fae.fau), "fae": fae}
    part.pop("fau", None)
    part.pop("fae", None)
    part["config"] = geometry_file
    case["part"] = part
    return case, geometry


def plot_curves(target: Target, default: Evaluation, best: Evaluation | None,
                path: Path, title: str) -> Path:
    """FEA (calibrated) vs target vs the uncalibrated default, dL (mm) over P (kPa)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(target.pressures_kpa, target.elongation_mm, "ko-", label=f"target ({target.name})")
    ax.plot([0, *default.pressures_kpa], [0, *default.elongation_mm], "s--", color="0.5",
            label=f"FEA default (RMS {default.rms_percent:.1f} %)")
    if best is not None:
        ax.plot([0, *best.pressures_kpa], [0, *best.elongation_mm], "o-", color="C0",
                label=f"FEA calibrated (RMS {best.rms_percent:.1f} %)")
    ax.set_xlabel("pressure P (kPa)")
    ax.set_ylabel("elongation dL (mm)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    top = max(float(target.elongation_mm.max()) * 1.6, 1.0)
    ax.set_ylim(0, top)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
