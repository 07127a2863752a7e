"""The field files of a run open in the ecosystem as they are (clce_fem.fem.fields.FieldWriter).

``fields.vtkhdf`` opens in ``pyvista`` (VTK's HDF reader) with every step: the displacement
(3 components, also for the ``(R, Z)`` meridian of an axisymmetric run), the cell fields and
the step's pressure as field data; ``fields.xdmf`` opens in meshio's ``TimeSeriesReader``.
Each file is read in a subprocess: a reader that crashes fails the test, not the suite. The
runs are tiny: coarse meshes, two pressure levels, no stability checks, no seed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytest.importorskip("pyvista")

from clce_fem import inflate, make_case  # noqa: E402
from clce_fem.output.tables import read_csv  # noqa: E402
from clce_fem.solvers.inflation import StepControl  # noqa: E402

pytestmark = pytest.mark.dolfinx
ROOT = Path(__file__).resolve().parents[1]

#: Reads a VTKHDF file with pyvista and prints, per step, what the tests check (JSON).
PYVISTA_READ = """
    import json, sys
    import numpy as np
    import pyvista as pv

    path, kind, length, rout = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
    first = pv.read(path)  # what a user types: the first step
    reader = pv.get_reader(path)
    vtk = reader.reader
    out = {"points": first.n_points, "steps": []}
    for k in range(vtk.GetNumberOfSteps()):
        vtk.SetStep(k)
        g = reader.read()
        X, u = np.asarray(g.points), np.asarray(g.point_data["displacement"])
        x = X + u
        if kind == "axisymmetric":  # the meridian: x = R, y = Z
            rho, z, r = X[:, 0], X[:, 1], x[:, 0]
        else:
            rho, z, r = np.hypot(X[:, 0], X[:, 1]), X[:, 2], np.hypot(x[:, 0], x[:, 1])
        ring = (np.abs(z - length / 2) < 1e-6 * length) & (np.abs(rho - rout) < 1e-6 * rout)
        out["steps"].append({
            "time": vtk.GetTimeValue(), "shape": list(u.shape),
            "pressure_kPa": float(g.field_data["pressure_kPa"][0]),
            "max_u": float(np.linalg.norm(u, axis=1).max()),
            "outer_radius": float(r[ring].mean()) if ring.any() else None,
            "arrays": sorted([*g.point_data, *g.cell_data])})
    print(json.dumps(out))
"""

#: Reads an XDMF file with meshio's TimeSeriesReader (JSON: times, largest displacement).
MESHIO_READ = """
    import json, sys
    import numpy as np
    import meshio

    with meshio.xdmf.TimeSeriesReader(sys.argv[1]) as r:
        points, cells = r.read_points_cells()
        steps = []
        for k in range(r.num_steps):
            t, point_data, cell_data = r.read_data(k)
            u = point_data["displacement"]
            steps.append({"time": t, "max_u": float(np.linalg.norm(u, axis=1).max())})
    print(json.dumps({"points": len(points), "steps": steps}))
"""


#: The VTKHDF format version the field files carry needs VTK >= 9.4 to be read.
VTK_FOR_VTKHDF = (9, 4)


def _needs_vtk_for_vtkhdf() -> None:
    """Skip (with the version) where this VTK is older than the files' format."""
    res = subprocess.run([sys.executable, "-c", "import vtk; v = vtk.vtkVersion; "
                          "print(v.GetVTKMajorVersion(), v.GetVTKMinorVersion())"],
                         capture_output=True, text=True, timeout=120, check=False)
    if res.returncode != 0:
        pytest.skip("vtk does not import here")
    version = tuple(int(x) for x in res.stdout.split())
    if version < VTK_FOR_VTKHDF:
        pytest.skip(f"VTK {version[0]}.{version[1]} cannot read VTKHDF 2.2 files (needs "
                    f"{VTK_FOR_VTKHDF[0]}.{VTK_FOR_VTKHDF[1]})")


def _read(tmp: Path, code: str, *args) -> dict:
    """Run ``code`` with ``args`` in a fresh interpreter; its JSON output."""
    if code is PYVISTA_READ:
        _needs_vtk_for_vtkhdf()
    script = tmp / "read_fields.py"
    script.write_text(textwrap.dedent(code))
    res = subprocess.run([sys.executable, str(script), *map(str, args)], capture_output=True,
                         text=True, timeout=300, check=False)
    assert res.returncode == 0, f"reader failed ({res.returncode}): {res.stderr[-2000:]}"
    return json.loads(res.stdout.strip().splitlines()[-1])


def _run(tmp_path_factory, kinematics: str, **options) -> tuple[Path, object]:
    case = make_case("twisted", pmax=4, dp=2)
    out = tmp_path_factory.mktemp(kinematics)
    run = inflate(case, kinematics, "coarse", out, progress=None,
                  control=StepControl(stability=False), **options)
    assert run.status == "completed" and len(run.rows) == 3
    return out, case


@pytest.fixture(scope="module")
def axisymmetric_run(tmp_path_factory):
    return _run(tmp_path_factory, "axisymmetric")


@pytest.fixture(scope="module")
def run_3d(tmp_path_factory):
    return _run(tmp_path_factory, "3d", seed="none")


@pytest.fixture(params=["axisymmetric", "3d"])
def run(request):
    fixture = "axisymmetric_run" if request.param == "axisymmetric" else "run_3d"
    return (request.param, *request.getfixturevalue(fixture))


def test_vtkhdf_opens_in_pyvista_with_every_step(run, tmp_path):
    kind, out, case = run
    g = case.geometry
    rows = read_csv(out / "results.csv")
    got = _read(tmp_path, PYVISTA_READ, out / "fields.vtkhdf", kind, g.length, g.rout)
    steps = got["steps"]
    assert got["points"] > 0
    assert len(steps) == len(rows)
    assert [s["time"] for s in steps] == list(range(len(rows)))  # time = row of results.csv
    assert [s["pressure_kPa"] for s in steps] == pytest.approx([r["pressure_kPa"]
                                                                for r in rows])
    expected = {"displacement", "pressure_multiplier", "mean_director", "director_order",
                "thickness_stretch", "wavelength_nm"}
    for s, row in zip(steps, rows, strict=True):
        assert expected <= set(s["arrays"])
        assert s["shape"] == [got["points"], 3]  # a 3-vector, also on the meridian
        # the probe's mean mid-length outer radius, read back from the file's nodes
        assert s["outer_radius"] == pytest.approx(g.rout * (1 + row["diameter_strain"]),
                                                  abs=1e-4 * g.rout)
    last = steps[-1]["max_u"]
    assert last >= 0.9 * abs(rows[-1]["length_strain"]) * g.length > 0  # at least the tip's
    if kind == "axisymmetric":
        assert "rotation" in steps[-1]["arrays"]


#: Reads the flat fields.xdmf with pyvista (JSON: per step, the arrays and the pressure).
PYVISTA_XDMF = """
    import json, sys
    import numpy as np
    import pyvista as pv

    first = pv.read(sys.argv[1])  # one mesh with every array (the first step)
    reader = pv.get_reader(sys.argv[1])
    steps = []
    for t in reader.time_values:
        reader.set_active_time_value(t)
        g = reader.read()
        steps.append({"time": t, "arrays": sorted([*g.point_data, *g.cell_data]),
                      "pressure_kPa": float(np.asarray(g.cell_data["pressure_kPa"])[0]),
                      "max_u": float(np.linalg.norm(g["displacement"], axis=1).max())})
    print(json.dumps({"type": type(first).__name__, "points": first.n_points,
                      "steps": steps}))
"""


def test_xdmf_opens_in_pyvista_with_every_step(run, tmp_path):
    """``pyvista.read`` and ``pyvista.get_reader`` open ``fields.xdmf`` itself (in a
    subprocess: a VTK reader that cannot follow a file crashes)."""
    pytest.importorskip("pyvista")
    kind, out, case = run
    rows = read_csv(out / "results.csv")
    got = _read(tmp_path, PYVISTA_XDMF, out / "fields.xdmf")
    assert got["type"] == "UnstructuredGrid" and got["points"] > 0
    assert [s["time"] for s in got["steps"]] == list(range(len(rows)))
    assert [s["pressure_kPa"] for s in got["steps"]] == pytest.approx(
        [r["pressure_kPa"] for r in rows])
    expected = {"displacement", "pressure_multiplier", "mean_director", "wavelength_nm"}
    assert all(expected <= set(s["arrays"]) for s in got["steps"])
    assert len({s["max_u"] for s in got["steps"]}) == len(rows)  # each step its own field


def test_xdmf_opens_in_meshio(run, tmp_path):
    pytest.importorskip("meshio")
    pytest.importorskip("h5py")
    kind, out, case = run
    g = case.geometry
    rows = read_csv(out / "results.csv")
    got = _read(tmp_path, MESHIO_READ, out / "fields.xdmf")
    assert [s["time"] for s in got["steps"]] == list(range(len(rows)))
    ref = _read(tmp_path, PYVISTA_READ, out / "fields.vtkhdf", kind, g.length, g.rout)
    assert got["points"] == ref["points"]
    assert [s["max_u"] for s in got["steps"]] == pytest.approx(
        [s["max_u"] for s in ref["steps"]], rel=1e-9)


def test_xdmf_holds_the_pressure_of_each_step(axisymmetric_run):
    out, _ = axisymmetric_run
    from clce_fem.pictures.revolve import FieldSeries

    rows = read_csv(out / "results.csv")
    with FieldSeries(out / "fields.xdmf", rows=[]) as series:  # no rows: the file's own
        for k, row in enumerate(rows):
            p = np.asarray(series.grid(k).cell_data["pressure_kPa"])
            assert p == pytest.approx(row["pressure_kPa"])


@pytest.mark.parametrize("name", ["fields.vtkhdf", "fields.xdmf"])
def test_field_series_by_step_or_pressure(axisymmetric_run, name):
    out, _ = axisymmetric_run
    if name.endswith(".vtkhdf"):
        _needs_vtk_for_vtkhdf()
    from clce_fem.pictures.revolve import FieldSeries, RevolvedSeries

    with FieldSeries(out / name) as series:
        assert series.times == [0.0, 1.0, 2.0]  # rows of results.csv, not pressures
        assert series.pressures == pytest.approx([0.0, 2.0, 4.0])
        assert series.step_at(4.0) == 2
        last = np.asarray(series.grid(2).point_data["displacement"])
        at_4 = np.asarray(series.grid(pressure=4.0).point_data["displacement"])
        assert np.array_equal(last, at_4)
        with pytest.raises(ValueError, match="50 kPa is not a stored step"):
            series.grid(pressure=50.0)
        with pytest.raises(TypeError):
            series.grid(50.0)  # a float is no step: the old grid(time) must not pass silently
        revolved = RevolvedSeries(series, n_theta=8)
        assert revolved.grid(pressure=2.0).n_cells == 8 * series.grid(1).n_cells


def test_vtkhdf_resumed_file_replaces_repeated_steps(tmp_path):
    """A resumed run repeats the row written before the kill: that step is replaced; a file of
    another mesh is kept and a ``-resumed1`` file started."""
    from mpi4py import MPI

    from dolfinx import mesh

    from clce_fem.fem.fields import VTKHDFSeries

    msh = mesh.create_unit_cube(MPI.COMM_SELF, 2, 2, 2)
    n = msh.geometry.index_map().size_local
    ncell = msh.topology.index_map(3).size_local
    path = tmp_path / "fields.vtkhdf"

    def add(series, k, value):
        series.append(k, {"u": np.full((n, 3), value)}, {"c": np.full(ncell, value)},
                      {"pressure_kPa": 10.0 * value})

    first = VTKHDFSeries(msh, path)
    for k in range(3):
        add(first, k, float(k))
    again = VTKHDFSeries(msh, path, append=True)
    assert again.path == path
    add(again, 2, 7.0)  # row 2 again, after the resume
    add(again, 3, 8.0)
    got = _read(tmp_path, """
        import json, sys
        import pyvista as pv
        r = pv.get_reader(sys.argv[1])
        out = []
        for k in range(r.reader.GetNumberOfSteps()):
            r.reader.SetStep(k)
            g = r.read()
            out.append([r.reader.GetTimeValue(), float(g["u"][0, 0]), float(g["c"][0]),
                        float(g.field_data["pressure_kPa"][0])])
        print(json.dumps(out))
    """, path)
    assert got == [[0, 0, 0, 0], [1, 1, 1, 10], [2, 7, 7, 70], [3, 8, 8, 80]]
    other = VTKHDFSeries(mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), path, append=True)
    assert other.path.name == "fields-resumed1.vtkhdf" and other.path.exists()


#: Writes the fields of a known displacement on 2 ranks (the file's node order is global).
PARALLEL_WRITE = """
    import sys
    from mpi4py import MPI
    import numpy as np
    from dolfinx import fem
    from clce_fem import make_case
    from clce_fem.solvers.runner import build_problem

    kind, level, out = sys.argv[1], sys.argv[2], sys.argv[3]
    p = build_problem(make_case("twisted"), kind, level, MPI.COMM_WORLD)
    V, dofs = p.W.sub(0).collapse()
    u = fem.Function(V)
    u.interpolate(lambda x: np.stack([0.01 * x[0] * x[1], 0.02 * x[1] ** 2, 0.03 * x[0] ** 2]))
    p.w.x.array[dofs] = u.x.array
    writer = p.field_writer(p.probe(), out)
    writer.write(0, 3.0)
    writer.close()
"""


@pytest.mark.mpi
@pytest.mark.parametrize(("kind", "level"), [("axisymmetric", "coarse"), ("3d", "coarse-p2")])
def test_two_ranks_write_the_nodes_in_the_files_order(tmp_path, kind, level):
    """Under ``mpiexec -n 2`` the point data sit on their points (curved P2 cells too)."""
    here = Path(sys.executable).parent / "mpiexec"
    mpiexec = str(here) if here.exists() else shutil.which("mpiexec")
    if mpiexec is None:
        pytest.skip("no mpiexec")
    script = tmp_path / "write.py"
    script.write_text(textwrap.dedent(PARALLEL_WRITE))
    res = subprocess.run([mpiexec, "-n", "2", sys.executable, str(script), kind, level,
                          str(tmp_path / "fields.xdmf")], capture_output=True, text=True,
                         timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)}, check=False)
    assert res.returncode == 0, res.stderr[-2000:]
    _needs_vtk_for_vtkhdf()
    got = _read(tmp_path, """
        import json, sys
        import numpy as np
        import pyvista as pv
        g = pv.read(sys.argv[1])
        X, u = np.asarray(g.points), np.asarray(g["displacement"])
        x, y = X[:, 0], X[:, 1]
        ref = np.stack([0.01 * x * y, 0.02 * y ** 2, 0.03 * x ** 2], axis=1)
        if sys.argv[2] == "axisymmetric":  # u = (u_R, phi, u_Z): the file's (u_R, u_Z, 0)
            ref = np.stack([ref[:, 0], ref[:, 2], 0 * x], axis=1)
        print(json.dumps({"error": float(np.abs(u - ref).max()), "n": len(X),
                          "p": float(g.field_data["pressure_kPa"][0])}))
    """, tmp_path / "fields.vtkhdf", kind)
    assert got["n"] > 0 and got["error"] < 1e-12
    assert got["p"] == 3.0
