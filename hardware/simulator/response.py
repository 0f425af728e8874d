"""The platform's quasi-static response to the three group pressures.

Two sources, one interface ``evaluate(pressures_kpa) -> Response``:

- :class:`ModelResponse`: the paper's closed-form chain, ``model.chain.forward_chain``
  (imported lazily). Pressures are clamped into the law's valid range first, because the
  plant must answer whatever the valves do; the model gives no contact forces (0 N).
- :class:`TableResponse`: a CSV table (e.g. from FEA or a measured rig), columns
  ``p0_kpa, p1_kpa, p2_kpa, alpha_deg, theta_deg, length_mm`` and optionally
  ``f0_n, f1_n, f2_n`` (forces on the three force sensors, N). Between rows it interpolates
  linearly (Delaunay simplices over the pressure columns that vary; ``numpy.interp`` for a
  one-column sweep) and takes the nearest row outside the table's hull. It interpolates the
  bending vector ``(alpha cos theta, alpha sin theta)`` rather than theta itself, because
  theta is undefined at alpha = 0 and wraps at +-180 deg.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

PRESSURE_COLUMNS = ("p0_kpa", "p1_kpa", "p2_kpa")
ATTITUDE_COLUMNS = ("alpha_deg", "theta_deg", "length_mm")
FORCE_COLUMNS = ("f0_n", "f1_n", "f2_n")


class Response(NamedTuple):
    """Quasi-static attitude (rad, mm) and sensor forces (N) for one pressure triple."""

    alpha_rad: float
    theta_rad: float
    length_mm: float
    forces_n: tuple[float, float, float]


class ModelResponse:
    """``model.chain.forward_chain`` with the default (or given) robot parameters."""

    def __init__(self, params=None) -> None:
        try:
            from model.chain import forward_chain
            from model.parameters import DEFAULT_PARAMETERS
        except ImportError as exc:  # pragma: no cover - model ships with the project
            raise RuntimeError(
                f"model.chain.forward_chain is not available ({exc}); pass --response-table"
            ) from exc
        self._forward = forward_chain
        self.params = params if params is not None else DEFAULT_PARAMETERS
        law = self.params.law
        self._lo, self._hi = float(law.min_pressure_kpa), float(law.max_pressure_kpa)

    def evaluate(self, pressures_kpa) -> Response:
        p = np.clip(np.asarray(pressures_kpa, dtype=float), self._lo, self._hi)
        r = self._forward(p, self.params)
        return Response(float(r.alpha_rad), float(r.theta_rad), float(r.length_mm), (0.0,) * 3)


class TableResponse:
    """Interpolated response table (see module docstring for the columns)."""

    def __init__(self, pressures_kpa: np.ndarray, outputs: np.ndarray, source: str) -> None:
        self.source = source
        self.pressures_kpa = pressures_kpa
        self.outputs = outputs  # columns: bx_rad, by_rad, length_mm, f0, f1, f2
        span = pressures_kpa.max(axis=0) - pressures_kpa.min(axis=0)
        self._varying = [k for k in range(3) if span[k] > 0]
        self._interp = None
        self._nearest = None
        if len(self._varying) >= 2:
            from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

            points = pressures_kpa[:, self._varying]
            try:
                self._interp = LinearNDInterpolator(points, outputs)
            except Exception as exc:  # scipy raises QhullError for degenerate points
                raise ValueError(
                    f"response table {source}: its pressure rows are degenerate "
                    f"(all on one line or plane in the varying columns): {exc}"
                ) from exc
            self._nearest = NearestNDInterpolator(points, outputs)
        elif len(self._varying) == 1:
            k = self._varying[0]
            order = np.argsort(pressures_kpa[:, k])
            self._x = pressures_kpa[order, k]
            self._y = outputs[order]

    @classmethod
    def from_csv(cls, path: str | Path) -> TableResponse:
        """Load and validate a table; errors name the file, row and column."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"response table {path} is not allowed: no such file")
        with path.open(newline="") as handle:
            reader = csv.DictReader(handle)
            header = [h.strip() for h in (reader.fieldnames or [])]
            missing = [c for c in (*PRESSURE_COLUMNS, *ATTITUDE_COLUMNS) if c not in header]
            if missing:
                raise ValueError(
                    f"--response-table = {path}: missing column(s) {missing}; need "
                    f"{list(PRESSURE_COLUMNS + ATTITUDE_COLUMNS)} and optionally "
                    f"{list(FORCE_COLUMNS)}"
                )
            has_forces = all(c in header for c in FORCE_COLUMNS)
            rows_p, rows_out = [], []
            for line, row in enumerate(reader, start=2):
                row = {k.strip(): v for k, v in row.items() if k is not None}
                values = {}
                wanted = PRESSURE_COLUMNS + ATTITUDE_COLUMNS + (FORCE_COLUMNS if has_forces else ())
                for column in wanted:
                    try:
                        values[column] = float(row[column])
                    except (TypeError, ValueError):
                        raise ValueError(
                            f"--response-table = {path}, line {line}: {column} = "
                            f"{row.get(column)!r} is not a number"
                        ) from None
                    if not math.isfinite(values[column]):
                        raise ValueError(
                            f"--response-table = {path}, line {line}: {column} = "
                            f"{values[column]} is not allowed: must be finite"
                        )
                if any(values[c] < 0 for c in PRESSURE_COLUMNS):
                    raise ValueError(
                        f"--response-table = {path}, line {line}: pressures must be >= 0 kPa"
                    )
                if not 0.0 <= values["alpha_deg"] < 90.0 or values["length_mm"] <= 0:
                    raise ValueError(
                        f"--response-table = {path}, line {line}: alpha_deg = "
                        f"{values['alpha_deg']}, length_mm = {values['length_mm']} is not "
                        "allowed: need 0 <= alpha_deg < 90 and length_mm > 0"
                    )
                alpha = math.radians(values["alpha_deg"])
                theta = math.radians(values["theta_deg"])
                forces = [values[c] for c in FORCE_COLUMNS] if has_forces else [0.0] * 3
                rows_p.append([values[c] for c in PRESSURE_COLUMNS])
                rows_out.append(
                    [alpha * math.cos(theta), alpha * math.sin(theta), values["length_mm"], *forces]
                )
        if not rows_p:
            raise ValueError(f"--response-table = {path} has no data rows")
        return cls(np.array(rows_p), np.array(rows_out), str(path))

    def evaluate(self, pressures_kpa) -> Response:
        p = np.asarray(pressures_kpa, dtype=float)
        if self._interp is not None:
            q = p[self._varying][None, :]
            out = self._interp(q)[0]
            if not np.isfinite(out).all():
                out = self._nearest(q)[0]
        elif self._varying:
            k = self._varying[0]
            out = np.array([np.interp(p[k], self._x, self._y[:, j]) for j in range(6)])
        else:
            out = self.outputs[0]
        bx, by, length = float(out[0]), float(out[1]), float(out[2])
        alpha = math.hypot(bx, by)
        theta = math.atan2(by, bx) if alpha > 0 else 0.0
        return Response(alpha, theta, length, (float(out[3]), float(out[4]), float(out[5])))
