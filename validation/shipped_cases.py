"""The case files shipped in ``validation/cases/``: where they are, and a name checked
against them."""

from __future__ import annotations

from pathlib import Path

CASES_DIR = Path(__file__).resolve().parent / "cases"


def case_file(name: str, key: str = "case") -> Path:
    """``validation/cases/NAME.toml``; ValueError naming ``key`` and the shipped names if
    there is no such case."""
    path = CASES_DIR / f"{name}.toml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in CASES_DIR.glob("*.toml")))
        raise ValueError(f"{key} {name!r} is not allowed: one of {known}")
    return path
