"""Tests of ``clce-fem sweep`` (clce_fem.cli.sweep): reduced-model sweeps run for real (seconds),
finite-element (3d, axisymmetric) sweeps with a stand-in for ``demos/inflate.py`` that writes
the same files (run.json, results.csv, checkpoint/) so that skipping, resuming, ballooning,
failures and interruption are checked without a solve. Fast: no mesh is built."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from clce_fem.cli import main as cli
from clce_fem.cli import sweep
from clce_fem.output.tables import read_csv, write_csv

ROOT = Path(__file__).resolve().parents[1]
REDUCED = ["--alignment", "twisted", "--pmax", "20", "--dp", "10", "--no-paths"]


def _code(argv: list[str]) -> int:
    try:
        return cli.main(argv)
    except SystemExit as err:
        return err.code


def _one_line_error(capsys, *words: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: "), err
    assert "Traceback" not in err and all(w in err for w in words), err
    return err


def test_reduced_sweep_writes_the_table_then_skips_done_cases(tmp_path, capsys):
    out = tmp_path / "tw"
    argv = ["sweep", "--over", "twist-density", "--values", "9", "18", "--kinematics",
            "thickwall", *REDUCED, "--output", str(out)]
    assert _code(argv) == 0
    rows = read_csv(out / "sweep.csv")
    assert [r["twist-density"] for r in rows] == [9.0, 18.0]
    assert all(r["status"] == "completed" and r["action"] == "run" for r in rows)
    assert rows[1]["final_twist_deg"] < rows[0]["final_twist_deg"] < 0  # more twist at 18
    assert all(r["final_pressure_kPa"] == 20.0 and r["wall_time_s"] > 0 for r in rows)
    summary = json.loads((out / "twist-density=9" / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["case"]["programme"]["twist_density"] == 9.0
    assert summary["summary"]["kinematics"] == "thickwall"
    record = json.loads((out / "sweep.json").read_text())
    assert record["over"] == "twist-density" and record["values"] == [9.0, 18.0]
    assert record["status"] == "completed" and len(record["cases"]) == 2
    stamp = (out / "twist-density=18" / "summary.json").stat().st_mtime_ns
    capsys.readouterr()
    assert _code(argv) == 0  # again: both done, nothing re-run
    assert "skipped (completed)" in capsys.readouterr().out
    assert (out / "twist-density=18" / "summary.json").stat().st_mtime_ns == stamp
    again = read_csv(out / "sweep.csv")
    assert [r["action"] for r in again] == ["skip", "skip"]
    assert again[1]["final_twist_deg"] == rows[1]["final_twist_deg"]


def test_a_twisted_parameter_sweeps_the_twisted_fibre_and_is_refused_elsewhere(tmp_path,
                                                                               capsys):
    """Without an alignment every command takes the twisted fibre, so a sweep over its twist
    density gives different rows; on another fibre the parameter is refused (it would change
    nothing)."""
    out = tmp_path / "tw"
    assert _code(["sweep", "--over", "twist-density", "--values", "9", "18", "--kinematics",
                  "thickwall", "--hand", "left", "--pmax", "20", "--no-paths",
                  "--output", str(out)]) == 0
    rows = read_csv(out / "sweep.csv")
    assert rows[0]["final_twist_deg"] != rows[1]["final_twist_deg"]
    assert rows[0]["max_contraction"] != rows[1]["max_contraction"]
    capsys.readouterr()
    assert _code(["sweep", "--over", "twist-density", "--values", "9", "18", "--kinematics",
                  "thickwall", "--alignment", "longitudinal", "--output",
                  str(tmp_path / "lo")]) == 2
    _one_line_error(capsys, "twist_density = 9.0", "no effect on a longitudinal fibre")
    assert not (tmp_path / "lo").exists()


def test_membrane_sweep_over_a_flag(tmp_path):
    out = tmp_path / "flag"
    assert _code(["sweep", "--over", "no-tip-load", "--values", "true", "false",
                  "--model-kind", "membrane",  # the old name of --kinematics still works
                  "--pmax", "10", "--dp", "10", "--no-paths", "--output", str(out)]) == 0
    loads = {v: json.loads((out / f"no-tip-load={v}" / "summary.json").read_text())
             ["case"]["loading"]["tip_load"] for v in ("true", "false")}
    assert loads["true"] == 0.0 and loads["false"] > 5.0
    assert [r["status"] for r in read_csv(out / "sweep.csv")] == ["completed"] * 2


@pytest.mark.parametrize(("extra", "words"), [
    (["--over", "twist", "--values", "9"], ["'twist'", "did you mean 'twist-density'"]),
    (["--over", "kinematics", "--values", "membrane"], ["'kinematics'", "not a case option"]),
    (["--over", "twist-density", "--values", "9", "50"], ["twist_density = 50.0", "<= 36"]),
    (["--over", "twist-density", "--values", "9", "9.0"], ["repeats", "twist-density = 9"]),
    (["--over", "rout", "--values", "1", "--rout", "2"], ["--rout", "--values only"]),
    (["--over", "rout", "--values", "1", "--bogus", "2"], ["unrecognized", "--bogus"]),
    (["--over", "no-tip-load", "--values", "maybe"], ["'maybe'", "true | false"]),
    (["--over", "rout", "--values", "x"], ["--rout", "invalid float value: 'x'"]),
    (["--over", "n-quad", "--values", "1"], ["n_quad = 1", ">= 2"]),
    (["--over", "rout", "--values", "1", "--kinematics", "2d"], ["--kinematics", "'2d'"]),
])
def test_bad_sweeps_are_one_line_exit_2_before_any_case(tmp_path, capsys, extra, words):
    out = tmp_path / "bad"
    assert _code(["sweep", "--kinematics", "thickwall", "--output", str(out), *extra]) == 2
    _one_line_error(capsys, *words)
    assert not out.exists()  # checked before the first case


@pytest.mark.parametrize(("kind", "extra", "words"), [
    ("3d", ["--over", "length", "--values", "15", "1e6", "--mesh", "coarse"],
     ["length=1000000", "cells", "allowed <="]),
    ("3d", ["--over", "mesh", "--values", "coarse", "--resume", "x"],
     ["--resume", "resumes interrupted cases itself"]),
    ("axisymmetric", ["--over", "mesh", "--values", "coarse", "default-p2"],
     ["mesh=default-p2", "kinematics axisymmetric", "finest"]),
    ("axisymmetric", ["--over", "pmax", "--values", "10", "--seed", "axisymmetric"],
     ["pmax=10", "seed", "needs kinematics 3d"]),
    ("axisymmetric", ["--over", "n-quad", "--values", "4"], ["'n-quad'", "not a case option"]),
    ("thickwall", ["--over", "mesh", "--values", "coarse"], ["'mesh'", "not a case option"]),
    (None, ["--over", "pmax", "--values", "10"], ["required", "--kinematics"]),
])
@pytest.mark.dolfinx
def test_fe_options_checked_before_any_case(tmp_path, capsys, kind, extra, words):
    argv = ["sweep", "--output", str(tmp_path / "o"), *extra]
    assert _code(argv + (["--kinematics", kind] if kind else [])) == 2
    _one_line_error(capsys, *words)
    assert not (tmp_path / "o").exists()


def test_a_folder_of_another_case_is_refused(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["sweep", "--over", "rout", "--values", "0.9", "--model-kind", "membrane",
            "--pmax", "10", "--dp", "10", "--no-paths", "--output", str(out)]
    assert _code(argv) == 0
    capsys.readouterr()
    assert _code([*argv[:-2], "--pmax", "20", "--output", str(out)]) == 2
    _one_line_error(capsys, "rout=0.9", "another case", "pmax = 10.0 there, 20.0 now")


# --- 3D sweeps with a stand-in for demos/inflate.py -------------------------------------------

def _fake_inflate(behaviour: Callable[[float, bool], str], calls: list):
    """A stand-in for ``demos/inflate.py``'s main: writes run.json (and results.csv,
    checkpoint/state.json) as the real one does; ``behaviour(twist density, resumed)`` is
    complete | balloon | raise | stop | exit2 | interrupt | ctrl-c."""

    def run(case, args) -> int:
        calls.append((case, args))
        out = Path(args.resume or args.output)
        if args.resume:
            record = json.loads((out / "run.json").read_text())
        else:
            record = {"case": case.to_dict(), "mesh_level": args.mesh,
                      "kinematics": args.kinematics, "jumps": [], "timings": {},
                      "setup_s": 1.0, "stop_reason": "", "limit_pressure_kPa": None}
        td = record["case"]["programme"]["twist_density"]
        what = behaviour(td, bool(args.resume))
        if what == "exit2":
            print("error: resume: the checkpoint was written by another number of MPI ranks",
                  file=sys.stderr)
            return 2
        if what == "ctrl-c":
            raise KeyboardInterrupt
        out.mkdir(parents=True, exist_ok=True)
        rows = [{"pressure_kPa": p, "length_strain": -0.01 * p * td / 18,
                 "diameter_strain": 0.02 * p, "twist_deg": -2.0 * p * td} for p in (0.0, 10.0)]
        write_csv(out / "results.csv", rows)
        status = {"complete": "completed", "raise": "running", "interrupt": "interrupted (x)",
                  "stop": "stopped: the fibre balloons at 10 kPa", "balloon": "ballooned"}[what]
        if what == "balloon":  # a result of the model: exit code 0, as demos/inflate.py
            record.update(stop_reason="no equilibrium past the pressure maximum at 8.5 kPa",
                          limit_pressure_kPa=8.5)
        if what in ("raise", "interrupt"):
            (out / "checkpoint").mkdir(exist_ok=True)
            (out / "checkpoint" / "state.json").write_text("{}")
        record.update(status=status, timings={"total_s": 12.0},
                      jumps=[{"pressure_kPa": 55.0}] if td == 6 else [])
        (out / "run.json").write_text(json.dumps(record, default=str))
        if what == "raise":
            raise RuntimeError("MUMPS failed\nsecond line")
        return 0 if what in ("complete", "balloon") else 3

    return run


def _sweep_3d(tmp_path: Path, values: list[str], *extra: str, kind: str = "3d") -> list[str]:
    return ["sweep", "--over", "twist-density", "--values", *values, "--kinematics", kind,
            "--mesh", "coarse", "--pmax", "10", "--output", str(tmp_path / "s3"), *extra]


@pytest.mark.dolfinx
def test_3d_sweep_records_failures_goes_on_then_skips_and_resumes(tmp_path, monkeypatch):
    calls: list = []
    first = {6: "complete", 9: "raise", 12: "stop", 18: "exit2"}
    monkeypatch.setitem(sweep.RUNNERS, "3d",
                        _fake_inflate(lambda td, resumed: first[int(td)], calls))
    argv = _sweep_3d(tmp_path, ["6", "9", "12", "18"])
    assert _code(argv) == 3
    assert len(calls) == 4  # a failure does not stop the others
    rows = {int(r["twist-density"]): r for r in read_csv(tmp_path / "s3" / "sweep.csv")}
    assert rows[6]["status"] == "completed" and rows[6]["snap_pressure_kPa"] == 55.0
    assert rows[6]["max_contraction"] == pytest.approx(0.1 * 6 / 18)
    assert rows[6]["wall_time_s"] == 13.0 and rows[6]["final_twist_deg"] == -120.0
    assert rows[9]["status"] == "failed: RuntimeError: MUMPS failed"
    assert "second line" in (tmp_path / "s3" / "twist-density=9" / "traceback.txt").read_text()
    assert rows[12]["status"].startswith("stopped: the fibre balloons")
    assert rows[12]["exit_code"] == 3 and rows[12]["error"] is None
    assert rows[18]["status"].startswith("failed: resume: the checkpoint was written")
    assert rows[18]["exit_code"] == 2
    assert json.loads((tmp_path / "s3" / "sweep.json").read_text())["status"] == \
        "some cases did not complete"

    calls.clear()
    monkeypatch.setitem(sweep.RUNNERS, "3d", _fake_inflate(lambda td, r: "complete", calls))
    assert _code(argv) == 3  # 12 stopped: kept as it is without --retry
    ran = {int(case.programme.twist_density): args for case, args in calls}
    assert sorted(ran) == [9, 18]
    assert ran[9].resume == str(tmp_path / "s3" / "twist-density=9")
    assert ran[18].resume is None  # no checkpoint: a fresh run
    rows = read_csv(tmp_path / "s3" / "sweep.csv")
    assert [r["action"] for r in rows] == ["skip", "resume", "skip", "run"]
    calls.clear()
    assert _code([*argv, "--retry"]) == 0
    assert len(calls) == 1 and calls[0][0].programme.twist_density == 12


@pytest.mark.dolfinx
def test_axisymmetric_sweep_counts_a_ballooned_case_as_done(tmp_path, monkeypatch, capsys):
    calls: list = []
    monkeypatch.setitem(sweep.RUNNERS, "axisymmetric", _fake_inflate(
        lambda td, r: "balloon" if td == 18 else "complete", calls))
    monkeypatch.setitem(sweep.RUNNERS, "3d", None)  # not called: an axisymmetric sweep
    argv = _sweep_3d(tmp_path, ["9", "18"], kind="axisymmetric")
    assert _code(argv) == 0  # ballooned: a result, not a stopped case
    assert all(args.kinematics == "axisymmetric" for _, args in calls)
    rows = {int(r["twist-density"]): r for r in read_csv(tmp_path / "s3" / "sweep.csv")}
    assert rows[18]["status"] == "ballooned" and rows[18]["exit_code"] == 0
    assert rows[18]["ballooning_kPa"] == 8.5 and rows[18]["error"] is None
    assert rows[9]["status"] == "completed" and rows[9]["ballooning_kPa"] is None
    record = json.loads((tmp_path / "s3" / "sweep.json").read_text())
    assert record["status"] == "completed" and record["kinematics"] == "axisymmetric"
    assert "2/2 done" in capsys.readouterr().out
    calls.clear()
    assert _code(argv) == 0 and calls == []  # both done: skipped, ballooned included
    assert "skipped (ballooned)" in capsys.readouterr().out
    assert read_csv(tmp_path / "s3" / "sweep.csv")[1]["ballooning_kPa"] == 8.5
    # the same folders swept in 3d hold runs of another kinematics
    assert _code(_sweep_3d(tmp_path, ["9", "18"])) == 2
    _one_line_error(capsys, "another case", "kinematics = 'axisymmetric' there, '3d' now")


@pytest.mark.dolfinx
@pytest.mark.parametrize("how", ["interrupt", "ctrl-c"])
def test_3d_sweep_stops_when_a_case_is_interrupted(tmp_path, monkeypatch, how):
    calls: list = []
    monkeypatch.setitem(sweep.RUNNERS, "3d", _fake_inflate(lambda td, r: how, calls))
    assert _code(_sweep_3d(tmp_path, ["6", "9"])) == 3
    assert len(calls) == 1
    rows = read_csv(tmp_path / "s3" / "sweep.csv")
    assert rows[0]["status"].startswith("interrupted") and rows[1]["status"] == "pending"
    assert json.loads((tmp_path / "s3" / "sweep.json").read_text())["status"] == "interrupted"


def test_cli_lists_sweep_and_documents_mpiexec(capsys):
    assert _code(["--help"]) == 0
    assert "sweep" in capsys.readouterr().out
    assert _code(["sweep", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "mpiexec -n N clce-fem sweep" in text and "--kinematics" in text
    assert "--model-kind" not in text  # the old name works but is not advertised
    assert "mpiexec -n N clce-fem sweep" in sweep.__doc__


def _mpiexec() -> str | None:
    here = Path(sys.executable).parent / "mpiexec"
    return str(here) if here.exists() else shutil.which("mpiexec")


@pytest.mark.mpi
def test_two_ranks_agree_on_done_cases(tmp_path, monkeypatch):
    """Under mpiexec every rank takes rank 0's reading of the folders (here: all done)."""
    mpiexec = _mpiexec()
    if mpiexec is None:
        pytest.skip("no mpiexec")
    monkeypatch.setitem(sweep.RUNNERS, "3d", _fake_inflate(lambda td, r: "complete", []))
    # one energy named for both: this suite's default (conftest) is not the subprocess's
    argv = _sweep_3d(tmp_path, ["6", "9"], "--relaxation", "laminate")
    assert _code(argv) == 0
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run([mpiexec, "-n", "2", sys.executable, "-m", "clce_fem.cli.main", *argv],
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.count("skipped (completed)") == 2  # printed by rank 0 only
    assert "2 rank(s)" in res.stdout
