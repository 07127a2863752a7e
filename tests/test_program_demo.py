"""``demos/program.py`` / ``clce-fem program``: the programming demo runs for every protocol
(thick-wall model only, small pressure range) and writes its files; bad input gives one line
naming the parameter and exit code 2; the help works. Also the statistics helper of
:mod:`clce_fem.programming.compare` against :meth:`Programmed.statistics`. All fast (no 3D)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from clce_fem.cli import main as cli
from clce_fem.cli import parsers, program
from clce_fem.model import presets
from clce_fem.output.tables import read_csv
from clce_fem.programming.compare import paper_values
from clce_fem.programming.protocol import Protocol
from clce_fem.programming.statistics import director_statistics


def _main(argv: list[str]) -> int:
    try:
        return program.main(argv)
    except SystemExit as err:
        return int(err.code)


@pytest.mark.parametrize("protocol", list(presets.PROTOCOLS))
def test_demo_writes_its_files(tmp_path, capsys, protocol):
    out = tmp_path / protocol
    assert _main(["--protocol", protocol, "--pmax", "20", "--dp", "10", "--output",
                  str(out)]) == 0
    text = capsys.readouterr().out
    assert "wobble amplitude delta" in text and "order parameter S" in text
    for name in ("programmed.csv", "prescribed.csv", "programming.json", "curves.png",
                 "run.toml"):
        assert (out / name).stat().st_size > 0, name
    prog, presc = read_csv(out / "programmed.csv"), read_csv(out / "prescribed.csv")
    assert [r["pressure_kPa"] for r in prog] == [0.0, 10.0, 20.0]
    assert [r["pressure_kPa"] for r in presc] == [0.0, 10.0, 20.0]
    assert all(r["wavelength_predicted_nm"] > 0 for r in prog)
    rec = json.loads((out / "programming.json").read_text())
    source, target = presets.PROTOCOLS[protocol]
    assert rec["protocol"]["name"] == protocol
    assert (rec["source"], rec["target"]) == (source, target)
    assert set(rec["geometry"]) >= {"source", "programmed", "released"}
    assert rec["geometry"]["source"]["rin_mm"] == presets.GEOMETRY[source]["rin"]
    assert rec["statistics"]["order_parameter"] <= 1.0
    assert rec["history"], "the programming history is recorded"
    # the run repeats from its run.toml
    assert "protocol = " in (out / "run.toml").read_text()


def test_demo_relaxed_springs_back(tmp_path):
    out = tmp_path / "relaxed"
    assert _main(["--protocol", "stretch", "--relaxed", str(presets.STRESS_RELAXED_MEASURED),
                  "--pmax", "10", "--output", str(out), "--quiet"]) == 0
    g = json.loads((out / "programming.json").read_text())["geometry"]
    assert g["released"]["length_mm"] < g["programmed"]["length_mm"]


@pytest.mark.parametrize(("argv", "word"), [
    (["--stretch", "9"], "stretch"),
    (["--relaxed", "0"], "relaxed"),
    (["--relaxed", "1.5"], "relaxed"),
    (["--protocol", "stretch-twist", "--twist-density", "-3"], "twist_density"),
    (["--protocol", "inflate", "--pressure", "-1"], "pressure"),
    (["--pmax", "-5"], "pmax"),
    (["--dp", "0"], "dp"),
    (["--length", "-2"], "length"),
    (["--protocol", "bend"], "protocol"),
    (["--stretch", "two"], "stretch"),
    (["--kinematics", "axisymmetric"], "no re-referenced networks"),
    (["--kinematics", "membrane"], "--kinematics"),
])
def test_bad_input_exits_2_naming_the_parameter(tmp_path, capsys, argv, word):
    out = tmp_path / "bad"
    assert _main([*argv, "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: ") and word in err
    assert not out.exists(), "no files are written for bad input"


def test_cli_program_help(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["program", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for opt in ("--protocol", "--stretch", "--twist-density", "--relaxed", "--pressure",
                "--pmax", "--dp", "--length", "--kinematics", "--mesh", "--output", "--config"):
        assert opt in text, opt
    assert "--3d" not in text  # the old name works but is not advertised
    assert "kPa" in text and "deg/mm" in text
    assert cli.main(["--help"]) == 0
    assert "program" in capsys.readouterr().out


def test_kinematics_option_and_its_old_name():
    p = parsers.program_parser()
    assert p.parse_args([]).kinematics == "thickwall"  # today's default: no 3D run
    assert p.parse_args(["--3d"]).kinematics == "3d"
    assert p.parse_args(["--kinematics", "3d"]).kinematics == "3d"
    assert p.parse_args(["--kinematics", "axisymmetric"]).kinematics == "axisymmetric"


def test_cli_program_runs_the_demo(tmp_path):
    out = tmp_path / "cli"
    assert cli.main(["program", "--pmax", "10", "--quiet", "--output", str(out)]) == 0
    assert (out / "programmed.csv").exists()


def test_director_statistics_of_known_profiles():
    """A prescribed profile theta0 + delta sin(2 pi s) gives back theta0 and delta; a hoop
    profile reads +90 deg whatever the sign of a tiny bias; reversing a director changes
    nothing (n and -n are one director)."""
    s = (np.arange(8) + 0.5) / 8

    def directors(theta):
        return np.stack([np.cos(theta), np.sin(theta), np.zeros(8)], axis=1)

    st = director_statistics(directors(0.3 + 0.1 * np.sin(2 * np.pi * s)))
    assert st["bias_deg"] == pytest.approx(np.degrees(0.3), abs=0.05)
    assert st["delta_equivalent_rad"] == pytest.approx(0.1, rel=2e-2)
    for eps in (1e-6, -1e-6):
        hoop = director_statistics(directors(np.pi / 2 + eps + 0.05 * np.sin(2 * np.pi * s)))
        assert hoop["bias_deg"] == pytest.approx(90.0, abs=1e-3)
    n = directors(0.3 + 0.1 * np.sin(2 * np.pi * s))
    n[::2] *= -1
    assert director_statistics(n)["bias_deg"] == pytest.approx(st["bias_deg"], abs=1e-9)


def test_paper_values_come_from_presets():
    twisted = paper_values(Protocol("stretch-twist", twist_density=9.0, hand="left"))
    assert twisted["theta0_deg"] == pytest.approx(-np.degrees(presets.BIAS_ANGLE_MEASURED[9.0]))
    assert twisted["order_parameter"] == presets.ORDER_PARAMETER_MEASURED["twisted9"]
    longitudinal = paper_values(Protocol("stretch"))
    assert longitudinal["delta_rad"] == presets.DELTA["longitudinal"]
    assert longitudinal["order_parameter"] == presets.ORDER_PARAMETER_MEASURED["longitudinal"]
