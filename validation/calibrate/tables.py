"""Markdown tables of a calibration for docs/calibration.md (kPa, mm, deg)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from validation.calibrate.loop import LoopRow
from validation.calibrate.target import Target


def calibration_table(target: Target, pressures_kpa: Sequence[float],
                      elongation_mm: Sequence[float], fea_label: str = "FEA (mm)") -> str:
    """P, FEA, target, difference at the target's pressures (FEA interpolated in its steps)."""
    from validation.calibrate.objective import fea_at

    values, _ = fea_at(pressures_kpa, elongation_mm, target.pressures_kpa)
    lines = [f"| P (kPa) | {fea_label} | {target.name} (mm) | difference (mm) |",
             "|---:|---:|---:|---:|"]
    for p, f, t in zip(target.pressures_kpa, values, target.elongation_mm, strict=True):
        lines.append(f"| {p:g} | {f:.2f} | {t:.2f} | {f - t:+.2f} |")
    rms = float(np.sqrt(np.mean((values - target.elongation_mm) ** 2)))
    lines.append(f"| RMS | | | {rms:.2f} mm = {100 * rms / target.range_mm:.1f} % of "
                 f"{target.range_mm:.2f} mm |")
    return "\n".join(lines)


def loop_table(rows: Sequence[LoopRow], fea_deg: dict[str, float] | None = None) -> str:
    """Load case, group pressures, alpha under the paper law, the FEA-fitted law, robot FEA."""
    fea_deg = fea_deg or {}
    lines = ["| load case | P1, P2, P3 (kPa) | model, paper law (deg) | model, FEA-fitted law "
             "(deg) | robot FEA (deg) |", "|---|---|---:|---:|---:|"]
    for r in rows:
        fea = fea_deg.get(r.case)
        lines.append(f"| {r.case} | {', '.join(f'{p:g}' for p in r.pressures_kpa)} | "
                     f"{r.alpha_paper_deg:.1f} | {r.alpha_fea_law_deg:.1f} | "
                     f"{'—' if fea is None else f'{fea:.1f}'} |")
    return "\n".join(lines)
