"""Shared pieces of the ``rig`` edge: flags onto specs, core fields onto flags, port checks."""

from __future__ import annotations

import argparse
from collections.abc import Iterator, Mapping
from contextlib import contextmanager

from hardware.host.errors import FaultLatchedError, PortError
from hardware.recorder.database import DatabaseRefusedError
from validation.edge import files
from validation.edge.errors import validate


def spec_from_args(model, args: argparse.Namespace, flags: Mapping[str, str]):
    """Validate the namespace's fields of ``model`` (errors name the flag) and run its
    cross-flag ``check()``."""
    data = {name: getattr(args, name) for name in model.model_fields if hasattr(args, name)}
    data = {k: v for k, v in data.items() if v is not None}
    spec = validate(model, data, aliases=flags)
    if hasattr(spec, "check"):
        spec.check()
    return spec


def flagged(message: str, flags: Mapping[str, str]) -> str:
    """A core message that starts with a field name (``max_kpa = 70 ...``) with the flag."""
    for name in sorted(flags, key=len, reverse=True):
        if message.startswith(f"{name} = ") or message.startswith(f"{name} "):
            return flags[name] + message[len(name):]
    return message


def check_port(port: str | None, port_file: str | None) -> None:
    """Refuse a missing, empty or unreadable port file, and a device path that does not
    exist, before anything is opened (the rest is found when the port is opened)."""
    if port_file is not None:
        text = files.read_text("--port-file", port_file).strip()
        if not text:
            raise ValueError(f"--port-file = {port_file!r} is not allowed: the file is empty")
    elif port is not None and port.startswith("/"):
        from pathlib import Path

        if not Path(port).exists():
            raise ValueError(f"--port = {port!r} is not allowed: no such device or file")


@contextmanager
def core_errors(flags: Mapping[str, str], *, port: str | None = None,
                port_file: str | None = None, db: str | None = None) -> Iterator[None]:
    """Turn the cores' errors into the edge's: field names become flags, a bad port or
    database names its flag, a latched fault says how to inspect and reset it."""
    try:
        yield
    except PortError as exc:
        flag, value = ("--port-file", port_file) if port_file is not None else ("--port", port)
        raise ValueError(f"{flag} = {value!r} is not allowed: {exc}") from None
    except DatabaseRefusedError as exc:
        raise ValueError(f"--db = {db if db is not None else exc.path} is not allowed: "
                         f"{exc.reason}") from None
    except FaultLatchedError as exc:
        where = f"--port-file {port_file}" if port_file is not None else f"--port {port}"
        run = getattr(exc, "run_id", None)
        resume = f", then `pasoro rig run --resume {run} ...`" if run is not None else ""
        raise RuntimeError(f"{exc}. Inspect it with `pasoro rig status {where}`, reset it "
                           f"with `pasoro rig status {where} --reset-fault`{resume}") from None
    except ValueError as exc:
        raise ValueError(flagged(str(exc), flags)) from None
