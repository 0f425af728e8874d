"""Serve the simulated rig as specified by a :class:`hardware.spec.SimulateSpec`.

``pasoro rig simulate`` calls :func:`serve`. ``python -m hardware.simulator.serve SPEC_JSON``
does the same in a process of its own, with the spec as one JSON argument and the summary
as one JSON line on stdout: the tests and the benchmark start the simulator that way, so
its real-time loop does not share a GIL with the host under test.
"""

from __future__ import annotations

import json
import signal
import sys

from hardware.firmware.config import FirmwareConfig
from hardware.simulator.faults import parse_fault_spec
from hardware.simulator.fixture import FixtureResponse
from hardware.simulator.response import ModelResponse, TableResponse
from hardware.simulator.server import SimulatorServer
from hardware.spec import SimulateSpec


def build_server(spec: SimulateSpec, log_stream=None) -> SimulatorServer:
    """The server, its pty and TCP endpoints open (bad specs fail here, nothing left open)."""
    plan = parse_fault_spec(spec.faults)
    config = FirmwareConfig(
        max_kpa=spec.max_kpa,
        sample_rate_hz=spec.rate_hz,
        slew_kpa_per_s=spec.slew_kpa_per_s,
        valve_full_scale_kpa=max(100.0, spec.max_kpa),
        firmware_version="pasoro-fw 1.0.0 (simulator)",
        # Wall-clock serving shares the CPU: catch up on up to 250 ms of missed sample slots.
        max_catchup_ms=250,
    )
    response = TableResponse.from_csv(spec.response_table) if spec.response_table \
        else ModelResponse()
    source = response.source if spec.response_table else "model.chain"
    if spec.fixture_base_kpa is not None:
        response = FixtureResponse(response, spec.fixture_base_kpa)
        source = response.source
    server = SimulatorServer(response, config=config, plan=plan, seed=spec.seed,
                             port_file=spec.port_file, tcp_port=spec.tcp,
                             log_stream=log_stream)
    server.response_source = source
    return server


def serve(spec: SimulateSpec, log_stream=None) -> dict:
    """Serve until SIGINT/SIGTERM (or ``spec.duration_s``); return the run's summary."""
    server = build_server(spec, log_stream)
    # Both signals stop the server cleanly (also when the shell started us with SIGINT
    # ignored, as it does for background jobs).
    previous = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        try:
            previous[signum] = signal.signal(signum, lambda *_: server.stop())
        except ValueError:  # not the main thread (in-process tests): duration/stop() only
            break
    try:
        summary = server.serve(duration_s=spec.duration_s)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    summary["response"] = server.response_source
    return summary


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    spec = SimulateSpec.model_validate(json.loads(args[0]))
    print(json.dumps(serve(spec, sys.stderr)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
