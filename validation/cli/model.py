"""``pasoro model ...``: the edge of the ``model`` package.

Transitional: the handlers still live in ``model.cli``; they move here (issue 8).
"""

from __future__ import annotations

from model.cli import register

__all__ = ["register"]
