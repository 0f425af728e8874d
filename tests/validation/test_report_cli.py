"""``pasoro report`` at the edge: bad flags are refused with exit 2 before any work."""

from __future__ import annotations

from validation.cli import run


def test_run_needs_rig_db(tmp_path, capsys):
    assert run(["report", "--out", str(tmp_path / "r"), "--run", "1"]) == 2
    assert "--run" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_missing_rig_db_names_the_flag(tmp_path, capsys):
    assert run(["report", "--out", str(tmp_path / "r"), "--rig-db", str(tmp_path / "no.db")]) == 2
    assert "--rig-db" in capsys.readouterr().err


def test_out_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "f"
    f.write_text("x")
    assert run(["report", "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err


def test_help_names_units(capsys):
    assert run(["report", "--help"]) == 0
    assert "kPa" in capsys.readouterr().out
