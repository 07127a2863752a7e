"""Fast versions of the validation (``validation/v_*.py``): Rivlin's exact solution
against the thick-wall model and against itself, the helpers, the thin-wall rate, one coarse 3D
inflation against the exact solution with the work-energy balance, and the report built from
cached tables. The long versions are ``@pytest.mark.slow`` or ``python -m validation.run_all``.
"""

import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

from clce_fem.model.params import make_case  # noqa: E402
from clce_fem.reduced.rivlin import Tube  # noqa: E402
from clce_fem.reduced.thickwall import equilibrium  # noqa: E402
from validation import vimport, vlib, vrun  # noqa: E402

TUBE = Tube(0.5, 0.85, 350.0)


@pytest.fixture
def figures(tmp_path, monkeypatch):
    """Point the validation tables and figures at a temporary directory."""
    fig = tmp_path / "figures"
    monkeypatch.setattr(vlib, "FIG", fig)
    return fig


@pytest.mark.parametrize("fraction,tip", [(0.2, 0.0), (0.6, 0.0), (0.9, 0.0), (0.5, 5.886)])
def test_rivlin_matches_thick_wall_model(fraction, tip):
    """Two independent derivations (closed-form equilibrium integrals vs numerical energy
    minimisation) of the neo-Hookean closed tube agree to 1e-8."""
    _, p_lim = TUBE.limit_point(tip)
    P = fraction * p_lim
    ex = TUBE.state(P, tip)
    case = make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, ns=2, tip_load=tip or False,
                     pmax=P, dp=P / 4)
    tw = equilibrium(case, P)
    assert tw["lam"] == pytest.approx(ex["lam"], rel=1e-8)
    assert tw["a"] == pytest.approx(ex["a"], rel=1e-8)
    assert tw["diameter_strain"] == pytest.approx(ex["diameter_strain"], rel=1e-7)


def test_rivlin_closed_forms_and_limit_point():
    """The closed-form integrals against Gauss quadrature of the equilibrium integrands, the
    limit point is a pressure maximum, and int P dV equals the stored energy."""
    a, lam = 0.7, 1.05
    b = TUBE.outer_radius(a, lam)
    x, w = np.polynomial.legendre.leggauss(60)
    r = a + 0.5 * (b - a) * (x + 1)
    R = np.sqrt(TUBE.A**2 + lam * (r**2 - a**2))
    lt2, lr2 = (r / R) ** 2, (R / (lam * r)) ** 2
    P = TUBE.mu * np.sum(w * (lt2 - lr2) / r) * 0.5 * (b - a)
    N = math.pi * TUBE.mu * np.sum(w * (2 * lam**2 - lt2 - lr2) * r) * 0.5 * (b - a)
    assert TUBE.pressure(a, lam) == pytest.approx(P, rel=1e-12)
    assert TUBE.reduced_axial_force(a, lam) == pytest.approx(N, rel=1e-12)
    a_lim, p_lim = TUBE.limit_point()
    for da in (-1e-3, 1e-3):
        assert TUBE.path_pressure(a_lim + da) < p_lim
    Ps = np.linspace(0.0, 0.9 * p_lim, 200)
    V = [TUBE.state(p)["volume_per_length"] for p in Ps]
    trap, cubic = vlib.work_integral(Ps, V)
    E = TUBE.state(Ps[-1])["energy_per_length"]
    assert cubic == pytest.approx(E, rel=1e-5)
    assert trap == pytest.approx(E, rel=1e-3)


def test_helpers():
    h = np.array([0.2, 0.1, 0.05])
    assert vlib.fit_rate(h, 3 * h**2) == pytest.approx(2.0)
    assert vlib.long_length("circumferential") == 30.0
    assert vlib.long_length("longitudinal") == 18.0
    assert "| a |" in vlib.md_table(["a"], [[1]])


@pytest.mark.dolfinx
def test_pressure_at_inverts_the_thick_wall_branch(figures):
    """The pressure that reaches a given diameter strain or twist density on the cached
    thick-wall branch, up to where the quantity stops rising (NaN beyond, and past a jump)."""
    from validation import v_thickwall

    length = v_thickwall.long_case("longitudinal").geometry.length
    tau = [0.0, 0.01, 0.03, 0.02, 0.05]  # rad/mm: stops rising after 2 kPa
    rows = [{"pressure_kPa": float(p), "diameter_strain": 0.01 * p,
             "twist_deg": -math.degrees(t * length), "jumped_before": int(p == 4)}
            for p, t in enumerate(tau)]
    vlib.write_table("thickwall_longitudinal_sweep", rows)
    at_d = v_thickwall.pressure_at("longitudinal", "diameter")
    assert at_d(0.025) == pytest.approx(2.5)
    assert math.isnan(at_d(0.035))  # beyond the jump before 4 kPa
    at_tau = v_thickwall.pressure_at("longitudinal", "twist")
    assert at_tau(0.02) == pytest.approx(1.5)
    assert math.isnan(at_tau(0.04))


@pytest.mark.parametrize("script,args,needle", [
    ("v_thickwall", ["--pmax", "1"], "--pmax 1 is out of range"),
    ("v_thickwall", ["--cases", "twisted"], "--cases twisted: unknown"),
    ("v_penalty", ["--rivlin-kappas", "-5"], "allowed >= 0"),
    ("v_penalty", ["--rivlin-kappas", "a"], "expected numbers")])
@pytest.mark.dolfinx
def test_validation_scripts_reject_bad_input(figures, capsys, script, args, needle):
    """A bad option ends with argparse's one-line error naming it, before anything runs."""
    import importlib

    mod = importlib.import_module(f"validation.{script}")
    with pytest.raises(SystemExit) as exc:
        mod.main(args)
    assert exc.value.code == 2 and needle in capsys.readouterr().err


def test_membrane_limit_rate(figures):
    """The membrane model's error against the thick-wall model falls like t/R."""
    from validation import v_membrane_limit

    rows = v_membrane_limit.reduced_rows()
    w = [r["w"] for r in rows]
    assert vlib.fit_rate(w, [r["err_dD_outer"] for r in rows]) == pytest.approx(1.0, abs=0.15)
    assert rows[-1]["err_dD_outer"] < 5e-3


@pytest.mark.dolfinx
def test_coarse_3d_tube_matches_rivlin_and_conserves_energy(figures):
    """Coarse mesh, 0.25 and 0.5 of the limit pressure: mid-length outer radius, far-field
    stretch and thickness within 1% of the exact solution, the work of the pressure equal to
    the stored energy up to the quadrature error of the same two-interval rule applied to the
    exact solution, and the report section from the cached table."""
    pytest.importorskip("dolfinx")
    from validation import v_rivlin

    tube = v_rivlin.exact_tube()
    _, p_lim = tube.limit_point()
    case = v_rivlin.tube_case(0.5 * p_lim, 0.25 * p_lim)
    run = vrun.run_3d("rivlin_coarse_quick", case, "coarse", progress=None,
                      extra={"h_mm": case.geometry.wall / 2, "level": "coarse"})
    assert run.status == "completed"
    cmp = v_rivlin.compare(run.rows, tube)
    for row in cmp:
        assert row["err_b"] < 1e-2 and row["err_lam"] < 1e-2 and row["err_t"] < 1e-2
    wc = v_rivlin.work_check(run.rows)
    ex = v_rivlin.exact_work_check([r["pressure_kPa"] for r in run.rows], tube)
    assert abs(wc["mismatch_pchip"] - ex["mismatch_pchip"]) < 2e-3
    assert abs(wc["mismatch_trapezoid"] - ex["mismatch_trapezoid"]) < 2e-3
    text = v_rivlin.report(quick=True)
    assert "coarse" in text and (figures / "v_rivlin.png").exists()


@pytest.mark.dolfinx
def test_report_builds_without_tables(figures):
    """Every section renders (saying which command makes it) when nothing is cached."""
    from validation import report

    text = report.build(quick=True)
    for k in (1, 2, 3, 5, 6, 7):
        assert f"## {k}." in text


@pytest.mark.slow
@pytest.mark.dolfinx
def test_long_circumferential_tube_matches_thick_wall(figures):
    """Long circumferential tube, coarse mesh, 10 kPa: 3D far field within 2% of the thick-wall
    model (b, t, lam)."""
    from validation import v_thickwall

    v_thickwall.run(["circumferential"], None, quick=True, reuse=False)
    rows = vlib.read_table("thickwall_circumferential_coarse_quick")
    case = v_thickwall.long_case("circumferential", v_thickwall.quick_pressures("circumferential"))
    ref = v_thickwall.reference("circumferential", quick=True)
    for r in v_thickwall.compare(rows, ref, case):
        assert r["err_b"] < 2e-2 and r["err_t"] < 2e-2 and r["err_lam"] < 2e-2


@pytest.mark.slow
@pytest.mark.dolfinx
def test_penalty_long_tube_keeps_volume_and_agrees(figures):
    """v_penalty.py --quick: the long circumferential tube at 10 kPa with kappa = 100 mu holds
    |J - 1| within 1e-3 in its middle third, stays within 2% of the thick-wall model and within
    1% of the run without the penalty (no locking); the section and its target row build."""
    from validation import v_penalty, v_thickwall

    v_thickwall.run(["circumferential"], None, quick=True, reuse=False)
    v_penalty.run(["circumferential"], ["coarse"], quick=True, reuse=False)
    s = v_penalty.summary("circumferential", "coarse", quick=True)
    assert s is not None and s["J_mid_k"] <= 1e-3 < s["J_mid_0"]
    assert max(s["err_b_k"], s["err_t_k"], s["err_lam_k"]) < 2e-2
    assert abs(s["dD_k"] - s["dD_0"]) < 1e-2 * s["dD_0"]
    assert "4b." in v_penalty.report(quick=True)
    assert v_penalty.targets(quick=True)[0]["ok"]


def _fake_run(path: Path, case, rows: list[dict], jumps: list[dict], **solver) -> Path:
    """A run folder as ``demos/inflate.py`` writes it (only what :func:`vlib.import_run` reads)."""
    import json

    from clce_fem.fem.fibre import SolverOptions
    from clce_fem.output.tables import write_csv

    path.mkdir(parents=True)
    meta = {"case": case.to_dict(), "solver": {**vars(SolverOptions()), **solver},
            "mesh_level": "coarse", "mesh": {"cells": 10, "dofs": 20}, "mpi_ranks": 1,
            "status": "completed", "timings": {"total_s": 12.0}, "jumps": jumps}
    (path / "run.json").write_text(json.dumps(meta))
    (path / "run.toml").write_text('alignment = "longitudinal"\n')
    write_csv(path / "results.csv", rows)
    return path


def test_import_run_checks_the_case_and_keeps_the_pressure_controlled_path(figures, tmp_path):
    """A demo run is adopted only if it is the sample's case, mesh and solver options; the
    arc-length states past a pressure maximum are dropped and the landing row is marked."""
    pytest.importorskip("dolfinx")
    from validation import v_samples

    case = v_samples.sample_case("longitudinal")
    state = {"length_strain": 0.0, "diameter_strain": 0.1, "twist_deg": 0.0,
             "wavelength_nm": 630.0, "newton_its": 3}
    rows = [dict(state, pressure_kPa=p, path=path, twist_deg=t)
            for p, path, t in ((0.0, "pressure", 0.0), (52.0, "arc-length", -400.0),
                               (51.0, "arc-length", -390.0), (52.5, "relaxation", -120.0),
                               (53.0, "relaxation", -119.0))]
    jumps = [{"snap": True, "from": rows[1], "to": rows[3]},
             {"snap": False, "from": rows[3], "to": rows[4]}]
    good = _fake_run(tmp_path / "good", case, rows, jumps)
    run = vimport.import_run("samples_longitudinal", good, case, "coarse")
    assert [r["pressure_kPa"] for r in run.rows] == [0.0, 52.0, 52.5, 53.0]
    assert [r.get("jumped_before") for r in run.rows] == [None, None, 1, None]
    assert vlib.read_table("samples_longitudinal")[2]["jumped_before"] == 1
    assert "v_samples_longitudinal.toml" in vlib.run_log()["samples_longitudinal"]["command"]
    assert "landing state" in v_samples._jump_line("longitudinal", run.rows)
    bad = _fake_run(tmp_path / "bad", case, rows, jumps, imperfection=1e-4)
    with pytest.raises(ValueError, match="solver.imperfection"):
        vimport.import_run("samples_longitudinal", bad, case, "coarse")
    other = v_samples.sample_case("circumferential")
    with pytest.raises(ValueError, match="case.geometry.rin"):
        vimport.import_run("samples_longitudinal", good, other, "coarse")
    with pytest.raises(ValueError, match="mesh_level"):
        vimport.import_run("samples_longitudinal", good, case, "default")


@pytest.mark.dolfinx
def test_import_run_adds_the_far_field_of_the_checkpointed_state(figures, tmp_path):
    """A real run folder (coarse circumferential fibre to 4 kPa): the import adds the far-field
    columns of its last state from the checkpoint and writes that state's axial profile."""
    pytest.importorskip("dolfinx")
    from clce_fem.fem import gmshmesh as geo
    from clce_fem.fem.fibre import FibreProblem
    from clce_fem.solvers.inflation import Inflation, StepControl

    case = make_case("circumferential", pmax=4.0, dp=4.0)
    fibre = geo.build_mesh(case.geometry, "coarse")
    inf = Inflation(FibreProblem(case, fibre), tmp_path / "run", StepControl(stability=False),
                    progress=None)
    inf.write_record({"mesh_level": "coarse"})
    inf.run()
    inf.write_record({"mesh_level": "coarse"})
    run = vimport.import_run("samples_circumferential", tmp_path / "run", case, "coarse")
    last = run.rows[-1]
    assert last["pressure_kPa"] == pytest.approx(4.0)
    assert 1.0 < last["lam_ff"] < 1.01  # the circumferential fibre lengthens a little
    # the middle third's stretch and the tip's differ only by the ends' share
    assert last["lam_ff"] - 1 == pytest.approx(last["length_strain"], rel=0.5)
    prof = vlib.read_table("samples_circumferential_profile")
    assert prof and all(r["pressure_kPa"] == pytest.approx(4.0) for r in prof)
    assert max(r["r_out_mm"] for r in prof) > case.geometry.rout


@pytest.mark.dolfinx
def test_discretisation_compares_curved_with_straight():
    """Section 5 pairs every curved level with its straight-sided one and with the finest curved
    level, and states the straight-sided diameter deficit at the default level from the data."""
    from validation import v_discretisation as vd

    d = {"mesh_coarse": 0.0734, "mesh_default": 0.0745, "mesh_fine": 0.0749,
         "curved_coarse": 0.0753, "curved_default": 0.0754, "curved_fine": 0.0755}
    last = {v: {"diameter_strain": x} for v, x in d.items()}
    pairs = vd.comparisons(last)
    assert ("curved vs straight", "curved_default", "mesh_default") in pairs
    assert ("mesh, curved", "curved_coarse", "curved_fine") in pairs
    assert ("mesh", "mesh_coarse", "mesh_fine") in pairs
    log = {vd.tag("twisted", "mesh_default", False): {"newton_its": 40},
           vd.tag("twisted", "curved_default", False): {"newton_its": 60}}
    (note,) = vd._curved_note(last, log, "twisted", False)
    assert f"{1 - 0.0745 / 0.0754:.2%} / {1 - 0.0749 / 0.0755:.2%} below" in note
    assert "area defect 2.55% / 1.14% / 0.64%" in note
    assert "took 60 Newton iterations against 40" in note
    del last["curved_default"]
    assert vd._curved_note(last, log, "twisted", False) == []
