"""``pasoro rig ...``: the command group owned by ``hardware``.

Handlers import heavy modules lazily so ``pasoro --help`` stays fast. Units at this edge:
pressures in kPa, times in s, angles in degrees, lengths in mm.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

PROTOCOL_NAMES = ("single-sweep", "double-sweep", "hold-sweep", "step", "blocked-force")


def _int_list(flag: str, text: str) -> tuple[int, ...]:
    try:
        return tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{flag} = {text!r} is not allowed: comma-separated integers") from None


def _float_list(flag: str, text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{flag} = {text!r} is not allowed: comma-separated numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{flag} = {text!r} is not allowed: finite numbers")
    return values


def _plan_parameters(args: argparse.Namespace):
    from hardware.protocols.plans import PlanParameters

    defaults = PlanParameters()
    kw: dict = {
        "max_kpa": args.max_kpa if args.max_kpa is not None else defaults.max_kpa,
        "step_kpa": args.step_kpa,
        "dwell_s": args.dwell_s,
        "base_kpa": args.base_kpa,
        "base_group": args.base_group,
        "step_to_kpa": args.step_to_kpa,
        "fixture_s": args.fixture_s,
    }
    if args.groups is not None:
        kw["groups"] = _int_list("--groups", args.groups)
    if args.hold_kpa is not None:
        kw["hold_kpa"] = _float_list("--hold-kpa", args.hold_kpa)
    if args.group_sets is not None:
        kw["group_sets"] = tuple(
            _int_list("--group-sets", part) for part in args.group_sets.split(";") if part
        )
    return PlanParameters(**kw)


def _check_port(args: argparse.Namespace) -> None:
    if (args.port is None) == (args.port_file is None):
        raise ValueError(
            f"--port = {args.port}, --port-file = {args.port_file} is not allowed: give exactly"
            " one (a pyserial URL, or the file `pasoro rig simulate --port-file` writes)"
        )


def _run(args: argparse.Namespace) -> dict:
    from hardware.processing.calibration import RigCalibration
    from hardware.protocols.runner import run_protocol

    _check_port(args)
    if args.resume is None and args.protocol is None:
        raise ValueError("PROTOCOL = None is not allowed: give one of "
                         f"{', '.join(PROTOCOL_NAMES)} or --resume RUN_ID")
    params = None if args.resume is not None else _plan_parameters(args)
    calibration = None
    if args.calibration is not None:
        try:
            calibration = RigCalibration.from_json(Path(args.calibration).read_text())
        except OSError as exc:
            raise ValueError(f"--calibration = {args.calibration} is not allowed: {exc}") from exc
    if not 1 <= args.rate_hz <= 1000:
        raise ValueError(f"--rate-hz = {args.rate_hz} is not allowed: 1 to 1000 Hz")
    if not 0 <= args.reconnect_attempts <= 10_000:
        raise ValueError(
            f"--reconnect-attempts = {args.reconnect_attempts} is not allowed: 0 to 10000"
        )
    return run_protocol(
        args.protocol, args.port, args.db, params, port_file=args.port_file, note=args.note,
        resume=args.resume, calibration=calibration,
        max_kpa=args.max_kpa if args.resume is not None else None,
        rate_hz=args.rate_hz, progress=not args.no_progress,
        rig_options={"reconnect_attempts": args.reconnect_attempts},
    )


def _open_db(path: str):
    from hardware.recorder.database import RunDatabase

    if not Path(path).exists():
        raise ValueError(f"--db = {path} is not allowed: no such file")
    return RunDatabase(path)


def _runs(args: argparse.Namespace) -> dict:
    with _open_db(args.db) as db:
        return {"db": args.db, "runs": [r.as_dict() for r in db.list_runs()]}


def _export(args: argparse.Namespace) -> dict:
    with _open_db(args.db) as db:
        n = db.export_csv(args.run, args.csv)
        out = {"run": args.run, "csv": args.csv, "samples": n}
        if args.events_csv:
            import csv

            events = db.events(args.run)
            with open(args.events_csv, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["host_time", "kind", "seq_from", "seq_to", "detail"])
                for e in events:
                    w.writerow([e["host_time"], e["kind"], e["seq_from"], e["seq_to"],
                                json.dumps(e["detail"])])
            out.update(events_csv=args.events_csv, events=len(events))
        out["metadata"] = db.run(args.run)
        return out


def _calibrate(args: argparse.Namespace) -> dict:
    from hardware.host.calibrate import calibrate_at_rest

    _check_port(args)
    if not 0.2 <= args.seconds <= 600:
        raise ValueError(f"--seconds = {args.seconds} is not allowed: 0.2 to 600 s")
    return calibrate_at_rest(
        args.port, args.port_file, args.seconds, args.straight_length_mm, args.force_csv,
        args.force_degree, args.out,
    )


def _bench(args: argparse.Namespace) -> dict:
    from hardware.benchmark import run_benchmark

    return run_benchmark(seconds=args.seconds, rate_hz=args.rate_hz,
                         round_trips=args.round_trips)


def _add_port(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", help="pyserial URL: /dev/ttyACM0, a pty path, "
                   "socket://127.0.0.1:PORT, loop://")
    p.add_argument("--port-file", help="file holding the port path (pasoro rig simulate "
                   "--port-file); re-read on reconnect")


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add this package's sub-commands to ``group`` (each with ``parents=[common]``)."""
    from hardware.cli_simulate import register_simulate

    register_simulate(group, common)

    p = group.add_parser(
        "run", parents=[common], help="run an experiment protocol into a run database",
        description="Run a protocol of the paper's section VI on the rig (or the simulator) "
        "and record every sample into an SQLite run database. Pressures in kPa, times in s. "
        "Groups are the paper's FAE groups 1, 2, 3 (device channels 0, 1, 2).",
    )
    p.add_argument("protocol", nargs="?", choices=PROTOCOL_NAMES, metavar="PROTOCOL",
                   help=f"one of: {', '.join(PROTOCOL_NAMES)} (omit with --resume)")
    _add_port(p)
    p.add_argument("--db", required=True, help="run database file (SQLite, created if missing)")
    p.add_argument("--max-kpa", type=float, help="highest set-point and host limit, kPa "
                   "(default 30; must not exceed the device's max_kpa)")
    p.add_argument("--step-kpa", type=float, default=5.0, help="sweep step, kPa (default 5)")
    p.add_argument("--dwell-s", type=float, default=2.0,
                   help="settling dwell per point, s (default 2); the last quarter is averaged")
    p.add_argument("--groups", help="comma-separated groups 1-3: single-sweep 1 group "
                   "(default 1), double-sweep 2 (default 1,2), hold-sweep HOLD,SWEEP "
                   "(default 1,2), step any (default 1)")
    p.add_argument("--hold-kpa", help="hold-sweep hold levels, kPa (default 10,20,30)")
    p.add_argument("--step-to-kpa", type=float, help="step: step level, kPa (default max)")
    p.add_argument("--base-kpa", type=float, default=10.0,
                   help="blocked-force: base-group pressure that bends the platform to the "
                   "fixture angle, kPa (default 10)")
    p.add_argument("--base-group", type=int, default=1, help="blocked-force: base group")
    p.add_argument("--group-sets", help="blocked-force: sets incremented together, e.g. "
                   "'1;1,2;1,2,3' (default)")
    p.add_argument("--fixture-s", type=float, help="blocked-force: time to fix the plate, s "
                   "(default: --dwell-s)")
    p.add_argument("--rate-hz", type=int, default=200, help="sample rate, Hz (default 200)")
    p.add_argument("--calibration", help="calibration JSON (pasoro rig calibrate --out)")
    p.add_argument("--note", default="", help="operator note stored with the run")
    p.add_argument("--resume", type=int, metavar="RUN_ID",
                   help="resume an interrupted run from its last completed point")
    p.add_argument("--reconnect-attempts", type=int, default=50,
                   help="after a lost link, reopen attempts (back-off 0.02 s doubling to "
                   "0.1 s, so 50 = about 5 s) before the run fails (default 50)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(handler=_run)

    p = group.add_parser("runs", parents=[common], help="list the runs of a run database",
                         description="List runs with sample, gap and fault counts.")
    p.add_argument("--db", required=True, help="run database file")
    p.set_defaults(handler=_runs)

    p = group.add_parser("export", parents=[common], help="export one run's samples to CSV",
                         description="Write a run's samples (kPa, mm, deg/s, m/s^2, counts, "
                         "N, deg) to CSV, optionally its events too.")
    p.add_argument("--db", required=True, help="run database file")
    p.add_argument("--run", type=int, required=True, help="run id (see pasoro rig runs)")
    p.add_argument("--csv", required=True, help="output CSV of samples")
    p.add_argument("--events-csv", help="output CSV of events (gaps, faults, points)")
    p.set_defaults(handler=_export)

    p = group.add_parser("calibrate", parents=[common], help="calibrate IMU, distance, forces",
                         description="Record the rig at rest (straight, unpressurised) for "
                         "--seconds: gyro bias (deg/s), level reference, ultrasonic offset "
                         "(mm); optionally fit force sensors from a CSV (sensor,raw,load_n).")
    _add_port(p)
    p.add_argument("--seconds", type=float, default=2.0, help="rest recording time, s")
    p.add_argument("--straight-length-mm", type=float,
                   help="known central length at rest, mm (gives the distance offset)")
    p.add_argument("--force-csv", help="CSV with columns sensor (1-3), raw, load_n")
    p.add_argument("--force-degree", type=int, default=2, help="force polynomial degree 1-3")
    p.add_argument("--out", required=True, help="calibration JSON to write")
    p.set_defaults(handler=_calibrate)

    p = group.add_parser("bench", parents=[common], help="benchmark the link (pty, TCP)",
                         description="Sustained sample stream over a pseudo-terminal against "
                         "the simulator (lost frames, host CPU) and SET_PRESSURE->ACK round "
                         "trips over pty and TCP loopback.")
    p.add_argument("--seconds", type=float, default=60.0, help="stream duration, s")
    p.add_argument("--rate-hz", type=int, default=1000, help="sample rate, Hz")
    p.add_argument("--round-trips", type=int, default=500, help="round trips per transport")
    p.set_defaults(handler=_bench)
