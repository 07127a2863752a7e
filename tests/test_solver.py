"""The 3D solver: consistent linearisation, Newton's rate, the director update, agreement with
the thick-wall model at low pressure, and independence of the number of MPI ranks."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from clce_fem.fem import gmshmesh as geo  # noqa: E402
from clce_fem.fem.fibre import FibreProblem  # noqa: E402
from clce_fem.fem.mesh import MeshSizes  # noqa: E402
from clce_fem.model.energy import sample_terms  # noqa: E402
from clce_fem.model.params import make_case  # noqa: E402
from clce_fem.output import tables as table_io  # noqa: E402
from clce_fem.reduced.thickwall import equilibrium  # noqa: E402
from clce_fem.solvers.inflation import Inflation, StepControl  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fibre():
    case = make_case("circumferential", pmax=10.0, tip_load=False)
    return FibreProblem(case, geo.build_mesh(case.geometry, "coarse"))


def test_jacobian_matches_finite_differences(fibre, jacobian_fd):
    """The assembled Jacobian (material tangent with director relaxation, incompressibility
    coupling and the follower pressure's load stiffness) against central differences of the
    residual, at a random state under 30 kPa; the error must fall like h^2."""
    prob = fibre
    prob.pressure.value = 30.0
    rng = np.random.default_rng(0)
    x, d = prob.x.copy(), prob.x.copy()
    x.array[:] = 1e-3 * rng.standard_normal(x.array.size)
    d.array[:] = rng.standard_normal(d.array.size)
    for bc in prob.bcs:
        bc.set(x.array, alpha=0.0)
        bc.set(d.array, alpha=0.0)
    b = prob.b.copy()
    prob._residual(None, x, b)
    _, errors = jacobian_fd(prob, x, d, (1e-4, 1e-5))
    assert errors[1] < 1e-6
    assert errors[1] < 0.05 * errors[0]  # second-order: 100x smaller for 10x smaller h
    At = prob.A.copy()
    At.transpose()
    At.axpy(-1.0, prob.A)
    assert At.norm() < 1e-10 * prob.A.norm()  # symmetric: the load is conservative


def test_jacobian_reusing_the_residuals_directors_is_unchanged(fibre):
    """The Jacobian at the state of the last residual reuses its directors (no second local
    minimisation): the matrix equals the one assembled with fresh minimisations."""
    prob = fibre
    prob.pressure.value = 20.0
    rng = np.random.default_rng(5)
    x = prob.x.copy()
    x.array[:] = 2e-3 * rng.standard_normal(x.array.size)
    for bc in prob.bcs:
        bc.set(x.array, alpha=0.0)
    prob._residual(None, x, prob.b.copy())
    assert prob._last_F is not None
    prob._jacobian(None, x, prob.A, prob.A)
    reused = prob.A.copy()
    prob._last_F = None  # no cache: the directors are minimised again
    prob._jacobian(None, x, prob.A, prob.A)
    reused.axpy(-1.0, prob.A)
    assert reused.norm() <= 1e-12 * prob.A.norm()


def test_newton_converges_quadratically_and_directors_minimise(fibre):
    prob = fibre
    prob.w.x.array[:] = 0.0
    prob.commit()
    ok, _, _ = prob.solve(2.0)
    assert ok
    prob.commit()
    ok, its, _ = prob.solve(2.05)
    assert ok
    hist = prob.iterations[-1]
    # the last reduction is far better than linear: e_{k+1} <= C e_k^2 with a modest C
    assert hist[-1] < 1e-3 * hist[-2]
    assert hist[-1] < 1e3 * hist[-2] ** 2 / hist[0]
    # every helix sample's director minimises its energy at the converged F
    F = prob.rule.evaluate(prob.F)[prob.in_fibre]
    F = F / np.cbrt(np.linalg.det(F))[:, None, None]
    from clce_fem.fem.quadrature import read

    n = read(prob.directors, (prob.case.programme.ns, 3))[prob.in_fibre]
    n0 = prob.n0[prob.in_fibre]
    rng = np.random.default_rng(1)
    for k in (0, 3):
        w = sample_terms(F, n0[:, k], n[:, k], prob.case.material)["w"]
        for _ in range(5):
            m = n[:, k] + 0.05 * rng.standard_normal(n[:, k].shape)
            m /= np.linalg.norm(m, axis=1)[:, None]
            assert np.all(sample_terms(F, n0[:, k], m, prob.case.material)["w"] >= w - 1e-9)


# Tolerances against the thick-wall model at 5 kPa on the *coarse* mesh, for the paper's real
# lengths (clamp and cap within ~2 Rout... of the ends): mid-length strains within 15% of the
# thick-wall value plus 1e-3 absolute (strains are ~1% here, so this is a ~1e-3 agreement), and
# the tip twist within 25% + 2 deg: the clamp (1 mm) and the rigid cap (0.5 mm) do not twist,
# which alone removes ~10% of the thick-wall twist over the full length.
# The twisted fibre converges too, but slowly (its soft twist mode makes Newton linear): ~5 min
# on the coarse mesh, so it runs with the slow validation (-m slow).
@pytest.mark.parametrize("alignment", ["polydomain", "longitudinal", "circumferential",
                                       pytest.param("twisted", marks=pytest.mark.slow)])
def test_coarse_run_matches_thick_wall(alignment):
    case = make_case(alignment, pmax=5.0, dp=5.0)
    prob = FibreProblem(case, geo.build_mesh(case.geometry, "coarse"))
    result = Inflation(prob, None, StepControl(stability=False), progress=None).run()
    assert result.status == "completed"
    got = result.rows[-1]
    ref = equilibrium(case, 5.0)
    for key in ("length_strain", "diameter_strain"):
        assert abs(got[key] - ref[key]) <= 0.15 * abs(ref[key]) + 1e-3, key
    assert abs(got["twist_deg"] - ref["twist_deg"]) <= 0.25 * abs(ref["twist_deg"]) + 2.0
    assert got["max_J_error"] < 0.05


def _mpiexec() -> str | None:
    here = Path(sys.executable).parent / "mpiexec"
    return str(here) if here.exists() else shutil.which("mpiexec")


@pytest.mark.mpi
@pytest.mark.parametrize("mesh", ["coarse", "coarse-p2"])
def test_one_and_two_ranks_give_the_same_table(tmp_path, mesh):
    """The demo's table on 1 and 2 ranks, straight-sided and curved (quadratic geometry,
    distributed with its edge-midpoint nodes)."""
    mpiexec = _mpiexec()
    if mpiexec is None:
        pytest.skip("no mpiexec")
    args = [sys.executable, str(ROOT / "demos" / "inflate.py"), "--alignment", "circumferential",
            "--mesh", mesh, "--pmax", "4", "--dp", "4", "--no-stability", "--quiet"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    tables = []
    for n in (1, 2):
        out = tmp_path / f"n{n}"
        res = subprocess.run([mpiexec, "-n", str(n), *args, "--output", str(out)], env=env,
                             capture_output=True, text=True, timeout=900)
        assert res.returncode == 0, res.stderr[-2000:]
        tables.append(table_io.read_csv(out / "results.csv"))
    for a, b in zip(*tables, strict=True):
        for key in ("length_strain", "diameter_strain", "twist_deg", "wavelength_nm"):
            assert a[key] == pytest.approx(b[key], rel=1e-6, abs=1e-8), key


@pytest.mark.parametrize("args,name", [(["--rin", "2"], "rout"), (["--alignment", "x"],
                                                                  "alignment"),
                                       (["--dp", "-1"], "dp"), (["--r", "0.5"], "r"),
                                       (["--bulk-ratio", "-1"], "bulk_ratio")])
def test_inflate_bad_input_is_one_line_exit_2(args, name):
    res = subprocess.run([sys.executable, str(ROOT / "demos" / "inflate.py"), *args],
                         capture_output=True, text=True, env={**os.environ,
                                                              "PYTHONPATH": str(ROOT)})
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in res.stderr


def test_user_director_field(fibre):
    """A user-supplied director field: the programme's own field, given as a function of the
    reference points, reproduces the programmed directors; a nematic (N, 3) field is repeated
    over the helix samples and normalised; a wrong shape is a clear error."""
    from clce_fem.model.director import cylindrical_basis, helix_angles, programmed_directors
    from clce_fem.model.params import ParameterError

    case, mesh = fibre.case, fibre.fibre
    theta = helix_angles(case.programme, case.geometry.rout) + fibre.opts.imperfection

    def programme(X):
        e_z, e_theta, _ = cylindrical_basis(X)
        return 2.0 * programmed_directors(theta, e_z, e_theta)  # not unit: normalised

    user = FibreProblem(case, mesh, director_field=programme)
    assert np.allclose(user.n0, fibre.n0, atol=1e-14)
    axial = FibreProblem(case, mesh, director_field=lambda X: np.tile([0, 0, 3.0], (len(X), 1)))
    assert axial.n0.shape == fibre.n0.shape
    assert np.allclose(axial.n0, [0, 0, 1])
    with pytest.raises(ParameterError, match="director_field returned shape"):
        FibreProblem(case, mesh, director_field=lambda X: np.ones((len(X), 2)))


def test_colour_observable_is_exact_in_the_reference_state(fibre):
    """At u = 0 the outer layer stretch is 1, so the wavelength is the initial one (the band
    average divides two integrals that must use one quadrature rule: it read 0.889 before)."""
    from clce_fem.fem.measure import Probe

    prob = FibreProblem(fibre.case, fibre.fibre)
    obs = Probe(prob).observables()
    assert obs["outer_radial_stretch"] == pytest.approx(1.0, abs=1e-12)
    assert obs["wavelength_nm"] == pytest.approx(fibre.case.wavelength0, rel=1e-12)


def test_bending_and_ovality_are_measured_and_zero_when_axisymmetric(fibre):
    """At rest and under an axisymmetric swelling the tip does not move sideways and the
    mid-length circle stays round; a sideways shear that grows along the fibre moves the tip
    by its value at the tip, and an elliptic stretch of the section shows as its ovality."""
    from clce_fem.fem.measure import Probe

    prob = FibreProblem(fibre.case, fibre.fibre)
    L = fibre.case.geometry.length
    cases = {"rest": (lambda X: 0 * X, 0.0, 0.0),
             "swelling": (lambda X: np.stack([0.1 * X[0], 0.1 * X[1], 0 * X[2]]), 0.0, 0.0),
             "bent": (lambda X: np.stack([0.05 * X[2] / L + 0 * X[0], 0 * X[1], 0 * X[2]]),
                      0.05, 0.0),
             "oval": (lambda X: np.stack([0.1 * X[0], -0.1 * X[1], 0 * X[2]]), 0.0, 0.2)}
    for name, (u, offset, spread) in cases.items():
        prob.w.sub(0).interpolate(u)
        prob.w.x.scatter_forward()
        obs = Probe(prob).observables()
        assert obs["tip_offset_mm"] == pytest.approx(offset, abs=1e-9), name
        # radii 1.1 and 0.9 Rout about the centre, over a mean radius between Rout and 1.01 Rout
        assert spread / 1.01 - 1e-9 <= obs["ovality"] <= spread + 1e-9, name
    prob.w.x.array[:] = 0.0


def test_displacement_degree_option():
    """P3-P2 on request: the spaces and quadrature follow ``degree``; other degrees are
    refused with the parameter named."""
    from clce_fem.fem.fibre import SolverOptions, facet_degree
    from clce_fem.model.params import ParameterError

    assert SolverOptions().quad_degree == 2 and SolverOptions(degree=3).quad_degree == 4
    assert SolverOptions(degree=3, quad_degree=5).quad_degree == 5
    assert facet_degree(2) == 4 and facet_degree(3) == 7
    for bad in ({"degree": 1}, {"degree": 4}, {"quad_degree": 0}):
        with pytest.raises(ParameterError, match=next(iter(bad))):
            SolverOptions(**bad)


def test_p3_tube_agrees_with_p2():
    """A short neo-Hookean tube at 10 kPa with P3-P2 and with P2-P1 on the same mesh: the
    same mid-length diameter strain to 1%, both converged in a few Newton iterations. (The
    pointwise |J - 1| is not smaller with P3-P2: J - 1 is orthogonal to the multiplier space,
    not zero; validation/REPORT.md, the incompressibility section.)"""
    from clce_fem.fem.fibre import SolverOptions
    from clce_fem.fem.measure import Probe

    case = make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, ns=2, tip_load=False,
                     length=4.0, pmax=10.0, dp=10.0)
    fibre = geo.build_mesh(case.geometry, MeshSizes(n_wall=2, n_circ=16, axial_size=0.4))
    strain = {}
    for k in (2, 3):
        prob = FibreProblem(case, fibre, SolverOptions(degree=k))
        assert prob.W.sub(0).ufl_element().embedded_superdegree == k
        ok, its, _ = prob.solve(10.0)
        assert ok and its <= 5
        strain[k] = Probe(prob).observables()["diameter_strain"]
        prob.snes.destroy()
    assert strain[2] > 0.005
    assert abs(strain[3] - strain[2]) < 0.01 * strain[2]


def test_volumetric_penalty_keeps_volume_without_locking():
    """The circumferential fibre at 20 kPa on the coarse mesh without and with the volumetric
    penalty kappa = 100 mu: the mid-length strains agree to 1% (no locking), and only with the
    penalty is max |J - 1| in the middle third of the free length within 1e-3."""
    import ufl

    from clce_fem.fem.fibre import SolverOptions
    from clce_fem.fem.measure import Probe

    case = make_case("circumferential", pmax=20.0, dp=10.0)
    fibre = geo.build_mesh(case.geometry, "coarse")
    g = case.geometry
    out = {}
    for kappa in (0.0, 100.0):
        prob = FibreProblem(case, fibre, SolverOptions(bulk_ratio=kappa))
        for P in (0.0, 10.0, 20.0):
            ok, _, _ = prob.solve(P)
            assert ok
            prob.commit()
        obs = Probe(prob).observables()
        J = prob.rule.evaluate(prob.volume_change)
        X = prob.rule.evaluate(ufl.SpatialCoordinate(fibre.mesh))
        z0, z1 = g.clamp_length, g.length - g.cap_length
        mid = (prob.in_fibre & (X[:, 2] > z0 + (z1 - z0) / 3)
               & (X[:, 2] < z1 - (z1 - z0) / 3))
        out[kappa] = (obs["diameter_strain"], obs["length_strain"], np.abs(J[mid]).max())
        prob.snes.destroy()
    (d0, l0, j0), (d1, l1, j1) = out[0.0], out[100.0]
    assert d0 > 0.03
    assert abs(d1 - d0) < 0.01 * d0 and abs(l1 - l0) < 0.01 * abs(d0)
    assert j0 > 1e-3 and j1 <= 1e-3


def test_inversion_guard_halves_an_inverting_update(fibre):
    """``SolverOptions(guard_steps=True)``'s pre-check: from the reference state an update
    to ``u = -3 X`` (``F = -2 I``) is halved twice, to ``u = -0.75 X`` (``F = I/4``, J > 0);
    an admissible update is left alone; the state is the iterate ``x`` again afterwards."""
    from dolfinx import fem
    from dolfinx.fem import petsc as fem_petsc

    from clce_fem.fem.stepguard import InversionGuard

    prob = fibre
    guard = InversionGuard(prob)
    x = prob.x.copy()
    x.zeroEntries()
    big = fem.Function(prob.W)
    big.sub(0).interpolate(lambda X: 3.0 * X)
    y = x.copy()
    fem_petsc.assign(big, y)
    saved = prob.w.x.array.copy()
    fem_petsc.assign(x, prob.w)  # as in SNES: the state is the current iterate x
    full, before = y.array.copy(), prob.w.x.array.copy()
    guard(x, y)
    assert guard.halvings == [2]
    assert np.allclose(y.array, full / 4)
    small = y.copy()
    guard(x, small)
    assert guard.halvings == [2, 0] and np.allclose(small.array, y.array)
    assert np.array_equal(prob.w.x.array, before)
    prob.w.x.array[:] = saved
