"""The ``pasoro`` console script: the edge of every package, wired together.

Each package's command group lives in ``validation/cli/<group>.py`` and exposes
``register(group, common)``; validation's own top-level commands (``verify``, ``report``,
``sweep``) expose ``register(top, common)``. All are plain imports, so a broken module fails
loudly at start-up instead of silently removing its commands. This module only builds the
parser tree, runs the handler and sets the exit code.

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
import json
import os
import re
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from validation.cli import fea as fea_cli
from validation.cli import geometry as geometry_cli
from validation.cli import model as model_cli
from validation.cli import report as report_cli
from validation.cli import rig as rig_cli
from validation.cli import sweep as sweep_cli
from validation.cli import verify as verify_cli
from validation.edge.output import format_human, json_default, sanitize

#: Sub-command groups and the edge module of each, in ``--help`` order.
GROUPS = {
    "model": (model_cli, "closed-form paper model: kinematics, pose, pressure law, statics"),
    "geometry": (geometry_cli, "FAU / FAE / robot solids, molds, wax cores, tagged meshes"),
    "fea": (fea_cli, "second-order Yeoh FEA on scikit-fem under cavity pressure"),
    "rig": (rig_cli, "rig simulator, acquisition plans, run database"),
}

#: validation's own top-level commands, in ``--help`` order.
TOP_LEVEL = (verify_cli, report_cli, sweep_cli)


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
    for name, (module, help_text) in GROUPS.items():
        group_parser = top.add_parser(name, help=help_text, description=help_text)
        group = group_parser.add_subparsers(
            dest="command", metavar="SUBCOMMAND", parser_class=OneLineErrorParser
        )
        group_parser.set_defaults(group_parser=group_parser)
        module.register(group, common)
    for module in TOP_LEVEL:
        module.register(top, common)
    return parser


def _sigterm_interrupts() -> None:
    """SIGTERM stops a command as Ctrl-C does (KeyboardInterrupt), so a long run writes
    what it did (an FEA run's summary says "stopped") instead of dying mid-write. Only from
    the main thread; a command that serves until SIGTERM installs its own handler."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)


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
    _sigterm_interrupts()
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
        print(json.dumps(sanitize(result), default=json_default))
    else:
        print(format_human(sanitize(result)))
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


__all__ = ["GROUPS", "OneLineErrorParser", "build_parser", "format_human", "main", "run"]
