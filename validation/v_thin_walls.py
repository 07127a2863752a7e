"""Thin walls: the axisymmetric solver against the membrane and thick-wall models for wall
ratios ``h/R = 1/4 ... 1/80`` below the snap.

The longitudinal and the twisted fibre (paper material, tip load, ``Rout = 0.85`` mm, ``Rin``
varied) are inflated on the axisymmetric mesh levels :data:`LEVELS` (with the thin-wall mesh
grading and tolerance of :mod:`clce_fem.fem.thinwall`) in :data:`N_LEVELS` pressure levels up
to :data:`BELOW_SNAP` times the thick-wall model's first pressure maximum (its snap or its
ballooning). At the last level the far-field axial strain ``lam_ff - 1`` and the mid-length
outer diameter strain are compared with the thick-wall model (the long-tube reference at any
wall) and with the membrane model, at equal pressure and at the same fraction of each model's
own first pressure maximum (target: within :data:`TARGET` at ``h/R = 1/80``; the membrane's
``O(h/R)`` shift of that maximum is amplified near it at equal pressure). The snap itself is not
followed here.

    python -m validation.v_thin_walls [--quick] [--reuse]

Also the residual's round-off floor under the tip load with and without the thin-wall mesh
(:func:`residual_floor`), which sets the thin-wall tolerance.

Outputs ``data/v_thin_walls.csv`` (one row per alignment, wall and level),
``data/v_thin_walls_floor.csv`` (the floors), ``data/v_thin_walls_ends.csv`` (the whole
fibre with and without the thin-wall mesh, :func:`whole_fibre`) and
``data/v_axi_thin_<alignment>_<R/h>_<level>.csv`` (the runs). Runtime: ~2 min (``--quick``:
``h/R = 1/80`` coarse only, seconds).
"""

from __future__ import annotations

import math
import sys

from clce_fem.fem.thinwall import wall_sizes
from validation import axi_runs, vlib, vrun
from validation.vlib import pointwise_case

#: ``R/h`` of the walls, ``Rout`` (mm) of every fibre.
RATIOS = (4, 10, 20, 40, 80)
ROUT = 0.85
ALIGNMENTS = ("longitudinal", "twisted")
#: Axisymmetric levels: every wall on the first, the thinnest on the others.
LEVELS = ("coarse", "default")
#: The last level over the thick-wall model's first pressure maximum, and the levels' count.
BELOW_SNAP = 0.9
N_LEVELS = 5
#: Axisymmetric vs membrane at ``h/R = 1/80``: relative error of both strains.
TARGET = 0.02
TABLE = "thin_walls"
FLOOR_TABLE = "thin_walls_floor"
#: Newton iterations of the floor measurement.
FLOOR_ITS = 12
#: The end-effect study: levels with and without the rule, and the reference level.
END_TABLE = "thin_walls_ends"
END_LEVELS = ("coarse", "default")
END_REFERENCE = "finer"
COMMAND = "python -m validation.v_thin_walls"


def wall_case(alignment: str, ratio: float, pmax: float | None = None):
    """The fibre of wall ``h = Rout/ratio`` (the paper's material and tip load)."""
    kw = {} if pmax is None else {"pmax": pmax, "dp": pmax / N_LEVELS}
    return pointwise_case(alignment, rin=ROUT * (1 - 1 / ratio), rout=ROUT, **kw)


def first_maximum(case, kinematics: str = "thickwall") -> float:
    """A reduced model's first pressure maximum (kPa): its first snap or its ballooning."""
    from clce_fem.reduced.paths import pressure_sweep
    from clce_fem.reduced.study import make_model

    mu, w = case.material.mu, case.geometry.wall / case.geometry.rout
    top = 2.0 * mu * w  # above any first maximum of these fibres: ~mu h/R
    sweep = pressure_sweep(make_model(case, kinematics), [top * k / 400 for k in range(401)])
    found = [j.p_critical for j in sweep.jumps]
    if sweep.ballooning is not None:
        found.append(sweep.ballooning["p_critical"])
    return min(found) if found else math.nan


def compare(alignment: str, ratio: float, level: str, reuse: bool) -> dict:
    """One table row: the run's last level against both reduced models at that pressure."""
    p_max = first_maximum(wall_case(alignment, ratio))
    p_max_memb = first_maximum(wall_case(alignment, ratio), "membrane")
    case = wall_case(alignment, ratio, pmax=round(BELOW_SNAP * p_max, 3))
    g = case.geometry
    name = f"thin_{alignment}_{ratio}_{level}"
    rows = axi_runs.run(name, case, level, reuse, command=COMMAND)
    from clce_fem.fem import meridian

    sizes = wall_sizes(g, meridian.resolve_sizes(level))
    out = {"alignment": alignment, "R_over_h": ratio, "level": level,
           "triangles": meridian.estimate_triangles(g, level),
           "end_size_mm": round(sizes.end_size, 4), "mid_size_mm": round(sizes.axial_size, 4),
           "p_first_max_tw": round(p_max, 3), "p_first_max_memb": round(p_max_memb, 3),
           "pmax": case.loading.pmax,
           "tip_load_ok": int(bool(rows) and rows[0]["pressure_kPa"] == 0.0),
           "levels_reached": sum(1 for r in rows if r["pressure_kPa"] > 0)}
    if not rows or rows[-1]["pressure_kPa"] <= 0:
        return out
    last = rows[-1]
    P = float(last["pressure_kPa"])
    memb = vrun.reduced_sweep(case, "membrane", [P])[-1]
    same = vrun.reduced_sweep(case, "membrane", [P * p_max_memb / p_max])[-1]
    tw = vrun.reduced_sweep(case, "thickwall", [P])[-1]
    axi_len, axi_dd = last["lam_ff"] - 1, last["b_mm"] / g.rout - 1
    out.update({"p_last": P, "axi_length": axi_len, "axi_dD": axi_dd,
                "memb_length": memb["length_strain"], "memb_dD": memb["diameter_strain"],
                "tw_length": tw["length_strain"], "tw_dD": tw["diameter_strain"],
                "err_len_memb": vlib.rel_err(axi_len, memb["length_strain"]),
                "err_dD_memb": vlib.rel_err(axi_dd, memb["diameter_strain"]),
                "err_len_memb_frac": vlib.rel_err(axi_len, same["length_strain"]),
                "err_dD_memb_frac": vlib.rel_err(axi_dd, same["diameter_strain"]),
                "err_len_tw": vlib.rel_err(axi_len, tw["length_strain"]),
                "err_dD_tw": vlib.rel_err(axi_dd, tw["diameter_strain"])})
    return out


def residual_floor(alignment: str, ratio: float, rule: bool = True) -> dict:
    """The round-off floor of the residual (mN) under the tip load, on the coarse level with
    the thin-wall rule (``rule``) or without it: the smallest residual norm of
    :data:`FLOOR_ITS` Newton iterations asked for zero at each quarter of the load."""
    from clce_fem.fem import meridian, thinwall
    from clce_fem.fem.axisymmetric import AxisymmetricProblem

    case = wall_case(alignment, ratio)
    saved = thinwall.THIN_WALL_RATIO
    thinwall.THIN_WALL_RATIO = saved if rule else 0.0  # off: the meshes before the rule
    try:
        problem = AxisymmetricProblem(case, meridian.build_mesh(case.geometry, "coarse"))
    finally:
        thinwall.THIN_WALL_RATIO = saved
    full, floor = float(problem.tip_traction.value), 0.0
    for frac in (0.25, 0.5, 0.75, 1.0):
        problem.tip_traction.value = frac * full
        problem.snes.setTolerances(atol=1e-30, rtol=1e-30, max_it=FLOOR_ITS)
        problem.solve(0.0)  # never converges: the floor is the history's minimum
        floor = max(floor, min(problem.iterations[-1]))
        problem.snes.setTolerances(atol=1e-6, rtol=1e-30, max_it=FLOOR_ITS)
        if not problem.solve(0.0)[0]:
            break
        problem.commit()
    return {"alignment": alignment, "R_over_h": ratio, "rule": int(rule),
            "triangles": problem.fibre.num_cells, "floor_mN": floor,
            "atol_mN": thinwall.wall_atol(case.geometry, 1e-9)}


def compute_floors(quick: bool, reuse: bool) -> list[dict]:
    """:func:`residual_floor` for every wall, with and without the rule."""
    if reuse:
        return vlib.read_table(FLOOR_TABLE) or []
    ratios = RATIOS[-1:] if quick else RATIOS
    rows = [residual_floor(a, k, rule) for a in ALIGNMENTS for k in ratios
            for rule in (False, True)]
    vlib.write_table(FLOOR_TABLE, rows)
    return rows


def whole_fibre(alignment: str, ratio: float, level: str, rule: bool = True) -> dict:
    """The whole fibre's length and twist at the last pressure level of :func:`compare` on
    ``level``, with the thin-wall mesh (``rule``) or the level's own sizes (the thin-wall
    tolerance in both): what the grading changes at the clamp and the plug."""
    from clce_fem.fem import meridian, thinwall
    from clce_fem.fem.axisymmetric import AxisymmetricProblem
    from clce_fem.fem.numerics import SolverOptions

    case = wall_case(alignment, ratio, pmax=round(BELOW_SNAP * first_maximum(
        wall_case(alignment, ratio)), 3))
    opts = SolverOptions(atol=thinwall.wall_atol(case.geometry, SolverOptions().atol))
    saved = thinwall.THIN_WALL_RATIO
    thinwall.THIN_WALL_RATIO = saved if rule else 0.0
    try:
        problem = AxisymmetricProblem(case, meridian.build_mesh(case.geometry, level), opts)
    finally:
        thinwall.THIN_WALL_RATIO = saved
    full, ok = float(problem.tip_traction.value), True
    steps = [(f * full, 0.0) for f in (0.25, 0.5, 0.75, 1.0)]
    for tip, P in steps + [(full, P) for P in case.loading.pressures()]:
        problem.tip_traction.value = tip
        ok = problem.solve(P)[0]
        if not ok:
            break
        problem.commit()
    obs = problem.probe().observables()
    return {"alignment": alignment, "R_over_h": ratio, "level": level, "rule": int(rule),
            "triangles": problem.fibre.num_cells, "converged": int(ok),
            "pressure_kPa": case.loading.pmax, "length_strain": obs["length_strain"],
            "twist_deg": obs["twist_deg"], "diameter_strain": obs["diameter_strain"]}


def compute_ends(quick: bool, reuse: bool) -> list[dict]:
    """:func:`whole_fibre` at the thinnest wall on :data:`END_LEVELS` with and without the
    rule, and on :data:`END_REFERENCE` with it."""
    if reuse:
        return vlib.read_table(END_TABLE) or []
    levels = END_LEVELS[:1] if quick else END_LEVELS
    rows = []
    for a in ALIGNMENTS:
        rows += [whole_fibre(a, RATIOS[-1], lv, rule) for lv in levels for rule in (False, True)]
        rows.append(whole_fibre(a, RATIOS[-1], END_REFERENCE))
    vlib.write_table(END_TABLE, rows)
    return rows


def compute(quick: bool, reuse: bool) -> list[dict]:
    """Every alignment, wall and level (``quick``: the thinnest wall, coarse)."""
    if reuse:
        return vlib.read_table(TABLE) or []
    ratios, levels = (RATIOS[-1:], LEVELS[:1]) if quick else (RATIOS, LEVELS)
    rows = []
    for alignment in ALIGNMENTS:
        for ratio in ratios:
            for level in levels:
                if level != levels[0] and ratio != ratios[-1]:
                    continue
                rows.append(compare(alignment, ratio, level, reuse=False))
                print(f"[thin] {alignment} h/R = 1/{ratio} {level}: "
                      f"err vs thick wall {vlib.fmt(rows[-1].get('err_len_tw'))} / "
                      f"{vlib.fmt(rows[-1].get('err_dD_tw'))}, vs membrane at equal P/Pmax "
                      f"{vlib.fmt(rows[-1].get('err_len_memb_frac'))} / "
                      f"{vlib.fmt(rows[-1].get('err_dD_memb_frac'))}", flush=True)
    vlib.write_table(TABLE, rows)
    return rows


def targets(quick: bool = False) -> list[dict]:
    """The thinnest wall against the membrane model, from the cached table."""
    rows = [r for r in vlib.read_table(TABLE) or [] if r["R_over_h"] == RATIOS[-1]]
    if not rows:
        return []
    frac = max(max(r.get("err_len_memb_frac", math.nan), r.get("err_dD_memb_frac", math.nan))
               for r in rows)
    equal = max(max(r.get("err_len_memb", math.nan), r.get("err_dD_memb", math.nan))
                for r in rows)
    return [{"item": "thin", "check": f"axisymmetric vs membrane at h/R = 1/{RATIOS[-1]}, "
             f"{BELOW_SNAP:g} of the first pressure maximum (length and outer diameter "
             "strain; at the same fraction of each model's maximum / at equal pressure)",
             "target": f"< {TARGET:g}", "measured": f"{frac:.2e} / {equal:.2e}",
             "ok": bool(frac < TARGET) and all(r["tip_load_ok"] for r in rows)}]


def report(quick: bool = False) -> str:
    """The section from the cached table."""
    head = "## Thin walls"
    rows = vlib.read_table(TABLE)
    if not rows:
        return head + f"\n\nNo cached results: run `{COMMAND}`.\n"
    body = [[r["alignment"], f"1/{r['R_over_h']:g}", r["level"], int(r["triangles"]),
             f"{r['end_size_mm']:g} / {r['mid_size_mm']:g}", vlib.fmt(r["p_first_max_tw"]),
             vlib.fmt(r["p_first_max_memb"]), vlib.fmt(r.get("p_last")),
             "yes" if r["tip_load_ok"] else "**no**", vlib.fmt(r.get("axi_length"), ".4f"),
             vlib.fmt(r.get("axi_dD"), ".4f"),
             *(vlib.fmt(r.get(k), ".1e") for k in ("err_len_tw", "err_dD_tw", "err_len_memb",
                                                   "err_dD_memb", "err_len_memb_frac",
                                                   "err_dD_memb_frac"))]
            for r in rows]
    lines = [head, "",
             f"Command: `{COMMAND}` (cached: `--reuse`). The longitudinal and twisted fibres "
             f"(paper material, tip load, Rout = {ROUT:g} mm) with h/R = "
             + ", ".join(f"1/{k}" for k in RATIOS) + " on the axisymmetric `coarse` level (the "
             f"thinnest also `default`), thin-wall grading and tolerance of "
             "`clce_fem/fem/thinwall.py`; "
             f"{N_LEVELS} pressure levels to {BELOW_SNAP:g} of the thick-wall model's first "
             "pressure maximum (P max, of the thick-wall and the membrane model). At the last "
             "level: the far-field axial strain (len) and the mid-length outer diameter strain "
             "(dD) of the axisymmetric run, and their relative errors against the thick-wall "
             "model (`tw`) and the membrane model at equal pressure (`memb`) and at the same "
             "fraction of its own maximum (`memb P/Pmax`). Layers: the end and mid-fibre axial "
             "layer lengths (mm).", "",
             vlib.md_table(["fibre", "h/R", "level", "triangles", "layers (mm)",
                            "P max tw", "P max memb", "P last", "tip load", "len", "dD",
                            "len tw", "dD tw", "len memb", "dD memb", "len memb P/Pmax",
                            "dD memb P/Pmax"], body), ""]
    floors = vlib.read_table(FLOOR_TABLE) or []
    if floors:
        by = {(r["alignment"], r["R_over_h"], r["rule"]): r for r in floors}
        lines += ["The residual's round-off floor under the tip load (the smallest residual "
                  f"norm of {FLOOR_ITS} Newton iterations at each quarter of the load, worst "
                  "quarter; coarse level) without and with the thin-wall mesh, against the "
                  "default absolute tolerance 1e-9 mN and the thin-wall one:", "",
                  vlib.md_table(["fibre", "h/R", "triangles without / with", "floor without",
                                 "floor with", "atol"],
                                [[a, f"1/{k:g}", f"{int(by[a, k, 0]['triangles'])} / "
                                  f"{int(by[a, k, 1]['triangles'])}",
                                  vlib.fmt(by[a, k, 0]["floor_mN"], ".1e"),
                                  vlib.fmt(by[a, k, 1]["floor_mN"], ".1e"),
                                  vlib.fmt(by[a, k, 1]["atol_mN"], ".1e")]
                                 for a, k in sorted({(r["alignment"], r["R_over_h"])
                                                     for r in floors})
                                 if (a, k, 0) in by and (a, k, 1) in by]), ""]
    ends = vlib.read_table(END_TABLE) or []
    if ends:
        ref = {r["alignment"]: r for r in ends if r["level"] == END_REFERENCE}
        body = [[r["alignment"], r["level"], "with" if r["rule"] else "without",
                 int(r["triangles"]), vlib.fmt(r["length_strain"], ".5f"),
                 vlib.fmt(vlib.rel_err(r["length_strain"], ref[r["alignment"]]
                                       ["length_strain"]), ".1e"),
                 vlib.fmt(r["twist_deg"], ".3f"),
                 vlib.fmt(r["twist_deg"] - ref[r["alignment"]]["twist_deg"], "+.3f")]
                for r in ends if r["alignment"] in ref]
        lines += [f"The whole fibre at h/R = 1/{RATIOS[-1]} (tip displacement and turn, which "
                  "the clamp's and the plug's boundary layers carry) at the last level, with "
                  "and without the thin-wall mesh (the thin-wall tolerance in both), against "
                  f"`{END_REFERENCE}` with it:", "",
                  vlib.md_table(["fibre", "level", "thin-wall mesh", "triangles",
                                 "length strain", "rel. error", "twist (deg)", "error (deg)"],
                                body), ""]
    lines += vlib.target_lines(targets(quick))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = vlib.cli(__doc__.splitlines()[0], argv)
    compute(args.quick, args.reuse)
    compute_floors(args.quick, args.reuse)
    compute_ends(args.quick, args.reuse)
    print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
