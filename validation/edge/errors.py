"""One place where a spec's ``pydantic.ValidationError`` becomes one line naming the key.

Spec modules (``fea.case``, ``geometry.spec``, ...) raise ``pydantic.ValidationError``; the
edge calls :func:`explain` and raises ``ValueError`` with the result, which the command line
prints as ``pasoro: error: ...`` with exit code 2.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError


def location(loc: tuple[Any, ...], aliases: Mapping[str, str] | None = None) -> str:
    """``("load", "cavity", 0, "boundary")`` -> ``load.cavity[0].boundary``; a dotted key that
    came from a flag is shown as the flag (``aliases = {"mesh.size_mm": "--size-mm"}``)."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif "[" in str(part):
            continue  # pydantic's validator labels (e.g. "function-after[...]")
        else:
            text += ("." if text else "") + str(part)
    if aliases and text in aliases:
        return aliases[text]
    return text or "(input)"


def explain(
    exc: ValidationError,
    *,
    aliases: Mapping[str, str] | None = None,
    prefix: str = "",
) -> str:
    """The first error of ``exc`` as ``KEY = VALUE is not allowed: REASON``."""
    err = exc.errors(include_url=False)[0]
    key = location(tuple(err.get("loc", ())), aliases)
    if prefix and not key.startswith("--"):
        key = f"{prefix}.{key}" if key != "(input)" else prefix
    message = str(err.get("msg", "invalid"))
    for lead in ("Value error, ", "Assertion failed, "):
        if message.startswith(lead):
            message = message[len(lead):]
    kind = err.get("type", "")
    if kind == "extra_forbidden":
        return f"{key} is not allowed: unknown key"
    if kind == "missing":
        return f"{key} is missing: it is required"
    value = err.get("input")
    if isinstance(value, dict | list) and len(repr(value)) > 80:
        return f"{key} is not allowed: {message}"
    return f"{key} = {value!r} is not allowed: {message}"


def validate(model: Any, data: Any, *, aliases: Mapping[str, str] | None = None,
             prefix: str = "", **context: Any) -> Any:
    """``model.model_validate(data)``; a ``ValidationError`` becomes a one-line ``ValueError``."""
    try:
        return model.model_validate(data, context=context or None)
    except ValidationError as exc:
        raise ValueError(explain(exc, aliases=aliases, prefix=prefix)) from None
