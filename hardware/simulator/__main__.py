"""``python -m hardware.simulator ...``: the same as ``pasoro rig simulate ...``."""

from __future__ import annotations

import argparse
import json
import sys

from hardware.cli_simulate import DESCRIPTION, add_simulate_arguments, simulate_handler


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hardware.simulator", description=DESCRIPTION)
    add_simulate_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = parser.parse_args(argv)
    try:
        summary = simulate_handler(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
