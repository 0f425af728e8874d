"""``pasoro sweep``: registered by validation itself (not built yet)."""

from __future__ import annotations

import argparse


def register(top: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add ``pasoro sweep`` to the top-level commands (nothing yet)."""
    del top, common
