"""Thin walls: the mesh grading and tolerance rule of :mod:`clce_fem.fem.thinwall` (NumPy only)
and a ``h/R = 1/80`` fibre through its tip load and a first pressure step (DOLFINx)."""

import math

import pytest

from clce_fem.fem import mesh as M
from clce_fem.fem import thinwall as T
from clce_fem.fem.numerics import SolverOptions
from clce_fem.model.params import make_case
from clce_fem.model.presets import GEOMETRY

ROUT = 0.85


def _thin(ratio: float, alignment: str = "longitudinal"):
    """The fibre of wall ``h = ROUT/ratio``."""
    return make_case(alignment, rin=ROUT * (1 - 1 / ratio), rout=ROUT)


def _layers(geometry, level: str) -> int:
    return sum(len(h) for _, _, h in M.axial_segments(geometry, M.resolve_sizes(level)))


@pytest.mark.parametrize("alignment", sorted(GEOMETRY))
def test_thick_fibres_keep_their_meshes_and_tolerance(alignment):
    g = make_case(alignment).geometry
    assert not T.is_thin(g)
    for level, sizes in M.LEVELS.items():
        assert T.wall_sizes(g, sizes) is sizes, level
    assert T.plug_divisions(g, M.LEVELS["coarse"])[1] == 1.0
    assert T.wall_atol(g, 1e-9) == 1e-9
    opts = SolverOptions()
    assert T.wall_options(opts, g) is opts


def test_paper_fibre_cell_counts_are_unchanged():
    g = make_case("twisted").geometry
    assert [M.estimate_cells(g, level) for level in M.LEVELS] == [4557, 20075, 50077]


@pytest.mark.parametrize("ratio", [10, 20, 40, 80])
def test_thin_walls_are_graded_finer_near_the_ends(ratio):
    g = _thin(ratio).geometry
    assert T.is_thin(g)
    for sizes in M.LEVELS.values():
        s = T.wall_sizes(g, sizes)
        assert s.end_size <= 2 * math.sqrt(g.rout * g.wall) / s.n_wall * (1 + 1e-12)
        assert s.end_size <= sizes.end_size and s.axial_size <= sizes.axial_size
        assert s.axial_size <= T.MID_TO_END * s.end_size * (1 + 1e-12)
        # the first and last layers of the free bore are the end size
        segs = M.axial_segments(g, sizes)
        free = [seg for seg in segs if seg[0] >= g.clamp_length and seg[1] <= g.length
                - g.cap_length]
        z0, z1, h = free[0]
        assert h[0] * (z1 - z0) == pytest.approx(s.end_size, rel=0.3)
    assert _layers(g, "coarse") > _layers(make_case("longitudinal").geometry, "coarse")


def test_thinner_walls_take_more_layers_but_not_many_more():
    counts = [_layers(_thin(k).geometry, "coarse") for k in (10, 20, 40, 80)]
    assert counts == sorted(counts)
    # ~log in the graded segments, ~sqrt(R/h) in the clamp and cap: far fewer than R/h
    assert counts[-1] < 4 * counts[0]


def test_plug_is_graded_from_the_bore_to_the_axis():
    g = _thin(80).geometry
    n, ratio = T.plug_divisions(g, M.LEVELS["coarse"])
    h_wall = g.wall / 2
    uniform = math.ceil(g.rin / h_wall)
    assert n < uniform / 4 and 0 < ratio < 1
    # the sizes, geometric from the axis, sum to rin and end at the wall's radial size
    first = g.rin * (1 - ratio) / (1 - ratio**n)
    assert first * ratio ** (n - 1) == pytest.approx(h_wall, rel=0.3)


def test_the_tolerance_grows_with_the_square_of_r_over_h():
    base = 1e-9
    a40, a80 = (T.wall_atol(_thin(k).geometry, base) for k in (40, 80))
    assert a80 / a40 == pytest.approx(4.0)
    assert a80 == pytest.approx(base * (T.THIN_WALL_RATIO * 80) ** 2)


@pytest.mark.dolfinx
@pytest.mark.parametrize("alignment", ["longitudinal", "twisted"])
def test_a_1_80_wall_takes_its_tip_load_and_a_pressure_step(alignment):
    pytest.importorskip("dolfinx")
    from mpi4py import MPI  # noqa: F401  (first: it loads the MPI library dolfinx links to)

    from clce_fem.fem import meridian
    from clce_fem.fem.axisymmetric import AxisymmetricProblem

    case = _thin(80, alignment)
    fibre = meridian.build_mesh(case.geometry, "coarse")
    assert fibre.num_cells == meridian.estimate_triangles(case.geometry, "coarse")
    problem = AxisymmetricProblem(case, fibre)
    assert problem.opts.atol == pytest.approx(T.wall_atol(case.geometry, SolverOptions().atol))
    full = float(problem.tip_traction.value)
    for frac in (0.5, 1.0):  # the twisted wall turns by ~100 deg: the run halves it too
        problem.tip_traction.value = frac * full
        ok, _, reason = problem.solve(0.0)
        assert ok, (frac, reason)
        problem.commit()
    ok, _, reason = problem.solve(0.4)  # well below the snap pressure
    assert ok, reason
