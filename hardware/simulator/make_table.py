"""Write a platform response table for the simulator (``--response-table``).

``python -m hardware.simulator.make_table --out FILE [--max-kpa X] [--step-kpa X]`` evaluates
the paper's forward chain (``model.chain.forward_chain``: pressure law -> FAE lengths ->
attitude by the inverse of eqs. (1)-(3)) on the full grid ``0, step, ..., max`` kPa of the
three group pressures and writes the columns :class:`~hardware.simulator.response.TableResponse`
reads: ``p0_kpa,p1_kpa,p2_kpa,alpha_deg,theta_deg,length_mm,f0_n,f1_n,f2_n``.

The model's platform is free, so it presses on nothing: the force columns are 0 N. FEA
results or rig recordings are converted the same way: build rows of (three pressures in
kPa, alpha and theta in degrees, central length in mm, three sensor forces in N) and pass
them to :func:`write_response_table`, which checks them as the simulator will.
``hardware/simulator/example_response.csv`` is this module's output with the defaults.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

from hardware.simulator.response import ATTITUDE_COLUMNS, FORCE_COLUMNS, PRESSURE_COLUMNS

HEADER = (*PRESSURE_COLUMNS, *ATTITUDE_COLUMNS, *FORCE_COLUMNS)
#: The shipped example's grid: 0-60 kPa (the simulator's default limit) in 15 kPa steps.
DEFAULT_MAX_KPA = 60.0
DEFAULT_STEP_KPA = 15.0
EXAMPLE_TABLE = Path(__file__).with_name("example_response.csv")


def pressure_levels(max_kpa: float, step_kpa: float) -> list[float]:
    """``0, step, 2 step, ...`` up to ``max_kpa`` (the last step may be short), in kPa."""
    if not (math.isfinite(max_kpa) and max_kpa > 0):
        raise ValueError(f"--max-kpa = {max_kpa} is not allowed: a number > 0 kPa")
    if not (math.isfinite(step_kpa) and 0 < step_kpa <= max_kpa):
        raise ValueError(f"--step-kpa = {step_kpa} is not allowed: 0 < step <= --max-kpa")
    n = math.floor(max_kpa / step_kpa + 1e-9)
    levels = [round(k * step_kpa, 9) for k in range(n + 1)]
    if max_kpa - levels[-1] > 1e-9:
        levels.append(max_kpa)
    return levels


def model_rows(levels_kpa: Sequence[float], params=None) -> list[tuple[float, ...]]:
    """One row per grid point (all pressure triples of ``levels_kpa``) from the model.

    Theta is undefined for a straight platform (alpha = 0); it is written as 0 there.
    """
    import numpy as np

    from model.chain import forward_chain
    from model.parameters import DEFAULT_PARAMETERS

    params = DEFAULT_PARAMETERS if params is None else params
    hi = float(params.law.max_pressure_kpa)
    if max(levels_kpa) > hi:
        raise ValueError(
            f"--max-kpa = {max(levels_kpa):g} is not allowed: the model's pressure law is "
            f"valid up to {hi:.2f} kPa"
        )
    grid = np.array([(a, b, c) for a in levels_kpa for b in levels_kpa for c in levels_kpa],
                    dtype=float)
    r = forward_chain(grid, params)
    theta_deg = np.where(r.theta_defined, np.degrees(r.theta_rad), 0.0)
    return [
        (*map(float, p), float(np.degrees(a)), float(t), float(length), 0.0, 0.0, 0.0)
        for p, a, t, length in zip(grid, r.alpha_rad, theta_deg, r.length_mm, strict=True)
    ]


def write_response_table(path: str | Path, rows: Iterable[Sequence[float]]) -> int:
    """Write ``rows`` (columns :data:`HEADER`, kPa / deg / mm / N) to ``path``; return the
    row count. Rows are checked as ``TableResponse.from_csv`` checks them."""
    checked = []
    for k, row in enumerate(rows, start=1):
        if len(row) != len(HEADER):
            raise ValueError(f"row {k} has {len(row)} values, need {len(HEADER)}: {HEADER}")
        values = [float(v) for v in row]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"row {k} = {values} is not allowed: values must be finite")
        if min(values[:3]) < 0 or not 0 <= values[3] < 90 or values[5] <= 0:
            raise ValueError(
                f"row {k} = {values} is not allowed: pressures >= 0 kPa, "
                "0 <= alpha_deg < 90, length_mm > 0"
            )
        checked.append(values)
    if not checked:
        raise ValueError("rows = [] is not allowed: a table needs at least one row")
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(HEADER)
        writer.writerows([f"{v:.6g}" for v in row[:3]] + [f"{v:.6f}" for v in row[3:]]
                         for row in checked)
    return len(checked)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m hardware.simulator.make_table",
        description="Write the model's platform response on a pressure grid as a simulator "
        "response table (pasoro rig simulate --response-table FILE).",
    )
    parser.add_argument("--out", required=True, help="CSV file to write")
    parser.add_argument("--max-kpa", type=float, default=DEFAULT_MAX_KPA,
                        help=f"highest grid pressure, kPa (default {DEFAULT_MAX_KPA:g})")
    parser.add_argument("--step-kpa", type=float, default=DEFAULT_STEP_KPA,
                        help=f"grid step, kPa (default {DEFAULT_STEP_KPA:g})")
    args = parser.parse_args(argv)
    try:
        n = write_response_table(args.out, model_rows(pressure_levels(args.max_kpa,
                                                                      args.step_kpa)))
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.out}: {n} rows")
    return 0


if __name__ == "__main__":
    sys.exit(main())
