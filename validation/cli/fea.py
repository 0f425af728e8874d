"""``pasoro fea ...``: the edge of the ``fea`` package.

Transitional: the handlers still live in ``fea.cli``; they move here (issue 8).
"""

from __future__ import annotations

from fea.cli import register

__all__ = ["register"]
