"""``pasoro rig simulate``: serve the firmware on a simulated rig over a pty and/or TCP.

Registered by ``hardware/cli.py`` through :func:`register_simulate`. Heavy imports happen
inside the handler so ``pasoro --help`` stays fast.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys

DESCRIPTION = (
    "Run the rig firmware (hardware/firmware) on a simulated rig in real time: valves with "
    "first-order lag, noisy sensors, the platform's response from the paper's model or a "
    "response table. Serves a pseudo-terminal (its path is written to --port-file; open it "
    "with pyserial) and/or TCP on 127.0.0.1 (pyserial URL socket://127.0.0.1:PORT) until "
    "SIGINT/SIGTERM or --duration-s. Status and every injected fault go to stderr as JSON "
    "lines; the summary is printed at exit. Protocol: hardware/PROTOCOL.md."
)


def register_simulate(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``simulate`` to the ``rig`` group."""
    p = group.add_parser(
        "simulate", parents=[common], help="serve a simulated rig over a pty / TCP",
        description=DESCRIPTION,
    )
    add_simulate_arguments(p)
    p.set_defaults(handler=simulate_handler)


def add_simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port-file", metavar="FILE",
                   help="write the pseudo-terminal's path (a stable symlink) to FILE")
    p.add_argument("--tcp", type=int, metavar="PORT",
                   help="also listen on 127.0.0.1:PORT (0 = any free port, shown on stderr)")
    p.add_argument("--faults", metavar="SPEC", default="",
                   help="seeded fault injection, e.g. 'corrupt=0.001,drop=0.001,stall=2.0@5s,"
                        "disconnect@10s,sensor=distance@3s,stuck=0@4s' (times in s)")
    p.add_argument("--seed", type=int, default=0, help="seed of all noise and faults (>= 0)")
    p.add_argument("--rate-hz", type=int, default=200,
                   help="sample rate after boot in Hz, 0..1000 (default 200)")
    p.add_argument("--max-kpa", type=float, default=60.0,
                   help="firmware pressure limit in kPa, 1..500 (default 60)")
    p.add_argument("--slew-kpa-per-s", type=float, default=100.0,
                   help="firmware slew-rate limit in kPa/s, 0.1..1e5 (default 100)")
    p.add_argument("--response-table", metavar="CSV",
                   help="platform response table (p0_kpa,p1_kpa,p2_kpa,alpha_deg,theta_deg,"
                        "length_mm[,f0_n,f1_n,f2_n]); default: the paper's model")
    p.add_argument("--duration-s", type=float,
                   help="stop after this many seconds (default: serve until SIGINT/SIGTERM)")


def _check_args(args: argparse.Namespace) -> None:
    """Reject bad flags before anything is opened."""
    if args.port_file is None and args.tcp is None:
        raise ValueError("--port-file / --tcp = none given is not allowed: give at least one")
    if args.tcp is not None and not 0 <= args.tcp <= 65535:
        raise ValueError(f"--tcp = {args.tcp} is not allowed: 0..65535")
    if args.seed < 0:
        raise ValueError(f"--seed = {args.seed} is not allowed: integer >= 0")
    if not 0 <= args.rate_hz <= 1000:
        raise ValueError(f"--rate-hz = {args.rate_hz} is not allowed: 0..1000 Hz")
    if not (math.isfinite(args.max_kpa) and 1.0 <= args.max_kpa <= 500.0):
        raise ValueError(f"--max-kpa = {args.max_kpa} is not allowed: 1..500 kPa")
    if not (math.isfinite(args.slew_kpa_per_s) and 0.1 <= args.slew_kpa_per_s <= 1e5):
        raise ValueError(f"--slew-kpa-per-s = {args.slew_kpa_per_s} is not allowed: 0.1..1e5")
    if args.duration_s is not None and not (
        math.isfinite(args.duration_s) and args.duration_s > 0
    ):
        raise ValueError(f"--duration-s = {args.duration_s} is not allowed: a number > 0")


def simulate_handler(args: argparse.Namespace) -> dict:
    """Serve until SIGINT/SIGTERM (or ``--duration-s``); return the run's summary."""
    _check_args(args)
    from hardware.firmware.config import FirmwareConfig
    from hardware.simulator.faults import parse_fault_spec
    from hardware.simulator.response import ModelResponse, TableResponse
    from hardware.simulator.server import SimulatorServer

    plan = parse_fault_spec(args.faults)
    config = FirmwareConfig(
        max_kpa=args.max_kpa,
        sample_rate_hz=args.rate_hz,
        slew_kpa_per_s=args.slew_kpa_per_s,
        valve_full_scale_kpa=max(100.0, args.max_kpa),
        firmware_version="pasoro-fw 1.0.0 (simulator)",
        # Wall-clock serving shares the CPU: catch up on up to 250 ms of missed sample slots.
        max_catchup_ms=250,
    )
    if args.response_table:
        response = TableResponse.from_csv(args.response_table)
    else:
        response = ModelResponse()
    server = SimulatorServer(
        response, config=config, plan=plan, seed=args.seed, port_file=args.port_file,
        tcp_port=args.tcp, log_stream=sys.stderr,
    )
    # Both signals stop the server cleanly (also when the shell started us with SIGINT
    # ignored, as it does for background jobs).
    previous = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        try:
            previous[signum] = signal.signal(signum, lambda *_: server.stop())
        except ValueError:  # not the main thread (in-process tests): duration/stop() only
            break
    try:
        summary = server.serve(duration_s=args.duration_s)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    summary["response"] = response.source if args.response_table else "model.chain"
    return summary
