"""``run_protocol``: plan -> rig -> engine -> run database, with resume and exit status.

Order of work: open the database and validate the inputs and build the plan (no device
I/O), connect the rig (the handshake refuses a host limit above the device's), create (or
claim, for ``resume``) the run, record, and on every way out
vent, flush the recorder and close the run with ``success`` / ``abort`` (Ctrl-C, SIGTERM) /
``fail`` (lost link, refused command, any error).
"""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path

from hardware.host.acquisition import Acquisition
from hardware.host.rig import Rig
from hardware.host.safety import vent_on_signals
from hardware.processing.calibration import RigCalibration
from hardware.protocols.analysis import step_response
from hardware.protocols.engine import RunEngine
from hardware.protocols.plans import PlanParameters, build_plan
from hardware.recorder.database import RunDatabase
from hardware.recorder.rows import EventRow
from hardware.recorder.writer import SampleWriter


def _analyse(db: RunDatabase, run_id: int, protocol: str) -> dict:
    """Protocol-specific results, also stored with the run as a ``note`` event."""
    if protocol != "step":
        return {}
    try:
        result: dict = {"step_response": step_response(db, run_id)}
    except ValueError as exc:  # too few samples etc.: the run itself still succeeded
        result = {"step_response_error": str(exc)}
    db.insert_events(run_id, [EventRow(time.time(), "note", result)])
    return result


def run_protocol(
    protocol: str | None,
    port: str | None,
    db_path: str | os.PathLike,
    params: PlanParameters | None = None,
    *,
    port_file: str | Path | None = None,
    note: str = "",
    resume: int | None = None,
    calibration: RigCalibration | None = None,
    max_kpa: float | None = None,
    rate_hz: int = 200,
    progress: bool = True,
    synchronous: str = "FULL",
    rig_options: dict | None = None,
) -> dict:
    """Execute (or resume) a protocol run; return a summary dict (see ``pasoro rig run``)."""
    db = RunDatabase(db_path, synchronous=synchronous)  # a bad --db fails here, no I/O yet
    try:
        if resume is not None:
            meta = db.run(resume)
            if protocol is not None and protocol != meta["protocol"]:
                raise ValueError(
                    f"PROTOCOL = {protocol!r} is not allowed with --resume {resume}: that run "
                    f"is {meta['protocol']!r}"
                )
            db.check_resumable(resume)
            protocol = meta["protocol"]
            params = PlanParameters.from_dict(meta["parameters"])
            calibration = RigCalibration.from_dict(meta["calibration"])
            completed = db.completed_points(resume)
        else:
            if protocol is None:
                raise ValueError("PROTOCOL = None is not allowed: give one or --resume RUN_ID")
            params = (params or PlanParameters()).resolved(protocol)
            calibration = calibration or RigCalibration()
            completed = set()
        plan = build_plan(protocol, params)  # bad input fails here, before any I/O
        if max_kpa is not None and max_kpa < params.max_kpa:
            raise ValueError(
                f"--max-kpa = {max_kpa:g} is not allowed below the plan's maximum "
                f"{params.max_kpa:g} kPa"
            )
        rig = Rig(port, port_file=port_file,
                  max_kpa=max_kpa if max_kpa is not None else params.max_kpa,
                  **(rig_options or {}))
    except BaseException:
        db.close()
        raise
    # Connect before the run is created: the handshake compares the host limit with the
    # device's INFO limit, and a refused configuration (ValueError, exit 2) records no run.
    # A link failure is a run failure: the run is recorded as ``fail`` (below).
    link_error: Exception | None = None
    try:
        info = rig.connect()
    except ValueError:
        rig.close()
        db.close()
        raise
    except Exception as exc:
        link_error = exc
    except BaseException:
        rig.close()
        db.close()
        raise
    try:
        if resume is None:
            run_id = db.create_run(protocol, params.to_dict(), calibration=calibration.to_dict(),
                                   note=note)
        else:
            run_id = resume
            db.claim_run(run_id)
        writer = SampleWriter(db_path, run_id, synchronous=synchronous)
    except BaseException:
        rig.close()
        db.close()
        raise
    acq = Acquisition(writer, calibration)
    # samples and events count from here: the run's recording starts with its row
    rig.on_sample, rig.on_event = acq.on_sample, acq.on_event
    status, detail = "fail", ""
    summaries: list[dict] = []
    t0 = time.time()
    try:
        if resume is not None:
            acq.note("resume", {"completed_points": sorted(completed), "pid": os.getpid()}, t0)
        if link_error is not None:
            raise link_error
        db.update_run_metadata(
            run_id,
            firmware_version=info.firmware_version,
            protocol_version=info.protocol_version,
            rig_config={"port": port, "port_file": None if port_file is None else str(port_file),
                        "rate_hz": rate_hz, "heartbeat_s": rig.heartbeat_s,
                        "host": socket.gethostname(), **info.as_dict()},
        )
        with vent_on_signals(rig):
            rig.set_rate(rate_hz)
            engine = RunEngine(rig, acq, progress=progress)
            summaries = engine.execute(plan, completed)
            status = "success"
    except KeyboardInterrupt as exc:
        status, detail = "abort", f"interrupted ({type(exc).__name__})"
    except BaseException as exc:
        status, detail = "fail", f"{type(exc).__name__}: {exc}"
        raise
    finally:
        rig.close()  # vents (idempotent: also done by vent_on_signals)
        try:
            writer.close()
        finally:
            db.finish_run(run_id, status, detail)
            counts = next(r for r in db.list_runs() if r.id == run_id)
            analysis = _analyse(db, run_id, protocol) if status == "success" else {}
            db.close()
    done = sorted(completed | {s["point"] for s in summaries})
    return {
        "run_id": run_id,
        "protocol": protocol,
        "exit_status": status,
        "detail": detail,
        "points_total": len(plan),
        "points_done": len(done),
        "samples": counts.samples,
        "gaps": counts.gaps,
        "frames_lost": counts.frames_lost,
        "faults": counts.faults,
        "link": rig.stats(),
        "duration_s": time.time() - t0,
        "points": summaries,
        **analysis,
        "_exit_code": 0 if status == "success" else (130 if status == "abort" else 1),
    }
