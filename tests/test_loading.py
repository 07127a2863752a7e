"""Load stepping: an arc-length increment lands on the equilibrium path, and an interrupted run
resumed from its checkpoint gives the same table as an uninterrupted one."""

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from clce_fem import geometry as geo  # noqa: E402
from clce_fem import io as table_io  # noqa: E402
from clce_fem.loading import Inflation, StepControl  # noqa: E402
from clce_fem.params import make_case  # noqa: E402
from clce_fem.solver import FibreProblem  # noqa: E402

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
    ok, its, reason = prob.arc_step(length, +1, p_max=10.0)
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
