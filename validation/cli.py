"""The ``pasoro`` console script: wires each package's sub-command group together.

Each package owns the code behind its group in ``<package>/cli.py`` and exposes
``register(group, common)``; this module only builds the parser tree and runs the handler.

Contract for handlers (``args.handler``):

- return a JSON-serialisable ``dict``; with ``--json`` it is printed as exactly one JSON
  object on stdout, otherwise as indented ``key: value`` lines;
- raise ``ValueError`` for bad user input, with a message that names the flag or key, the
  value given and what is allowed: printed as one line, exit code 2, no traceback;
- raise ``RuntimeError`` for a run that started but could not finish (a failed solve, a lost
  rig): one line, exit code 1.

Progress and live status go to stderr so that stdout stays machine-readable.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

#: Sub-command groups and the module that owns each, in ``--help`` order.
GROUPS: dict[str, tuple[str, str]] = {
    "model": ("model.cli", "closed-form paper model: kinematics, pose, pressure law, statics"),
    "geometry": ("geometry.cli", "FAU / FAE / robot solids, molds, wax cores, tagged meshes"),
    "fea": ("fea.cli", "second-order Yeoh FEA on scikit-fem under cavity pressure"),
    "rig": ("hardware.cli", "rig simulator, acquisition protocols, run database"),
}

#: Top-level commands owned by ``validation`` itself (registered by ``validation.commands``).
VALIDATION_MODULE = "validation.commands"


_NUMBER = r"-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_NEGATIVE_NUMBERS = re.compile(rf"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?:,{_NUMBER})*$")


class OneLineErrorParser(argparse.ArgumentParser):
    """Argument parser whose errors are one line naming the flag, then exit code 2.

    Values that look like negative numbers or comma lists of numbers (``-20,35,80``) are
    taken as values, not as flags, so ``--position-mm -20,35,80`` works.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # argparse's own matcher accepts only one number; ours accepts comma lists of them.
        self._negative_number_matcher = _NEGATIVE_NUMBERS

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _json_default(value: Any) -> Any:
    """Make numpy scalars/arrays and paths JSON-serialisable."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "__fspath__"):
        return str(value)
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")


def _sanitize(value: Any) -> Any:
    """Replace non-finite floats by ``None`` so the output is strict JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _sanitize(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_sanitize(v) for v in value]
    if hasattr(value, "tolist"):
        return _sanitize(value.tolist())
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


def build_parser() -> argparse.ArgumentParser:
    """The whole parser tree: one group per package plus validation's own commands."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--json", action="store_true", help="print exactly one JSON object on stdout"
    )
    parser = OneLineErrorParser(
        prog="pasoro",
        description=(
            "pasoro: pneumatic parallel soft robots. Units at this edge: lengths in mm, "
            "pressures in kPa, angles in degrees, forces in N, moments in N*mm."
        ),
    )
    top = parser.add_subparsers(dest="group", metavar="COMMAND", parser_class=OneLineErrorParser)
    for name, (module_name, help_text) in GROUPS.items():
        group_parser = top.add_parser(name, help=help_text, description=help_text)
        group = group_parser.add_subparsers(
            dest="command", metavar="SUBCOMMAND", parser_class=OneLineErrorParser
        )
        group_parser.set_defaults(group_parser=group_parser)
        importlib.import_module(module_name).register(group, common)
    importlib.import_module(VALIDATION_MODULE).register(top, common)
    return parser


def run(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv``, run the chosen handler and print its result; return the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a one-line usage error already printed
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    handler: Callable[[argparse.Namespace], dict] | None = getattr(args, "handler", None)
    if handler is None:
        (getattr(args, "group_parser", None) or parser).print_help(sys.stderr)
        return 2
    try:
        result = handler(args)
    except ValueError as exc:
        print(f"pasoro: error: {exc}", file=sys.stderr)
        return 2
    except (RuntimeError, OSError) as exc:
        print(f"pasoro: failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("pasoro: interrupted", file=sys.stderr)
        return 130
    if result is None:
        return 0
    exit_code = int(result.pop("_exit_code", 0)) if isinstance(result, dict) else 0
    if getattr(args, "json", False):
        print(json.dumps(_sanitize(result), default=_json_default))
    else:
        print(format_human(_sanitize(result)))
    return exit_code


def main() -> None:
    """Console-script entry point."""
    try:
        code = run()
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader closed the pipe (``pasoro ... | head``): not an error of ours. Point
        # stdout at devnull so the interpreter's final flush does not raise again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 0
    sys.exit(code)


if __name__ == "__main__":
    main()
