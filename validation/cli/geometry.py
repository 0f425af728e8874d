"""``pasoro geometry ...``: the edge of the ``geometry`` package.

Transitional: the handlers still live in ``geometry.cli``; they move here (issue 8).
"""

from __future__ import annotations

import argparse

from geometry.cli import register as _register_geometry
from validation.cli import geometry_fea


def register(group: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    """The geometry commands, plus ``fea-mesh`` (:mod:`validation.cli.geometry_fea`)."""
    _register_geometry(group, common)
    geometry_fea.register(group, common)


__all__ = ["register"]
