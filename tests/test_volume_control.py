"""Volume control and landing by following the path (:mod:`clce_fem.solvers.volume`,
:mod:`clce_fem.solvers.landing`): on a stable branch volume control finds the pressure-controlled
states; through the snap of a short neo-Hookean Gent tube the path lands where the damped flow
lands and where the thick-wall model jumps to; a landing interrupted half-way resumes to the
same result; the whole run can be volume-controlled."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from clce_fem.fem import meridian  # noqa: E402
from clce_fem.fem.axisymmetric import AxisymmetricProblem  # noqa: E402
from clce_fem.model.params import make_case  # noqa: E402
from clce_fem.reduced.paths import pressure_sweep  # noqa: E402
from clce_fem.reduced.thickwall import ThickWallModel  # noqa: E402
from clce_fem.solvers.inflation import Inflation, StepControl  # noqa: E402
from clce_fem.solvers.volume import Constraint, VolumeControl  # noqa: E402

#: A short neo-Hookean Gent tube (no tip load): its pressure maximum near 146 kPa, landing on
#: the far branch of its loop.
GENT = dict(r=1.0, alpha=0.0, mu=350.0, energy="gent", jm=30.0, tip_load=False, length=12.0)


@pytest.fixture(scope="module")
def gent():
    case = make_case("longitudinal", pmax=160.0, dp=20.0, **GENT)
    return case, meridian.build_mesh(case.geometry, "coarse")


def _run(case, fibre, snap: str, **kw):
    problem = AxisymmetricProblem(case, fibre)
    control = StepControl(snap=snap, stability=True, stable_steps=True, **kw)
    result = Inflation(problem, None, control, progress=None).run()
    return problem, result


def test_volume_control_finds_the_pressure_controlled_state():
    """At the volume of the pressure-controlled equilibrium at 40 kPa, volume control from rest
    finds that state, its multiplier the pressure, to solver tolerance; and back."""
    case = make_case("twisted", pmax=40.0, tip_load=False)
    fibre = meridian.build_mesh(case.geometry, "coarse")
    by_pressure = AxisymmetricProblem(case, fibre)
    for p in (20.0, 40.0):
        assert by_pressure.solve(p)[0]
        by_pressure.commit()
    V = by_pressure.volume()
    by_volume = AxisymmetricProblem(case, fibre)
    vc = VolumeControl(by_volume)
    for v in (0.5 * (by_volume.volume() + V), V):
        ok, its, reason = vc.solve(Constraint.volume(v))
        assert ok, reason
        by_volume.commit()
    assert float(by_volume.pressure.value) == pytest.approx(40.0, rel=1e-9)
    scale = np.abs(by_pressure.w.x.array).max()
    assert np.abs(by_volume.w.x.array - by_pressure.w.x.array).max() < 1e-7 * scale
    assert vc.dV_dP > 0  # a rising branch: stable under both controls
    assert vc.negative_modes(0) == 0


def test_path_lands_where_the_flow_lands_and_the_thick_wall_jumps(gent):
    """Past the Gent tube's pressure maximum the volume path comes back up at the maximum on
    the inflated branch (method "path"); it and the damped flow's run continue to the same
    equilibrium at 160 kPa. The landing's mid-length outer and inner diameters are the
    thick-wall model's state at that pressure, within 0.5%."""
    case, fibre = gent
    path_pb, path = _run(case, fibre, "path")
    flow_pb, flow = _run(case, fibre, "relax")
    assert path.status == flow.status == "completed"
    (jp,), (jf,) = path.jumps, flow.jumps
    assert jp["method"] == "path" and jf["method"] == "flow"
    assert jp["to_pressure_kPa"] == pytest.approx(jp["pressure_kPa"], rel=1e-12)
    assert jp["residual_mN"] < 1e-6 and jp["valley_kPa"] < jp["pressure_kPa"]
    # the same final equilibrium, to solver tolerance
    scale = np.abs(flow_pb.w.x.array).max()
    assert np.abs(path_pb.w.x.array - flow_pb.w.x.array).max() < 1e-6 * scale
    # the landing against the thick wall at the same pressure: past its jump
    to = jp["to"]
    P = to["pressure_kPa"]
    sweep = pressure_sweep(ThickWallModel(case), [0.0, 100.0, 140.0, P])
    assert sweep.jumps, "the thick-wall model snaps below the landing pressure"
    ref = sweep.rows[-1]
    for key in ("diameter_strain", "inner_diameter_strain"):  # at mid-length: the far field
        assert abs((1 + to[key]) / (1 + ref[key]) - 1) < 5e-3, (key, to[key], ref[key])


def test_a_landing_interrupted_half_way_resumes_to_the_same_result(gent, tmp_path):
    """Stopped at the third state of the volume path and resumed from the checkpoint, the run
    lands on the same state and ends with the same table as the run without a stop."""
    case, fibre = gent
    _, whole = _run(case, fibre, "path")
    seen = []

    def stop_on_the_path(row):
        seen.append(row["path"])
        if seen.count("volume") == 3:
            raise KeyboardInterrupt("test")

    control = StepControl(snap="path", stable_steps=True)
    first = Inflation(AxisymmetricProblem(case, fibre), tmp_path, control, progress=None,
                      observers=(stop_on_the_path,)).run()
    assert first.status.startswith("interrupted")
    messages: list[str] = []
    resumed = Inflation(AxisymmetricProblem(case, fibre), tmp_path, control,
                        progress=messages.append, resume=True).run()
    assert resumed.status == "completed"
    assert any("resumed from the checkpoint" in m for m in messages)
    assert len(resumed.rows) == len(whole.rows)  # the interrupted state solved again
    a, b = resumed.jumps[0], whole.jumps[0]
    assert a["method"] == "path" and a["pressure_kPa"] == pytest.approx(b["pressure_kPa"])
    for key in ("length_strain", "diameter_strain", "pressure_kPa"):
        assert resumed.rows[-1][key] == pytest.approx(whole.rows[-1][key], rel=1e-8, abs=1e-10)


def test_a_volume_controlled_run_goes_through_the_snap_without_a_jump(gent):
    """control="volume": one path from rest through the maximum and the loop to the last
    pressure; no jump, the pressure falls and rises again along it, and the volume grows."""
    case, fibre = gent
    _, result = _run(case, fibre, "path", control="volume")
    assert result.status == "completed" and not result.jumps
    rows = [r for r in result.rows if r["path"] == "volume-control"]
    P = np.array([r["pressure_kPa"] for r in rows])
    V = np.array([r["volume_mm3"] for r in rows])
    assert np.all(np.diff(V) > 0)
    peak = int(np.argmax(np.diff(P) < 0))  # the first maximum
    assert peak > 0 and P[peak:].min() < P[peak] - 2.0  # the loop: down, then up to the end
    assert rows[-1]["pressure_kPa"] == pytest.approx(160.0)


def test_volume_control_in_3d_finds_the_pressure_controlled_state():
    """The same solver on the 3D problem (its residual, Jacobian and volume form): at the
    volume of the equilibrium at 2 kPa, the pressure-controlled state and its pressure."""
    from clce_fem.fem import gmshmesh
    from clce_fem.fem.fibre import FibreProblem

    case = make_case("circumferential", pmax=2.0, dp=2.0, tip_load=False)
    fibre = gmshmesh.build_mesh(case.geometry, "coarse")
    by_pressure = FibreProblem(case, fibre)
    assert by_pressure.solve(2.0)[0]
    by_volume = FibreProblem(case, fibre)
    ok, its, reason = VolumeControl(by_volume).solve(Constraint.volume(by_pressure.volume()))
    assert ok, reason
    assert float(by_volume.pressure.value) == pytest.approx(2.0, rel=1e-8)
    scale = np.abs(by_pressure.w.x.array).max()
    assert np.abs(by_volume.w.x.array - by_pressure.w.x.array).max() < 1e-6 * scale
