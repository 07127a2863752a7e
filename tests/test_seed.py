"""The 3D run seeded by the axisymmetric run, and runs that end by ballooning.

A seeded 3D step must land on the same 3D equilibrium as an unseeded one (the seed is only a
Newton start); an axisymmetric run past its last pressure maximum ends with the ``ballooned``
status, its limit pressure and every state it computed.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from mpi4py import MPI  # noqa: E402

from clce_fem import make_case  # noqa: E402
from clce_fem.fem import gmshmesh as geometry  # noqa: E402
from clce_fem.fem import meridian as aximesh  # noqa: E402
from clce_fem.fem.axisymmetric import AxisymmetricProblem  # noqa: E402
from clce_fem.fem.fibre import FibreProblem  # noqa: E402
from clce_fem.fem.measure import Probe  # noqa: E402
from clce_fem.output.tables import read_csv  # noqa: E402
from clce_fem.solvers.inflation import Inflation, StepControl  # noqa: E402
from clce_fem.solvers.runner import inflate  # noqa: E402
from clce_fem.solvers.seed import Revolver  # noqa: E402


@pytest.fixture(scope="module")
def twisted():
    case = make_case("twisted", pmax=20.0, tip_load=False)
    axi = AxisymmetricProblem(case, aximesh.build_mesh(case.geometry, "coarse",
                                                       comm=MPI.COMM_SELF))
    assert axi.solve(10.0)[0] and axi.solve(20.0)[0]
    return case, axi


def test_revolved_reference_state_is_the_reference(twisted):
    """The map of a zero axisymmetric state is the zero 3D state (round-off)."""
    case, axi = twisted
    p3 = FibreProblem(case, geometry.build_mesh(case.geometry, "coarse"))
    w = Revolver(axi, p3).unknowns(np.zeros_like(axi.w.x.array))
    assert np.abs(w).max() < 1e-12


def test_seeded_3d_state_equals_the_unseeded_one(twisted):
    """At 20 kPa the 3D Newton from the revolved axisymmetric state converges (in fewer
    iterations) to the state the 3D run reaches by its own adaptive steps to 20 kPa."""
    case, axi = twisted
    fibre = geometry.build_mesh(case.geometry, "coarse")
    own = FibreProblem(case, fibre)
    result = Inflation(own, None, StepControl(stability=False), progress=None).run()
    assert result.status == "completed"
    its_own = sum(r["newton_its"] for r in result.rows)
    seeded = FibreProblem(case, fibre)
    seeded.w.x.array[:] = Revolver(axi, seeded).unknowns(axi.w.x.array)
    seeded.w.x.scatter_forward()
    ok, its_seeded, _ = seeded.solve(20.0)
    assert ok
    assert its_seeded < its_own
    # solver tolerance on the residual (atol 1e-9 mN) makes the states agree far below 1e-6
    du = np.abs(seeded.w.x.array - own.w.x.array).max()
    assert du < 1e-6 * max(1.0, np.abs(own.w.x.array).max())
    a, b = Probe(own).observables(), Probe(seeded).observables()
    assert abs(a["twist_deg"] - b["twist_deg"]) < 1e-6


def test_axisymmetric_run_that_balloons_ends_with_the_status(tmp_path):
    """A neo-Hookean tube asked past its pressure maximum balloons: status ``ballooned``, the
    limit pressure in the result and run.json, every state in results.csv, exit-worthy."""
    case = make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, ns=2, tip_load=False,
                     pmax=160.0, dp=20.0)
    out = tmp_path / "run"
    result = inflate(case, "axisymmetric", "coarse", out,
                     control=StepControl(stability=False), progress=None)
    assert result.status == "ballooned"
    # Rivlin's exact limit pressure of this tube is 139.11 kPa (validation/REPORT.md)
    assert result.limit_kPa == pytest.approx(139.1, abs=0.5)
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "ballooned"
    assert record["limit_pressure_kPa"] == pytest.approx(result.limit_kPa)
    rows = read_csv(out / "results.csv")
    assert len(rows) == len(result.rows) >= 8
    assert max(r["pressure_kPa"] for r in rows) == pytest.approx(result.limit_kPa, abs=1e-6)


def test_seed_option_errors():
    """A seed for a kinematics that has nothing to seed, an unknown kinematics or a mesh of
    the other kinematics: one ParameterError naming the option."""
    from clce_fem.model.params import ParameterError
    from clce_fem.solvers.runner import check_options

    for args, name in ((("axisymmetric", None, "axisymmetric"), "seed"),
                       (("2d", None, None), "kinematics"),
                       (("axisymmetric", "default-p2", None), "mesh")):
        with pytest.raises(ParameterError, match=name):
            check_options(*args)
    assert check_options("3d", None, None) == ("default", "axisymmetric")
    assert check_options("axisymmetric", None, None) == (aximesh.DEFAULT_LEVEL, "none")


def test_seeder_lands_past_a_snap_without_interpolating_across_it(twisted):
    """The recorded path's state at a pressure past a snap is the landing state, not a blend
    of the two branches."""
    from clce_fem.solvers.seed import AxisymmetricPath

    case, axi = twisted
    path = AxisymmetricPath(axi)
    a, b = np.zeros(4), np.ones(4)
    for P, state in ((10.0, a), (20.0, b)):
        path.pressures.append(P)
        path.stable.append(True)
        path.states.append(state)
        path.jumps_after.append(False)
        path.rotations.append(0.0)
    assert path.state_at(15.0) == pytest.approx(0.5 * b)
    path.jumps_after[0] = True  # a snap between the two states
    assert path.state_at(15.0) == pytest.approx(b)
    assert path.state_at(25.0) is None


def test_inflation_observer_sees_every_row(tmp_path):
    """Observers of the driver get every recorded row (the seed's recorder relies on it)."""
    case = make_case("twisted", pmax=10.0, tip_load=False)
    axi = AxisymmetricProblem(case, aximesh.build_mesh(case.geometry, "coarse"))
    seen = []
    result = Inflation(axi, None, StepControl(stability=False), progress=None,
                       observers=(seen.append,)).run()
    assert result.status == "completed"
    assert [r["pressure_kPa"] for r in seen] == [r["pressure_kPa"] for r in result.rows]


def test_axisymmetric_run_resumes_from_its_checkpoint(tmp_path):
    """An axisymmetric run interrupted after its first level continues from its checkpoint to
    the same states as an uninterrupted run (the checkpoints are the 3D ones)."""
    case = make_case("twisted", pmax=20.0, dp=10.0, tip_load=False)
    control = StepControl(stability=False)

    def run(out, **kw):
        axi = AxisymmetricProblem(case, aximesh.build_mesh(case.geometry, "coarse"))
        return Inflation(axi, out, control, **kw).run()

    whole = run(tmp_path / "whole", progress=None)

    def stop_after_first_level(msg: str) -> None:
        if msg.startswith("P =  10.00"):
            raise KeyboardInterrupt("test")

    first = run(tmp_path / "cut", progress=stop_after_first_level)
    assert first.status.startswith("interrupted")
    resumed = run(tmp_path / "cut", progress=None, resume=True)
    assert resumed.status == "completed"
    assert [r["pressure_kPa"] for r in resumed.rows] == [r["pressure_kPa"] for r in whole.rows]
    assert resumed.rows[-1]["twist_deg"] == pytest.approx(whole.rows[-1]["twist_deg"], abs=1e-6)
