"""Errors of the host link. All are ``RuntimeError`` (exit code 1 at the CLI)."""

from __future__ import annotations


class ProtocolVersionError(RuntimeError):
    """The device speaks another protocol version than this host."""


class LinkLostError(RuntimeError):
    """The serial link is down and could not be re-established."""


class CommandRefusedError(RuntimeError):
    """The device answered a command with NAK; ``reason`` is the NAK reason code."""

    def __init__(self, message: str, reason: int) -> None:
        super().__init__(message)
        self.reason = reason
