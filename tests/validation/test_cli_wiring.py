"""The ``pasoro`` entry point: exit codes, one-line errors and the JSON contract."""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys

import pytest

from validation import cli


def _parser_with(handler) -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true")
    parser = cli.OneLineErrorParser(prog="pasoro")
    sub = parser.add_subparsers(parser_class=cli.OneLineErrorParser)
    p = sub.add_parser("probe", parents=[common])
    p.add_argument("--value", type=float, required=True)
    p.set_defaults(handler=handler)
    return parser


def _run_with(monkeypatch, handler, argv):
    monkeypatch.setattr(cli, "build_parser", lambda: _parser_with(handler))
    return cli.run(argv)


def test_json_output_is_exactly_one_object(monkeypatch, capsys):
    def handler(args):
        return {"value": args.value, "nan": float("nan"), "array": __import__("numpy").arange(3)}

    assert _run_with(monkeypatch, handler, ["probe", "--value", "2.5", "--json"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out) == {"value": 2.5, "nan": None, "array": [0, 1, 2]}
    assert out.count("\n") == 1


def test_value_error_is_one_line_exit_2(monkeypatch, capsys):
    def handler(args):
        raise ValueError(f"--value = {args.value} is not allowed: must be in [0, 1]")

    assert _run_with(monkeypatch, handler, ["probe", "--value", "7"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == "pasoro: error: --value = 7.0 is not allowed: must be in [0, 1]"


def test_runtime_error_exit_1(monkeypatch, capsys):
    def handler(args):
        raise RuntimeError("solver diverged at load factor 0.4")

    assert _run_with(monkeypatch, handler, ["probe", "--value", "1"]) == 1
    assert "diverged at load factor 0.4" in capsys.readouterr().err


def test_argparse_errors_are_one_line(monkeypatch, capsys):
    assert _run_with(monkeypatch, lambda a: {}, ["probe", "--value", "abc"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "--value" in err and "abc" in err


def test_human_format_nested():
    text = cli.format_human({"a": 1.23456789, "b": {"c": [1, 2]}, "d": [{"e": 1}]})
    assert "a: 1.23457" in text and "  c: [1, 2]" in text and "- e: 1" in text


def test_console_script_help_runs_in_subprocess():
    proc = subprocess.run(
        [sys.executable, "-m", "validation.cli", "--help"], capture_output=True, text=True
    )
    assert proc.returncode == 0
    for group in ("model", "geometry", "fea", "rig"):
        assert group in proc.stdout


def test_negative_comma_lists_are_values_not_flags(monkeypatch, capsys):
    common = argparse.ArgumentParser(add_help=False)
    parser = cli.OneLineErrorParser(prog="pasoro")
    sub = parser.add_subparsers(parser_class=cli.OneLineErrorParser)
    p = sub.add_parser("probe", parents=[common])
    p.add_argument("--position-mm")
    p.add_argument("--scale", type=float)
    args = parser.parse_args(["probe", "--position-mm", "-20,35.5,-8e1", "--scale", "-.5"])
    assert args.position_mm == "-20,35.5,-8e1" and args.scale == -0.5
    with pytest.raises(SystemExit):
        parser.parse_args(["probe", "--position-mm", "-x"])  # still an unknown flag


def test_run_returns_exit_code_for_usage_errors(capsys):
    assert cli.run(["model", "forward", "--no-such-flag"]) == 2
    assert cli.run(["--help"]) == 0


class _ClosedPipe(io.TextIOBase):
    """stdout whose reader has gone: writes fail with EPIPE (as after `| head -1`).

    A stand-in rather than a real closed pipe: native libraries loaded by other tests may
    reset SIGPIPE to its default action, which would kill the test process instead.
    """

    def __init__(self, fd: int) -> None:
        self._fd = fd

    def write(self, text: str) -> int:
        raise BrokenPipeError(32, "Broken pipe")

    def fileno(self) -> int:
        return self._fd


def test_closed_stdout_pipe_is_not_a_traceback(monkeypatch, tmp_path):
    with open(tmp_path / "stdout", "w") as target:
        monkeypatch.setattr(sys, "stdout", _ClosedPipe(target.fileno()))
        monkeypatch.setattr(
            sys, "argv", ["pasoro", "model", "forward", "--pressures-kpa", "40,0,0"]
        )
        with pytest.raises(SystemExit) as exc:
            cli.main()
    assert exc.value.code == 0
