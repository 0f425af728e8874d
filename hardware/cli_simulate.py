"""``pasoro rig simulate``: serve the firmware on a simulated rig (work in progress)."""

from __future__ import annotations

import argparse


def register_simulate(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``simulate`` to the ``rig`` group (called from ``hardware/cli.py``)."""
    del group, common
