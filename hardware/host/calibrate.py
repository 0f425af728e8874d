"""``pasoro rig calibrate``: rest calibration from the live rig, force fits from a CSV."""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from hardware.host.rig import Rig
from hardware.host.safety import vent_on_signals
from hardware.processing.calibration import RigCalibration
from hardware.processing.force import fit_force_calibration
from hardware.protocol.messages import Header, Sample


def force_calibrations_from_csv(path: str | Path, degree: int) -> tuple:
    """Fit each sensor listed in a CSV with columns ``sensor`` (1-3), ``raw``, ``load_n``."""
    rows: dict[int, list[tuple[float, float]]] = {1: [], 2: [], 3: []}
    try:
        with open(path, newline="") as fh:
            reader = csv.DictReader(fh)
            need = {"sensor", "raw", "load_n"}
            if reader.fieldnames is None or not need <= set(reader.fieldnames):
                raise ValueError(
                    f"--force-csv = {path} is not allowed: needs columns {sorted(need)}, "
                    f"has {reader.fieldnames}"
                )
            for line, row in enumerate(reader, start=2):
                sensor = int(row["sensor"])
                if sensor not in rows:
                    raise ValueError(
                        f"--force-csv line {line}: sensor = {sensor} is not allowed: 1, 2, 3"
                    )
                rows[sensor].append((float(row["raw"]), float(row["load_n"])))
    except OSError as exc:
        raise ValueError(f"--force-csv = {path} is not allowed: {exc}") from exc
    return tuple(
        fit_force_calibration(*zip(*rows[s], strict=True), degree=degree) if rows[s] else None
        for s in (1, 2, 3)
    )


def calibrate_at_rest(
    port: str | None,
    port_file: str | None,
    seconds: float,
    straight_length_mm: float | None,
    force_csv: str | None,
    force_degree: int,
    out: str,
) -> dict:
    """Record ``seconds`` at rest, build the calibration, write it as JSON to ``out``."""
    forces = force_calibrations_from_csv(force_csv, force_degree) if force_csv else None
    gyro, accel, dist = [], [], []

    def on_sample(host_time: float, header: Header, s: Sample) -> None:
        gyro.append(s.gyro_dps)
        accel.append(s.accel_mps2)
        dist.append(s.distance_mm)

    rig = Rig(port, port_file=port_file, on_sample=on_sample)
    rig.connect()
    with vent_on_signals(rig):  # closes (and vents) on every way out
        rig.vent()
        time.sleep(seconds)
    if len(gyro) < 20:
        raise RuntimeError(f"only {len(gyro)} samples in {seconds} s: is the rig streaming?")
    cal = RigCalibration().with_rest_data(np.array(gyro), np.array(accel), np.array(dist),
                                          straight_length_mm)
    if forces is not None:
        cal = RigCalibration.from_dict({**cal.to_dict(),
                                        "force": [None if f is None else f.to_dict()
                                                  for f in forces]})
    Path(out).write_text(cal.to_json())
    return {"out": out, "samples": len(gyro), **cal.to_dict()}
