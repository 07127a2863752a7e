"""Input checks, one test per rule: every bad parameter gives ONE line on stderr naming the
parameter, the value and the allowed range, exit code 2, no traceback, and nothing written
(no output folder, no mesh). Through the command line (``clce-fem membrane`` / ``inflate``,
which run ``demos/*.py``'s main, and two real subprocesses), or through the API for the few
parameters that have no option (clamp and cap lengths, mesh sizes). Fast: nothing is solved.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from clce_fem.cli import main as cli
from clce_fem.model.params import MAX_PRESSURE_LEVELS, ParameterError, make_case

ROOT = Path(__file__).resolve().parents[1]

#: rule id -> (options of ``clce-fem membrane``, words the one-line message must contain:
#: the parameter, the value, the allowed range).
RULES: dict[str, tuple[list[str], list[str]]] = {
    # geometry (mm)
    "rin > 0": (["--rin", "0"], ["rin = 0.0", "0 < rin < rout"]),
    "rin < rout": (["--rin", "0.9", "--rout", "0.85"], ["rout = 0.85", "rout > rin = 0.9"]),
    "length > 0": (["--length", "-1"], ["length = -1.0", "length > 0"]),
    "clamp and cap shorter than the fibre": (
        ["--length", "2"], ["length = 2.0", "length > 2 (clamp_length + cap_length) = 3 mm"]),
    "geometry finite": (["--rout", "inf"], ["rout = inf", "finite"]),
    # material (kPa)
    "mu > 0": (["--mu", "0"], ["mu = 0.0", "mu > 0 (kPa)"]),
    "mu a number": (["--mu", "abc"], ["--mu", "abc", "float"]),  # argparse quoting varies
    "mu finite": (["--mu", "nan"], ["mu = nan", "finite"]),
    "r > 1 or exactly 1": (["--r", "0.5"], ["r = 0.5", "r > 1, or r = 1 exactly"]),
    "alpha >= 0": (["--alpha", "-0.1"], ["alpha = -0.1", "alpha >= 0"]),
    "mu2 >= 0": (["--model", "2", "--mu2", "-1"], ["mu2 = -1.0", "mu2 >= 0 (kPa)"]),
    "mu2 needs model 2": (["--mu2", "5"], ["mu2 = 5.0", "model = 2"]),
    # (argparse words its choice lists differently from one Python version to the next)
    "model 1 or 2": (["--model", "3"], ["--model", "invalid choice", "3", "choose from"]),
    "energy name": (["--energy", "mooney"], ["--energy", "invalid choice", "mooney", "gent"]),
    "relaxation name": (["--relaxation", "rank-one"],
                        ["--relaxation", "invalid choice", "rank-one", "laminate"]),
    "Gent jm > 0": (["--energy", "gent", "--jm", "0"], ["jm = 0.0", "jm > 0"]),
    "Gent needs jm": (["--energy", "gent"], ["jm", "energy = 'gent'", "jm > 0"]),
    "jm needs Gent": (["--jm", "5"], ["jm = 5.0", "energy = 'gent'"]),
    # loading (kPa)
    "pmax > 0": (["--pmax", "0"], ["pmax = 0.0", "pmax > 0 (kPa)"]),
    "dp > 0": (["--dp", "0"], ["dp = 0.0", "dp > 0 (kPa)"]),
    "dp <= pmax": (["--pmax", "5", "--dp", "10"], ["dp = 10.0", "0 < dp <= pmax = 5.0 kPa"]),
    "dp not absurdly small": (["--dp", "1e-9"], ["dp = 1e-09", "pmax/10000 = 0.014 <= dp",
                                                 f"at most {MAX_PRESSURE_LEVELS}"]),
    # programme
    "alignment name": (["--alignment", "spiral"], ["--alignment", "'spiral'", "'twisted'"]),
    "hand name": (["--hand", "up"], ["--hand", "'up'", "'right', 'left'"]),
    "twist density > 0": (["--alignment", "twisted", "--twist-density", "0"],
                          ["twist_density = 0.0", "0 < twist_density <= 36.0 deg/mm"]),
    "twist density <= 36": (["--alignment", "twisted", "--twist-density", "50"],
                            ["twist_density = 50.0", "0 < twist_density <= 36.0 deg/mm"]),
    "Ns >= 2": (["--ns", "1"], ["ns = 1", "integer ns >= 2"]),
    "Ns an integer": (["--ns", "2.5"], ["--ns", "'2.5'", "int"]),
    "delta": (["--delta", "3"], ["delta = 3.0", "|delta| <= pi/2"]),
    # an option the chosen fibre has no use for would change nothing: refused
    "twist density of a twisted fibre only": (
        ["--alignment", "longitudinal", "--twist-density", "9"],
        ["twist_density = 9.0", "no effect on a longitudinal fibre", "twisted"]),
    "hand of a twisted fibre only": (
        ["--alignment", "circumferential", "--hand", "left"],
        ["hand = 'left'", "no effect on a circumferential fibre", "twisted"]),
    "no bias angle for a polydomain fibre": (
        ["--alignment", "polydomain", "--theta0", "0.2"],
        ["theta0 = 0.2", "no effect on a polydomain fibre"]),
    # the reduced model's own options
    "kinematics name": (["--kinematics", "shell"], ["--kinematics", "'shell'", "'thickwall'"]),
    "n_quad >= 2": (["--n-quad", "1"], ["n_quad = 1", "integer >= 2"]),
}


def _run(argv: list[str]) -> int:
    try:
        return cli.main(argv)
    except SystemExit as err:
        return err.code


def _assert_one_line(capsys, words: list[str]) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error: ") and "Traceback" not in captured.err
    missing = [w for w in words if w not in lines[0]]
    assert not missing, f"{missing} not in: {lines[0]}"
    return lines[0]


@pytest.mark.parametrize("rule", list(RULES))
def test_rule_one_line_exit_2(rule, tmp_path, capsys):
    options, words = RULES[rule]
    out = tmp_path / "out"
    assert _run(["membrane", *options, "--output", str(out)]) == 2
    _assert_one_line(capsys, words)
    assert not out.exists()  # checked before anything is computed or written


def test_toml_unknown_key_names_it_and_the_closest(tmp_path, capsys):
    cfg = tmp_path / "case.toml"
    cfg.write_text('alignment = "twisted"\ntwist-densty = 9.0\n')
    assert _run(["membrane", "--config", str(cfg), "--output", str(tmp_path / "o")]) == 2
    _assert_one_line(capsys, ["unknown key 'twist-densty'", "did you mean 'twist-density'"])


def test_toml_values_get_the_same_range_checks(tmp_path, capsys):
    cfg = tmp_path / "case.toml"
    cfg.write_text('alignment = "twisted"\ntwist-density = 50.0\n')
    assert _run(["membrane", "--config", str(cfg), "--output", str(tmp_path / "o")]) == 2
    _assert_one_line(capsys, ["twist_density = 50.0", "<= 36.0 deg/mm"])


def test_config_that_is_not_text_is_one_line(tmp_path, capsys):
    bad = tmp_path / "run.toml"
    bad.write_bytes(b"\x80\xff\xfe not text")
    assert _run(["membrane", "--config", str(bad), "--output", str(tmp_path / "o")]) == 2
    _assert_one_line(capsys, [str(bad), "not valid TOML", "not UTF-8"])


def test_r_exactly_one_is_allowed():
    assert make_case("longitudinal", r=1.0, alpha=0.0).material.r == 1.0  # isotropic check


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"clamp_length": -1.0}, ["clamp_length = -1.0", "clamp_length >= 0 (mm)"]),
    ({"cap_length": 0.0}, ["cap_length = 0.0", "cap_length > 0 (mm)"]),
    ({"clamp_length": 5.0, "cap_length": 3.0}, ["length = 15.0", "= 16 mm", "clamp 5 mm"]),
    ({"tip_load": -1.0}, ["tip_load = -1.0", "tip_load >= 0 (mN)"]),
    ({"wavelength0": 0.0}, ["wavelength0 = 0.0", "> 0 nm"]),
])
def test_api_only_parameters(kwargs, words):
    """Parameters without a command-line option: the same one-line ParameterError."""
    with pytest.raises(ParameterError) as err:
        make_case("twisted", **kwargs)
    text = str(err.value)
    assert "\n" not in text and all(w in text for w in words), text


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"n_wall": 0, "n_circ": 16, "axial_size": 1.0}, "n_wall = 0"),
    ({"n_wall": 2, "n_circ": 4, "axial_size": 1.0}, "n_circ = 4"),
    ({"n_wall": 2, "n_circ": 16, "axial_size": -1.0}, "axial_size = -1.0"),
    ({"n_wall": 2, "n_circ": 16, "axial_size": 1.0, "end_axial_size": 0.0},
     "end_axial_size = 0.0"),
])
def test_mesh_sizes_positive(kwargs, name):
    geometry = pytest.importorskip("clce_fem.fem.mesh")
    with pytest.raises(ParameterError, match="out of range: allowed") as err:
        geometry.MeshSizes(**kwargs)
    assert name in str(err.value)


def test_mesh_size_guard_is_instant_and_follows_the_memory(monkeypatch):
    """The cell count is estimated from the sizes (no layer list, no gmsh) and compared with
    what fits in memory at BYTES_PER_CELL: on a 4 GiB machine the fine level is refused."""
    G = pytest.importorskip("clce_fem.fem.mesh")
    case = make_case("twisted")
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match="cells is out of range: allowed <=") as err:
        G.check_mesh_size(case.geometry, G.MeshSizes(n_wall=2, n_circ=16, axial_size=1e-12))
    assert time.perf_counter() - t0 < 0.5
    assert "\n" not in str(err.value) and f"<= {G.max_cells()} cells" in str(err.value)
    assert G.max_cells() == min(G.MAX_CELLS, G.machine_memory() // G.BYTES_PER_CELL)
    for level in G.LEVELS:  # this machine runs every level
        assert G.check_mesh_size(case.geometry, level) == G.estimate_cells(case.geometry, level)
    monkeypatch.setattr(G, "machine_memory", lambda: 4 * 2**30)
    assert G.max_cells() == 4 * 2**30 // G.BYTES_PER_CELL
    assert G.check_mesh_size(case.geometry, "default") > 0
    with pytest.raises(ParameterError, match=r"4\.0 GiB of memory at ~100 kB per cell"):
        G.check_mesh_size(case.geometry, "fine")


def test_inflate_checks_before_any_mesh(tmp_path, capsys):
    """The 3D command: a bad parameter, and a mesh too big for the memory, end before gmsh
    runs or the output folder is made."""
    pytest.importorskip("dolfinx")
    out = tmp_path / "o"
    assert _run(["inflate", "--alpha", "-1", "--output", str(out)]) == 2
    _assert_one_line(capsys, ["alpha = -1.0", "alpha >= 0"])
    t0 = time.perf_counter()
    assert _run(["inflate", "--length", "1e6", "--mesh", "coarse", "--output", str(out)]) == 2
    _assert_one_line(capsys, ["mesh size = ~", "cells is out of range: allowed <="])
    assert time.perf_counter() - t0 < 5 and not out.exists()


@pytest.mark.parametrize(("options", "words"), [
    (["--control", "flow"], ["--control", "'flow'", "'pressure', 'volume'"]),
    (["--control", "volume", "--kinematics", "thickwall"],
     ["control = 'volume'", "--kinematics thickwall", "allowed 'pressure'"]),
    (["--seed", "axisymmetric", "--kinematics", "thickwall"],
     ["seed = 'axisymmetric'", "no effect on --kinematics thickwall", "axisymmetric | 3d"]),
    (["--mesh", "coarse", "--kinematics", "membrane"],
     ["mesh = 'coarse'", "no effect on --kinematics membrane"]),
])
def test_inflate_control_one_line_exit_2(tmp_path, capsys, options, words):
    """The load of the run: pressure or volume, the latter for the finite elements only."""
    out = tmp_path / "o"
    assert _run(["inflate", *options, "--output", str(out)]) == 2
    _assert_one_line(capsys, words)
    assert not out.exists()


@pytest.mark.parametrize(("script", "options", "words"), [
    ("membrane.py", ["--alignment", "twisted", "--twist-density", "50"],
     ["twist_density = 50.0", "<= 36.0 deg/mm"]),
    ("inflate.py", ["--length", "1e6", "--mesh", "coarse"], ["mesh size = ~", "cells"]),
])
def test_real_command_line_one_line_exit_2(tmp_path, script, options, words):
    out = tmp_path / "o"
    res = subprocess.run([sys.executable, str(ROOT / "demos" / script), *options, "--output",
                          str(out)], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 2 and "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and all(w in lines[0] for w in words), res.stderr
    assert not out.exists()
