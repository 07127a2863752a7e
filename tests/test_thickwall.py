"""The thick-wall semi-inverse model: derivatives, Rivlin's exact solution, the thin-wall limit,
quadrature convergence and the equilibrium API."""

import math

import numpy as np
import pytest
from scipy import integrate, optimize

from clce_fem.model.params import Material, make_case
from clce_fem.reduced.continuation import continuation
from clce_fem.reduced.membrane import MembraneModel
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.thickwall import ThickWallModel, equilibrium


@pytest.mark.parametrize("kind,q", [(MembraneModel, [0.8, 1.4, 0.2]),
                                    (ThickWallModel, [0.7, 0.8, 0.3])], ids=["membrane",
                                                                             "thickwall"])
@pytest.mark.parametrize("model", [1, 2])
def test_gradient_and_hessian_against_finite_differences(kind, q, model):
    """Both reduced models: exact gradient and Hessian in the unknowns against FD."""
    m = kind(make_case("twisted", model=model))
    q, P, h = np.array(q), 50.0, 1e-6
    _, g, H = m.evaluate(q, P)
    E = np.eye(3)
    g_fd = np.array([(m.energy(q + h * e, P) - m.energy(q - h * e, P)) / (2 * h) for e in E])
    H_fd = np.array([(m.gradient(q + h * e, P) - m.gradient(q - h * e, P)) / (2 * h) for e in E])
    assert np.abs(g - g_fd).max() < 1e-7 * np.abs(g).max()
    assert np.abs(H - H_fd).max() < 1e-5 * np.abs(H).max()


def rivlin_closed_tube(mu, rin, rout, P, f):
    """Rivlin's inflation + extension of a closed neo-Hookean thick tube, from the equilibrium
    equations (not from an energy): radial balance d(s_rr)/dr = (s_tt - s_rr)/r with
    s_rr(a) = -P, s_rr(b) = 0, and the axial balance 2 pi int s_zz r dr = pi a^2 P + f."""

    def stretches(r, a, lam):
        R = math.sqrt(rin**2 + lam * (r**2 - a**2))
        return r / R, R / (lam * r)  # hoop, radial

    def hoop_minus_radial(r, a, lam):
        lt, lr = stretches(r, a, lam)
        return mu * (lt**2 - lr**2) / r

    def equations(v):
        a, lam = v
        b = math.sqrt(a**2 + (rout**2 - rin**2) / lam)
        opts = dict(epsabs=1e-13, epsrel=1e-13, limit=200)
        radial = integrate.quad(hoop_minus_radial, a, b, args=(a, lam), **opts)[0] - P

        def s_zz_r(r):
            s_rr = -P + integrate.quad(hoop_minus_radial, a, r, args=(a, lam), **opts)[0]
            lr = stretches(r, a, lam)[1]
            return (s_rr + mu * (lam**2 - lr**2)) * r

        axial = 2 * math.pi * integrate.quad(s_zz_r, a, b, **opts)[0] - math.pi * a**2 * P - f
        return [radial / mu, axial / (mu * rin**2)]

    sol = optimize.root(equations, [rin * 1.1, 1.05], method="hybr", tol=1e-13)
    assert np.abs(equations(sol.x)).max() < 1e-11, sol.message
    return sol.x


@pytest.mark.parametrize("P", [30.0, 90.0])
def test_neo_hookean_limit_is_rivlin(P):
    """r = 1, alpha = 0: the thick-wall model equals Rivlin's exact solution to 1e-6."""
    case = make_case("longitudinal", r=1.0, alpha=0.0)
    g, mat = case.geometry, case.material
    assert mat == Material(mu=350.0, r=1.0, alpha=0.0)
    a_ref, lam_ref = rivlin_closed_tube(mat.mu, g.rin, g.rout, P, case.loading.tip_load)
    state = equilibrium(case, P, n_quad=16)
    assert abs(state["a"] - a_ref) < 1e-6 * g.rin
    assert abs(state["lam"] - lam_ref) < 1e-6
    assert abs(state["tau"]) < 1e-9  # an isotropic tube does not twist
    assert state["stable"]


def test_thin_wall_limit_is_the_membrane():
    """As wall/radius -> 0 at a fixed membrane load P R/h, the thick-wall strains and twist
    tend to the membrane's; the error falls at least linearly in wall/radius."""
    walls = np.array([0.02, 0.04, 0.08, 0.16])
    errors = []
    for eps in walls:
        case = make_case("twisted", rin=1 - eps / 2, rout=1 + eps / 2, length=10.0,
                         tip_load=False)
        levels = list(np.linspace(0.0, 60.0 * eps, 5))
        a = pressure_sweep(MembraneModel(case), levels).rows[-1]
        b = pressure_sweep(ThickWallModel(case), levels).rows[-1]
        errors.append(max(abs(a["length_strain"] - b["length_strain"]),
                          abs(a["diameter_strain"] - b["diameter_strain"]),
                          abs(a["twist_deg"] - b["twist_deg"]) / abs(a["twist_deg"])))
    rate = np.polyfit(np.log(walls), np.log(errors), 1)[0]
    assert rate > 0.9, (rate, errors)
    assert errors[0] < 0.05


def test_quadrature_convergence():
    """Gauss-Legendre through the wall: the state at a given pressure converges fast in
    ``n_quad`` (the default 8 is within 1e-5 of 32 points before the snap)."""
    case = make_case("twisted", pmax=40.0)
    ref = equilibrium(case, 40.0, n_quad=32)
    diffs = [max(abs(equilibrium(case, 40.0, n_quad=n)[k] - ref[k])
                 for k in ("length_strain", "diameter_strain", "twist_deg"))
             for n in (2, 4, 8)]
    assert diffs[2] < 1e-5 and diffs[2] < diffs[0]


def test_equilibrium_low_pressure_is_small_and_stable():
    state = equilibrium(make_case("circumferential"), 10.0)
    assert state["stable"] and state["pressure_kPa"] == pytest.approx(10.0)
    assert 0 < state["diameter_strain"] < 0.05 and abs(state["length_strain"]) < 0.05
    # the colour comes from the outer-surface radial stretch
    assert state["wavelength_nm"] == pytest.approx(611.0 * state["outer_radial_stretch"])


def test_continuation_finds_the_snap_pressure():
    """The limit point of the equilibrium path is where pressure control loses the branch."""
    model = ThickWallModel(make_case("longitudinal"))
    sweep = pressure_sweep(model, [0.0, 20.0, 40.0, 60.0])
    branch = continuation(model, 70.0)
    maxima = [lp["pressure_kPa"] for lp in branch.limit_points if lp["kind"] == "max"]
    assert sweep.jumps and maxima
    assert abs(maxima[0] - sweep.jumps[0].p_critical) < 0.1
    assert any(not r["stable"] for r in branch.rows)
