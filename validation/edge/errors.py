"""One place where a spec's ``pydantic.ValidationError`` becomes one line naming the key.

Spec modules (``fea.case``, ``geometry.spec``, ...) raise ``pydantic.ValidationError``; the
edge calls :func:`explain` and raises ``ValueError`` with the result, which the command line
prints as ``pasoro: error: ...`` with exit code 2.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError

#: Short forms of pydantic's messages (``short=True``), keyed by the error type.
SHORT_MESSAGES = {
    "greater_than": lambda c: f"must be > {c['gt']}",
    "greater_than_equal": lambda c: f"must be >= {c['ge']}",
    "less_than": lambda c: f"must be < {c['lt']}",
    "less_than_equal": lambda c: f"must be <= {c['le']}",
    "literal_error": lambda c: f"must be one of {c['expected']}",
    "finite_number": lambda c: "must be a finite number",
    "float_parsing": lambda c: "must be a number",
    "float_type": lambda c: "must be a number",
    "int_type": lambda c: "must be an integer",
    "int_parsing": lambda c: "must be an integer",
    "int_from_float": lambda c: "must be an integer",
    "bool_type": lambda c: "must be true or false",
    "bool_parsing": lambda c: "must be true or false",
    "string_type": lambda c: "must be a string",
    "list_type": lambda c: "must be a list",
    "too_short": lambda c: f"must have at least {c.get('min_length')} items",
    "too_long": lambda c: f"must have at most {c.get('max_length')} items",
    "model_type": lambda c: "must be a table",
    "union_tag_invalid": lambda c: f"kind must be one of {c.get('expected_tags')}",
    "union_tag_not_found": lambda c: "needs kind",
}


def location(loc: tuple[Any, ...], aliases: Mapping[str, str] | None = None,
             tags: tuple[str, ...] = ()) -> str:
    """``("load", "cavity", 0, "boundary")`` -> ``load.cavity[0].boundary``; a dotted key that
    came from a flag is shown as the flag (``aliases = {"mesh.size_mm": "--size-mm"}``);
    ``tags``: a discriminated union's tag values, left out of the key; ``"field:tag"`` leaves
    the tag out only right after ``field[i]`` (so another table's key of that name stays)."""
    text = ""
    for i, part in enumerate(loc):
        if part in tags or (i >= 2 and isinstance(loc[i - 1], int)
                            and f"{loc[i - 2]}:{part}" in tags):
            continue
        if isinstance(part, int):
            text += f"[{part}]"
        elif "[" in str(part):
            continue  # pydantic's validator labels (e.g. "function-after[...]")
        else:
            text += ("." if text else "") + str(part)
    if aliases and text in aliases:
        return aliases[text]
    head = text.split("[", 1)[0]
    if aliases and head in aliases:  # one value of a flag that takes several
        return aliases[head] + text[len(head):]
    return text or "(input)"


def _value(value: Any) -> str:
    """``repr``, except the placeholders ``{...}`` / ``[...]`` that stand for a whole table."""
    if isinstance(value, dict) and len(repr(value)) > 40:
        return "{...}"
    if isinstance(value, str) and value in ("{...}", "[...]"):
        return value
    return repr(value)


def explain(
    exc: ValidationError,
    *,
    aliases: Mapping[str, str] | None = None,
    prefix: str = "",
    tags: tuple[str, ...] = (),
    short: bool = False,
) -> str:
    """The first error of ``exc`` as ``KEY = VALUE is not allowed: REASON``.

    A spec validator may raise a ``ValueError`` that knows its key: attributes ``loc`` (a
    tuple; relative to the failing table, or to the root with ``absolute = True``), ``value``
    (None: missing) and ``why``; the message then names that key. ``short``: pydantic's
    messages in the short form of :data:`SHORT_MESSAGES` ("must be > 0").
    """
    err = exc.errors(include_url=False)[0]
    loc = tuple(err.get("loc", ()))
    cause = (err.get("ctx") or {}).get("error")
    if cause is not None and hasattr(cause, "loc") and hasattr(cause, "why"):
        key = location((*(() if getattr(cause, "absolute", False) else loc), *cause.loc),
                       aliases, tags)
        if prefix and not key.startswith("--"):
            key = f"{prefix}.{key}"
        if getattr(cause, "value", None) is None:
            return f"{key} is missing: {cause.why}"
        return f"{key} = {_value(cause.value)} is not allowed: {cause.why}"
    key = location(loc, aliases, tags)
    if prefix and not key.startswith("--"):
        key = f"{prefix}.{key}" if key != "(input)" else prefix
    message = str(err.get("msg", "invalid"))
    for lead in ("Value error, ", "Assertion failed, "):
        if message.startswith(lead):
            message = message[len(lead):]
    kind = err.get("type", "")
    if short and kind in SHORT_MESSAGES:
        message = SHORT_MESSAGES[kind](err.get("ctx") or {})
    if kind == "extra_forbidden":
        return f"{key} is not allowed: unknown key"
    if kind == "missing":
        return f"{key} is missing: it is required"
    value = err.get("input")
    if isinstance(value, dict | list) and len(repr(value)) > 80:
        return f"{key} is not allowed: {message}"
    return f"{key} = {_value(value)} is not allowed: {message}"


def validate(model: Any, data: Any, *, aliases: Mapping[str, str] | None = None,
             prefix: str = "", **context: Any) -> Any:
    """``model.model_validate(data)``; a ``ValidationError`` becomes a one-line ``ValueError``."""
    try:
        return model.model_validate(data, context=context or None)
    except ValidationError as exc:
        raise ValueError(explain(exc, aliases=aliases, prefix=prefix)) from None


def call(parse: Any, *args: Any, aliases: Mapping[str, str] | None = None,
         tags: tuple[str, ...] = (), short: bool = False, **kwargs: Any) -> Any:
    """``parse(*args, **kwargs)`` (a spec's own parse function, e.g. ``fea.case.parse_case``);
    a ``ValidationError`` becomes a one-line ``ValueError``."""
    try:
        return parse(*args, **kwargs)
    except ValidationError as exc:
        raise ValueError(explain(exc, aliases=aliases, tags=tags, short=short)) from None
