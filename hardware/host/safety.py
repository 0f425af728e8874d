"""Vent on every way out: SIGINT, SIGTERM and interpreter exit (issue 4 item 4).

The signal handlers do no I/O themselves (a handler runs between the main thread's
bytecodes and could meet the link's own lock held): they raise, the stack unwinds through
``Rig.close()`` (context manager / ``finally``) which vents. ``atexit`` covers a plain
``sys.exit`` elsewhere. The firmware's 500 ms heartbeat watchdog covers ``kill -9``.
"""

from __future__ import annotations

import atexit
import contextlib
import signal
import threading
from collections.abc import Iterator


class TerminatedBySignalError(KeyboardInterrupt):
    """SIGTERM arrived; handled like Ctrl-C (the run is recorded as ``abort``)."""


def _raise_interrupt(signum: int, frame: object) -> None:
    del frame
    if signum == signal.SIGTERM:
        raise TerminatedBySignalError("SIGTERM")
    raise KeyboardInterrupt


@contextlib.contextmanager
def vent_on_signals(rig) -> Iterator[None]:
    """Within the block SIGINT/SIGTERM unwind through ``rig.close()``; atexit closes too."""
    atexit.register(rig.close)
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, _raise_interrupt)
    try:
        yield
    finally:
        try:
            rig.close()
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            atexit.unregister(rig.close)
