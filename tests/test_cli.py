"""Tests of the ``clce-fem`` command (clce_fem.cli.main), its TOML configuration files
(clce_fem.cli.config) and the progress lines (clce_fem.cli.progress). All fast: no finite-element
solve (``--kinematics`` errors are caught before any mesh; the finite-element runs of
``clce-fem membrane`` are checked against a stand-in for ``clce-fem inflate``)."""

from __future__ import annotations

import io

import pytest

from clce_fem.cli import inflate as inflate_command
from clce_fem.cli import main as cli
from clce_fem.cli import parsers
from clce_fem.cli.config import config_text, load_config, write_config
from clce_fem.cli.options import case_from_args
from clce_fem.cli.progress import Progress
from clce_fem.output.tables import read_csv


def _exit_code(argv: list[str]) -> int:
    try:
        return cli.main(argv)
    except SystemExit as err:
        return err.code


def test_unknown_toml_key_names_it_and_suggests(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('alignment = "circumferential"\npmx = 10.0\n')
    assert _exit_code(["membrane", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "unknown key 'pmx'" in err and "did you mean 'pmax'" in err


@pytest.mark.parametrize(("text", "words"), [
    ('alignment = "spiral"\n', ["alignment", "circumferential"]),
    ('pmax = "high"\n', ["pmax", "float"]),
    ("no-tip-load = 1\n", ["no-tip-load", "true or false"]),
    ("ns = 2.5\n", ["ns", "integer"]),
    ("[geometry]\nrin = 1.0\n", ["geometry", "table"]),
    ("pmax = \n", ["not valid TOML"]),
])
def test_bad_toml_values_exit_2(tmp_path, capsys, text, words):
    cfg = tmp_path / "run.toml"
    cfg.write_text(text)
    assert _exit_code(["membrane", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and all(w in err for w in words)


def test_help_lists_units(capsys):
    assert _exit_code(["--help"]) == 0
    top = capsys.readouterr().out
    assert all(c in top for c in ("inflate", "membrane", "render", "validate"))
    assert all(u in top for u in ("mm", "kPa", "mN", "deg", "nm"))
    for command in ("inflate", "membrane", "render"):
        assert _exit_code([command, "--help"]) == 0
        text = capsys.readouterr().out
        assert "--config" in text and "kPa" in text
        if command != "render":
            assert "mm" in text and "deg/mm" in text


def _one_line(capsys, *words: str) -> None:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: "), err
    assert "Traceback" not in err and all(w in err for w in words), err


@pytest.mark.parametrize(("argv", "words"), [
    (["--kinematics", "axisymmetric", "--seed", "axisymmetric"],
     ["seed = 'axisymmetric'", "needs kinematics 3d", "allowed seed none"]),
    (["--kinematics", "axisymmetric", "--mesh", "default-p2"],
     ["mesh = 'default-p2'", "kinematics axisymmetric", "allowed coarse", "ultra"]),
    (["--kinematics", "2d"], ["--kinematics", "invalid choice: '2d'", "axisymmetric"]),
])
@pytest.mark.dolfinx
def test_inflate_kinematics_errors_are_one_line(tmp_path, capsys, argv, words):
    out = tmp_path / "run"
    assert _exit_code(["inflate", *argv, "--pmax", "10", "--output", str(out)]) == 2
    _one_line(capsys, *words)
    assert not out.exists(), "no files are written for bad input"


CASE = ["--alignment", "twisted", "--hand", "left", "--twist-density", "9", "--pmax", "12.5",
        "--dp", "2.5", "--no-tip-load", "--rout", "0.9", "--model", "2", "--ns", "4"]


@pytest.mark.parametrize("kind", ["axisymmetric", "3d"])
def test_membrane_with_fe_kinematics_is_inflate(tmp_path, monkeypatch, kind):
    """``clce-fem membrane --kinematics axisymmetric|3d ...`` runs ``clce-fem inflate`` with the
    same case and options (here a stand-in recording them)."""
    seen: list = []
    monkeypatch.setattr(inflate_command, "execute", lambda case, args: seen.append(
        (case, args)) or 0)
    out = ["--output", str(tmp_path / "fe")]
    assert cli.main(["membrane", "--kinematics", kind, *CASE, *out]) == 0
    p = parsers.inflate_parser()
    want = p.parse_args(["--kinematics", kind, *CASE, *out])
    assert vars(seen[0][1]) == vars(want)
    assert seen[0][0] == case_from_args(want)
    # this command's own defaults hold (the twisted fibre, as everywhere); the output is
    # inflate's default
    assert cli.main(["membrane", "--kinematics", kind]) == 0
    args = seen[1][1]
    assert (args.alignment, args.kinematics, args.output) == ("twisted", kind, None)


@pytest.mark.parametrize("option", [["--n-quad", "4"], ["--no-paths"]])
def test_membrane_only_options_with_fe_kinematics_exit_2(monkeypatch, capsys, option):
    monkeypatch.setattr(inflate_command, "execute", lambda *a: pytest.fail("must not run"))
    assert _exit_code(["membrane", "--kinematics", "axisymmetric", *option]) == 2
    _one_line(capsys, option[0], "reduced models", "not of kinematics axisymmetric")


def test_unknown_command_suggests(capsys):
    assert _exit_code(["inflat"]) == 2
    assert "did you mean 'inflate'" in capsys.readouterr().err
    assert _exit_code([]) == 2


def test_config_round_trip_and_override(tmp_path):
    p = parsers.membrane_parser()
    args = p.parse_args(["--alignment", "twisted", "--hand", "left", "--twist-density", "9",
                         "--pmax", "12.5", "--no-tip-load", "--kinematics", "thickwall",
                         "--output", str(tmp_path / "out")])
    path = write_config(args, tmp_path, p)
    assert path.name == "run.toml"
    again = p.parse_args(["--config", str(path)])
    a, b = vars(args), vars(again)
    assert b.pop("config") == str(path) and a.pop("config") is None
    assert a == b
    assert p.parse_args(["--config", str(path), "--pmax", "33"]).pmax == 33.0
    # the parser's own defaults are unchanged after a --config parse
    assert p.parse_args([]).pmax is None and p.parse_args([]).alignment == "twisted"
    # keys may use underscores too
    (tmp_path / "u.toml").write_text("twist_density = 18\nno_paths = true\n")
    assert load_config(tmp_path / "u.toml", p) == {"twist_density": 18.0, "no_paths": True}
    text = config_text(args, p)
    assert "# rin = (unset: default)" in text and 'hand = "left"' in text


def test_membrane_command_repeats_from_its_run_toml(tmp_path, capsys):
    out = tmp_path / "m"
    argv = ["membrane", "--alignment", "circumferential", "--pmax", "10", "--dp", "5",
            "--no-paths", "--output", str(out)]
    assert cli.main(argv) == 0
    assert (out / "run.toml").exists() and (out / "curves.png").exists()
    first = read_csv(out / "inflation.csv")
    again = tmp_path / "again"
    assert cli.main(["membrane", "--config", str(out / "run.toml"), "--output", str(again)]) == 0
    assert read_csv(again / "inflation.csv") == first
    assert "files in" in capsys.readouterr().out


def test_render_command_errors(tmp_path, capsys):
    assert _exit_code(["render", str(tmp_path)]) == 2
    assert "no fields.xdmf" in capsys.readouterr().err


def test_validate_help():
    assert _exit_code(["validate", "--help"]) == 0


def test_progress_lines():
    log = io.StringIO()
    say = Progress(stream=log, tty=False)
    say("P =   5.00 kPa [1/2] Newton   4 | ...")
    say("    step cut to 2.5 (diverged after 25 its)")
    assert log.getvalue().splitlines() == ["P =   5.00 kPa [1/2] Newton   4 | ...",
                                           "    step cut to 2.5 (diverged after 25 its)"]
    quiet = io.StringIO()
    Progress(quiet=True, stream=quiet)("anything")
    assert quiet.getvalue() == ""
    term = io.StringIO()
    say = Progress(stream=term, tty=True)
    say("    step cut to 2.5")
    say("P =  10.00 kPa [2/2] Newton   5")
    say.close()
    text = term.getvalue()
    assert text.startswith("\r\x1b[Kstep cut to 2.5")  # transient: overwritten in place
    assert text.endswith("\r\x1b[KP =  10.00 kPa [2/2] Newton   5\n")
