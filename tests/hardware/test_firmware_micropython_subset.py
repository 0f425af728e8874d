"""The firmware path stays inside what MicroPython offers.

No MicroPython interpreter is available here, so two substitutes: a static check of the
imports and constructs of every file a board needs, and a run of the firmware in a fresh
interpreter where importing numpy, dataclasses, typing, enum, abc or collections fails.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BOARD_FILES = [
    "hardware/limits.py",
    "hardware/protocol/crc.py",
    "hardware/protocol/framing.py",
    "hardware/protocol/wire.py",
    "hardware/firmware/config.py",
    "hardware/firmware/device.py",
    "hardware/firmware/hal.py",
    "hardware/firmware/pressure_loop.py",
    "hardware/firmware/main.py",
]
MICROPYTHON_MODULES = {"struct", "math", "time", "machine", "binascii"}
OUR_MODULES = {"limits", "crc", "framing", "wire", "config", "device", "hal", "pressure_loop"}


@pytest.mark.parametrize("path", BOARD_FILES)
def test_board_files_import_only_micropython_modules(path):
    tree = ast.parse((REPO / path).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        else:
            if isinstance(node, ast.ClassDef):
                assert not node.decorator_list, f"{path}: class decorators (dataclass?)"
            if isinstance(node, ast.AnnAssign | ast.arg) and getattr(node, "annotation", None):
                raise AssertionError(f"{path}:{node.lineno}: annotations need typing")
            if isinstance(node, ast.FunctionDef):
                assert node.returns is None, f"{path}:{node.lineno}: return annotation"
            continue
        for name in names:
            top = name.split(".")[0]
            ours = name.startswith("hardware.") or name in OUR_MODULES
            assert top in MICROPYTHON_MODULES or ours, f"{path}: imports {name}"


BLOCKED_RUN = r"""
import sys
BLOCKED = {"numpy", "dataclasses", "typing", "enum", "abc", "collections"}
class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError("blocked: " + name)
        return None
sys.meta_path.insert(0, Blocker())
for name in list(sys.modules):
    if name.split(".")[0] in BLOCKED:
        del sys.modules[name]
sys.path.insert(0, REPO)
from hardware.firmware.device import Firmware
from hardware.firmware.hal import Hal
from hardware.protocol import wire
from hardware.protocol.framing import FrameDecoder, pack_frame

class TinyHal(Hal):
    def __init__(self):
        self.t = 0; self.rx = b""; self.tx = b""; self.p = [0.0, 0.0, 0.0]
    def ticks_us(self): return self.t % self.ticks_period
    def read_pressure_kpa(self, ch): return self.p[ch]
    def set_valve(self, ch, duty): self.p[ch] = duty * 100.0
    def vent(self, ch, opened=True): pass
    def read_distance_mm(self): return 75.0
    def read_imu(self): return ((0.0, 0.0, 0.0), (0.0, 0.0, 9.81))
    def read_force_raw(self, i): return 100
    def uart_read(self):
        data, self.rx = self.rx, b""
        return data
    def uart_write(self, data): self.tx += data
    def wait_us(self, us): self.t += us

hal = TinyHal()
fw = Firmware(hal)
hal.rx = pack_frame(1, wire.HELLO, 0, 0, b"") + pack_frame(
    1, wire.SET_PRESSURE, 1, 0, wire.pack_payload(wire.SET_PRESSURE, (20.0, 0.0, 0.0)))
for _ in range(2000):
    hal.t += 100
    fw.step()
frames = FrameDecoder().feed(hal.tx)
types = [f.msg_type for f in frames]
assert types[:3] == [wire.ACK, wire.INFO, wire.ACK], types[:3]
assert types.count(wire.SAMPLE) == 41, types.count(wire.SAMPLE)  # slots 0, 5, ..., 200 ms
assert 19.0 < hal.p[0] <= 20.5, hal.p
for name in sys.modules:
    assert name.split(".")[0] not in BLOCKED, name
print("ok")
"""


def test_firmware_runs_without_numpy_dataclasses_typing():
    code = f"REPO = {str(REPO)!r}\n" + BLOCKED_RUN
    result = subprocess.run(
        [sys.executable, "-I", "-S", "-c", code], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"
