"""``pasoro rig runs|export|calibrate|status|simulate|bench``: flags -> specs -> the cores."""

from __future__ import annotations

import argparse
import csv
import json
import sys

from hardware.host.calibrate import calibrate_at_rest, fit_forces, parse_force_table
from hardware.host.device import Rig
from hardware.host.errors import CommandRefusedError
from hardware.protocol import wire
from hardware.recorder.database import RunDatabase
from hardware.spec import BenchSpec, CalibrateSpec, SimulateSpec, StatusSpec
from validation.cli.rig_common import check_port, core_errors, spec_from_args
from validation.edge import files
from validation.edge.progress import ProgressRenderer

FLAGS = {
    "port": "--port", "port_file": "--port-file", "seconds": "--seconds",
    "straight_length_mm": "--straight-length-mm", "force_csv": "--force-csv",
    "force_degree": "--force-degree", "out": "--out", "tcp": "--tcp", "faults": "--faults",
    "seed": "--seed", "rate_hz": "--rate-hz", "max_kpa": "--max-kpa",
    "slew_kpa_per_s": "--slew-kpa-per-s", "response_table": "--response-table",
    "fixture_base_kpa": "--fixture-base-kpa",
    "duration_s": "--duration-s", "round_trips": "--round-trips", "run": "--run",
    "db": "--db",
}

STATUS_BITS = {
    wire.STATUS_FAULT_LATCHED: "fault_latched", wire.STATUS_HEARTBEAT_LOST: "heartbeat_lost",
    wire.STATUS_DISTANCE_FAILED: "distance_failed", wire.STATUS_IMU_FAILED: "imu_failed",
    wire.STATUS_FORCE_FAILED: "force_failed",
}


def _open_db(path: str) -> RunDatabase:
    """Read-only: listing and export never change the file (archives on read-only media)."""
    files.input_file("--db", path)
    with core_errors(FLAGS, db=path):
        return RunDatabase(path, readonly=True)


def runs_handler(args: argparse.Namespace) -> dict:
    with _open_db(args.db) as db:
        return {"db": args.db, "runs": [r.as_dict() for r in db.list_runs()]}


def export_handler(args: argparse.Namespace) -> dict:
    files.output_file("--csv", args.csv)
    if args.events_csv:
        files.output_file("--events-csv", args.events_csv)
    with _open_db(args.db) as db, core_errors(FLAGS, db=args.db):
        meta = db.run(args.run)
        n = db.export_csv(args.run, args.csv)
        out = {"run": args.run, "csv": args.csv, "samples": n}
        if args.events_csv:
            events = db.events(args.run)
            with open(args.events_csv, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["host_time", "kind", "seq_from", "seq_to", "detail"])
                for e in events:
                    w.writerow([e["host_time"], e["kind"], e["seq_from"], e["seq_to"],
                                json.dumps(e["detail"])])
            out.update(events_csv=args.events_csv, events=len(events))
        holes = db.holes(args.run)
        out["holes"] = holes
        out["hole_s"] = sum(h["duration_s"] or 0.0 for h in holes)
        out["metadata"] = meta
        return out


def calibrate_handler(args: argparse.Namespace) -> dict:
    spec = spec_from_args(CalibrateSpec, args, FLAGS)
    files.output_file("--out", spec.out)
    forces = None
    if spec.force_csv:
        text = files.read_text("--force-csv", spec.force_csv)
        try:
            forces = fit_forces(parse_force_table(text), spec.force_degree)
        except ValueError as exc:
            raise ValueError(f"--force-csv = {spec.force_csv!r} is not allowed: {exc}") from None
    check_port(spec.port, spec.port_file)
    with ProgressRenderer(enabled=not spec.no_progress) as progress, \
            core_errors(FLAGS, port=spec.port, port_file=spec.port_file):
        rig = Rig(spec.port, port_file=spec.port_file, restore_setpoint=False)
        rig.connect()
        cal, n = calibrate_at_rest(rig, spec.seconds, spec.straight_length_mm, forces,
                                   progress)
    try:
        with open(spec.out, "w") as fh:
            fh.write(cal.to_json())
    except OSError as exc:
        raise ValueError(f"--out = {spec.out!r} is not allowed: {exc.strerror}") from None
    return {"out": spec.out, "samples": n, **cal.to_dict()}


def _status_dict(status) -> dict:
    from hardware.host.session import FAULT_NAMES

    latched = None
    if status.latched_code:
        latched = {"code": status.latched_code,
                   "name": FAULT_NAMES.get(status.latched_code, status.latched_code),
                   "channel": status.latched_channel}
    return {
        "latched": latched,
        "controller": status.controller,
        "status": [name for bit, name in STATUS_BITS.items() if status.status_bits & bit],
        "sample_rate_hz": status.sample_rate_hz,
        "target_kpa": list(status.target_kpa),
        "setpoint_t_us": status.setpoint_t_us,
    }


def status_handler(args: argparse.Namespace) -> dict:
    """Show the device's state; ``--reset-fault`` sends RESET_FAULT and shows it again."""
    spec = spec_from_args(StatusSpec, args, FLAGS)
    check_port(spec.port, spec.port_file)
    with core_errors(FLAGS, port=spec.port, port_file=spec.port_file), \
            Rig(spec.port, port_file=spec.port_file, restore_setpoint=False) as rig:
            before = _status_dict(rig.status())
            out: dict = {"firmware_version": rig.info.firmware_version, **before}
            if spec.reset_fault:
                try:
                    rig.reset_fault()
                except CommandRefusedError as exc:
                    if exc.reason == wire.NAK_FAULT_PERSISTS:
                        raise RuntimeError(
                            "RESET_FAULT refused (FAULT_PERSISTS): a pressure is still above "
                            f"max_kpa or a pressure sensor still fails; latched: "
                            f"{before['latched']}") from None
                    if exc.reason == wire.NAK_NOT_CONTROLLER:
                        raise RuntimeError("RESET_FAULT refused: another host controls the "
                                           "device (one controller at a time)") from None
                    raise
                out = {"firmware_version": rig.info.firmware_version, "reset": True,
                       "was_latched": before["latched"], **_status_dict(rig.status())}
    return out


def simulate_handler(args: argparse.Namespace) -> dict:
    from hardware.simulator.serve import serve

    spec = spec_from_args(SimulateSpec, args, FLAGS)
    if spec.port_file is not None:
        files.output_file("--port-file", spec.port_file)
    if spec.response_table is not None:
        files.read_text("--response-table", spec.response_table)
    with core_errors(FLAGS):
        return serve(spec, sys.stderr)


def bench_handler(args: argparse.Namespace) -> dict:
    from hardware.benchmark import run_benchmark

    spec = spec_from_args(BenchSpec, args, FLAGS)
    with ProgressRenderer(enabled=not spec.no_progress) as progress, core_errors(FLAGS):
        result = run_benchmark(spec.seconds, spec.rate_hz, spec.round_trips, progress)
    if not result.get("ok"):
        print(f"pasoro: failed: {result.get('error')}", file=sys.stderr)
        result["_exit_code"] = 1
    return result


__all__ = ["bench_handler", "calibrate_handler", "export_handler", "runs_handler",
           "simulate_handler", "status_handler"]
