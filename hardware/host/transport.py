"""Transport layer of the host link: which port, opened how, bytes in and out.

Resolves the port (a pyserial URL, or the file ``rig simulate`` writes its pty path to, re-read
on every open because a re-created pty gets a new path), opens it with pyserial and reads
**everything that is waiting** in one call: pyserial's ``socket://`` handler reports at most
one waiting byte, so ``read(in_waiting)`` over TCP costs one call per byte and a 1 kHz stream
(60 kB/s) then starves the host (ACKs queued behind seconds of samples).
"""

from __future__ import annotations

import contextlib
import os
import select
import socket
from pathlib import Path

from hardware.host.errors import LinkLostError, PortError

READ_CHUNK = 65536


class Transport:
    """One pyserial link. ``read``/``write`` raise :class:`LinkLostError` when it fails."""

    def __init__(self, url: str | None = None, port_file: str | Path | None = None,
                 baudrate: int = 1_000_000) -> None:
        if url is None and port_file is None:
            raise ValueError("url = None and port_file = None is not allowed: give one")
        self.url = url
        self.port_file = None if port_file is None else Path(port_file)
        self.baudrate = baudrate
        self._port = None
        self._fd: int | None = None
        self._sock: socket.socket | None = None

    @property
    def is_open(self) -> bool:
        return self._port is not None

    def resolve_url(self) -> str:
        """The URL to open now (the port file's content when there is one)."""
        if self.port_file is not None:
            try:
                text = self.port_file.read_text().strip()
            except OSError as exc:
                raise PortError(f"port file {self.port_file}: {exc.strerror or exc}") from exc
            if text:
                return text
            if self.url is None:
                raise PortError(f"port file {self.port_file} is empty")
        assert self.url is not None
        return self.url

    def open(self, flush_input: bool = True) -> None:
        """Open the port; ``flush_input`` drops what the device sent before anyone listened."""
        import serial

        url = self.resolve_url()
        try:
            port = serial.serial_for_url(url, baudrate=self.baudrate, timeout=0.02,
                                         write_timeout=1.0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise PortError(f"cannot open {url}: {exc}") from exc
        sock = getattr(port, "_socket", None)  # pyserial's socket:// handler keeps it here
        if sock is not None:
            # without TCP_NODELAY, Nagle holds a command while the previous one is unacked
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        if flush_input:
            with contextlib.suppress(Exception):
                port.reset_input_buffer()
        self._sock = sock
        fd = getattr(port, "fd", None)  # POSIX serial ports and ptys
        self._fd = sock.fileno() if sock is not None else fd if isinstance(fd, int) else None
        self._port = port

    def read(self, timeout_s: float = 0.02) -> bytes:
        """All bytes waiting, after waiting up to ``timeout_s`` for the first (b"" if none)."""
        port = self._port
        if port is None:
            raise LinkLostError("port is closed")
        try:
            if self._fd is None:  # loop:// and other handlers without a descriptor
                return port.read(max(1, port.in_waiting))
            ready, _, _ = select.select([self._fd], [], [], timeout_s)
            if not ready:
                return b""
            data = self._sock.recv(READ_CHUNK) if self._sock is not None else \
                os.read(self._fd, READ_CHUNK)
        except (OSError, ValueError, TypeError, AttributeError) as exc:
            raise LinkLostError(f"read failed: {exc}") from exc
        except Exception as exc:  # serial.SerialException from the fallback
            raise LinkLostError(f"read failed: {exc}") from exc
        if not data:
            raise LinkLostError("the port was closed by the other end")
        return data

    def write(self, data: bytes) -> None:
        port = self._port
        if port is None:
            raise LinkLostError("port is closed")
        try:
            port.write(data)
        except Exception as exc:
            raise LinkLostError(f"write failed: {exc}") from exc

    def close(self) -> None:
        port, self._port, self._fd, self._sock = self._port, None, None, None
        if port is not None:
            with contextlib.suppress(Exception):
                port.close()
