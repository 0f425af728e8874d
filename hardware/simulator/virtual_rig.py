"""Firmware + simulated HAL on a virtual clock: fast, deterministic, no I/O.

Used by the tests (and usable by the host's tests): ``send`` a typed message as the host
would, ``run`` simulated time in small steps, read the decoded device frames.
"""

from __future__ import annotations

from hardware.firmware.config import FirmwareConfig
from hardware.firmware.device import Firmware
from hardware.protocol.framing import FrameDecoder
from hardware.protocol.messages import Header, Message, decode_frame, encode
from hardware.simulator.clock import VirtualClock
from hardware.simulator.sim_hal import SimHal


class VirtualRig:
    """A device under test. Times in microseconds of the virtual clock."""

    def __init__(self, config: FirmwareConfig | None = None, response=None, seed: int = 0,
                 start_us: int = 0, step_us: int = 100, **hal_options) -> None:
        if response is None:
            from hardware.simulator.response import ModelResponse

            response = ModelResponse()
        self.clock = VirtualClock(start_us)
        self.hal = SimHal(self.clock, response, seed=seed, **hal_options)
        self.firmware = Firmware(self.hal, config)
        self.step_us = step_us
        self.host_seq = 0
        self._decoder = FrameDecoder()
        self.received: list[tuple[Header, Message]] = []

    @property
    def now_us(self) -> int:
        return self.clock.now_us()

    def send(self, msg: Message, version: int | None = None) -> int:
        """Queue ``msg`` for the device as the host; returns the host seq used."""
        seq = self.host_seq
        kwargs = {} if version is None else {"version": version}
        self.hal.rx.extend(encode(msg, seq, self.now_us, **kwargs))
        self.host_seq = (self.host_seq + 1) & 0xFFFF
        return seq

    def send_raw(self, data: bytes) -> None:
        self.hal.rx.extend(data)

    def run(self, duration_s: float, on_step=None) -> list[tuple[Header, Message]]:
        """Advance ``duration_s`` in ``step_us`` steps; returns the frames received meanwhile."""
        start = len(self.received)
        end_us = self.now_us + round(duration_s * 1e6)
        while self.now_us < end_us:
            self.clock.advance_us(min(self.step_us, end_us - self.now_us))
            self.firmware.step()
            self._collect()
            if on_step is not None:
                on_step(self)
        return self.received[start:]

    def _collect(self) -> None:
        if not self.hal.tx:
            return
        data = bytes(self.hal.tx)
        self.hal.tx = bytearray()
        for frame in self._decoder.feed(data):
            header = Header(frame.version, frame.msg_type, frame.seq, frame.t_us)
            self.received.append((header, decode_frame(frame)))

    def of_type(self, cls, frames=None) -> list:
        """Messages of class ``cls`` among ``frames`` (default: all received)."""
        return [m for _, m in (self.received if frames is None else frames) if isinstance(m, cls)]
