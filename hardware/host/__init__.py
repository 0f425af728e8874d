"""Host side of the rig: the link in three layers, safety limits, acquisition.

- ``transport``: which port (a pyserial URL or a port file), opened how, bytes in and out;
- ``session``: HELLO -> INFO handshake with a protocol version check, reader / delivery /
  heartbeat threads, ACK matching with retries, gap detection, reconnect;
- ``device``: ``Rig``, the typed commands (set pressure, vent, rate, reset fault, status)
  and the host's safety limit.

``Acquisition`` couples a ``Rig`` to the sensor processing and the run's documents.
"""

from hardware.host.device import Latch, Rig, RigInfo
from hardware.host.errors import (
    CommandRefusedError,
    FaultLatchedError,
    LinkLostError,
    PortError,
    ProtocolVersionError,
)
from hardware.host.limits import check_setpoints
from hardware.host.sequence import SequenceTracker
from hardware.host.session import Session
from hardware.host.transport import Transport

__all__ = [
    "CommandRefusedError",
    "FaultLatchedError",
    "Latch",
    "LinkLostError",
    "PortError",
    "ProtocolVersionError",
    "Rig",
    "RigInfo",
    "SequenceTracker",
    "Session",
    "Transport",
    "check_setpoints",
]
