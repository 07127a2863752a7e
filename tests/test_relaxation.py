"""The damped flow that carries a fibre past the end of a pressure-controlled branch
(:mod:`clce_fem.solvers.relaxation`, :mod:`clce_fem.solvers.snap`): it leaves an equilibrium where
it is, it arrives at the pressure-controlled equilibrium from elsewhere, and a run whose pressure
steps stall relaxes onto its branch and goes on."""

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from clce_fem.fem import gmshmesh as geo  # noqa: E402
from clce_fem.fem.fibre import FibreProblem, SolverOptions  # noqa: E402
from clce_fem.model.params import ParameterError, make_case  # noqa: E402
from clce_fem.output import tables as table_io  # noqa: E402
from clce_fem.solvers.inflation import Inflation, StepControl  # noqa: E402
from clce_fem.solvers.relaxation import DampedFlow, RelaxControl, relax  # noqa: E402


@pytest.fixture(scope="module")
def setup():
    case = make_case("circumferential", pmax=2.0, dp=2.0, tip_load=False)
    fibre = geo.build_mesh(case.geometry, "coarse")
    ref = FibreProblem(case, fibre)
    assert ref.solve(2.0)[0]
    return case, fibre, ref.w.x.array.copy()


def test_damping_is_zero_at_an_equilibrium(setup):
    """A flow step from an equilibrium: no out-of-balance force, the state does not move."""
    case, fibre, u_eq = setup
    prob = FibreProblem(case, fibre)
    prob.w.x.array[:] = u_eq
    prob.w.x.scatter_forward()
    prob.pressure.value = 2.0
    ok, its, reason, force = DampedFlow(prob).step(0.1 * case.material.mu)
    assert ok, reason
    assert force < 1e-7
    assert np.abs(prob.w.x.array - u_eq).max() < 1e-8


def test_flow_arrives_at_the_equilibrium(setup):
    """From the unloaded state at 2 kPa, with heavy damping (many small steps): the flow's
    force rises and then falls, and where it settles is the pressure-controlled equilibrium."""
    case, fibre, u_eq = setup
    prob = FibreProblem(case, fibre)
    prob.pressure.value = 2.0
    messages: list[str] = []
    res = relax(DampedFlow(prob),
                lambda: {"length_strain": 0.0, "diameter_strain": 0.0, "twist_deg": 0.0},
                stable=lambda: True, control=RelaxControl(damping=1.0, easy_its=0),
                progress=messages.append)
    assert res.arrived, res.message
    assert len(res.steps) >= 3 and len(messages) == len(res.steps)
    forces = [s["force_mN"] for s in res.steps]
    assert max(forces) > 4 * forces[-1]  # it slowed down before it settled
    times = [s["pseudo_time"] for s in res.steps]
    assert np.all(np.diff(times) > 0)
    scale = np.abs(u_eq).max()
    assert np.abs(prob.w.x.array - u_eq).max() < 1e-7 * scale


def test_flow_at_rest_where_newton_cannot_close_the_residual(setup):
    """With plain Newton never allowed to finish (0 iterations), the flow stops by the rest
    criterion: the out-of-balance force is below rest x |P dV/du|, reported as the residual,
    and the state is near the equilibrium (the residual left is a small fraction of the
    load)."""
    case, fibre, u_eq = setup
    prob = FibreProblem(case, fibre)
    prob.pressure.value = 2.0
    res = relax(DampedFlow(prob),
                lambda: {"length_strain": 0.0, "diameter_strain": 0.0, "twist_deg": 0.0},
                stable=lambda: True, control=RelaxControl(settle_its=0, rest=1e-2))
    assert res.arrived and res.at_rest, res.message
    last = res.steps[-1]
    assert res.residual == last["force_mN"] < 1e-2 * last["load_mN"]
    assert all(s["force_mN"] >= 1e-2 * s["load_mN"] for s in res.steps[:-1])
    assert np.abs(prob.w.x.array - u_eq).max() < 0.1 * np.abs(u_eq).max()


def test_bad_damping_is_refused(setup):
    case, fibre, _ = setup
    with pytest.raises(ValueError, match="damping"):
        DampedFlow(FibreProblem(case, fibre)).step(0.0)
    with pytest.raises(ParameterError, match="snap"):
        StepControl(snap="jump")


def test_stalled_steps_relax_onto_the_branch(setup, tmp_path):
    """Newton limited to 2 iterations cannot take the 2 kPa step: the pressure-controlled
    branch 'ends' at 0 kPa, the arc length is given no steps, so the flow takes over and
    carries the fibre to equilibrium at 2 kPa, which is
    recorded (path "relaxation", the flow in relaxation-1.csv) as a turn of the branch, not a
    snap: the state is the one a plain solve finds."""
    case, fibre, u_eq = setup
    prob = FibreProblem(case, fibre, SolverOptions(max_it=2))
    inf = Inflation(prob, tmp_path, StepControl(stability=False, min_step=0.6, arc_max_steps=0,
                                             snap="relax"),
                    progress=None)
    result = inf.run()
    assert result.status == "completed", result.status
    assert [r["path"] for r in result.rows] == ["pressure", "relaxation"]
    assert result.rows[-1]["pressure_kPa"] == pytest.approx(2.0)
    (jump,) = result.jumps
    assert jump["via"] == "relaxation-1" and not jump["snap"]
    flow = table_io.read_csv(tmp_path / "relaxation-1.csv")
    assert len(flow) == len([s for s in flow if float(s["force_mN"]) >= 0]) >= 1
    assert np.abs(prob.w.x.array - u_eq).max() < 1e-6 * np.abs(u_eq).max()


def test_a_flow_interrupted_resumes_from_its_last_step(setup, tmp_path):
    """Ctrl-C in the middle of the flow (after its third step): the checkpoint holds the flow
    state, a resumed run continues it (the table goes on from step 3) and settles in the same
    equilibrium as the uninterrupted run."""
    case, fibre, u_eq = setup

    def stop_in_the_flow(msg: str) -> None:
        if "relax   2:" in msg:
            raise KeyboardInterrupt("test")

    control = StepControl(stability=False, min_step=0.6, arc_max_steps=0, snap="relax",
                          relax=RelaxControl(damping=1.0, easy_its=0))
    first = Inflation(FibreProblem(case, fibre, SolverOptions(max_it=2)), tmp_path, control,
                      progress=stop_in_the_flow).run()
    assert first.status.startswith("interrupted")
    prob = FibreProblem(case, fibre, SolverOptions(max_it=2))
    messages: list[str] = []
    resumed = Inflation(prob, tmp_path, control, progress=messages.append, resume=True)
    result = resumed.run()
    assert result.status == "completed", result.status
    assert any("resumed after 3 steps" in m for m in messages)
    steps = [int(r["step"]) for r in table_io.read_csv(tmp_path / "relaxation-1.csv")]
    assert steps == list(range(len(steps))) and len(steps) > 3
    assert [r["path"] for r in result.rows] == ["pressure", "relaxation"]
    assert np.abs(prob.w.x.array - u_eq).max() < 1e-6 * np.abs(u_eq).max()


def test_from_a_state_at_rest_the_next_level_is_reached_by_the_flow(tmp_path):
    """Newton is never allowed to close the residual (2 iterations, no settling): the first
    flow ends at rest, and the next pressure level is reached by a flow too (no Newton
    attempts from a state that is not an equilibrium), recorded as a relaxation but not as a
    second jump; each flow has its own table."""
    case = make_case("circumferential", pmax=4.0, dp=2.0, tip_load=False)
    fibre = geo.build_mesh(case.geometry, "coarse")
    prob = FibreProblem(case, fibre, SolverOptions(max_it=2))
    control = StepControl(stability=False, min_step=0.6, arc_max_steps=0, snap="relax",
                          relax=RelaxControl(settle_its=0, rest=1e-2))
    messages: list[str] = []
    result = Inflation(prob, tmp_path, control, progress=messages.append).run()
    assert result.status == "completed", result.status
    paths = [r["path"] for r in result.rows]
    assert paths[0] == "pressure" and len(paths) >= 3 and set(paths[1:]) == {"relaxation"}
    P = [r["pressure_kPa"] for r in result.rows]
    assert P[1] == pytest.approx(2.0) and P[-1] == pytest.approx(4.0)
    assert np.all(np.diff(P) > 0)  # the flow's pressure steps (the ramp's last step on)
    assert all(r["residual_mN"] > 0 for r in result.rows[1:])
    assert len(result.jumps) == 1
    assert any("from the state at rest at 2 kPa" in m for m in messages)
    for n in range(1, len(paths)):
        assert (tmp_path / f"relaxation-{n}.csv").exists()
    D = [r["diameter_strain"] for r in result.rows]
    assert np.all(np.diff(D) > 0)
