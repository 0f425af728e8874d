"""Top-level commands owned by ``validation``: ``pasoro verify``, ``report``, ``sweep``.

Not implemented yet (later issues); registered so ``pasoro --help`` shows the map.
"""

from __future__ import annotations

import argparse


def register(top: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Register validation's own top-level commands (none yet)."""
    del top, common
