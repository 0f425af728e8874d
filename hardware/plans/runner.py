"""``run_protocol``: plan -> rig -> engine -> documents -> recorder, with resume and exit status.

Order of work: open the database (schema and integrity checked, nothing written yet),
validate the inputs and build the plan (no device I/O), connect the rig (a bad port, a
device that does not answer, a host limit above the device's, a latched fault or another
controller all fail here: **no run is recorded**), set the rate if asked, then run the
engine with the recorder subscribed. The engine vents, and the recorder closes the run with
``success`` / ``abort`` (Ctrl-C, SIGTERM) / ``fail`` (lost link, latched fault, any error).
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
from pathlib import Path

from hardware.host.device import Rig
from hardware.host.errors import FaultLatchedError
from hardware.host.safety import vent_on_signals
from hardware.plans.analysis import step_response
from hardware.plans.engine import Progress, RunEngine
from hardware.plans.plans import PlanParameters, build_plan
from hardware.processing.calibration import RigCalibration
from hardware.recorder.database import RunDatabase
from hardware.recorder.rows import EventRow
from hardware.recorder.subscriber import RunRecorder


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


def _check_device(rig: Rig) -> None:
    """Refuse, before anything is recorded, a device that is latched or controlled by another
    host (a device without STATUS, an older firmware, is taken as it is)."""
    status = rig._query_status()
    if status is None:
        return
    if status.controller == "other":
        raise RuntimeError("the device is controlled by another host: one controller at a time")
    if status.latched_code:
        rig.status()
        latch = rig.latched
        raise FaultLatchedError(
            f"the device has a latched fault ({latch.name} on channel {latch.channel}); "
            "nothing was recorded", latch.code, latch.channel, latch.value)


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
    rate_hz: int | None = None,
    progress: Progress | None = None,
    synchronous: str = "FULL",
    rig_options: dict | None = None,
) -> dict:
    """Execute (or resume) a protocol run; return a summary dict (see ``pasoro rig run``).

    ``rate_hz`` None keeps the device's sample rate; the rate in effect is stored in the
    run's ``rig_config`` and returned as ``rate_hz``.
    """
    if not callable(progress):  # False/True from older callers: no callback
        progress = None
    db = RunDatabase(db_path, synchronous=synchronous)  # a bad database fails here, unchanged
    try:
        if resume is not None:
            meta = db.run(resume, field="resume")
            if protocol is not None and protocol != meta["protocol"]:
                raise ValueError(
                    f"protocol = {protocol!r} is not allowed with resume = {resume}: that run "
                    f"is {meta['protocol']!r}"
                )
            db.check_resumable(resume)
            protocol = meta["protocol"]
            params = PlanParameters.from_dict(meta["parameters"])
            calibration = RigCalibration.from_dict(meta["calibration"])
            completed = db.completed_points(resume)
        else:
            if protocol is None:
                raise ValueError("protocol = None is not allowed: give one, or resume a run")
            params = (params or PlanParameters()).resolved(protocol)
            calibration = calibration or RigCalibration()
            completed = set()
        plan = build_plan(protocol, params)  # bad input fails here, before any I/O
        if max_kpa is not None and max_kpa < params.max_kpa:
            raise ValueError(
                f"max_kpa = {max_kpa:g} is not allowed below the plan's maximum "
                f"{params.max_kpa:g} kPa"
            )
        rig = Rig(port, port_file=port_file,
                  max_kpa=max_kpa if max_kpa is not None else params.max_kpa,
                  **(rig_options or {}))
    except BaseException:
        db.close()
        raise
    try:
        info = rig.connect()
        _check_device(rig)
        if rate_hz is not None and rate_hz != info.sample_rate_hz:
            rig.set_rate(rate_hz)
        rate = info.sample_rate_hz if rate_hz is None else rate_hz
    except BaseException:
        rig.close()
        db.close()
        raise
    recorder = RunRecorder(db, synchronous=synchronous)
    engine = RunEngine(rig, calibration, progress=progress)
    engine.subscribe(recorder)
    metadata = {
        "protocol": protocol, "parameters": params.to_dict(),
        "calibration": calibration.to_dict(), "note": note, "resume": resume,
        "pid": os.getpid(),
        "rig": info.as_dict(),
        "rig_config": {"port": port, "port_file": None if port_file is None else str(port_file),
                       "rate_hz": rate, "rate_source": "device" if rate_hz is None else "host",
                       "heartbeat_s": rig.heartbeat_s, "host": socket.gethostname(),
                       **info.as_dict()},
    }
    status, detail = "fail", ""
    t0 = time.time()
    try:
        with vent_on_signals(rig):
            engine.run(plan, metadata, completed)
            status = "success"
    except KeyboardInterrupt as exc:
        status, detail = "abort", f"interrupted ({type(exc).__name__})"
    except BaseException as exc:
        status, detail = "fail", f"{type(exc).__name__}: {exc}"
        with contextlib.suppress(AttributeError, TypeError):
            exc.run_id = recorder.run_id  # lets the edge say which run to resume
        raise
    finally:
        try:
            if not recorder.closed and recorder.run_id is not None:  # stop never came
                recorder("stop", {"exit_status": status, "reason": detail})
        finally:
            run_id = recorder.run_id
            counts = next((r for r in db.list_runs() if r.id == run_id), None)
            done = db.completed_points(run_id) if run_id is not None else set()
            analysis = _analyse(db, run_id, protocol) if status == "success" else {}
            db.close()
    return {
        "run_id": run_id,
        "protocol": protocol,
        "exit_status": status,
        "detail": detail,
        "rate_hz": rate,
        "points_total": len(plan),
        "points_done": len(done),
        "samples": counts.samples,
        "gaps": counts.gaps,
        "holes": counts.holes,
        "hole_s": counts.hole_s,
        "frames_lost": counts.frames_lost,
        "faults": counts.faults,
        "link": rig.stats(),
        "duration_s": time.time() - t0,
        "points": engine.summaries,
        **analysis,
        "_exit_code": 0 if status == "success" else (130 if status == "abort" else 1),
    }
