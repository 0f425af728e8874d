"""FEA results on disk: the JSON objects under a folder, and which of them are run summaries.

``pasoro verify --results DIR`` and ``pasoro report --fea-results DIR`` both find their
results here: every ``*.json`` under DIR (recursively, sorted by path) that holds one JSON
object. A ``pasoro fea run CASE.toml --out D`` folder holds ``D/summary.json``, a *run
summary*: an object with a ``steps`` list (its converged steps) and the ``case`` path the
run was given, whose file name stem names the case (``validation/cases/robot_one_group.toml``
-> ``robot_one_group``). Other objects are left to the caller (verify also reads plain result
files). Files that are not UTF-8 JSON objects are passed over: a results tree may hold other
JSON.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class FoundJson:
    """One JSON object found under a results folder."""

    path: Path
    data: dict[str, Any]

    @property
    def is_run_summary(self) -> bool:
        """A ``pasoro fea run`` summary (it has ``steps``), of whatever case."""
        return "steps" in self.data

    @property
    def case_name(self) -> str | None:
        """The stem of the recorded ``case`` path; None when none is recorded."""
        case = self.data.get("case")
        if not isinstance(case, str) or not case.strip():
            return None
        return Path(case).stem or None

    @property
    def folder(self) -> Path:
        """The folder the file is in (a ``pasoro fea run`` output folder for summary.json)."""
        return self.path.parent


def json_objects(root: str | Path) -> list[FoundJson]:
    """Every ``*.json`` under ``root`` (recursively, sorted) that holds one JSON object."""
    out = []
    for path in sorted(Path(root).rglob("*.json")):
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            continue
        if isinstance(data, dict):
            out.append(FoundJson(path, data))
    return out


def run_summaries(root: str | Path) -> list[FoundJson]:
    """The ``pasoro fea run`` summaries under ``root`` (see :func:`json_objects`)."""
    return [f for f in json_objects(root) if f.is_run_summary]
