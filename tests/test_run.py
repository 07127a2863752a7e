"""The public API's result type: ``clce_fem.inflate`` returns a ``Run`` for every kind, which
writes, reads back, plots and (finite elements) resumes, extending the programme."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import clce_fem
from clce_fem.model.params import ParameterError


def _not_strict(token: str):
    raise ValueError(f"{token} is not JSON")


def test_reduced_run_has_columns_jumps_and_round_trips(tmp_path):
    case = clce_fem.make_case("longitudinal", pmax=80)
    run = clce_fem.inflate(case, "thickwall", output=tmp_path / "tw")
    assert run.kinematics == "thickwall" and len(run) == len(run["pressure_kPa"])
    assert np.all(np.diff(run["pressure_kPa"]) > 0)
    assert run.jumps and run.jumps[0]["from"]["pressure_kPa"] <= run.jumps[0]["pressure_kPa"]
    again = clce_fem.Run.open(tmp_path / "tw")
    assert again.case == case and again.kinematics == "thickwall"
    for name in ("run.json", "summary.json"):  # strict JSON: no Infinity or NaN tokens
        json.loads((tmp_path / "tw" / name).read_text(), parse_constant=_not_strict)
    assert np.allclose(again["twist_deg"], run["twist_deg"])
    assert run.plot().exists()
    with pytest.raises(KeyError, match="no such column"):
        run["twist"]
    with pytest.raises(ParameterError, match="no fields"):
        run.render()
    with pytest.raises(ParameterError, match="no checkpoint"):
        run.resume()


def test_run_toml_written_from_python_repeats_the_case(tmp_path):
    """A run made from Python writes the run.toml that repeats it: every value explicit, so
    the command line rebuilds the same case (a sample's measured angle and modulus too)."""
    from clce_fem.cli.options import case_from_args
    from clce_fem.cli.parsers import inflate_parser

    case = clce_fem.make_case("twisted9", hand="left", pmax=30, rout=0.9, ns=4)
    clce_fem.inflate(case, "membrane", output=tmp_path / "m", paths=False)
    args = inflate_parser().parse_args(["--config", str(tmp_path / "m" / "run.toml")])
    assert args.kinematics == "membrane"
    assert case_from_args(args) == case


def test_bad_kinematics_and_options_are_one_line():
    case = clce_fem.make_case("twisted")
    with pytest.raises(ParameterError, match="kinematics = '2d' is out of range"):
        clce_fem.inflate(case, "2d")
    with pytest.raises(ParameterError, match="mesh_file is not an option of the reduced"):
        clce_fem.inflate(case, "membrane", mesh_file="x.msh")
    with pytest.raises(ParameterError, match="not a run folder"):
        clce_fem.Run.open("/nonexistent")


@pytest.mark.dolfinx
def test_resume_extends_the_programme(tmp_path, capsys):
    pytest.importorskip("dolfinx")
    from clce_fem.cli import inflate as command

    out = tmp_path / "axi"
    argv = ["--alignment", "twisted", "--kinematics", "axisymmetric", "--mesh", "coarse",
            "--pmax", "4", "--dp", "2", "--no-stability", "--quiet", "--output", str(out)]
    assert command.main(argv) == 0
    assert command.main(["--resume", str(out), "--mu", "300"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--mu cannot change a resumed run" in err
    assert command.main(["--resume", str(out), "--pmax", "2"]) == 2  # below what it reached
    assert "allowed >= 4" in capsys.readouterr().err
    assert command.main(["--resume", str(out), "--pmax", "8", "--quiet"]) == 0
    run = clce_fem.Run.open(out)
    assert list(run["pressure_kPa"]) == [0.0, 2.0, 4.0, 6.0, 8.0]
    assert json.loads((out / "run.json").read_text())["case"]["loading"]["pmax"] == 8.0
    longer = run.resume(pmax=10.0, progress=None)  # the same from Python
    assert longer.status == "completed" and longer["pressure_kPa"][-1] == 10.0
    fresh = clce_fem.inflate(clce_fem.make_case("twisted", pmax=10, dp=2), "axisymmetric",
                             mesh="coarse", progress=None,
                             control=clce_fem.solvers.control.StepControl(stability=False))
    assert math.isclose(longer["twist_deg"][-1], fresh["twist_deg"][-1], rel_tol=1e-6)
