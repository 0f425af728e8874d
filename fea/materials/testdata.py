"""Readers for stress-strain test data: Soft Robotics Materials Database CSV and the long format.

Two file formats, detected from the content (:func:`read_test_data`):

Soft Robotics Materials Database (SRMD; Marechal, Lindenroth et al., Soft Robotics 8(3), 2021)
    ``;``-separated. A key/value header (``PARAMETER;INFO;URL``, specimen size, machine,
    ``Material;EcoFlex30``...), an empty row, then the columns
    ``Time (s);True Strain;True Stress (MPa);Engineering Strain;Engineering Stress (MPa)``.
    We read the *engineering* columns: engineering strain is a plain ratio (mm/mm, not %:
    the shipped files satisfy ``True Strain = ln(1 + Engineering Strain)`` and engineering
    strain = crosshead speed x time / specimen length, e.g. 450 mm/min x 1 s / 33 mm =
    0.2273), engineering stress is force / undeformed area in the unit in the column name
    (MPa in every shipped file; kPa, Pa and psi are converted). Strain is global (crosshead),
    so it includes the grips' compliance: the database says so, and we keep the data as is.
    Mode: uniaxial tension (ASTM D412 die C).

Long format (used for Treloar's 1944 data, and the simplest way to bring your own data)
    ``,``-separated, ``#`` comment lines, a header with the columns ``mode`` (optional,
    ``uniaxial`` | ``equibiaxial`` | ``pure_shear``; default uniaxial), ``stretch`` or
    ``engineering_strain``, and ``nominal_stress_mpa`` or ``nominal_stress_kpa``.

Both give a :class:`TestData`: per mode the stretch ``l = 1 + engineering strain`` and the
nominal (engineering, first Piola) stress in MPa.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fea.materials.homogeneous import MODES

#: Stress unit in a column name -> factor to MPa.
STRESS_UNITS_TO_MPA = {"mpa": 1.0, "kpa": 1.0e-3, "pa": 1.0e-6, "psi": 6.894757293168e-3}

SRMD_STRAIN_COLUMN = "Engineering Strain"
SRMD_STRESS_COLUMN = "Engineering Stress"


@dataclass(frozen=True)
class ModeCurve:
    """One homogeneous test: stretch (-) and nominal stress (MPa) in the loading direction."""

    mode: str
    stretch: NDArray[np.float64]
    nominal_stress_mpa: NDArray[np.float64]

    @property
    def strain(self) -> NDArray[np.float64]:
        """Engineering strain ``l - 1`` (-)."""
        return self.stretch - 1.0


@dataclass(frozen=True)
class TestData:
    """All curves of one test file, with where they came from."""

    __test__ = False  # not a pytest test class despite the name

    curves: tuple[ModeCurve, ...]
    source: str
    material: str = ""
    file_format: str = ""
    metadata: dict[str, str] = field(default_factory=dict)

    @property
    def modes(self) -> tuple[str, ...]:
        return tuple(c.mode for c in self.curves)

    def curve(self, mode: str) -> ModeCurve:
        for c in self.curves:
            if c.mode == mode:
                return c
        raise ValueError(f"mode = {mode!r} is not allowed: {self.source} has {list(self.modes)}")


def _bad_file(path: Path, why: str) -> ValueError:
    return ValueError(f"FILE = '{path}' is not allowed: {why}")


def _to_float(text: str, path: Path, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise _bad_file(path, f"line {line}, column '{column}': {text!r} is not a number") from None
    if not math.isfinite(value):
        raise _bad_file(path, f"line {line}, column '{column}': {text!r} is not finite")
    return value


def _stress_factor(column: str, path: Path) -> float:
    match = re.search(r"\(([^)]*)\)\s*$", column)
    unit = match.group(1).strip().lower() if match else ""
    if unit not in STRESS_UNITS_TO_MPA:
        raise _bad_file(
            path,
            f"column '{column}': stress unit {unit!r} unknown, expected one of "
            f"{sorted(STRESS_UNITS_TO_MPA)} in parentheses",
        )
    return STRESS_UNITS_TO_MPA[unit]


def _strain_factor(column: str) -> float:
    """Engineering strain given in % is divided by 100; a bare ratio (mm/mm) is kept."""
    return 0.01 if "%" in column else 1.0


def read_srmd_csv(path: str | Path) -> TestData:
    """Read a Soft Robotics Materials Database tensile CSV (uniaxial, engineering columns)."""
    path = Path(path)
    lines = _read_lines(path)
    header_row = None
    metadata: dict[str, str] = {}
    for i, line in enumerate(lines):
        cells = [c.strip() for c in line.split(";")]
        if any(c.startswith(SRMD_STRAIN_COLUMN) for c in cells):
            header_row = i
            break
        if len(cells) >= 2 and cells[0] and cells[0] != "PARAMETER":
            metadata[cells[0]] = cells[1]
    if header_row is None:
        raise _bad_file(path, f"no header row with a column '{SRMD_STRAIN_COLUMN}' found")
    columns = [c.strip() for c in lines[header_row].split(";")]
    strain_col = _find_column(columns, SRMD_STRAIN_COLUMN, path)
    stress_col = _find_column(columns, SRMD_STRESS_COLUMN, path)
    s_factor = _stress_factor(columns[stress_col], path)
    e_factor = _strain_factor(columns[strain_col])
    strain, stress = [], []
    for number, line in enumerate(lines[header_row + 1 :], start=header_row + 2):
        cells = line.split(";")
        if not line.strip() or all(not c.strip() for c in cells):
            continue
        if len(cells) <= max(strain_col, stress_col):
            raise _bad_file(path, f"line {number} has {len(cells)} fields, expected {len(columns)}")
        strain.append(_to_float(cells[strain_col], path, number, columns[strain_col]) * e_factor)
        stress.append(_to_float(cells[stress_col], path, number, columns[stress_col]) * s_factor)
    curve = _make_curve("uniaxial", 1.0 + np.array(strain), np.array(stress), path)
    return TestData(
        (curve,),
        source=path.name,
        material=metadata.get("Material", ""),
        file_format="srmd",
        metadata=metadata,
    )


def read_long_csv(path: str | Path) -> TestData:
    """Read the long format: ``mode, stretch | engineering_strain, nominal_stress_mpa | _kpa``."""
    path = Path(path)
    lines = [ln for ln in _read_lines(path) if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise _bad_file(path, "no data rows")
    reader = csv.DictReader(lines)
    columns = [c.strip() for c in (reader.fieldnames or [])]
    reader.fieldnames = columns
    if "stretch" in columns:
        x_col, x_to_stretch = "stretch", 0.0
    elif "engineering_strain" in columns:
        x_col, x_to_stretch = "engineering_strain", 1.0
    else:
        raise _bad_file(path, f"needs a column 'stretch' or 'engineering_strain'; has {columns}")
    if "nominal_stress_mpa" in columns:
        y_col, y_factor = "nominal_stress_mpa", 1.0
    elif "nominal_stress_kpa" in columns:
        y_col, y_factor = "nominal_stress_kpa", 1.0e-3
    else:
        raise _bad_file(
            path, f"needs a column 'nominal_stress_mpa' or 'nominal_stress_kpa'; has {columns}"
        )
    data: dict[str, tuple[list[float], list[float]]] = {}
    for number, row in enumerate(reader, start=2):
        mode = (row.get("mode") or "uniaxial").strip()
        if mode not in MODES:
            raise _bad_file(
                path, f"row {number}, column 'mode': {mode!r} is not one of {list(MODES)}"
            )
        x = _to_float(row.get(x_col) or "", path, number, x_col) + x_to_stretch
        y = _to_float(row.get(y_col) or "", path, number, y_col) * y_factor
        data.setdefault(mode, ([], []))
        data[mode][0].append(x)
        data[mode][1].append(y)
    curves = tuple(
        _make_curve(mode, np.array(xs), np.array(ys), path) for mode, (xs, ys) in data.items()
    )
    return TestData(curves, source=path.name, material=path.stem, file_format="long")


def read_test_data(path: str | Path) -> TestData:
    """Read either format, detected from the first non-comment line of the file."""
    path = Path(path)
    first = next(
        (ln for ln in _read_lines(path) if ln.strip() and not ln.lstrip().startswith("#")), ""
    )
    if ";" in first:
        return read_srmd_csv(path)
    if "," in first:
        return read_long_csv(path)
    raise _bad_file(
        path,
        "not a Soft Robotics Materials Database CSV (';'-separated) nor the long format "
        "(',' with columns mode, stretch, nominal_stress_mpa)",
    )


def _read_lines(path: Path) -> list[str]:
    if not path.is_file():
        raise _bad_file(path, "no such file")
    try:
        return path.read_text(encoding="utf-8-sig", errors="replace").splitlines()
    except OSError as exc:
        raise _bad_file(path, f"cannot be read ({exc.strerror})") from None


def _find_column(columns: list[str], prefix: str, path: Path) -> int:
    for i, c in enumerate(columns):
        if c.startswith(prefix):
            return i
    raise _bad_file(path, f"no column '{prefix} (...)'; columns are {columns}")


def _make_curve(mode: str, stretch: NDArray, stress: NDArray, path: Path) -> ModeCurve:
    if stretch.size == 0:
        raise _bad_file(path, f"no data rows for mode {mode!r}")
    if np.any(stretch <= 0.0):
        raise _bad_file(path, f"mode {mode!r}: stretch must be > 0 (strain > -1)")
    order = np.argsort(stretch, kind="stable")
    return ModeCurve(mode, stretch[order], stress[order])
