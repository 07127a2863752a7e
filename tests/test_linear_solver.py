"""The lagged-LU linear solver (``SolverOptions.lag_factorisation``): GMRES preconditioned by an
LU refactorised every few Newton iterations reaches the LU solution in as many iterations."""

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from clce_fem.fem import gmshmesh as geo  # noqa: E402
from clce_fem.fem.fibre import FibreProblem, SolverOptions  # noqa: E402
from clce_fem.fem.linsolve import LAGGED_LU_MIN_DOFS  # noqa: E402
from clce_fem.model.params import make_case  # noqa: E402


def test_lagged_lu_reaches_the_lu_solution():
    """Two load steps (2 then 4 kPa) with LU and with the LU lagged by 3 (kept across the
    steps): the same Newton iterations and the same state to 1e-8 relative; the automatic
    choice on the coarse mesh (below :data:`LAGGED_LU_MIN_DOFS`) is the LU."""
    case = make_case("circumferential", pmax=4.0, dp=2.0, tip_load=False)
    fibre = geo.build_mesh(case.geometry, "coarse")
    auto = FibreProblem(case, fibre)
    n = auto.W.dofmap.index_map.size_global * auto.W.dofmap.index_map_bs
    assert n < LAGGED_LU_MIN_DOFS and auto.lag == 1
    assert auto.snes.getKSP().getType() == "preonly"
    auto.snes.destroy()
    states, its = {}, {}
    for lag in (1, 3):
        prob = FibreProblem(case, fibre, SolverOptions(lag_factorisation=lag))
        assert prob.lag == lag
        assert prob.snes.getKSP().getType() == ("preonly" if lag == 1 else "gmres")
        its[lag] = []
        for pressure in (2.0, 4.0):
            ok, k, reason = prob.solve(pressure)
            assert ok, reason
            prob.commit()
            its[lag].append(k)
        states[lag] = prob.w.x.array.copy()
        prob.snes.destroy()
    assert its[3] == its[1]
    diff = np.linalg.norm(states[3] - states[1]) / np.linalg.norm(states[1])
    assert diff < 1e-8



def test_line_search_option_reaches_the_same_state():
    """``SolverOptions(line_search=...)`` sets the SNES line search; every one converges to the
    same equilibrium (to 1e-8 relative); an unknown name is refused naming the option."""
    from clce_fem.model.params import ParameterError
    from clce_fem.model.presets import DEFAULT_LINE_SEARCH, LINE_SEARCHES

    assert SolverOptions().line_search == DEFAULT_LINE_SEARCH
    case = make_case("circumferential", pmax=2.0, dp=2.0, tip_load=False)
    fibre = geo.build_mesh(case.geometry, "coarse")
    states = {}
    for kind in LINE_SEARCHES:
        prob = FibreProblem(case, fibre, SolverOptions(line_search=kind))
        assert prob.snes.getLineSearch().getType() == kind
        ok, _, reason = prob.solve(2.0)
        assert ok, reason
        states[kind] = prob.w.x.array.copy()
        prob.snes.destroy()
    for kind in LINE_SEARCHES:
        diff = np.linalg.norm(states[kind] - states["cp"]) / np.linalg.norm(states["cp"])
        assert diff < 1e-8, kind
    with pytest.raises(ParameterError, match="line_search"):
        SolverOptions(line_search="newton")
