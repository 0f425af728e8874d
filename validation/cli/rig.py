"""``pasoro rig ...``: the edge of the ``hardware`` package.

Transitional: the handlers still live in ``hardware.cli``; they move here (issue 8).
"""

from __future__ import annotations

from hardware.cli import register

__all__ = ["register"]
