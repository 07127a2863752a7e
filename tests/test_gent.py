"""The Gent-type finite-extensibility variant: the neo-classical limit, the initial
modulus, stress and tangent against finite differences, the domain guard, the reduced models
(no limit point for the circumferential fibre to 200 kPa) and the command line."""

import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from test_material import finite_differences, helix, random_F

from clce_fem.model.gent import GentDomainError, base_material
from clce_fem.model.material import isochoric_response, response
from clce_fem.model.params import Material, ParameterError, make_case
from clce_fem.reduced.continuation import continuation
from clce_fem.reduced.membrane import MembraneModel
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.study import make_model
from clce_fem.reduced.thickwall import ThickWallModel

ROOT = Path(__file__).resolve().parents[1]
MODELS = {"model1": dict(mu=350.0), "model2": dict(mu=350.0, model=2, mu2=122.5)}
ENERGIES = ("gent", "gent-averaged")


def gent(model: str, energy: str = "gent", jm: float = 5.0) -> Material:
    return Material(**MODELS[model], energy=energy, jm=jm)


def strained(rng, n=12):
    """Random deformations, four of them stretching hard across the twisted helix (far-rotated
    directors, as in test_material)."""
    F = random_F(rng, n)
    F[:4] = np.diag([0.6, 2.2, 1 / 1.32])[None] + 0.05 * rng.standard_normal((4, 3, 3))
    return F


def sample_excess(F, n0, mat, kernel=response):
    """``x = 2 psi/mu - 3`` of every helix sample (N, Ns) with the neo-classical energy."""
    base = base_material(mat)
    N, ns = len(F), len(n0)
    res = kernel(np.repeat(F, ns, axis=0), np.tile(n0, (N, 1))[:, None], base)
    return (2 * res.W / base.mu - 3).reshape(N, ns)


@pytest.mark.parametrize("kernel", [response, isochoric_response], ids=["plain", "isochoric"])
@pytest.mark.parametrize("energy", ENERGIES)
@pytest.mark.parametrize("model", MODELS)
def test_large_jm_recovers_the_neoclassical_energy(model, energy, kernel):
    """Jm -> inf: energy, stress, tangent and directors of models 1 and 2 to 1e-6 (Jm = 1e9
    runs the Gent code path; Jm = inf is the neo-classical kernel itself)."""
    rng = np.random.default_rng(11)
    F, n0 = strained(rng), helix("twisted")
    ref = kernel(F, n0, Material(**MODELS[model]))
    for jm in (1e9, math.inf):
        res = kernel(F, n0, gent(model, energy, jm))
        for a, b in ((res.W, ref.W), (res.P, ref.P), (res.C, ref.C)):
            assert np.abs(a - b).max() <= 1e-6 * np.abs(b).max()
        assert np.allclose(res.n, ref.n, atol=1e-9)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("alignment", ["polydomain", "twisted"])
def test_initial_modulus_does_not_depend_on_jm(alignment, model):
    """At F = I every Jm gives W = 3 mu/2, n = n0 and the same isochoric tangent (the Gent term
    adds only a volumetric ``I (x) I``); a small isochoric stretch gives the same stress."""
    n0 = helix(alignment)
    eps = 1e-4
    stretch = np.stack([np.eye(3), np.diag([1 + eps, 1 / math.sqrt(1 + eps),
                                           1 / math.sqrt(1 + eps)])])
    ref = isochoric_response(stretch, n0, Material(**MODELS[model]))
    for energy in ENERGIES:
        for jm in (0.5, 5.0, 50.0):
            res = isochoric_response(stretch, n0, gent(model, energy, jm))
            assert res.W[0] == pytest.approx(1.5 * 350.0, rel=1e-12)
            assert np.allclose(np.abs(np.einsum("ki,ki->k", res.n[0], n0)), 1.0, atol=1e-10)
            assert np.abs(res.C[0] - ref.C[0]).max() < 1e-10 * np.abs(ref.C[0]).max()
            assert np.abs(res.P[1] - ref.P[1]).max() < 2 * eps * np.abs(ref.P[1]).max()


@pytest.mark.parametrize("kernel", [response, isochoric_response], ids=["plain", "isochoric"])
@pytest.mark.parametrize("energy", ENERGIES)
@pytest.mark.parametrize("model", MODELS)
def test_stress_and_tangent_against_finite_differences(model, energy, kernel):
    """Jm just above the largest sample excess (Gent factor up to ~6): stress and consistent
    tangent (director relaxation + the rank-one Gent term) against central differences."""
    rng = np.random.default_rng(12)
    F, n0 = strained(rng), helix("twisted")
    jm = 1.2 * sample_excess(F, n0, Material(**MODELS[model]), kernel).max()
    mat = gent(model, energy, jm)
    ref = kernel(F, n0, mat)
    h = 1e-6
    P_fd = finite_differences(lambda G: kernel(G, n0, mat, n_prev=ref.n, tangent=False).W, F, h)
    C_fd = finite_differences(lambda G: kernel(G, n0, mat, n_prev=ref.n, tangent=False).P, F, h)
    assert np.abs(P_fd - ref.P).max() / np.abs(ref.P).max() < 1e-6
    assert np.abs(C_fd - ref.C).max() / np.abs(ref.C).max() < 1e-6
    assert np.allclose(ref.C, ref.C.transpose(0, 3, 4, 1, 2), atol=1e-9 * np.abs(ref.C).max())
    # the finite extensibility is felt: the response differs from the neo-classical one
    neo = kernel(F, n0, Material(**MODELS[model]))
    assert np.abs(ref.P - neo.P).max() > 0.1 * np.abs(neo.P).max()


@pytest.mark.parametrize("model", MODELS)
def test_director_is_the_neoclassical_one(model):
    """The log is monotone: the Gent directors are those of the energy it transforms."""
    rng = np.random.default_rng(13)
    F, n0 = strained(rng), helix("twisted")
    neo = response(F, n0, Material(**MODELS[model]), tangent=False)
    for energy in ENERGIES:
        res = response(F, n0, gent(model, energy, 40.0), tangent=False)
        assert np.allclose(res.n, neo.n, atol=1e-10)


def test_per_sample_equals_averaged_for_a_uniform_helix():
    """With all helix samples alike (no wobble) the shortcut is exact; with a spread of
    directors the per-sample energy is larger (Jensen: the log term is convex)."""
    rng = np.random.default_rng(14)
    F = strained(rng)
    n0 = np.tile([1.0, 0.0, 0.0], (8, 1))
    a = response(F, n0, gent("model1", "gent", 30.0))
    b = response(F, n0, gent("model1", "gent-averaged", 30.0))
    for x, y in ((a.W, b.W), (a.P, b.P), (a.C, b.C)):
        assert np.abs(x - y).max() < 1e-10 * np.abs(y).max()
    n0 = helix("polydomain")
    a = response(F, n0, gent("model1", "gent", 30.0), tangent=False)
    b = response(F, n0, gent("model1", "gent-averaged", 30.0), tangent=False)
    assert np.all(a.W >= b.W - 1e-9 * np.abs(b.W))


def test_outside_the_domain_is_a_clear_error_without_a_log():
    """x >= Jm raises GentDomainError (a ValueError, which the 3D solver's guard turns into a
    cut step) naming the limit; no log of a negative number is ever evaluated."""
    assert issubclass(GentDomainError, ValueError)
    F = np.diag([3.0, 1 / math.sqrt(3.0), 1 / math.sqrt(3.0)])[None]
    n0 = helix("circumferential")
    for energy in ENERGIES:
        with warnings.catch_warnings(), np.errstate(all="raise"):
            warnings.simplefilter("error")
            with pytest.raises(GentDomainError, match="jm = 1.2"):  # x = 1.25 here
                response(F, n0, gent("model1", energy, 1.2))
            with pytest.raises(GentDomainError):
                isochoric_response(F, n0, gent("model2", energy, 1.2), tangent=False)
            assert np.isfinite(response(F, n0, gent("model1", energy, 1.3)).W).all()


def test_reduced_models_treat_the_domain_limit_as_inadmissible():
    """A thick-wall state beyond the limit has infinite energy (the path followers reject it
    like a negative stretch) instead of an exception."""
    model = ThickWallModel(make_case("circumferential", energy="gent", jm=1.0))
    E, g, H = model.evaluate(np.array([3.0, 2.0, 0.0]), 100.0)
    assert E == math.inf and g is None and H is None
    assert np.isfinite(model.energy(model.q_ref, 0.0))


@pytest.mark.parametrize("kw,name", [(dict(energy="gent", jm=0.0), "jm"),
                                     (dict(energy="gent", jm=-3.0), "jm"),
                                     (dict(energy="gent", jm=math.nan), "jm"),
                                     (dict(energy="gent", jm="big"), "jm"),
                                     (dict(jm=5.0), "jm"),
                                     (dict(energy="ogden"), "energy")])
def test_bad_parameters(kw, name):
    with pytest.raises(ParameterError, match=name):
        Material(mu=350.0, **kw)


def test_make_case_needs_jm_for_gent():
    with pytest.raises(ParameterError, match="jm"):
        make_case("circumferential", energy="gent")
    m = make_case("circumferential", energy="gent", jm=4.0).material
    assert (m.energy, m.jm) == ("gent", 4.0)
    assert make_case("circumferential").material.jm == math.inf


@pytest.mark.parametrize("kinematics", ["membrane", "thickwall"])
def test_large_jm_thick_wall_sweep_is_model_1(kinematics):
    """A whole pressure sweep through the longitudinal snap: Jm = 1e9 gives model 1's states
    to 1e-6 (same jump, same levels)."""
    rows = []
    for kw in ({}, dict(energy="gent", jm=1e9)):
        case = make_case("longitudinal", pmax=80.0, dp=20.0, **kw)
        rows.append(pressure_sweep(make_model(case, kinematics),
                                   [0.0] + case.loading.pressures()))
    a, b = rows
    assert len(a.jumps) == len(b.jumps) == 1
    assert abs(a.jumps[0].p_critical - b.jumps[0].p_critical) < 1e-6
    for x, y in zip(a.states, b.states, strict=True):
        assert np.abs(x - y).max() < 1e-6


@pytest.mark.parametrize("model", [1, 2])
@pytest.mark.parametrize("kind", [MembraneModel, ThickWallModel], ids=["membrane", "thickwall"])
def test_circumferential_passes_200_kPa_without_a_limit_point(kind, model):
    """Model 1 balloons at 70-92 kPa, model 2 at 117-152 kPa; with Jm = 5 the circumferential
    fibre inflates smoothly to 200 kPa: no jump, every level stable, no pressure maximum on the
    equilibrium path (traced to 200 kPa)."""
    case = make_case("circumferential", model=model, energy="gent", jm=5.0, pmax=200.0)
    m = kind(case)
    sweep = pressure_sweep(m, [0.0] + case.loading.pressures())
    assert sweep.ballooning is None and not sweep.jumps
    assert sweep.rows[-1]["pressure_kPa"] == 200.0 and all(r["stable"] for r in sweep.rows)
    branch = continuation(m, 200.0, volume_stop=1e3)
    assert branch.message == "reached p_stop" and not branch.limit_points
    assert all(r["stable"] for r in branch.rows)
    neo = pressure_sweep(kind(make_case("circumferential", model=model, pmax=200.0)),
                         [0.0] + case.loading.pressures())
    assert neo.ballooning is not None  # the neo-classical balloon does not get there


def test_command_line_records_the_energy(tmp_path):
    """``--energy`` and ``--jm`` on the command line, in the run record; bad values exit 2."""
    out = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "demos" / "membrane.py"), "--alignment", "circumferential",
           "--energy", "gent", "--jm", "5", "--pmax", "40", "--no-paths", "--output", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
    assert done.returncode == 0, done.stderr
    material = json.loads((out / "summary.json").read_text())["case"]["material"]
    assert material["energy"] == "gent" and material["jm"] == 5.0
    for bad, name in ((["--energy", "gent"], "jm"), (["--jm", "5"], "jm"),
                      (["--energy", "gent", "--jm", "-1"], "jm")):
        done = subprocess.run(cmd[:4] + bad + ["--output", str(out)], capture_output=True,
                              text=True, cwd=ROOT, env=env)
        assert done.returncode == 2 and name in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1


@pytest.mark.dolfinx
def test_newton_beyond_the_limit_fails_with_its_reason_instead_of_raising():
    """Axisymmetric solves that meet the Gent limit (``Jm = 2``) return a failure whose
    one-line reason names it, never an exception: Newton's first update from rest at 200 kPa
    overshoots the limit; a start beyond it (a predicted state stretched 5x along the axis)
    fails at once and is restored without an error, although the restore cannot evaluate
    the material there either (the pressure tangent there is None). From rest the same
    problem then converges again."""
    pytest.importorskip("dolfinx")
    from mpi4py import MPI  # noqa: F401

    from clce_fem.fem import meridian
    from clce_fem.fem.axisymmetric import AxisymmetricProblem

    case = make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, ns=2, tip_load=False,
                     energy="gent", jm=2.0, pmax=10.0)
    prob = AxisymmetricProblem(case, meridian.build_mesh(case.geometry, "coarse"))
    V, dofs = prob.W.sub(0).collapse()
    stretched = np.zeros_like(prob.w.x.array)
    # u_Z = 4 Z: clamp-compatible, J = 5, x = 27/5^(2/3) - 3 about 6
    stretched[np.asarray(dofs).reshape(-1)[2::3]] = 4.0 * V.tabulate_dof_coordinates()[:, 1]
    for start, pressure in ((np.zeros_like(stretched), 200.0), (stretched, 10.0)):
        prob.w.x.array[:] = start
        prob.w.x.scatter_forward()
        ok, _, reason = prob.solve(pressure)
        assert not ok and reason == "DIVERGED_FUNCTION_NANORINF"
        assert prob.failure.startswith("GentDomainError: ") and "jm = 2" in prob.failure
        assert len(prob.failure.splitlines()) == 1
        assert np.array_equal(prob.w.x.array, start) and float(prob.pressure.value) == 0.0
    assert prob.pressure_tangent() is None
    prob.w.x.array[:] = 0.0
    prob.w.x.scatter_forward()
    ok, _, reason = prob.solve(10.0)
    assert ok, reason
