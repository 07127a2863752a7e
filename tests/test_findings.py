"""Runs say what they found: the stability of the recorded states in run.json and in the line
that ends a run (clce_fem.output.findings), ``max_J_error_middle`` away from the clamp's and
the plug's corners (clce_fem.fem.measure), and curves titled with the run's kinematics and
sample (clce_fem.pictures.render)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import clce_fem
from clce_fem.cli.inflate import summary_line
from clce_fem.output.findings import describe, stability_findings
from clce_fem.output.tables import read_csv, write_csv

ROW = {"length_strain": -0.01, "diameter_strain": 0.05, "twist_deg": -20.0,
       "wavelength_nm": 650.0, "path": "pressure"}


def _axi_rows() -> list[dict]:
    """Rows of an axisymmetric run: stable, unstable in m = 1 and m = 3 on the pressure path,
    unstable in m = 0 on an arc-length path, then one whose stability was not computed."""
    def modes(*n):
        return {f"negative_modes_m{m}": k for m, k in enumerate(n)}

    return [{**ROW, "pressure_kPa": 0.0, "stable": True, "negative_modes": 0, **modes(0, 0, 0, 0)},
            {**ROW, "pressure_kPa": 20.0, "stable": False, "negative_modes": 2,
             **modes(0, 1, 0, 0)},
            {**ROW, "pressure_kPa": 25.0, "stable": False, "negative_modes": 3,
             "path": "arc-length", **modes(1, 0, 0, 1)},
            {**ROW, "pressure_kPa": 30.0, "stable": "", "negative_modes": ""}]


def test_findings_count_unstable_states_and_wavenumbers(tmp_path):
    found = stability_findings(_axi_rows())
    assert found == {"checked_states": 3, "unstable_states": 2, "unstable_off_path": 1,
                     "first_unstable_kPa": 20.0, "unstable_wavenumbers": [0, 1, 3]}
    write_csv(tmp_path / "results.csv", _axi_rows())  # the rows as Run.open reads them back
    assert stability_findings(read_csv(tmp_path / "results.csv")) == found
    assert describe(found) == ("2 of 3 states unstable (1 on a path through a snap), first at "
                               "20 kPa, wavenumbers m = 0, 1, 3")
    three_d = [{**ROW, "pressure_kPa": 5.0, "stable": False, "negative_modes": 1}]
    assert stability_findings(three_d)["unstable_wavenumbers"] == []
    assert stability_findings(three_d)["unstable_states"] == 1


def test_summary_line_says_what_the_run_found():
    case = clce_fem.make_case("twisted")
    unstable = clce_fem.Run(case, "axisymmetric", _axi_rows(), status="completed")
    line = summary_line(unstable)
    assert line.startswith("summary: 4 states up to 30 kPa")
    assert line.endswith("2 of 3 states unstable (1 on a path through a snap), first at 20 kPa,"
                         " wavenumbers m = 0, 1, 3")
    stable = clce_fem.Run(case, "3d", [{**ROW, "pressure_kPa": p, "stable": True,
                                        "negative_modes": 0} for p in (0.0, 10.0)])
    assert summary_line(stable).endswith("; all 2 states stable")
    unchecked = clce_fem.Run(case, "3d", [{**ROW, "pressure_kPa": 0.0, "stable": "",
                                           "negative_modes": ""}])
    assert summary_line(unchecked).endswith("; stability not checked")


def test_run_json_has_the_findings(tmp_path):
    run = clce_fem.Run(clce_fem.make_case("twisted"), "axisymmetric", _axi_rows(),
                       status="ballooned", limit_kPa=30.0)
    run.write(tmp_path)
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["status"] == "ballooned"  # the status itself is unchanged
    assert record["unstable_states"] == 2 and record["unstable_wavenumbers"] == [0, 1, 3]
    assert record["checked_states"] == 3 and record["first_unstable_kPa"] == 20.0


@pytest.mark.dolfinx
def test_axisymmetric_run_records_its_stability_and_middle_J(tmp_path):
    """A small axisymmetric run with the Fourier check: run.json and the status line carry the
    findings of its rows, and every row has ``max_J_error_middle`` below ``max_J_error``."""
    pytest.importorskip("dolfinx")
    lines = []
    case = clce_fem.make_case("twisted", pmax=4.0, dp=2.0)
    run = clce_fem.inflate(case, "axisymmetric", mesh="coarse", output=tmp_path,
                           progress=lines.append)
    assert run.status == "completed"
    rows = read_csv(tmp_path / "results.csv")
    record = json.loads((tmp_path / "run.json").read_text())
    found = stability_findings(rows)
    assert found["checked_states"] == len(rows) == 3
    assert {k: record[k] for k in found} == found
    assert any(line.strip() == f"completed; {describe(found)}" for line in lines), lines
    for row in rows:
        assert 0.0 <= row["max_J_error_middle"] <= row["max_J_error"]
    assert rows[-1]["max_J_error_middle"] < rows[-1]["max_J_error"]  # the corners dominate


@pytest.mark.dolfinx
@pytest.mark.parametrize("kinematics", ["axisymmetric", "3d"])
def test_middle_J_error_is_over_the_middle_third_of_the_free_length(kinematics):
    """The probe's ``max_J_error_middle`` is max |J - 1| over the fibre's points with their
    axial coordinate (Z in 2D, z in 3D) in the middle third of clamp_length < Z < length -
    cap_length, below the whole fibre's ``max_J_error``."""
    pytest.importorskip("dolfinx")
    import ufl

    from clce_fem.fem.quadrature import read
    from clce_fem.solvers.runner import build_problem

    case = clce_fem.make_case("circumferential", pmax=10.0, tip_load=False)
    prob = build_problem(case, kinematics, "coarse")
    assert prob.solve(5.0)[0]
    prob.commit()
    obs = prob.probe().observables()
    g = case.geometry
    X = prob.rule.evaluate(ufl.SpatialCoordinate(prob.fibre.mesh))
    Z = X[:, 1] if kinematics == "axisymmetric" else X[:, 2]
    z0, z1 = g.clamp_length, g.length - g.cap_length
    mid = prob.in_fibre & (Z > z0 + (z1 - z0) / 3) & (Z < z1 - (z1 - z0) / 3)
    dJ = np.abs(read(prob.volume_change, ()))
    assert mid.sum() > 0 and obs["max_J_error_middle"] == pytest.approx(dJ[mid].max())
    assert obs["max_J_error"] == pytest.approx(dJ[prob.in_fibre].max())
    assert obs["max_J_error_middle"] < obs["max_J_error"]


def _fake_run(folder, kinematics: str, sample: str) -> None:
    """A run folder with a run.json of ``kinematics`` for ``sample`` and two rows."""
    case = clce_fem.make_case(sample, pmax=10.0, dp=5.0)
    write_csv(folder / "results.csv", [{**ROW, "pressure_kPa": p, "stable": True}
                                       for p in (0.0, 10.0)])
    (folder / "run.json").write_text(json.dumps(
        {"case": case.to_dict(), "derived": case.derived(), "kinematics": kinematics,
         "mesh": {"cells": 123}, "jumps": []}, default=str))


@pytest.mark.parametrize(("kinematics", "sample", "words"), [
    ("axisymmetric", "twisted18", "axisymmetric"), ("3d", "longitudinal", "3D")])
def test_curves_say_the_kinematics_and_the_sample(tmp_path, monkeypatch, kinematics, sample,
                                                  words):
    pytest.importorskip("matplotlib")
    from clce_fem.pictures import curves
    from clce_fem.pictures.render import curve_figure

    drawn = {}
    monkeypatch.setattr(curves, "plot_curves", lambda path, *a, **kw: drawn.update(kw))
    _fake_run(tmp_path, kinematics, sample)
    curve_figure(tmp_path, paths=False)
    assert list(drawn["fem"]) == [f"{words} FE, {sample} (123 cells)"]
    assert drawn["title"].startswith(f"{sample} (right), model 1: {words} run ")
    other = "3D" if words == "axisymmetric" else "axisymmetric"
    assert other not in drawn["title"] and other not in list(drawn["fem"])[0]
