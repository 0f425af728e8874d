"""``pasoro geometry mold``: owned by the molds helper (stub until they implement it)."""

from __future__ import annotations

import argparse


def register_mold(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add the ``mold`` sub-command to ``group`` (implemented by the molds helper)."""
    del group, common
