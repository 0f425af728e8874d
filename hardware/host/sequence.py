"""Gap detection on the device's 16-bit frame sequence number (PROTOCOL.md section 1)."""

from __future__ import annotations

SEQ_MODULUS = 1 << 16


class SequenceTracker:
    """Counts device frames lost between consecutive received frames.

    ``update(seq)`` returns ``(lost, first_missing)``: ``lost = (seq - (last + 1)) mod 2^16``
    frames are missing, starting at ``first_missing``. The first frame has no reference.
    A run of more than ``2^16 - 1`` lost frames is indistinguishable from fewer (documented
    limit of a 16-bit counter; at 1 kHz that is a 65 s outage).
    """

    def __init__(self) -> None:
        self.last: int | None = None
        self.received = 0
        self.lost = 0
        self.gaps = 0

    def update(self, seq: int) -> tuple[int, int]:
        self.received += 1
        if self.last is None:
            self.last = seq
            return 0, seq
        first_missing = (self.last + 1) % SEQ_MODULUS
        lost = (seq - first_missing) % SEQ_MODULUS
        self.last = seq
        if lost:
            self.lost += lost
            self.gaps += 1
        return lost, first_missing
