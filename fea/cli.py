"""``pasoro fea ...``: the command group owned by ``fea``.

Handlers import heavy modules lazily so ``pasoro --help`` stays fast.
"""

from __future__ import annotations

import argparse


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """Add this package's sub-commands to ``group`` (each with ``parents=[common]``)."""
    del group, common
