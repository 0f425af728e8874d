"""The simulator's child process (hardware.simulator.process): start, failure messages, stop.

The children here are tiny stand-ins (``python -c``, no simulator), and no assertion rests on
how fast they start: an exit is waited for as long as it takes, and the timeout case only
needs a child that never writes its port file.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from hardware.simulator import process
from hardware.simulator.process import SimulatorStartError, simulator_process

#: Long enough that no start-up under load reaches it (the children exit or write at once).
PATIENT_S = 120.0


def _python(code: str) -> list[str]:
    return [sys.executable, "-c", code]


@pytest.fixture
def started(monkeypatch) -> list[subprocess.Popen]:
    """The children the helper starts, recorded to see that they were stopped."""
    procs: list[subprocess.Popen] = []

    class Recorded(subprocess.Popen):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            procs.append(self)

    monkeypatch.setattr(process.subprocess, "Popen", Recorded)
    return procs


def test_a_child_that_exits_at_once_is_named_with_its_code_and_last_output(tmp_path):
    port_file = tmp_path / "port.txt"
    port_file.write_text("/dev/stale-from-an-earlier-run\n")  # removed, not taken as ready
    child = _python("import sys\nprint('loading the table', file=sys.stderr)\n"
                    "sys.exit('no response table: table.csv')")
    with pytest.raises(SimulatorStartError) as err, simulator_process(
            port_file, tmp_path / "sim.log", name="the test's simulator",
            start_timeout_s=PATIENT_S, command=child):
        pytest.fail("the block must not run")
    message = str(err.value)
    assert message.startswith("the test's simulator (")
    assert "exited with code 1" in message
    assert f"it wrote no port file {port_file}" in message
    assert message.endswith("it printed last: loading the table | no response table: table.csv")
    assert "\n" not in message and not port_file.exists()


def test_a_kept_log_is_appended_to_named_and_quoted_from_this_start_only(tmp_path):
    log = tmp_path / "sim.log"
    log.write_text("Traceback of an earlier start\n")
    child = _python("import sys\nprint('this start failed', file=sys.stderr)\nsys.exit(4)")
    with pytest.raises(SimulatorStartError) as err, simulator_process(
            tmp_path / "port.txt", log, keep_log=True, start_timeout_s=PATIENT_S,
            command=child):
        pass
    message = str(err.value)
    assert "exited with code 4" in message
    assert message.endswith(f"it printed last: this start failed (log: {log})")
    assert "earlier start" not in message
    assert log.read_text() == "Traceback of an earlier start\nthis start failed\n"


def test_a_child_that_never_writes_its_port_file_times_out_and_is_stopped(tmp_path,
                                                                          started):
    with pytest.raises(SimulatorStartError) as err, simulator_process(
            tmp_path / "port.txt", tmp_path / "sim.log", start_timeout_s=0.2,
            stop_timeout_s=PATIENT_S, command=_python("import time\ntime.sleep(600)")):
        pass
    assert str(err.value).startswith("the simulator (")
    assert "did not start within 0.2 s: it wrote no port file" in str(err.value)
    (proc,) = started
    assert proc.returncode is not None  # terminated and reaped, not left running


def test_the_block_gets_the_port_file_and_the_child_is_stopped_after_it(tmp_path,
                                                                        started):
    port_file = tmp_path / "port.txt"
    child = _python(f"import pathlib, time\npathlib.Path({str(port_file)!r}).write_text("
                    "'/dev/pts/test\\n')\ntime.sleep(600)")
    with simulator_process(port_file, tmp_path / "sim.log", start_timeout_s=PATIENT_S,
                           stop_timeout_s=PATIENT_S, command=child) as ready:
        assert ready == port_file and ready.read_text() == "/dev/pts/test\n"
        assert started[0].poll() is None
    assert started[0].returncode is not None


def test_the_default_command_serves_the_spec_with_the_port_file():
    cmd = process.serve_command({"seed": 3, "port_file": "/tmp/p"})
    assert cmd[:3] == [sys.executable, "-m", "hardware.simulator.serve"]
    assert cmd[3] == '{"seed": 3, "port_file": "/tmp/p"}'
