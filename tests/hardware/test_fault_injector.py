"""Seeded fault injection in isolation: the same seed and spec give the same decisions.

The pty scenarios run in real time, so which frame a fault hits there depends on timing;
the per-frame decisions themselves (``LinkFaults``) are a pure function of seed, spec and
the frame sequence, which is what makes a failing fault scenario reproducible.
"""

from __future__ import annotations

import math

from hardware.protocol.framing import FrameDecoder
from hardware.protocol.messages import Heartbeat, Vent, encode
from hardware.simulator.faults import FaultLog, LinkFaults, frame_seq, parse_fault_spec

SPEC = "corrupt=0.05,drop=0.05,stall=0.2@1s,disconnect=0.3@2s"
N_FRAMES = 4000


def _frames():
    return [encode(Vent() if seq % 3 == 0 else Heartbeat(), seq & 0xFFFF, 1000 * seq)
            for seq in range(N_FRAMES)]


def _inject(seed: int, spec: str = SPEC):
    log = FaultLog(stream=False)
    faults = LinkFaults(parse_fault_spec(spec), log, seed)
    wire = [faults.apply(f, k / 1000) for k, f in enumerate(_frames())]
    return wire, log


def test_same_seed_and_spec_give_the_same_fault_decisions():
    wire_a, log_a = _inject(seed=11)
    wire_b, log_b = _inject(seed=11)
    assert wire_a == wire_b  # byte for byte, drops as None
    assert log_a.events == log_b.events
    assert parse_fault_spec(SPEC).timed_events() == [(1.0, "stall", 0.2),
                                                      (2.0, "disconnect", 0.3)]


def test_another_seed_gives_other_decisions():
    wire_a, log_a = _inject(seed=11)
    wire_c, log_c = _inject(seed=12)
    assert log_a.lost_seqs() != log_c.lost_seqs()
    assert wire_a != wire_c


def test_decisions_match_the_spec_and_the_log_accounts_for_every_loss():
    wire, log = _inject(seed=11)
    frames = _frames()
    dropped = {k for k, w in enumerate(wire) if w is None}
    changed = {k for k, w in enumerate(wire) if w is not None and w != frames[k]}
    assert dropped == {e["seq"] for e in log.events if e["kind"] == "drop"}
    assert changed == {e["seq"] for e in log.events if e["kind"] == "corrupt"}
    assert log.lost_seqs() == dropped | changed
    # drop ~ Binomial(N, 0.05); corrupt ~ Binomial(N - drops, 0.05): within 5 sigma
    sigma = math.sqrt(N_FRAMES * 0.05 * 0.95)
    assert abs(len(dropped) - 0.05 * N_FRAMES) < 5 * sigma
    assert abs(len(changed) - 0.05 * (N_FRAMES - len(dropped))) < 5 * sigma
    # a corrupted frame loses exactly itself: the decoder rejects it and keeps the next one
    decoder = FrameDecoder()
    received = [f.seq for f in decoder.feed(b"".join(w for w in wire if w is not None))]
    assert set(received) == set(range(N_FRAMES)) - dropped - changed
    assert all(frame_seq(frames[k]) == k for k in (0, 1, N_FRAMES - 1))
    # each loss names the message type it cost, as the framing encoded it
    assert {e["seq"]: e["type"] for e in log.events if e["kind"] in ("drop", "corrupt")} == {
        k: "VENT" if k % 3 == 0 else "HEARTBEAT" for k in dropped | changed}


def test_no_fault_spec_passes_every_frame_unchanged():
    wire, log = _inject(seed=11, spec="")
    assert wire == _frames() and log.events == []
