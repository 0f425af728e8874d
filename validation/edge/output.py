"""Results as people and programs read them: strict JSON (one object) or ``key: value`` lines."""

from __future__ import annotations

import math
from typing import Any


def json_default(value: Any) -> Any:
    """Make numpy scalars/arrays and paths JSON-serialisable."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "__fspath__"):
        return str(value)
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")


def sanitize(value: Any) -> Any:
    """Replace non-finite floats by ``None`` so the output is strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): sanitize(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [sanitize(v) for v in value]
    if hasattr(value, "tolist"):
        return sanitize(value.tolist())
    return value


def format_human(value: Any, indent: int = 0) -> str:
    """Render a result dict as indented ``key: value`` lines for people."""
    pad = "  " * indent
    if isinstance(value, dict):
        lines = []
        for key, item in value.items():
            if isinstance(item, dict) or (
                isinstance(item, list) and item and isinstance(item[0], dict)
            ):
                lines.append(f"{pad}{key}:")
                lines.append(format_human(item, indent + 1))
            else:
                lines.append(f"{pad}{key}: {format_human(item)}")
        return "\n".join(lines)
    if isinstance(value, list):
        if value and isinstance(value[0], dict):
            return "\n".join(
                f"{pad}- " + format_human(item, indent + 1).lstrip() for item in value
            )
        return "[" + ", ".join(format_human(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
