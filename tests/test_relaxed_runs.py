"""The relaxed energy in the finite elements: a run with ``relaxation="laminate"`` records its
laminates and the ellipticity, says when the pointwise energy first loses it, writes the
laminates as fields, resumes from its checkpoint to the run without a stop, and agrees on 1 and
2 MPI ranks."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from clce_fem import inflate  # noqa: E402
from clce_fem.fem import meridian  # noqa: E402
from clce_fem.fem.axisymmetric import AxisymmetricProblem  # noqa: E402
from clce_fem.model.params import make_case  # noqa: E402
from clce_fem.output.tables import read_csv  # noqa: E402
from clce_fem.solvers.inflation import Inflation, StepControl  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: The twisted sample to just past the onset of its laminates (below its snap).
OPTIONS = ["--alignment", "twisted18", "--kinematics", "axisymmetric", "--mesh", "coarse",
           "--pmax", "50", "--relaxation", "laminate"]


@pytest.fixture(scope="module")
def case_and_mesh():
    case = make_case("twisted18", pmax=50.0, relaxation="laminate")
    return case, meridian.build_mesh(case.geometry, "coarse")


def _inflation(case, fibre, output, **kw) -> Inflation:
    control = StepControl(stability=False)
    return Inflation(AxisymmetricProblem(case, fibre), output, control, **kw)


def test_a_relaxed_run_records_its_laminates(case_and_mesh, tmp_path):
    case, fibre = case_and_mesh
    messages: list[str] = []
    run = inflate(case, "axisymmetric", "coarse", output=tmp_path, progress=messages.append)
    assert run.status == "completed"
    rows = read_csv(tmp_path / "results.csv")
    first, last = rows[0], rows[-1]
    assert first["laminate_fraction"] == 0 and first["ellipticity_min"] > 0
    assert last["laminate_fraction"] > 0.05 and last["nonelliptic_fraction"] > 0
    # relaxation restores the ellipticity the pointwise energy lost, or nearly so
    assert last["ellipticity_min_relaxed"] > last["ellipticity_min"]
    onset = [m for m in messages if "loses strong ellipticity" in m]
    assert len(onset) == 1 and "laminated" in onset[0]
    pv = pytest.importorskip("pyvista")
    fields = pv.read(tmp_path / "fields.vtkhdf")
    for name in ("ellipticity", "laminate_fraction", "laminate_normal", "laminate_amplitude"):
        assert name in fields.cell_data
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["case"]["material"]["relaxation"] == "laminate"


def test_a_relaxed_run_resumes_to_the_same_result(case_and_mesh, tmp_path):
    case, fibre = case_and_mesh
    whole = _inflation(case, fibre, None, progress=None).run()
    seen = []

    def stop_after_the_onset(row):
        seen.append(row)
        if row.get("laminate_fraction", 0) > 0:
            raise KeyboardInterrupt("test")

    first = _inflation(case, fibre, tmp_path, progress=None,
                       observers=(stop_after_the_onset,)).run()
    assert first.status.startswith("interrupted")
    resumed = _inflation(case, fibre, tmp_path, progress=None, resume=True).run()
    assert resumed.status == "completed" and len(resumed.rows) == len(whole.rows)
    for key in ("length_strain", "diameter_strain", "twist_deg", "laminate_fraction"):
        assert resumed.rows[-1][key] == pytest.approx(whole.rows[-1][key], rel=1e-7, abs=1e-9)


@pytest.mark.mpi
def test_one_and_two_ranks_agree(tmp_path):
    here = Path(sys.executable).parent / "mpiexec"
    mpiexec = str(here) if here.exists() else shutil.which("mpiexec")
    if mpiexec is None:
        pytest.skip("no mpiexec")
    rows = {}
    for n in (1, 2):
        out = tmp_path / f"n{n}"
        res = subprocess.run([mpiexec, "-n", str(n), sys.executable,
                              str(ROOT / "demos" / "inflate.py"), *OPTIONS, "--output", str(out),
                              "--quiet"], capture_output=True, text=True, timeout=600,
                             env={**os.environ, "PYTHONPATH": str(ROOT)}, check=False)
        assert res.returncode == 0, res.stderr[-2000:]
        rows[n] = read_csv(out / "results.csv")
    assert len(rows[1]) == len(rows[2])
    for key in ("length_strain", "diameter_strain", "twist_deg", "laminate_fraction"):
        a = np.array([r[key] for r in rows[1]])
        b = np.array([r[key] for r in rows[2]])
        assert np.allclose(a, b, rtol=1e-6, atol=1e-8), key
