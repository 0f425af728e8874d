"""Rest calibration from the live rig, and force-sensor fits from a table of loads."""

from __future__ import annotations

import csv
import io
import math
import time

import numpy as np

from hardware.host.device import Rig
from hardware.host.safety import vent_on_signals
from hardware.processing.calibration import RigCalibration
from hardware.processing.force import fit_force_calibration
from hardware.protocol.messages import Header, Sample

FORCE_COLUMNS = ("sensor", "raw", "load_n")


def parse_force_table(text: str) -> dict[int, list[tuple[float, float]]]:
    """``(raw, load_n)`` pairs per sensor 1-3 from CSV text with columns sensor, raw, load_n.

    Errors name the line and the column: ``line 3: raw = 'abc' is not allowed: a number``.
    """
    rows: dict[int, list[tuple[float, float]]] = {1: [], 2: [], 3: []}
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames is None or not set(FORCE_COLUMNS) <= set(reader.fieldnames):
        raise ValueError(f"columns = {reader.fieldnames} is not allowed: need "
                         f"{list(FORCE_COLUMNS)}")
    for line, row in enumerate(reader, start=2):
        values = {}
        for name in FORCE_COLUMNS:
            cell = row[name]
            try:
                values[name] = float(cell)
            except (TypeError, ValueError):
                raise ValueError(f"line {line}: {name} = {cell!r} is not allowed: a number"
                                 ) from None
            if not math.isfinite(values[name]):
                raise ValueError(f"line {line}: {name} = {cell!r} is not allowed: finite")
        sensor = values["sensor"]
        if sensor not in (1.0, 2.0, 3.0):
            raise ValueError(f"line {line}: sensor = {row['sensor']!r} is not allowed: 1, 2, 3")
        rows[int(sensor)].append((values["raw"], values["load_n"]))
    return rows


def fit_forces(rows: dict[int, list[tuple[float, float]]], degree: int) -> tuple:
    """A polynomial fit (load in N of raw counts) per sensor with data, else None."""
    return tuple(
        fit_force_calibration(*zip(*rows[s], strict=True), degree=degree) if rows[s] else None
        for s in (1, 2, 3)
    )


def calibrate_at_rest(
    rig: Rig,
    seconds: float,
    straight_length_mm: float | None = None,
    forces: tuple | None = None,
    progress=None,
) -> tuple[RigCalibration, int]:
    """Record ``seconds`` (s) at rest on a connected ``rig`` (vented first); return the
    calibration (gyro bias, level, ultrasonic offset for ``straight_length_mm`` mm, force
    fits) and the number of samples used."""
    gyro, accel, dist = [], [], []

    def on_sample(host_time: float, header: Header, s: Sample) -> None:
        gyro.append(s.gyro_dps)
        accel.append(s.accel_mps2)
        dist.append(s.distance_mm)

    rig.on_sample = on_sample
    with vent_on_signals(rig):  # closes (and vents) on every way out
        rig.vent()
        t0 = time.monotonic()
        while (elapsed := time.monotonic() - t0) < seconds:
            if progress is not None:
                progress("rest", round(elapsed, 1), seconds, f"{len(gyro)} samples")
            time.sleep(min(0.25, max(0.0, seconds - elapsed)))
        if progress is not None:
            progress("rest", seconds, seconds, f"{len(gyro)} samples")
    if len(gyro) < 20:
        raise RuntimeError(f"only {len(gyro)} samples in {seconds} s: is the rig streaming?")
    cal = RigCalibration().with_rest_data(np.array(gyro), np.array(accel), np.array(dist),
                                          straight_length_mm)
    if forces is not None:
        cal = RigCalibration.from_dict({**cal.to_dict(),
                                        "force": [None if f is None else f.to_dict()
                                                  for f in forces]})
    return cal, len(gyro)
