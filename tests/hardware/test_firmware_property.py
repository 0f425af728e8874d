"""Safety property: no sequence of SET_PRESSURE / VENT commands, however fast, makes a
simulated valve's true pressure exceed the firmware's maximum."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hardware.firmware.config import FirmwareConfig
from hardware.protocol import messages as m
from hardware.simulator.virtual_rig import VirtualRig

MAX_KPA = 25.0

targets = st.floats(allow_nan=True, allow_infinity=True, width=32) | st.floats(-10, 200)
commands = st.lists(
    st.tuples(
        st.one_of(
            st.builds(m.SetPressure, st.tuples(targets, targets, targets)),
            st.builds(m.Vent, st.integers(0, 7)),
            st.just(m.ResetFault()),
        ),
        st.integers(0, 60_000),  # microseconds until the next command: 0 = back to back
    ),
    min_size=1,
    max_size=40,
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(commands, st.integers(0, 2**16), st.sampled_from([5.0, 100.0, 1e4]))
def test_no_command_sequence_exceeds_max(cmds, seed, slew):
    config = FirmwareConfig(max_kpa=MAX_KPA, slew_kpa_per_s=slew)
    rig = VirtualRig(config, seed=seed, step_us=250, valve_gains=(1.0, 1.0, 1.0))
    for msg, gap_us in cmds:
        rig.send(msg)
        rig.send(m.Heartbeat())
        rig.run(gap_us / 1e6)
    rig.run(0.3)  # let everything settle
    peaks = [c.peak_kpa for c in rig.hal.channels]
    assert max(peaks) <= MAX_KPA + 1e-9
    assert rig.firmware.latched_code == 0  # the clamp alone kept it below the latch level


@settings(max_examples=100, deadline=None)
@given(st.lists(st.binary(max_size=60) | commands.map(lambda c: m.encode(c[0][0], 5, 0)),
                max_size=10))
def test_garbage_on_the_uart_never_crashes_the_firmware(chunks):
    """Random bytes mixed with valid frames: the firmware keeps running, answers exactly the
    valid host frames it was given (one ACK or NAK each) and nothing else."""
    rig = VirtualRig(seed=1, step_us=500)
    for chunk in chunks:
        rig.send_raw(chunk)
        rig.run(0.002)
    valid = rig.firmware.rx_frames
    answered = rig.of_type(m.Ack) + rig.of_type(m.Nak)
    assert len(answered) == valid
    assert rig.firmware.decoder.frames == valid
