"""``pasoro rig run``: flags -> :class:`hardware.spec.RunSpec` -> ``run_protocol``."""

from __future__ import annotations

import argparse
import json

from hardware.plans.runner import run_protocol
from hardware.processing.calibration import RigCalibration
from hardware.recorder.database import RunDatabase
from hardware.spec import RUN_FLAGS, RunSpec
from validation.cli.rig_common import check_port, core_errors, flagged, spec_from_args
from validation.edge import files
from validation.edge.progress import ProgressRenderer


def read_calibration(path: str) -> RigCalibration:
    """A calibration JSON file (``pasoro rig calibrate --out``); errors name the flag."""
    text = files.read_text("--calibration", path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--calibration = {path!r} is not allowed: not valid JSON "
                         f"({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    if not isinstance(data, dict):
        raise ValueError(f"--calibration = {path!r} is not allowed: a JSON object is needed")
    try:
        return RigCalibration.from_dict(data)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"--calibration = {path!r} is not allowed: {exc}") from None


def run_handler(args: argparse.Namespace) -> dict:
    spec = spec_from_args(RunSpec, args, RUN_FLAGS)
    files.output_file("--db", spec.db)
    with core_errors(RUN_FLAGS, db=spec.db):
        RunDatabase.check_writable(spec.db)  # before the port: nothing opened or written yet
        if spec.resume is not None:
            with RunDatabase(spec.db, readonly=True) as db:
                db.run(spec.resume, field="resume")
                db.check_resumable(spec.resume)
    calibration = read_calibration(spec.calibration) if spec.calibration else None
    params = None
    if spec.resume is None:
        try:
            params = spec.plan_parameters()
        except ValueError as exc:
            raise ValueError(flagged(str(exc), RUN_FLAGS)) from None
    check_port(spec.port, spec.port_file)
    with ProgressRenderer(enabled=not spec.no_progress) as progress, \
            core_errors(RUN_FLAGS, port=spec.port, port_file=spec.port_file, db=spec.db):
        return run_protocol(
            spec.protocol, spec.port, spec.db, params, port_file=spec.port_file,
            note=spec.note, resume=spec.resume, calibration=calibration,
            max_kpa=spec.max_kpa if spec.resume is not None else None,
            rate_hz=spec.rate_hz, progress=progress,
            rig_options={"reconnect_attempts": spec.reconnect_attempts},
        )
