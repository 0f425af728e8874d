"""``pasoro geometry ...``: the edge of the ``geometry`` package.

Transitional: the handlers still live in ``geometry.cli``; they move here (issue 8).
"""

from __future__ import annotations

from geometry.cli import register

__all__ = ["register"]
