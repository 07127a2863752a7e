"""The Maxwell (equal-area) pressure: the construction on curves whose answer is known, its
refusals, and the thick-wall Gent tube, whose result is checked against an independent
quadrature of its traced pressure-volume path and against pressure control."""

import math

import numpy as np
import pytest

from clce_fem.model.params import make_case
from clce_fem.reduced.continuation import continuation
from clce_fem.reduced.equilibria import newton
from clce_fem.reduced.maxwell import VolumeControl, equal_area, maxwell_pressure
from clce_fem.reduced.thickwall import ThickWallModel

# a cubic P0 - k x + c x^3 (x = v - v0) is odd about its inflection (v0, P0): P_M = P0,
# v1,3 = v0 -+ sqrt(k/c), extrema P0 +- (2k/3) sqrt(k/(3c)) at v0 -+ sqrt(k/(3c))
P0, K, C, V0 = 120.0, 45.0, 7.0, 4.0


def cubic(v):
    x = v - V0
    return P0 - K * x + C * x**3


def cubic_work(a, b):
    """The exact integral of :func:`cubic` from ``a`` to ``b``."""
    def prim(v):
        x = v - V0
        return P0 * x - K * x**2 / 2 + C * x**4 / 4
    return prim(b) - prim(a)


def gent_tube(jm, **kw):
    """The neo-Hookean Gent tube of the command line's ``--r 1 --alpha 0 --mu 350 --energy
    gent --jm JM --no-tip-load``."""
    return make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, energy="gent", jm=float(jm),
                     tip_load=False, **kw)


@pytest.mark.parametrize("work", [None, cubic_work], ids=["quadrature", "exact-work"])
def test_cubic_has_its_inflection_pressure(work):
    """On an unevenly sampled cubic the construction finds the analytic Maxwell pressure, the
    coexisting volumes and both extrema, whether the area is integrated or given."""
    v = np.sort(np.r_[1.0, np.random.default_rng(3).uniform(1.0, 7.5, 60), 7.5])
    m = equal_area(cubic, v, work)
    s, s3 = math.sqrt(K / C), math.sqrt(K / (3 * C))
    assert m["pressure_kPa"] == pytest.approx(P0, rel=1e-12)
    assert m["v1"] == pytest.approx(V0 - s, rel=1e-10)
    assert m["v3"] == pytest.approx(V0 + s, rel=1e-10)
    assert m["p_max_kPa"] == pytest.approx(P0 + 2 * K / 3 * s3, rel=1e-12)
    assert m["p_min_kPa"] == pytest.approx(P0 - 2 * K / 3 * s3, rel=1e-12)
    assert m["v_max"] == pytest.approx(V0 - s3, rel=1e-6)
    assert m["v_min"] == pytest.approx(V0 + s3, rel=1e-6)


def test_lopsided_loop_balances_its_areas():
    """A curve that is not symmetric (a stiffening exponential added to the cubic): the areas
    above and below P_M, integrated exactly, cancel, and P_M lies on both branches."""
    def curve(v):
        return cubic(v) + 0.5 * math.exp(v - V0)

    m = equal_area(curve, np.linspace(1.0, 8.0, 200))
    v1, v3, pm = m["v1"], m["v3"], m["pressure_kPa"]
    area = cubic_work(v1, v3) + 0.5 * (math.exp(v3 - V0) - math.exp(v1 - V0)) - pm * (v3 - v1)
    assert abs(area) < 1e-10 * pm * (v3 - v1)
    assert curve(m["v1"]) == pytest.approx(m["pressure_kPa"], rel=1e-12)
    assert curve(m["v3"]) == pytest.approx(m["pressure_kPa"], rel=1e-12)
    assert m["p_min_kPa"] < m["pressure_kPa"] < m["p_max_kPa"]
    assert m["pressure_kPa"] != pytest.approx(curve(V0), rel=1e-3)  # not the inflection


@pytest.mark.parametrize("curve,v,match", [
    (lambda v: 10.0 * v, np.linspace(1.0, 5.0, 20), "no bulge"),
    (lambda v: 100.0 * v * math.exp(1.0 - v), np.linspace(0.1, 8.0, 50), "ballooning"),
    (cubic, np.linspace(1.0, V0 + 1.2 * math.sqrt(K / (3 * C)), 50), "trace it further"),
], ids=["monotonic", "falling", "short"])
def test_refuses_curves_without_a_maxwell_state(curve, v, match):
    """A monotonic curve (no bulge), one that falls to the end after its maximum (ballooning)
    and one traced too briefly past its minimum are errors that say so."""
    with pytest.raises(ValueError, match=match):
        equal_area(curve, v)


def test_gent_tube_maxwell_pressure_lies_inside_its_loop():
    """The thick-wall neo-Hookean Gent tube (Jm = 30, no tip load): P_M between the pressure
    minimum and the maximum (near the FE models' limit pressure), the coexisting states
    equilibria under pressure control at P_M, stable there, the bulged one wider; and the
    equal-area condition holds for the trapezoidal quadrature of a finely traced path."""
    case = gent_tube(30)
    m = maxwell_pressure(case)
    assert m["p_min_kPa"] < m["pressure_kPa"] < m["p_max_kPa"]
    assert m["p_max_kPa"] == pytest.approx(146.0, abs=2.0)
    assert 1.0 < m["v1"] < m["v_max"] < m["v_min"] < m["v3"]
    model = ThickWallModel(case)
    for phase in m["phases"]:
        q0 = np.array([phase["a"], phase["lam"], phase["tau"]])
        q, ok = newton(model, q0, m["pressure_kPa"])
        assert ok and np.allclose(q, q0, rtol=1e-8, atol=1e-12)
        assert np.linalg.eigvalsh(model.evaluate(q, m["pressure_kPa"])[2])[0] > 0
    assert m["phases"][1]["diameter_strain"] > 2 * m["phases"][0]["diameter_strain"]
    path = continuation(model, model.p_scale, volume_stop=1e3, ds_max=0.005, max_points=20000)
    v = np.array([r["volume_ratio"] for r in path.rows])
    dP = np.array([r["pressure_kPa"] for r in path.rows]) - m["pressure_kPa"]
    inside = (v > m["v1"]) & (v < m["v3"])
    trapezoid = float(np.sum(0.5 * (dP[1:] + dP[:-1]) * np.diff(v) * inside[1:] * inside[:-1]))
    total = float(np.sum(np.abs(dP[1:]) * np.diff(v) * inside[1:]))
    assert abs(trapezoid) < 2e-3 * total


def test_gent_tube_at_its_tip_load_and_the_neo_hookean_balloon():
    """With the clip's tip load the construction runs on the case's own path (the dead load
    lowers the loop); a neo-Hookean tube balloons without a stiffening branch: an error."""
    free, loaded = maxwell_pressure(gent_tube(30)), maxwell_pressure(
        make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, energy="gent", jm=30.0))
    assert loaded["p_min_kPa"] < loaded["pressure_kPa"] < loaded["p_max_kPa"]
    assert loaded["pressure_kPa"] != pytest.approx(free["pressure_kPa"], rel=1e-4)
    with pytest.raises(ValueError, match="ballooning"):
        maxwell_pressure(make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0,
                                   tip_load=False), volume_stop=50.0)


def test_volume_control_reproduces_the_traced_path():
    """Newton under volume control, started from the nearest traced state, lands on the
    traced states between samples: the pressure at a traced volume is its traced pressure."""
    model = ThickWallModel(gent_tube(30))
    path = continuation(model, 200.0, volume_stop=1e3)
    P = [r["pressure_kPa"] for r in path.rows]
    vc = VolumeControl(model, path.states[::2], P[::2])
    for k in range(1, len(P) - 1, 7):
        v = model.volume(path.states[k])[0] / vc.v_ref
        assert vc.pressure(v) == pytest.approx(P[k], rel=1e-7, abs=1e-7)
