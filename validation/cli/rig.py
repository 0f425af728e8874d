"""``pasoro rig ...``: the edge of the ``hardware`` package (parsers; handlers in rig_*.py).

Units at this edge: pressures in kPa, times in s, angles in degrees, lengths in mm. Flags
without a default here take the spec's (``hardware/spec.py``), which takes its ranges from
``hardware/limits.py``. ``--max-kpa`` means one thing: the highest pressure the component the
command drives may command (``rig run``: the plan's top set-point and the host's limit;
``rig simulate``: the firmware's limit), 1 to 200 kPa.
"""

from __future__ import annotations

import argparse

from hardware import limits
from hardware.plans.plans import PROTOCOLS
from validation.cli.rig_run import run_handler
from validation.cli.rig_tools import (
    bench_handler,
    calibrate_handler,
    export_handler,
    runs_handler,
    simulate_handler,
    status_handler,
)

SIMULATE_DESCRIPTION = (
    "Run the rig firmware (hardware/firmware) on a simulated rig in real time: valves with "
    "first-order lag, noisy sensors, the platform's response from the paper's model or a "
    "response table. Serves a pseudo-terminal (its path is written to --port-file; open it "
    "with pyserial) and/or TCP on 127.0.0.1 (pyserial URL socket://127.0.0.1:PORT) until "
    "SIGINT/SIGTERM or --duration-s. One host at a time controls it; others may read. Status "
    "and every injected fault go to stderr as JSON lines; the summary is printed at exit. "
    "Protocol: hardware/PROTOCOL.md."
)


def _add_port(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", help="pyserial URL: /dev/ttyACM0, a pty path, "
                   "socket://127.0.0.1:PORT, loop://")
    p.add_argument("--port-file", help="file holding the port path (pasoro rig simulate "
                   "--port-file); re-read on reconnect")


def _register_run(group, common) -> None:
    p = group.add_parser(
        "run", parents=[common], help="run an experiment protocol into a run database",
        description="Run a protocol of the paper's section VI on the rig (or the simulator) "
        "and record every sample into an SQLite run database. Pressures in kPa, times in s. "
        "Groups are the paper's FAE groups 1, 2, 3 (device channels 0, 1, 2). A bad port or "
        "database, or a device that is latched or controlled by another host, is refused "
        "before any run is recorded.",
    )
    p.add_argument("protocol", nargs="?", choices=PROTOCOLS, metavar="PROTOCOL",
                   help=f"one of: {', '.join(PROTOCOLS)} (omit with --resume)")
    _add_port(p)
    p.add_argument("--db", required=True, help="run database file (SQLite, created if missing)")
    p.add_argument("--max-kpa", type=float, help="the plan's highest set-point and the host's "
                   f"limit, kPa (default {limits.PLAN_MAX_KPA:g}; at most the device's "
                   "max_kpa; with --resume: the host limit, not below the plan's)")
    p.add_argument("--step-kpa", type=float, help="sweep step, kPa (default 5)")
    p.add_argument("--dwell-s", type=float,
                   help="settling dwell per point, s (default 2); the last quarter is averaged")
    p.add_argument("--groups", help="comma-separated groups 1-3: single-sweep 1 group "
                   "(default 1), double-sweep 2 (default 1,2), hold-sweep HOLD,SWEEP "
                   "(default 1,2), step any (default 1)")
    p.add_argument("--hold-kpa", help="hold-sweep hold levels, kPa (default 10,20,30)")
    p.add_argument("--step-to-kpa", type=float, help="step: step level, kPa (default max)")
    p.add_argument("--base-kpa", type=float,
                   help="blocked-force: base-group pressure that bends the platform to the "
                   "fixture angle, kPa (default 10)")
    p.add_argument("--base-group", type=int, help="blocked-force: base group (default 1)")
    p.add_argument("--group-sets", help="blocked-force: sets incremented together, e.g. "
                   "'1;1,2;1,2,3' (default)")
    p.add_argument("--fixture-s", type=float, help="blocked-force: time to fix the plate, s "
                   "(default: --dwell-s)")
    p.add_argument("--rate-hz", type=int, help="sample rate, Hz, 1-1000 (default: keep the "
                   "device's rate; the rate in effect is stored with the run and printed)")
    p.add_argument("--calibration", help="calibration JSON (pasoro rig calibrate --out)")
    p.add_argument("--note", help="operator note stored with the run")
    p.add_argument("--resume", type=int, metavar="RUN_ID",
                   help="resume an interrupted run from its last completed point")
    p.add_argument("--reconnect-attempts", type=int,
                   help="after a lost link, reopen attempts (back-off 0.02 s doubling to "
                   "0.1 s, so 50 = about 5 s) before the run fails (default 50)")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=run_handler)


def _register_db(group, common) -> None:
    p = group.add_parser("runs", parents=[common], help="list the runs of a run database",
                         description="List runs with sample, gap, hole and fault counts "
                         "(opened read-only).")
    p.add_argument("--db", required=True, help="run database file")
    p.set_defaults(handler=runs_handler)

    p = group.add_parser("export", parents=[common], help="export one run's samples to CSV",
                         description="Write a run's samples (kPa, mm, deg/s, m/s^2, counts, "
                         "N, deg) to CSV, optionally its events too; list its holes "
                         "(opened read-only).")
    p.add_argument("--db", required=True, help="run database file")
    p.add_argument("--run", type=int, required=True, help="run id (see pasoro rig runs)")
    p.add_argument("--csv", required=True, help="output CSV of samples")
    p.add_argument("--events-csv", help="output CSV of events (gaps, faults, points)")
    p.set_defaults(handler=export_handler)


def _register_device(group, common) -> None:
    p = group.add_parser("calibrate", parents=[common], help="calibrate IMU, distance, forces",
                         description="Record the rig at rest (straight, unpressurised) for "
                         "--seconds: gyro bias (deg/s), level reference, ultrasonic offset "
                         "(mm); optionally fit force sensors from a CSV (sensor,raw,load_n).")
    _add_port(p)
    p.add_argument("--seconds", type=float, help="rest recording time, s (default 2)")
    p.add_argument("--straight-length-mm", type=float,
                   help=f"known central length at rest, mm ({limits.MIN_LENGTH_MM:g} to "
                   f"{limits.MAX_LENGTH_MM:g}; gives the distance offset)")
    p.add_argument("--force-csv", help="CSV with columns sensor (1-3), raw, load_n")
    p.add_argument("--force-degree", type=int, help="force polynomial degree 1-3 (default 2)")
    p.add_argument("--out", required=True, help="calibration JSON to write")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=calibrate_handler)

    p = group.add_parser("status", parents=[common], help="show (and reset) a latched fault",
                         description="Read the device's STATUS: latched fault, controller, "
                         "sensor status, rate, set-point. --reset-fault sends RESET_FAULT "
                         "(refused while the cause persists), so a latched run can resume.")
    _add_port(p)
    p.add_argument("--reset-fault", action="store_true", help="clear a latched fault")
    p.set_defaults(handler=status_handler)

    p = group.add_parser("simulate", parents=[common], help="serve a simulated rig over a "
                         "pty / TCP", description=SIMULATE_DESCRIPTION)
    p.add_argument("--port-file", metavar="FILE",
                   help="write the pseudo-terminal's path (a stable symlink) to FILE")
    p.add_argument("--tcp", type=int, metavar="PORT",
                   help="also listen on 127.0.0.1:PORT (0 = any free port, shown on stderr)")
    p.add_argument("--faults", metavar="SPEC",
                   help="seeded fault injection, e.g. 'corrupt=0.001,drop=0.001,stall=2.0@5s,"
                        "disconnect@10s,sensor=distance@3s,stuck=0@4s' (times in s)")
    p.add_argument("--seed", type=int, help="seed of all noise and faults (>= 0, default 0)")
    p.add_argument("--rate-hz", type=int, help="sample rate after boot in Hz, 0..1000 "
                   f"(default {limits.BOOT_SAMPLE_RATE_HZ})")
    p.add_argument("--max-kpa", type=float, help="the firmware's pressure limit in kPa, "
                   f"{limits.MIN_MAX_KPA:g}..{limits.CEILING_KPA:g} "
                   f"(default {limits.DEVICE_MAX_KPA:g})")
    p.add_argument("--slew-kpa-per-s", type=float,
                   help="firmware slew-rate limit in kPa/s, 0.1..1e5 (default 100)")
    p.add_argument("--response-table", metavar="CSV",
                   help="platform response table (p0_kpa,p1_kpa,p2_kpa,alpha_deg,theta_deg,"
                        "length_mm[,f0_n,f1_n,f2_n]); default: the paper's model")
    p.add_argument("--fixture-base-kpa", type=float, nargs=3, metavar=("P1", "P2", "P3"),
                   help="the blocked-force fixture (Figs. 21-24): the plate is fixed where "
                        "these group pressures (kPa) bend it; the force sensors then read "
                        "eq. (20)'s force of each increment")
    p.add_argument("--duration-s", type=float,
                   help="stop after this many seconds (default: serve until SIGINT/SIGTERM)")
    p.set_defaults(handler=simulate_handler)

    p = group.add_parser("bench", parents=[common], help="benchmark the link (pty, TCP)",
                         description="Sustained sample stream over a pseudo-terminal against "
                         "the simulator (lost frames, host CPU) and SET_PRESSURE->ACK round "
                         "trips over pty and TCP loopback. With --json the result is printed "
                         "also when a part fails (exit 1, its error in 'error').")
    p.add_argument("--seconds", type=float, help="stream duration, s (default 60)")
    p.add_argument("--rate-hz", type=int, help="sample rate, Hz (default 1000)")
    p.add_argument("--round-trips", type=int, help="round trips per transport (default 500)")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=bench_handler)


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add the ``rig`` sub-commands to ``group`` (each with ``parents=[common]``)."""
    _register_device(group, common)
    _register_run(group, common)
    _register_db(group, common)


__all__ = ["register"]
