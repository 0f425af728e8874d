"""The simulated rig in a child process: started, waited for, stopped.

``python -m hardware.simulator.serve SPEC_JSON`` (:mod:`hardware.simulator.serve`) serves
the rig in a process of its own, so its real-time loop does not share a GIL with the host
that drives it. :func:`simulator_process` starts it, waits until it has written its port
file (the pty path), yields that file, and stops the child when the block ends. A child
that exits or does not come up in time is a :class:`SimulatorStartError` naming the child,
its exit code or the timeout, the port file it did not write and the last lines it printed.
"""

from __future__ import annotations

import contextlib
import json
import os
import shlex
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

SERVE_MODULE = "hardware.simulator.serve"
#: How often the port file is looked for while the child starts (s).
POLL_S = 0.05
#: After SIGKILL, how long the child is waited for (s).
KILL_WAIT_S = 5.0
#: What a failure message quotes of the child's output: its last lines, at most this long.
TAIL_LINES = 5
TAIL_CHARS = 500


class SimulatorStartError(RuntimeError):
    """The simulator's process exited, or did not write its port file in time."""


def serve_command(spec: Mapping[str, Any]) -> list[str]:
    """``python -m hardware.simulator.serve SPEC_JSON`` (``spec``: SimulateSpec fields)."""
    return [sys.executable, "-m", SERVE_MODULE, json.dumps(dict(spec))]


def _ready(port_file: Path) -> bool:
    # the server writes the file atomically (a temporary file, then os.replace)
    try:
        return bool(port_file.read_text().strip())
    except FileNotFoundError:
        return False


def _one_line(text: str, most: int = 80) -> str:
    text = " ".join(text.split())
    return text if len(text) <= most else text[: most - 3] + "..."


def _tail(log_path: Path, offset: int) -> str:
    """The last lines the child wrote to ``log_path`` after ``offset``, on one line."""
    try:
        with open(log_path, "rb") as f:
            f.seek(offset)
            text = f.read().decode("utf-8", errors="replace")
    except OSError as exc:
        return f"(its log {log_path} could not be read: {exc})"
    # a traceback's caret lines (``^^^^``, ``~~~``) mark a column and say nothing here
    lines = [line.strip() for line in text.splitlines() if line.strip(" ^~\t")]
    if not lines:
        return "nothing"
    tail = " | ".join(lines[-TAIL_LINES:])
    return tail if len(tail) <= TAIL_CHARS else "..." + tail[-TAIL_CHARS:]


def _stop(proc: subprocess.Popen, stop_timeout_s: float) -> None:
    """SIGTERM (the server stops cleanly), then SIGKILL after ``stop_timeout_s``."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(stop_timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        # not reaped in time after SIGKILL: leave it to the OS rather than hide the
        # exception the block may be raising
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(KILL_WAIT_S)


@contextlib.contextmanager
def simulator_process(
    port_file: Path,
    log_path: Path,
    spec: Mapping[str, Any] | None = None,
    *,
    name: str = "the simulator",
    start_timeout_s: float = 30.0,
    stop_timeout_s: float = 20.0,
    keep_log: bool = False,
    command: Sequence[str] | None = None,
) -> Iterator[Path]:
    """Serve the simulated rig in a child process for the block; yields ``port_file``.

    ``spec`` holds more :class:`hardware.spec.SimulateSpec` fields (``port_file`` is set
    here). The child's stderr goes to ``log_path``: truncated, or with ``keep_log`` appended
    to (a log kept across starts; failure messages then also name it). ``name`` says whose
    simulator it is in failure messages. A stale ``port_file`` is removed first, so only this
    child's can end the wait. ``command`` replaces the child's command line (default
    :func:`serve_command` of the spec); the port file is still what is waited for.

    Raises :class:`SimulatorStartError` when the child exits before it writes ``port_file``
    or has not written it within ``start_timeout_s``. When the block ends the child gets
    SIGTERM, and SIGKILL if it is still running after ``stop_timeout_s``.
    """
    port_file = Path(port_file)
    log_path = Path(log_path)
    cmd = list(command) if command is not None else serve_command(
        {**(spec or {}), "port_file": str(port_file)})
    program = f"python -m {SERVE_MODULE}" if command is None else _one_line(shlex.join(cmd))
    port_file.unlink(missing_ok=True)
    with open(log_path, "ab" if keep_log else "wb") as log:
        offset = log.tell()
        # the child keeps its own copy of the log's descriptor
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=log,
                                env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        deadline = time.monotonic() + start_timeout_s
        # the port file is looked at before the clock, so a host descheduled past the
        # deadline (a loaded machine) still sees a child that did start
        while not _ready(port_file):
            where = f"{name} ({program}, pid {proc.pid})"
            if proc.poll() is not None:
                problem = f"exited with code {proc.returncode}"
            elif time.monotonic() > deadline:
                problem = f"did not start within {start_timeout_s:g} s"
            else:
                time.sleep(POLL_S)
                continue
            raise SimulatorStartError(
                f"{where} {problem}: it wrote no port file {port_file}; it printed last: "
                f"{_tail(log_path, offset)}" + (f" (log: {log_path})" if keep_log else ""))
        yield port_file
    finally:
        _stop(proc, stop_timeout_s)
