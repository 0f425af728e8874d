"""The one TOML reader, and the checks every input file and output path gets before any work.

Every message names the flag or argument (``CASE``, ``--out``), the value and what is wrong,
so that a bad path fails at once with exit code 2 rather than late with a raw errno.
"""

from __future__ import annotations

import os
import tempfile
import tomllib
from pathlib import Path
from typing import Any


def input_file(flag: str, path: str | os.PathLike) -> Path:
    """An existing, readable regular file."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{flag} = {str(p)!r} is not allowed: is a directory, need a file")
    if not p.is_file():
        raise ValueError(f"{flag} = {str(p)!r} is not allowed: no such file")
    if not os.access(p, os.R_OK):
        raise ValueError(f"{flag} = {str(p)!r} is not allowed: not readable")
    return p


def read_text(flag: str, path: str | os.PathLike) -> str:
    """The UTF-8 text of an input file; a non-UTF-8 file names the file and the byte offset."""
    p = input_file(flag, path)
    try:
        return p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{flag} = {str(p)!r} is not allowed: not UTF-8 text (byte {exc.start})"
        ) from None


def read_toml(flag: str, path: str | os.PathLike) -> dict[str, Any]:
    """The tables of a TOML file (the project's one TOML reader)."""
    text = read_text(flag, path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{flag} = {str(path)!r} is not valid TOML: {exc}") from None


def parse_toml(text: str, source: str = "TOML") -> dict[str, Any]:
    """Tables of TOML text (for specs embedded in other files or given inline)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source} is not valid TOML: {exc}") from None


def _writable_dir(flag: str, value: str, directory: Path) -> None:
    """The nearest existing ancestor of ``directory`` must be a writable directory."""
    probe = directory
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"{flag} = {value!r} is not allowed: {str(probe)!r} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} = {value!r} is not allowed: {str(probe)!r} is not writable")


def output_dir(flag: str, path: str | os.PathLike, *, create: bool = True) -> Path:
    """A directory the run may write into: existing and writable, or creatable."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{flag} = {str(p)!r} is not allowed: exists and is not a directory")
    _writable_dir(flag, str(p), p)
    if create:
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ValueError(f"{flag} = {str(p)!r} is not allowed: {exc.strerror}") from None
        try:  # the only real proof of writability (read-only mounts, ACLs)
            with tempfile.NamedTemporaryFile(dir=p, prefix=".pasoro-probe-"):
                pass
        except OSError as exc:
            raise ValueError(f"{flag} = {str(p)!r} is not allowed: {exc.strerror}") from None
    return p


def output_file(flag: str, path: str | os.PathLike, *, suffix: str | None = None) -> Path:
    """A file the run may create or replace: not a directory, its folder writable.

    With ``suffix`` (``".png"``), a path without it is refused rather than silently renamed.
    """
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{flag} = {str(p)!r} is not allowed: is a directory, need a file path")
    if suffix is not None and p.suffix.lower() != suffix:
        raise ValueError(f"{flag} = {str(p)!r} is not allowed: the file name must end in {suffix}")
    if p.exists() and not os.access(p, os.W_OK):
        raise ValueError(f"{flag} = {str(p)!r} is not allowed: not writable")
    _writable_dir(flag, str(p), p.parent if str(p.parent) else Path("."))
    return p
