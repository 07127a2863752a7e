"""The membrane balloon, the shared path following, the tables and the demo's command line;
qualitative physics of the paper's samples with both reduced models."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from clce_fem.model.params import make_case
from clce_fem.output import tables as io
from clce_fem.reduced.membrane import MembraneModel
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.study import make_model

ROOT = Path(__file__).resolve().parents[1]


def test_shear_only_soft_path_is_flat():
    """alpha = 0, n0 = e_z: along lam eta = 1, lam^2 = (1 + (r-1) cos^2 psi)/r,
    gamma = (r-1) cos psi sin psi/(r lam) the elastic energy stays 3 mu/2 per volume, its
    gradient along the path vanishes and the Hessian has a zero mode there."""
    case = make_case("longitudinal", alpha=0.0, delta=0.0, tip_load=False)
    m = MembraneModel(case, imperfection=0.0)
    r, mu = case.material.r, case.material.mu
    for psi in np.linspace(0.05, math.pi / 2 - 0.05, 9):
        lam = math.sqrt((1 + (r - 1) * math.cos(psi) ** 2) / r)
        q = np.array([lam, 1 / lam, (r - 1) * math.cos(psi) * math.sin(psi) / (r * lam)])
        assert m.strain_energy(q) == pytest.approx(1.5 * mu * m.wall_volume, rel=1e-12)
        _, g, H = m.evaluate(q, 0.0)
        assert np.abs(g).max() < 1e-8 * m.e_scale
        assert abs(np.linalg.eigvalsh(H / m.e_scale)[0]) < 1e-7


def sweep(alignment, kinematics, hand=None, **kw):
    case = make_case(alignment, hand=hand, **kw)
    return pressure_sweep(make_model(case, kinematics), [0.0] + case.loading.pressures())


@pytest.mark.parametrize("kinematics", ["membrane", "thickwall"])
def test_longitudinal_subcritical_jump(kinematics):
    """A snap with > 40% contraction whose thickness ratio changes by < 10% across it."""
    s = sweep("longitudinal", kinematics)
    assert s.jumps, "no jump"
    j = s.jumps[0]
    assert j.to_state["length_strain"] < -0.40
    assert j.to_state["diameter_strain"] > j.from_state["diameter_strain"] + 0.3
    assert abs(j.to_state["thickness_ratio"] / j.from_state["thickness_ratio"] - 1) < 0.10
    assert all(r["stable"] for r in s.rows)


@pytest.mark.parametrize("kinematics", ["membrane", "thickwall"])
def test_twisted_rotates_then_reverses(kinematics):
    s = sweep("twisted", kinematics)
    assert s.jumps
    j = s.jumps[0]
    before = [r["twist_deg"] for r in s.rows if r["pressure_kPa"] <= j.p_critical]
    # right-handed: rotates anticlockwise seen from the cap (twist_deg < 0) first ...
    assert min(before) < -90.0
    assert j.to_state["twist_deg"] > 90.0  # ... and snaps the other way
    after = [r["twist_deg"] for r in s.rows if r["pressure_kPa"] >= j.p_step]
    assert all(t > 0 for t in after)


@pytest.mark.parametrize("kinematics", ["membrane", "thickwall"])
def test_right_and_left_mirror_exactly(kinematics):
    kw = dict(pmax=80.0, dp=20.0)
    right, left = (sweep("twisted", kinematics, hand=h, **kw) for h in ("right", "left"))
    assert len(right.rows) == len(left.rows) and len(right.jumps) == len(left.jumps)
    for a, b in zip(right.rows, left.rows, strict=True):
        for k in ("length_strain", "diameter_strain", "thickness_ratio", "wavelength_nm"):
            assert a[k] == pytest.approx(b[k], rel=1e-9, abs=1e-12)
        assert a["twist_deg"] == pytest.approx(-b["twist_deg"], rel=1e-9, abs=1e-9)


def test_csv_tables_roundtrip_and_atomic(tmp_path):
    rows = [{"pressure_kPa": 0.0, "length_strain": 0.0, "diameter_strain": 0.0,
             "twist_deg": 0.0, "thickness_ratio": 1.0, "wavelength_nm": 650.0, "stable": True,
             "lam": 1.0}]
    path = tmp_path / "t.csv"
    cols = io.write_csv(path, rows)
    assert cols[:7] == list(io.COLUMNS) and cols[7] == "lam"
    io.append_row(path, dict(rows[0], pressure_kPa=10.0, stable=False, extra=3))
    back = io.read_csv(path)
    assert [r["pressure_kPa"] for r in back] == [0.0, 10.0]
    assert [r["stable"] for r in back] == [1.0, 0.0] and "extra" not in back[1]
    io.append_row(tmp_path / "new.csv", rows[0])
    assert io.read_csv(tmp_path / "new.csv")[0]["wavelength_nm"] == 650.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.csv", "t.csv"]


def run_demo(*args):
    return subprocess.run([sys.executable, str(ROOT / "demos" / "membrane.py"), *args],
                          capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.mark.parametrize("args,name", [(["--rin", "2"], "rout"), (["--model", "3"], "model"),
                                       (["--pmax", "-1"], "pmax"), (["--ns", "1"], "ns"),
                                       (["--kinematics", "shell"], "kinematics")])
def test_demo_bad_input_is_one_line_exit_2(args, name):
    res = run_demo(*args)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in res.stderr


def test_demo_writes_table_and_plot(tmp_path):
    res = run_demo("--alignment", "circumferential", "--pmax", "40", "--output",
                   str(tmp_path), "--no-paths")
    assert res.returncode == 0, res.stderr
    header = (tmp_path / "inflation.csv").read_text().splitlines()[0].split(",")
    assert header[:7] == list(io.COLUMNS)
    assert (tmp_path / "curves.png").stat().st_size > 10_000
    assert "maximum contraction" in res.stdout
