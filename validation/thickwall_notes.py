"""The thick-wall section's observations (``thickwall_report.report``): the longitudinal tube's
imperfection-driven twist per mesh, straight-sided against curved meshes, and the stability of
the states that runs with ``--snap`` checked. Each reads the cached tables only."""

from __future__ import annotations

import math

from clce_fem.fem.mesh import CURVED_SUFFIX, LEVELS, level_names, polygon_area_defect
from validation import thickwall_cases as tw
from validation import vlib, vrun


def twist(tables: dict, quick: bool) -> list[str]:
    """The longitudinal tube's imperfection-driven twist per mesh: its worst error at equal
    pressure, and the pressure at equal twist."""
    if quick:
        return []
    name = "longitudinal"
    runs = {level: rows for (n, level), rows in tables.items() if n == name}
    if not runs:
        return []
    ref, case, p_of_tau = tw.reference(name), tw.long_case(name), tw.pressure_at(name, "twist")
    worst = {}  # mesh level -> (worst tau error, its pressure, worst P at equal tau, top)
    at_first = {}  # mesh level -> (first pressure where tau is compared, its tau error)
    for level, rows in runs.items():
        c = [r for r in tw.compare(rows, ref, case, None, p_of_tau)
             if not math.isnan(r["err_tau"])]
        if c:
            w = max(c, key=lambda r: r["err_tau"])
            worst[level] = (w["err_tau"], w["pressure_kPa"],
                            max(r["err_P_at_tau"] for r in c), c[-1]["pressure_kPa"])
            at_first[level] = (c[0]["pressure_kPa"], c[0]["err_tau"])
    if not worst:
        return []
    P = tw.CASES[name][1][-1]
    own = {round(r["pressure_kPa"], 6): r for r in vrun.reduced_sweep(case, "thickwall", [P])}
    by_p = {round(r["pressure_kPa"], 6): r for r in ref}
    tau = {round(r["pressure_kPa"]): abs(r["tau"]) for r in ref}
    grow = (f" (tau grows {tau[41] / tau[40]:.1f}x from 40 to 41 kPa)"
            if tau.get(40) and 41 in tau else "")
    parts = [f"{lv} mesh (to {top:g} kPa): {e:.1%} at {p:g} kPa, at equal twist {q:.2%}"
             for lv, (e, p, q, top) in worst.items()]
    series = [lv for lv in ("coarse", "default", "fine") if lv in worst]
    p1 = {at_first[lv][0] for lv in series}
    falls = len(p1) == 1 and all(at_first[a][1] > at_first[b][1]
                                 for a, b in zip(series, series[1:], strict=False))
    return ["", "**The longitudinal tube's twist** is imperfection-driven: the thick-wall twist "
            f"at {P:g} kPa is {by_p[P]['twist_deg']:.1f} deg with the 3D solver's 1e-3 rad "
            f"imperfection and {own[P]['twist_deg']:.1f} deg with the reduced models' own "
            f"1e-4 rad, and it grows fast at the onset of the soft twist mode{grow}. There a "
            "small difference in the onset pressure is a large relative error of tau at equal "
            "pressure, while the pressure that reaches a given twist stays well-conditioned. "
            "Worst tau error at equal pressure, and the largest relative difference of the "
            "pressure at equal twist: " + "; ".join(parts) + "."
            + (f" At {min(p1):g} kPa it falls with the mesh: "
               + ", ".join(f"{lv} {at_first[lv][1]:.1%}" for lv in series)
               + ": a discretisation error amplified by the mode's sensitivity."
               if len(series) > 1 and falls else "")]


def geometry(tables: dict, quick: bool) -> list[str]:
    """The relative error of the diameter strain at each tube's first level per mesh, against
    the straight-sided meshes' polygonal area defect, and straight against curved (``-p2``)."""
    if quick:
        return []
    levels = [lv for lv in level_names() if any(lv == level for _, level in tables)]
    body, pairs, err_b = [], [], []
    for name in tw.CASES:
        ref, case = tw.reference(name), tw.long_case(name)
        cells = []
        for level in levels:
            rows = tables.get((name, level))
            c = tw.compare(rows, ref, case) if rows else []
            cells.append(f"{c[0]['dD_3d'] / c[0]['dD_tw'] - 1:+.2%}" if c else "-")
            if c and level == "default":
                err_b.append(c[0]["err_b"])
        body.append([f"{name} ({tw.CASES[name][1][0]:g} kPa)", *cells])
        for level in levels:
            straight, curved = tables.get((name, level)), tables.get((name, level + CURVED_SUFFIX))
            if CURVED_SUFFIX in level or not (straight and curved):
                continue
            top = min(max(r["pressure_kPa"] for r in rr) for rr in (straight, curved))
            lim = tw.first_limit(name)
            if lim and lim[0] == "jump" and top >= lim[1] - tw.NEAR_LIMIT_KPA:
                top = max(r["pressure_kPa"] for r in straight  # as the targets do
                          if r["pressure_kPa"] < lim[1] - tw.NEAR_LIMIT_KPA)
            worst = [max(max(r[f"err_{k}"] for k in ("b", "t", "lam")) for r in
                         tw.compare(rr, ref, case)
                         if r["pressure_kPa"] <= top + 1e-9) for rr in (straight, curved)]
            pairs.append(f"{name}, {level} mesh, to {top:g} kPa: {worst[0]:.2e} -> "
                         f"{worst[1]:.2e}")
    if not any(CURVED_SUFFIX in lv for lv in levels):
        return []
    defect = [f"-{polygon_area_defect(LEVELS[lv].n_circ):.2%}" if CURVED_SUFFIX not in lv
              else "0" for lv in levels]
    body.append(["polygon area defect 1 - sin(2 pi/n)/(2 pi/n)", *defect])
    return ["", "**Straight-sided against curved geometry.** The relative error of the 3D "
            "diameter strain at each tube's first level (`<level>-p2`: the same mesh with "
            "quadratic tetrahedra whose edge midpoints lie on the cylinders, the same unknowns; "
            "`python -m validation.v_thickwall --levels default-p2`):", "",
            vlib.md_table(["tube (first level)", *levels], body), "",
            "On the straight-sided meshes the strain is low by about the polygonal "
            "cross-section's area defect, whatever the alignment; at small pressures this is "
            "the largest relative error of the 3D results, while b itself (1 + strain) agrees "
            f"within {max(err_b, default=math.nan):.1e} there on the default mesh. The curved "
            "geometry removes most of it with the same unknowns. Worst of b, t, lam, straight "
            "-> curved: " + "; ".join(pairs) + ". The package's meshes stay straight-sided by "
            "default (every quoted run is): on the paper's twisted fibre the curved default "
            "mesh costs Newton more iterations (section 5), while `--mesh default-p2` is the "
            "more accurate choice where the strains' last percent matters."]


def stability(tables: dict) -> list[str]:
    """Where a run that checked its states (``--snap``) passed unstable ones."""
    parts = []
    for (name, level), rows in tables.items():
        checked = [r for r in rows if r.get("stable") not in ("", None)]
        if not checked:
            continue
        bad = [r for r in checked if not r["stable"]]
        if not bad:
            parts.append(f"{name} ({level}): every state stable")
        else:
            parts.append(f"{name} ({level}): unstable from {bad[0]['pressure_kPa']:.2f} kPa on "
                         f"({len(bad)} of {len(checked)} states, up to "
                         f"{max(int(r['negative_modes']) for r in bad)} negative modes of the "
                         "tangent)")
    if not parts:
        return []
    return ["", "**Stability** of the runs that checked it (the inertia of the tangent at every "
            "state; `--snap` runs): " + "; ".join(parts) + ". An unstable state is an "
            "equilibrium the pressure-controlled tube leaves (it jumps), so the comparison "
            "there is between equilibria, not between what a pressure-controlled experiment "
            "would follow."]
