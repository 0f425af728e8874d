"""Host side of the rig (issue 4 item 4): the ``Rig`` link, safety limits, acquisition.

``Rig`` opens any pyserial URL (a device path, the simulator's pseudo-terminal,
``socket://127.0.0.1:PORT``, ``loop://``), does the HELLO -> INFO handshake with a protocol
version check, sends heartbeats, detects gaps by the device's sequence number, reconnects
after a disconnect and always vents on the way out. ``Acquisition`` couples a ``Rig`` to the
sensor processing and the run database.
"""

from hardware.host.errors import CommandRefusedError, LinkLostError, ProtocolVersionError
from hardware.host.limits import check_setpoints
from hardware.host.rig import Rig, RigInfo
from hardware.host.sequence import SequenceTracker

__all__ = [
    "CommandRefusedError",
    "LinkLostError",
    "ProtocolVersionError",
    "Rig",
    "RigInfo",
    "SequenceTracker",
    "check_setpoints",
]
