"""Firmware logic on the simulated HAL with a virtual clock (fast and deterministic)."""

from __future__ import annotations

import itertools
import math

import pytest

from hardware.firmware.config import FirmwareConfig
from hardware.protocol import messages as m
from hardware.protocol import wire
from hardware.simulator.virtual_rig import VirtualRig

IDEAL = {"valve_gains": (1.0, 1.0, 1.0)}


def heartbeat_every(period_s: float):
    period_us = round(period_s * 1e6)

    def on_step(rig: VirtualRig) -> None:
        if rig.now_us % period_us == 0:
            rig.send(m.Heartbeat())

    return on_step


def answers(rig: VirtualRig, frames, seq: int):
    return [msg for _, msg in frames if isinstance(msg, m.Ack | m.Nak) and msg.acked_seq == seq]


def test_hello_gets_ack_then_info_with_the_configured_limits():
    cfg = FirmwareConfig(max_kpa=42.0, slew_kpa_per_s=80.0)
    rig = VirtualRig(cfg)
    seq = rig.send(m.Hello())
    frames = rig.run(0.002)
    replies = [msg for _, msg in frames if not isinstance(msg, m.Sample)]
    assert replies[0] == m.Ack(seq, wire.HELLO, 0)
    info = replies[1]
    assert isinstance(info, m.Info)
    assert (info.protocol_version, info.n_channels, info.n_force) == (1, 3, 3)
    assert info.max_kpa == 42.0 and info.slew_kpa_per_s == 80.0
    assert (info.sample_rate_hz, info.max_sample_rate_hz, info.heartbeat_timeout_ms) == (
        200,
        1000,
        500,
    )


@pytest.mark.parametrize(
    ("msg", "reason"),
    [
        (m.SetPressure((10.0, math.nan, 0.0)), wire.NAK_BAD_VALUE),
        (m.SetPressure((math.inf, 0.0, 0.0)), wire.NAK_BAD_VALUE),
        (m.SetRate(1001), wire.NAK_BAD_VALUE),
        (m.Vent(0), wire.NAK_BAD_VALUE),
        (m.Vent(0x08), wire.NAK_BAD_VALUE),
        (m.Ack(1, 2, 0), wire.NAK_UNKNOWN_TYPE),  # a device->host type sent to the device
    ],
)
def test_bad_commands_are_naked_with_the_reason(msg, reason):
    rig = VirtualRig()
    seq = rig.send(msg)
    assert answers(rig, rig.run(0.002), seq) == [m.Nak(seq, msg.TYPE, reason)]


def test_bad_length_unknown_type_and_wrong_version():
    from hardware.protocol.framing import pack_frame

    rig = VirtualRig()
    rig.send_raw(pack_frame(1, wire.SET_PRESSURE, 40, 0, b"\x00" * 4))
    rig.send_raw(pack_frame(1, 0x33, 41, 0, b""))
    rig.send_raw(pack_frame(9, wire.HELLO, 42, 0, b""))
    frames = rig.run(0.002)
    assert answers(rig, frames, 40) == [m.Nak(40, wire.SET_PRESSURE, wire.NAK_BAD_LENGTH)]
    assert answers(rig, frames, 41) == [m.Nak(41, 0x33, wire.NAK_UNKNOWN_TYPE)]
    assert answers(rig, frames, 42) == [m.Nak(42, wire.HELLO, wire.NAK_BAD_VERSION)]
    assert len(rig.of_type(m.Info, frames)) == 1  # the host can still report our version


def test_every_command_gets_exactly_one_answer_and_device_seq_is_contiguous():
    rig = VirtualRig()
    sent = [
        rig.send(msg)
        for msg in (
            m.Hello(),
            m.Heartbeat(),
            m.SetRate(500),
            m.SetPressure((5.0, 5.0, 5.0)),
            m.Vent(0x07),
            m.ResetFault(),
            m.SetPressure((1.0, 2.0, 3.0)),
        )
    ]
    frames = rig.run(0.2, heartbeat_every(0.1))
    for seq in sent:
        assert len(answers(rig, frames, seq)) == 1
    seqs = [h.seq for h, _ in rig.received]
    assert seqs == list(range(len(seqs)))


def test_target_above_max_is_clamped_and_the_pressure_settles_at_max():
    rig = VirtualRig(FirmwareConfig(max_kpa=30.0), **IDEAL)
    seq = rig.send(m.SetPressure((100.0, -5.0, 10.0)))
    frames = rig.run(2.0, heartbeat_every(0.1))
    assert answers(rig, frames, seq) == [m.Ack(seq, wire.SET_PRESSURE, wire.ACK_CLAMPED)]
    p = rig.hal.true_pressures_kpa()
    assert p[0] == pytest.approx(30.0, abs=0.3)
    assert p[1] == pytest.approx(0.0, abs=0.3)
    assert p[2] == pytest.approx(10.0, abs=0.3)
    assert rig.hal.channels[0].peak_kpa <= 30.0
    assert not rig.of_type(m.Fault, frames)


def test_slew_rate_limits_the_true_pressure():
    slew = 100.0
    rig = VirtualRig(FirmwareConfig(slew_kpa_per_s=slew), **IDEAL)
    rig.send(m.SetPressure((50.0, 0.0, 0.0)))
    trace = []
    rig.run(
        1.0,
        lambda r: (
            heartbeat_every(0.1)(r),
            trace.append((r.now_us, r.hal.true_pressures_kpa()[0])),
        ),
    )
    slopes = [(p1 - p0) / ((t1 - t0) / 1e6) for (t0, p0), (t1, p1) in itertools.pairwise(trace)]
    # A command ramping at `slew` through a zero-order hold (T = 1 ms) into a first-order
    # valve (tau = 50 ms) gives a pressure slope of at most slew * (1 + T / tau).
    assert max(slopes) <= slew * (1 + 0.001 / 0.05)
    assert max(slopes) >= slew * 0.95  # and the limit is what sets the ramp
    # Without the limit the 50 ms valve would reach 45 kPa after ~0.12 s; limited: >= 0.45 s.
    t45 = next(t for t, p in trace if p >= 45.0)
    assert t45 >= 0.45e6
    assert trace[-1][1] == pytest.approx(50.0, abs=0.5)


def test_over_pressure_latches_vents_and_needs_an_explicit_reset():
    rig = VirtualRig(FirmwareConfig(max_kpa=20.0, overpressure_margin_kpa=2.0), **IDEAL)
    hb = heartbeat_every(0.1)
    rig.send(m.SetPressure((10.0, 10.0, 10.0)))
    rig.run(0.5, hb)
    rig.hal.stick_valve(0)  # regulator fails fully open: 100 kPa supply
    frames = rig.run(0.3, hb)
    faults = rig.of_type(m.Fault, frames)
    assert faults[0].code == wire.FAULT_OVER_PRESSURE and faults[0].channel == 0
    assert faults[0].value > 22.0
    assert all(rig.hal.channels[ch].vent_open for ch in range(3))
    assert rig.of_type(m.Sample, frames)[-1].status_bits & wire.STATUS_FAULT_LATCHED
    # Vent against a stuck valve settles at 100 * 20/(20+50) = 28.6 kPa > max: reset refused.
    seq = rig.send(m.ResetFault())
    assert answers(rig, rig.run(0.01, hb), seq) == [
        m.Nak(seq, wire.RESET_FAULT, wire.NAK_FAULT_PERSISTS)
    ]
    seq = rig.send(m.SetPressure((5.0, 5.0, 5.0)))
    assert answers(rig, rig.run(0.01, hb), seq) == [
        m.Nak(seq, wire.SET_PRESSURE, wire.NAK_FAULT_LATCHED)
    ]
    # Condition gone: the latch holds until RESET_FAULT, which then succeeds.
    rig.hal.stick_valve(0, False)
    rig.run(0.3, hb)
    assert rig.firmware.latched_code == wire.FAULT_OVER_PRESSURE
    assert max(rig.hal.true_pressures_kpa()) < 1.0
    seq = rig.send(m.ResetFault())
    frames = rig.run(0.01, hb)
    assert answers(rig, frames, seq) == [m.Ack(seq, wire.RESET_FAULT, 0)]
    assert m.Fault(wire.FAULT_CLEARED, 0, float(wire.FAULT_OVER_PRESSURE)) in rig.of_type(
        m.Fault, frames
    )
    seq = rig.send(m.SetPressure((5.0, 5.0, 5.0)))
    assert answers(rig, rig.run(0.01, hb), seq) == [m.Ack(seq, wire.SET_PRESSURE, 0)]


def test_one_noisy_reading_above_the_limit_does_not_latch():
    rig = VirtualRig(FirmwareConfig(max_kpa=20.0), **IDEAL)
    real = rig.hal.read_pressure_kpa
    spikes = iter([99.0])
    rig.hal.read_pressure_kpa = lambda ch: next(spikes, None) or real(ch) if ch == 1 else real(ch)
    rig.run(0.05, heartbeat_every(0.01))
    assert rig.firmware.latched_code == 0


def test_failed_pressure_sensor_latches():
    rig = VirtualRig(**IDEAL)
    rig.send(m.SetPressure((10.0, 10.0, 10.0)))
    rig.run(0.2, heartbeat_every(0.1))
    rig.hal.fail_sensor("pressure2")
    frames = rig.run(0.01, heartbeat_every(0.1))
    faults = rig.of_type(m.Fault, frames)
    assert (faults[0].code, faults[0].channel) == (wire.FAULT_SENSOR_FAILED, 2)
    assert all(rig.hal.channels[ch].vent_open for ch in range(3))


def test_vent_within_500_ms_of_the_last_heartbeat_and_not_before():
    rig = VirtualRig(**IDEAL)
    rig.send(m.SetPressure((30.0, 20.0, 10.0)))
    rig.run(1.0, heartbeat_every(0.4))  # 400 ms gaps are tolerated
    assert rig.firmware.vent_events == []
    rig.send(m.Heartbeat())
    last_us = rig.now_us
    frames = rig.run(0.8)
    vent_times = [t for t, ch, opened in rig.hal.vent_log if opened and t > last_us]
    assert len(vent_times) == 3
    # The watchdog's timeout is 500 ms; it is checked every control tick (1 ms).
    assert all(500_000 <= t - last_us <= 501_000 for t in vent_times)
    fault = rig.of_type(m.Fault, frames)[0]
    assert fault.code == wire.FAULT_HEARTBEAT_LOST and 500.0 <= fault.value <= 501.0
    # Vent (20 ms) and regulator (50 ms) in parallel: tau 14.3 ms, 30 kPa -> < 0.1 kPa in 0.1 s.
    assert max(rig.hal.true_pressures_kpa()) < 0.1
    # The link comes back: CLEARED, but the channels stay vented until the next SET_PRESSURE.
    rig.send(m.Heartbeat())
    frames = rig.run(0.3, heartbeat_every(0.1))
    assert m.Fault(
        wire.FAULT_CLEARED, wire.CHANNEL_NONE, float(wire.FAULT_HEARTBEAT_LOST)
    ) in rig.of_type(m.Fault, frames)
    assert all(rig.hal.channels[ch].vent_open for ch in range(3))


def test_sample_rate_and_slot_timestamps():
    rig = VirtualRig()
    rig.send(m.SetRate(1000))
    rig.run(0.01, heartbeat_every(0.1))
    frames = rig.run(1.0, heartbeat_every(0.1))
    stamps = [h.t_us for h, msg in frames if isinstance(msg, m.Sample)]
    assert len(stamps) == 1000
    assert {b - a for a, b in itertools.pairwise(stamps)} == {1000}
    rig.send(m.SetRate(0))
    rig.run(0.01)
    assert not rig.of_type(m.Sample, rig.run(0.2))


def test_hal_tick_wrap_and_device_clock_wrap():
    """ticks_us wraps at 2**30 (MicroPython) during the run and t_us wraps at 2**32."""
    rig = VirtualRig(start_us=(1 << 30) - 20_000)
    rig.firmware.now_us = (1 << 32) - 30_000
    rig.firmware._set_rate(200)
    frames = rig.run(0.1)
    stamps = [h.t_us for h, msg in frames if isinstance(msg, m.Sample)]
    unwrapped = [stamps[0]]
    for t in stamps[1:]:
        unwrapped.append(unwrapped[-1] + ((t - unwrapped[-1]) % (1 << 32)))
    assert min(stamps) < 100_000 < max(stamps)  # it did wrap
    assert {b - a for a, b in itertools.pairwise(unwrapped)} == {5000}


def test_sensors_at_rest():
    rig = VirtualRig(seed=3)
    rig.send(m.SetRate(1000))
    samples = rig.of_type(m.Sample, rig.run(0.45, heartbeat_every(0.1)))[10:]
    distances = [s.distance_mm for s in samples if not math.isnan(s.distance_mm)]
    assert all(d % 3.0 == 0 for d in distances)  # 3 mm resolution
    assert sum(distances) / len(distances) == pytest.approx(75.0, abs=1.5)  # rest length
    acc = [sum(s.accel_mps2[k] for s in samples) / len(samples) for k in range(3)]
    assert math.hypot(*acc) == pytest.approx(9.80665, abs=0.1)
    gyro = [sum(s.gyro_dps[k] for s in samples) / len(samples) for k in range(3)]
    bias = rig.hal.imu.gyro_bias_dps
    assert gyro == pytest.approx(list(bias), abs=0.02)


def test_failed_distance_sensor_is_reported_after_one_second():
    rig = VirtualRig()
    rig.hal.fail_sensor("distance")
    frames = rig.run(1.2, heartbeat_every(0.1))
    faults = rig.of_type(m.Fault, frames)
    assert [(f.code, f.channel) for f in faults] == [
        (wire.FAULT_SENSOR_FAILED, wire.SENSOR_DISTANCE)
    ]
    assert rig.of_type(m.Sample, frames)[-1].status_bits & wire.STATUS_DISTANCE_FAILED
    assert rig.firmware.latched_code == 0  # not latching


def test_config_rejects_out_of_range_values():
    with pytest.raises(ValueError, match=r"max_kpa = 0.5 is not allowed"):
        FirmwareConfig(max_kpa=0.5)
    with pytest.raises(ValueError, match="not known"):
        FirmwareConfig(maximum=3)
