"""Load stepping: an arc-length increment lands on the equilibrium path, and an interrupted run
resumed from its checkpoint gives the same table as an uninterrupted one."""

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from clce_fem.fem import gmshmesh as geo  # noqa: E402
from clce_fem.fem.fibre import FibreProblem  # noqa: E402
from clce_fem.model.params import make_case  # noqa: E402
from clce_fem.output import tables as table_io  # noqa: E402
from clce_fem.solvers.arclength import ArcLength  # noqa: E402
from clce_fem.solvers.inflation import Inflation, StepControl  # noqa: E402

NUMERIC = ("pressure_kPa", "length_strain", "diameter_strain", "twist_deg", "thickness_ratio",
           "wavelength_nm", "volume_mm3")


@pytest.fixture(scope="module")
def setup():
    case = make_case("circumferential", pmax=4.0, dp=2.0, tip_load=False)
    return case, geo.build_mesh(case.geometry, "coarse")


def test_arc_length_step_lands_on_the_path(setup):
    """From an equilibrium at 2 kPa, one SNESNEWTONAL increment of a given length: the new
    state has moved by that length (in the unknowns and the pressure), the pressure went up,
    and a pressure-controlled solve at the new pressure finds it already in equilibrium."""
    case, fibre = setup
    prob = FibreProblem(case, fibre)
    assert prob.solve(2.0)[0]
    prob.commit()
    before = prob.w.x.array.copy()
    length = 0.5
    ok, its, reason = ArcLength(prob).step(length, +1, p_max=10.0)
    assert ok, reason
    P = float(prob.pressure.value)
    assert P > 2.0
    moved = np.sqrt(np.sum((prob.w.x.array - before) ** 2) + (P - 2.0) ** 2)
    assert moved == pytest.approx(length, rel=1e-3)
    prob.commit()
    after = prob.w.x.array.copy()
    ok, its, _ = prob.solve(P)
    assert ok and its <= 1
    assert np.abs(prob.w.x.array - after).max() < 1e-8 * np.abs(after).max()


def test_pressure_tangent_predicts_to_second_order(setup):
    """``w + dP dw/dP`` from an equilibrium at 2 kPa against the solved states at 2 + dP: the
    error falls like dP^2 (a wrong sign or a missing load stiffness would leave it O(dP)),
    both with Newton's last Jacobian and with one assembled afresh; and Newton needs fewer
    iterations from it than from the old state."""
    case, fibre = setup
    prob = FibreProblem(case, fibre)
    assert prob.solve(2.0)[0]
    prob.commit()
    w0 = prob.w.x.array.copy()
    t_reused = prob.pressure_tangent().copy()
    prob._jacobian_current = False
    t_fresh = prob.pressure_tangent().copy()
    assert np.abs(t_fresh - t_reused).max() < 1e-3 * np.abs(t_fresh).max()
    errors, its = [], {}
    for dp in (1.0, 0.5):
        for start in ("old state", "predictor"):
            prob.w.x.array[:] = w0 + (dp * t_fresh if start == "predictor" else 0.0)
            prob.w.x.scatter_forward()
            ok, n, _ = prob.solve(2.0 + dp)
            assert ok
            its[dp, start] = n
        errors.append(np.abs(w0 + dp * t_fresh - prob.w.x.array).max())
    assert errors[0] / errors[1] > 3.0  # ~4 for a second-order predictor
    assert all(its[dp, "predictor"] < its[dp, "old state"] for dp in (1.0, 0.5))


def test_resume_gives_the_uninterrupted_table(setup, tmp_path):
    """Interrupt a run after its first pressure level (as Ctrl-C would), resume it from the
    checkpoint in a fresh problem, and compare every row with an uninterrupted run's."""
    case, fibre = setup
    control = StepControl(stability=False)
    full = Inflation(FibreProblem(case, fibre), tmp_path / "full", control,
                     progress=None).run()
    assert full.status == "completed"

    def stop_after_first_level(msg: str) -> None:
        if "[1/2]" in msg:
            raise KeyboardInterrupt("test")

    run = tmp_path / "interrupted"
    part = Inflation(FibreProblem(case, fibre), run, control,
                     progress=stop_after_first_level).run()
    assert part.status.startswith("interrupted")
    assert len(table_io.read_csv(run / "results.csv")) == 2  # P = 0 and 2 kPa, kept

    resumed = Inflation(FibreProblem(case, fibre), run, control, progress=None, resume=True)
    assert resumed.resumed
    rest = resumed.run()
    assert rest.status == "completed"
    rows = table_io.read_csv(run / "results.csv")
    assert [r["pressure_kPa"] for r in rows] == [0.0, 2.0, 4.0]
    for got, want in zip(rows, full.rows, strict=True):
        for key in NUMERIC:
            assert got[key] == pytest.approx(want[key], rel=1e-7, abs=1e-9), key


def test_infeasible_predictor_is_retried_from_the_last_state(setup):
    """A secant predictor that inverts elements (here: a fake previous state far off the path)
    fails at once; the step is then solved from the last converged state instead of cut."""
    case, fibre = setup
    prob = FibreProblem(case, fibre)
    assert prob.solve(2.0)[0]
    prob.commit()
    said: list[str] = []
    inf = Inflation(prob, None, StepControl(stability=False), progress=said.append)
    w = prob.w.x.array.copy()
    inf.state.history = ("pressure", 1.99, w - 50.0 * np.abs(w).max())  # a wild secant
    reached, its = inf._ramp(lambda v: None, 2.0, 3.0, 1.0, lambda v: v, "pressure")
    assert reached == pytest.approx(3.0)
    assert any("predicted state failed" in m for m in said)
    assert not any("step cut" in m for m in said)
