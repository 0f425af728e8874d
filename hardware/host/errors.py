"""Errors of the host link. All are ``RuntimeError`` (exit code 1 at the CLI) except where
the cause is the caller's input (:class:`PortError` is also a ``ValueError``)."""

from __future__ import annotations


class ProtocolVersionError(RuntimeError):
    """The device speaks another protocol version than this host."""


class LinkLostError(RuntimeError):
    """The serial link is down and could not be re-established."""


class PortError(LinkLostError, ValueError):
    """The port cannot be opened or does not answer as a rig: a wrong port, not a lost link."""


class CommandRefusedError(RuntimeError):
    """The device answered a command with NAK; ``reason`` is the NAK reason code."""

    def __init__(self, message: str, reason: int) -> None:
        super().__init__(message)
        self.reason = reason


class FaultLatchedError(RuntimeError):
    """The device latched a fault (vented, refuses set-points until RESET_FAULT)."""

    def __init__(self, message: str, code: int, channel: int, value: float | None) -> None:
        super().__init__(message)
        self.code = code
        self.channel = channel
        self.value = value
