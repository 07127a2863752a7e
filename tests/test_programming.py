"""Programming simulation: the re-referenced networks' kernel, the protocols, and the programmed
fibre in the thick-wall model and the 3D solver."""

import math

import numpy as np
import pytest

from clce_fem.model.material import isochoric_response
from clce_fem.model.network import Network, networks_response
from clce_fem.model.params import Material, ParameterError, make_case
from clce_fem.programming.protocol import Protocol
from clce_fem.programming.simulate import program
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.thickwall import ThickWallModel

MAT = Material(mu=350.0, r=5.5, alpha=0.05)


@pytest.mark.parametrize("kw, name", [
    ({"name": "anneal"}, "protocol"), ({"stretch": 0.0}, "stretch"),
    ({"stretch": math.nan}, "stretch"), ({"relaxed": 0.0}, "relaxed"),
    ({"relaxed": 1.5}, "relaxed"), ({"pressure": -1.0}, "pressure"),
    ({"twist_density": 99.0}, "twist_density"), ({"hand": "up"}, "hand"),
    ({"steps": 0}, "steps")])
def test_bad_protocol_is_rejected_by_name(kw, name):
    with pytest.raises(ParameterError, match=rf"^{name} = .*allowed"):
        Protocol(**kw)


def _random_state(rng, N=6, ns=4):
    F = np.eye(3) + 0.2 * rng.standard_normal((N, 3, 3))
    F /= np.cbrt(np.linalg.det(F))[:, None, None]
    n0 = rng.standard_normal((N, ns, 3))
    n0 /= np.linalg.norm(n0, axis=-1, keepdims=True)
    return F, n0


@pytest.mark.parametrize("isochoric", [False, True])
def test_networks_stress_and_tangent_are_the_derivatives(isochoric):
    """Two networks, one with a natural-state map A: P against central differences of W, C
    against central differences of P (chain rule through F A)."""
    rng = np.random.default_rng(3)
    F, n0 = _random_state(rng)
    _, n1 = _random_state(rng)
    A = np.eye(3) + 0.15 * rng.standard_normal((len(F), 3, 3))
    nets = [Network(0.7, n0), Network(0.3, n1, A)]
    res = networks_response(F, nets, MAT, isochoric=isochoric)
    h = 1e-6
    for i, j in ((0, 0), (1, 2), (2, 1)):
        dF = np.zeros((3, 3))
        dF[i, j] = h
        rp = networks_response(F + dF, nets, MAT, isochoric=isochoric)
        rm = networks_response(F - dF, nets, MAT, isochoric=isochoric)
        dW = (rp.W - rm.W) / (2 * h)
        assert np.allclose(dW, res.P[:, i, j], rtol=1e-6, atol=1e-6)
        dP = (rp.P - rm.P) / (2 * h)
        assert np.allclose(dP, res.C[:, :, :, i, j], rtol=1e-5, atol=1e-4)


def test_soft_programming_leaves_no_stress_and_rotates_the_director_exactly():
    """alpha = 0: F = l(n)^1/2 l(n0)^-1/2 is soft. The minimised director is the rotated n
    exactly, so re-referencing there (new n0 = n, stress free at F = I) and the old network at
    the programmed F both carry no stress, whatever fraction relaxes (the isochoric response:
    the stress of an incompressible soft state is a pure pressure, taken by the multiplier)."""
    mat = Material(mu=350.0, r=5.5, alpha=0.0)
    r = mat.r
    e_z = np.array([1.0, 0.0, 0.0])
    for psi in (0.3, 0.9, 1.4):
        n = np.array([math.cos(psi), math.sin(psi), 0.0])
        sqrt_l = r ** (-1 / 6) * (np.eye(3) + (math.sqrt(r) - 1) * np.outer(n, n))
        inv_sqrt_l0 = r ** (1 / 6) * (np.eye(3) + (1 / math.sqrt(r) - 1) * np.outer(e_z, e_z))
        F = (sqrt_l @ inv_sqrt_l0)[None]
        res = isochoric_response(F, e_z[None, None], mat)
        got = res.n[0, 0] * np.sign(res.n[0, 0] @ n)
        assert np.allclose(got, n, atol=1e-10)
        assert res.W[0] == pytest.approx(1.5 * mat.mu, rel=1e-12)
        assert np.abs(res.P).max() < 1e-9 * mat.mu
        for f in (1.0, 0.5):  # re-referenced at F: new network n0 = n, old one mapped by F
            nets = [Network(f, res.n)] + ([Network(1 - f, e_z[None, None], F)] if f < 1 else [])
            again = networks_response(np.eye(3)[None], nets, mat, isochoric=True)
            assert np.abs(again.P).max() < 1e-9 * mat.mu
            assert again.W[0] == pytest.approx(1.5 * mat.mu, rel=1e-12)


def test_reprogramming_an_unloaded_fibre_changes_nothing():
    """stretch = 1: the programmed state is the reference, the new n0 the old one, and the
    programmed thick-wall model has the source's energy and gradient everywhere."""
    source = make_case("longitudinal", tip_load=False)
    for relaxed in (1.0, 0.5):
        prog = program(Protocol("stretch", stretch=1.0, relaxed=relaxed, steps=2), source)
        base = ThickWallModel(source)
        assert np.allclose(prog.q_prog, base.q_ref, atol=1e-12)
        assert np.allclose(prog.q_rel, base.q_ref, atol=1e-12)
        n = prog.programmed_directors(base.R)
        assert np.allclose(n, base.n0[None], atol=1e-12)
        model = prog.model(source)
        for q in ([0.55, 0.9, 0.05], [0.6, 1.1, -0.1]):
            assert model.energy(np.array(q), 20.0) == pytest.approx(base.energy(np.array(q),
                                                                                20.0), rel=1e-12)
            assert np.allclose(model.gradient(np.array(q), 20.0),
                               base.gradient(np.array(q), 20.0), rtol=1e-9, atol=1e-9)


def test_stretching_orders_the_polydomain_along_the_axis():
    """The polydomain's in-plane samples (order parameter 1/4 exactly) turn towards the axis:
    the order rises with the stretch, the bias stays on the axis, no radial component."""
    stats = [program(Protocol("stretch", stretch=s)).statistics() for s in (1.0, 1.5, 2.0)]
    assert stats[0]["order_parameter"] == pytest.approx(0.25, abs=1e-9)
    assert stats[0]["order_parameter"] < stats[1]["order_parameter"] < \
        stats[2]["order_parameter"] < 1
    assert stats[1]["delta_equivalent_rad"] > stats[2]["delta_equivalent_rad"]
    for s in stats[1:]:
        assert abs(s["bias_deg"]) < 0.1
        assert s["max_radial_component"] < 1e-12


def test_stretch_twist_bias_follows_the_outer_material_helix():
    """The bias angle grows through the wall towards the outer surface, mirrors with the hand,
    and on the outer surface is within 1 deg of atan(Rout tau0) of the programmed tube (the
    samples follow the sheared material lines there)."""
    right = program(Protocol("stretch-twist", twist_density=18.0))
    left = program(Protocol("stretch-twist", twist_density=18.0, hand="left"))
    sr, sl = right.statistics(), left.statistics()
    assert 0 < sr["bias_inner_deg"] < sr["bias_deg"] < sr["bias_outer_deg"] < 45
    assert sl["bias_deg"] == pytest.approx(-sr["bias_deg"], abs=1e-6)
    rout = right.programmed_geometry().rout
    assert sr["bias_outer_deg"] == pytest.approx(
        math.degrees(math.atan(rout * math.radians(18.0))), abs=1.0)


def test_inflate_protocol_programs_at_the_length_minimum_and_turns_to_hoop():
    prog = program(Protocol("inflate"))
    lams = [h["lam"] for h in prog.history]
    assert prog.q_prog[1] == pytest.approx(min(lams))
    assert prog.q_prog[1] < 0.9  # the longitudinal fibre contracted
    assert abs(prog.statistics()["bias_deg"]) > 80  # hoop directors
    with pytest.raises(ParameterError, match="^pressure = 500"):
        program(Protocol("inflate", pressure=500.0))


def test_partial_relaxation_springs_back_part_of_the_way():
    """relaxed < 1: the free tube recovers part of the stretch, more when less relaxes; the
    released state is an equilibrium (zero gradient) of the programmed model."""
    L = {}
    for f in (1.0, 0.8, 0.5):
        prog = program(Protocol("stretch", relaxed=f))
        L[f] = prog.released_geometry().length
        if f < 1:
            model = prog._programmed_model()
            g = model.gradient(prog.q_rel, 0.0) * model.q_scale
            assert np.linalg.norm(g) < 1e-6 * model.e_scale
    L0 = make_case("polydomain").geometry.length
    assert L[1.0] == pytest.approx(2 * L0)
    assert L0 < L[0.5] < L[0.8] < L[1.0]


@pytest.mark.dolfinx
def test_programmed_fibre_in_3d():
    """The 3D solver with the re-referenced networks: (1) an unprogrammed fibre given as two
    half networks has the plain fibre's residual at a random state; (2) the programmed
    (stretched, 80% relaxed) fibre at 5 kPa matches its thick-wall model at mid-length with
    the coarse-mesh tolerances of tests/test_solver.py."""
    pytest.importorskip("dolfinx")
    from clce_fem.fem import gmshmesh as geo
    from clce_fem.fem.fibre import FibreProblem, SolverOptions
    from clce_fem.reduced.core import IMPERFECTION_RAD
    from clce_fem.solvers.inflation import Inflation, StepControl

    source = make_case("longitudinal", tip_load=False, pmax=5.0, dp=5.0)
    same = program(Protocol("stretch", stretch=1.0, relaxed=0.5, steps=1), source)
    fibre = geo.build_mesh(source.geometry, "coarse")
    # the programmed directors carry the thick-wall source's imperfection
    plain = FibreProblem(source, fibre, SolverOptions(imperfection=IMPERFECTION_RAD))
    nets = FibreProblem(source, fibre, networks=same.networks_3d)
    assert len(nets.networks) == 2 and nets.networks[1].A is not None
    rng = np.random.default_rng(0)
    x = plain.x.copy()
    x.array[:] = 1e-3 * rng.standard_normal(x.array.size)
    for bc in plain.bcs:
        bc.set(x.array, alpha=0.0)
    b1, b2 = plain.b.copy(), nets.b.copy()
    plain._residual(None, x, b1)
    nets._residual(None, x, b2)
    assert (b1 - b2).norm() < 1e-9 * b1.norm()

    prog = program(Protocol("stretch", relaxed=0.8))
    case = prog.case(pmax=5.0, dp=5.0)
    prob = FibreProblem(case, geo.build_mesh(case.geometry, "coarse"), networks=prog.networks_3d)
    result = Inflation(prob, None, StepControl(stability=False), progress=None).run()
    assert result.status == "completed"
    got = result.rows[-1]
    ref = pressure_sweep(prog.model(case), [0.0, 5.0]).rows[-1]
    for key in ("length_strain", "diameter_strain"):
        assert abs(got[key] - ref[key]) <= 0.15 * abs(ref[key]) + 1e-3, key
    assert got["wavelength_nm"] == pytest.approx(ref["wavelength_nm"], rel=2e-3)
