"""Rig link basics against a tiny scripted device on a real pseudo-terminal.

The scripted device answers HELLO with ACK + INFO in a chosen protocol version and can
stream SAMPLE frames with chosen sequence numbers, so version checks and gap detection are
tested against exactly known byte streams (the simulator tests cover the real firmware).
"""

from __future__ import annotations

import os
import threading
import time
import tty

import pytest

from hardware.host import LinkLostError, ProtocolVersionError, Rig, SequenceTracker
from hardware.protocol import wire
from hardware.protocol.framing import FrameDecoder
from hardware.protocol.messages import Ack, Info, Sample, encode


class ScriptedDevice:
    def __init__(self, version: int = 1, info_version: int = 1, max_kpa: float = 60.0) -> None:
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.path = os.ttyname(slave)
        self._slave = slave
        self.version = version
        self.info_version = info_version
        self.max_kpa = max_kpa
        self.seq = 0
        self.received: list[int] = []
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def send(self, msg, seq: int | None = None) -> None:
        with self.lock:
            s = self.seq if seq is None else seq
            self.seq = (s + 1) & 0xFFFF
            os.write(self.master, encode(msg, s, int(time.monotonic() * 1e6),
                                         version=self.version))

    def sample(self, seq: int) -> None:
        self.send(Sample((1.0, 2.0, 3.0), 100.0, (0.0, 0.0, 0.0), (0.0, 0.0, 9.81),
                         (1, 2, 3), 0, 0), seq=seq)

    def _loop(self) -> None:
        import select

        dec = FrameDecoder()
        while not self.stop.is_set():
            r, _, _ = select.select([self.master], [], [], 0.02)
            if not r:
                continue
            try:
                data = os.read(self.master, 4096)
            except OSError:
                return
            for frame in dec.feed(data):
                self.received.append(frame.msg_type)
                self.send(Ack(frame.seq, frame.msg_type, 0))
                if frame.msg_type == wire.HELLO:
                    self.send(Info(self.info_version, 3, 3, 0, self.max_kpa, 5.0, 100.0, 200,
                                   1000, 500, 1000, "scripted 0.1"))

    def close(self) -> None:
        self.stop.set()
        self.thread.join(1)
        os.close(self.master)
        os.close(self._slave)


@pytest.fixture
def device():
    dev = ScriptedDevice()
    yield dev
    dev.close()


def test_handshake_heartbeat_gaps_and_vent_on_exit(device):
    events = []
    samples = []
    with Rig(device.path, max_kpa=40, on_event=events.append,
             on_sample=lambda t, h, s: samples.append(h.seq)) as rig:
        assert rig.info.firmware_version == "scripted 0.1"
        assert rig.info.host_max_kpa == 40 and rig.info.device_max_kpa == 60
        time.sleep(0.35)
        base = device.seq
        for k in (0, 1, 2, 5, 6, 9):  # 3, 4 and 7, 8 missing
            device.sample(base + k)
        deadline = time.monotonic() + 2
        while len(samples) < 6 and time.monotonic() < deadline:
            time.sleep(0.01)
        with pytest.raises(ValueError, match="channel 1 = 41 kPa is not allowed: 0 to 40"):
            rig.set_pressure((0, 41, 0))
    assert samples == [base + k for k in (0, 1, 2, 5, 6, 9)]
    gaps = [(e.seq_from, e.seq_to) for e in events if e.kind == "gap"]
    assert gaps == [(base + 3, base + 4), (base + 7, base + 8)]
    assert device.received.count(wire.HEARTBEAT) >= 2  # 0.1 s period over ~0.4 s
    assert wire.SET_PRESSURE not in device.received  # refused before sending
    assert device.received[-1] == wire.VENT  # vented on the way out
    assert any(e.kind == "vent" for e in events)


def test_exception_inside_the_with_block_vents_and_propagates(device):
    """An error in the caller's code: ``Rig.__exit__`` vents all channels, the error goes on."""
    events = []
    with pytest.raises(RuntimeError, match="operator code failed"), \
            Rig(device.path, max_kpa=40, on_event=events.append) as rig:
        rig.set_pressure((10.0, 0.0, 5.0))
        raise RuntimeError("operator code failed")
    commands = [t for t in device.received if t != wire.HEARTBEAT]
    assert commands[-2:] == [wire.SET_PRESSURE, wire.VENT]  # the last command is VENT
    assert [e.detail for e in events if e.kind == "vent"] == [{"channel_mask": 0x07}]
    assert rig.last_targets_kpa == (0.0, 0.0, 0.0)


def test_protocol_version_mismatch_is_a_clear_error():
    dev = ScriptedDevice(version=2, info_version=2)
    try:
        with pytest.raises(ProtocolVersionError, match=r"protocol version 2.*version 1"):
            Rig(dev.path).connect(timeout_s=1.0)
    finally:
        dev.close()
    dev = ScriptedDevice(version=1, info_version=3)  # frames v1 but INFO claims 3
    try:
        with pytest.raises(ProtocolVersionError, match="version 3 in INFO"):
            Rig(dev.path).connect(timeout_s=1.0)
    finally:
        dev.close()


def test_host_limit_above_device_limit_is_refused(device):
    with pytest.raises(ValueError, match=r"max_kpa = 70 is not allowed.*60 kPa"):
        Rig(device.path, max_kpa=70).connect()


def test_loop_url_and_missing_port_fail_cleanly():
    with pytest.raises(LinkLostError, match="no INFO from loop://"):
        Rig("loop://").connect(timeout_s=0.3)
    with pytest.raises(LinkLostError, match="cannot open /nonexistent/tty"):
        Rig("/nonexistent/tty").connect()
    with pytest.raises(ValueError, match="heartbeat_s = 1"):
        Rig("loop://", heartbeat_s=1)


def test_sequence_tracker_wraps_modulo_2_16():
    t = SequenceTracker()
    assert t.update(65534) == (0, 65534)
    assert t.update(65535) == (0, 65535)
    assert t.update(2) == (2, 0)  # 0 and 1 lost across the wrap
    assert (t.lost, t.gaps, t.received) == (2, 1, 3)
