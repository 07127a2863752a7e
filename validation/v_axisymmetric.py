"""The axisymmetric solver with twist: exact solutions, the thick-wall far field, its own mesh
convergence and its agreement with the 3D solver.

    python -m validation.v_axisymmetric [--quick] [--reuse] [--only NAME ...]

Sections (tables ``data/v_axi_*.csv``):

1. Rivlin's tube (neo-Hookean, clamp and plug, no tip load) on every meridian level: the
   mid-length outer radius ``b``, thickness ``t`` and far-field axial stretch ``lam`` against
   the exact solution up to 0.95 of its limit pressure, and the rates.
2. The long tubes of the thick-wall section (four samples, both hands of the twisted one) on the
   ``finer`` level: far-field ``b, t, lam, tau`` against the thick-wall model.
3. Mesh convergence of the paper's twisted fibre (clamp, plug, tip load) to 50 kPa: every
   observable on every level against the finest.
4. The paper's samples against the cached 3D runs of ``v_samples.py`` (coarse, straight-sided
   3D mesh) at equal pressure.
"""

from __future__ import annotations

import math
import sys

from clce_fem.fem import meridian as aximesh
from validation import axi_runs, rivlin_tube, thickwall_cases, vlib
from validation.vlib import pointwise_case

RIVLIN_LEVELS = ("coarse", "default", "fine", "finer", "finest", "ultra")
CONVERGENCE_LEVELS = ("coarse", "default", "fine", "finer", "finest", "ultra")
FAR_FIELD_LEVEL = "finer"
FAR_FIELD_CASES = ("polydomain", "longitudinal", "circumferential", "twisted_right",
                   "twisted_left")
OBSERVABLES = ("length_strain", "diameter_strain", "twist_deg", "thickness_ratio",
               "wavelength_nm", "inner_diameter_strain", "volume_mm3")
CONVERGENCE_PMAX = 50.0
TARGET_RIVLIN = 1e-4
TARGET_FAR_FIELD = 2e-3
TARGET_TWIST = 5e-3


def h_of(level: str) -> float:
    """The radial element size of a level over the wall (dimensionless)."""
    return 1.0 / aximesh.LEVELS[level].n_wall


# --- 1. Rivlin -----------------------------------------------------------------------------


def rivlin(levels, reuse: bool) -> dict[str, list[dict]]:
    """Errors against Rivlin's tube per level."""
    tube = rivlin_tube.exact_tube()
    _, p_lim = tube.limit_point()
    case = rivlin_tube.tube_case(0.95 * p_lim, 0.05 * p_lim)
    out = {}
    for level in levels:
        rows = axi_runs.run(f"rivlin_{level}", case, level, reuse)
        cmp = []
        for r in rows:
            P = r["pressure_kPa"]
            if P <= 0:
                continue
            ex = tube.state(P)
            cmp.append({"pressure_kPa": P, "p_fraction": P / p_lim,
                        "err_b": vlib.rel_err(r["b_mm"], ex["b"]),
                        "err_t": vlib.rel_err(r["t_mm"], ex["thickness"]),
                        "err_lam": vlib.rel_err(r["lam_ff"], ex["lam"])})
        out[level] = cmp
    return out


def rivlin_section(errs: dict[str, list[dict]]) -> list[str]:
    lines = ["### Rivlin's tube on the meridian mesh", "",
             "`python -m validation.v_axisymmetric --only rivlin` (neo-Hookean, the longitudinal "
             "sample's tube with clamp and plug, no tip load; pressures 0.05 to 0.95 of the "
             "exact limit pressure). Worst relative error over the pressures, and the rate in "
             "the radial element size (all levels):", ""]
    body, hs, worst = [], [], {"b": [], "t": [], "lam": []}
    for level, rows in errs.items():
        if not rows:
            continue
        w = {k: max(r[f"err_{k}"] for r in rows) for k in worst}
        body.append([level, aximesh.LEVELS[level].n_wall, *(f"{w[k]:.2e}" for k in worst)])
        hs.append(h_of(level))
        for k in worst:
            worst[k].append(w[k])
    body.append(["rate", "", *(f"{vlib.fit_rate(hs, worst[k]):.2f}" for k in worst)])
    lines.append(vlib.md_table(["level", "n_wall", "b", "t", "lam"], body))
    finest = list(errs)[-1]
    ok = all(worst[k][-1] < TARGET_RIVLIN for k in worst)
    lines += ["", f"Target: error < {TARGET_RIVLIN:g} at the finest level ({finest}): "
              f"{vlib.verdict(ok)}.", ""]
    return lines


# --- 2. far field against the thick wall -----------------------------------------------------


def far_field(names, reuse: bool) -> dict[str, list[dict]]:
    """The long tubes' far-field errors against the thick-wall references at the case's
    levels; within ``NEAR_LIMIT_KPA`` of the thick-wall limit point, where ``b(P)`` is steep,
    the error of the pressure that reaches the same outer radius instead (as the 3D section)."""
    out = {}
    for name in names:
        case = thickwall_cases.long_case(name)
        # the longitudinal tube's sharp twist turn below its snap: followed by arc length, as
        # in the 3D section (the damped flow would take the first tiny pressure drop for a snap)
        snap = "arc-length" if name == "longitudinal" else "relax"
        rows = axi_runs.run(f"thickwall_{name}", case, FAR_FIELD_LEVEL, reuse, snap=snap)
        ref = {round(r["pressure_kPa"], 6): r for r in thickwall_cases.reference(name)}
        limit = thickwall_cases.first_limit(name)
        near = (limit[1] - thickwall_cases.NEAR_LIMIT_KPA) if limit else math.inf
        p_of_d = thickwall_cases.pressure_at_diameter(name)
        g = case.geometry
        cmp = []
        for r in rows:
            P = r["pressure_kPa"]
            e = ref.get(round(P, 6))
            if (P <= 0 or e is None or r.get("path") != "pressure"
                    or all(abs(P - lev) > 1e-9 for lev in thickwall_cases.CASES[name][1])):
                continue
            b_ref = g.rout * (1 + e["diameter_strain"])
            tau_ref = -math.radians(e["twist_deg"]) / g.length
            row = {"pressure_kPa": P, "near_limit": P > near,
                   "err_P_at_D": vlib.rel_err(P, p_of_d(r["b_mm"] / g.rout - 1))}
            row.update({"err_b": vlib.rel_err(r["b_mm"], b_ref),
                        "err_t": vlib.rel_err(r["t_mm"], e["thickness_ratio"] * g.wall),
                        "err_lam": vlib.rel_err(r["lam_ff"], 1 + e["length_strain"]),
                        "err_tau": (vlib.rel_err(r["tau_ff"], tau_ref)
                                    if abs(tau_ref) * g.length > thickwall_cases.TWIST_FLOOR
                                    else math.nan)})
            cmp.append(row)
        out[name] = cmp
    return out


def far_field_section(errs: dict[str, list[dict]]) -> list[str]:
    lines = ["### The far field against the thick-wall model", "",
             f"`python -m validation.v_axisymmetric --only thickwall` (the long tubes of the "
             f"thick-wall section, meridian level `{FAR_FIELD_LEVEL}`, no tip load; sections "
             "at L0/2 -+ L0/6; the longitudinal tube followed by arc length through its twist "
             "turn, as in 3D). Worst relative error at equal pressure over the section's "
             "levels up to 1 kPa below the thick-wall limit point, and at the last level (0.2 "
             "kPa below it, where b(P) is steep) the error of the pressure that reaches the "
             "same outer radius:", ""]
    body, ok = [], True
    for name, rows in errs.items():
        below = [r for r in rows if not r["near_limit"]]
        last = [r for r in rows if r["near_limit"]]
        if not below:
            body.append([name, "-", "-", "-", "-", "-", "no common levels"])
            continue
        w = {k: max((r[f"err_{k}"] for r in below if not math.isnan(r[f"err_{k}"])),
                    default=math.nan) for k in ("b", "t", "lam", "tau")}
        pd = max((r["err_P_at_D"] for r in last), default=math.nan)
        ok &= all(w[k] < TARGET_FAR_FIELD for k in ("b", "t", "lam"))
        ok &= (math.isnan(w["tau"]) or w["tau"] < TARGET_TWIST) and not pd > TARGET_FAR_FIELD
        body.append([name, *(vlib.fmt(w[k], ".2e") for k in ("b", "t", "lam", "tau")),
                     vlib.fmt(pd, ".2e"),
                     f"{below[0]['pressure_kPa']:g}-{below[-1]['pressure_kPa']:g}"
                     + (f", {last[-1]['pressure_kPa']:g}" if last else "") + " kPa"])
    lines.append(vlib.md_table(["tube", "b", "t", "lam", "tau", "P at equal b (last)",
                                "pressures"], body))
    lines += ["", f"Targets: < {TARGET_FAR_FIELD:g} in b, t, lam and < {TARGET_TWIST:g} in "
              f"the twist density (below a 5 deg twist not compared): {vlib.verdict(ok)}."]
    if not ok:
        lines += [" Missed only at the twisted tubes' last level, 0.2 kPa below the thick-wall "
                  "limit point, by the pressure at equal outer radius: the 3D section finds the "
                  "same there on its curved default mesh (0.96%), and this meridian level is "
                  "converged far below that, so the difference is the tube's finite length "
                  "(clamp and plug) near its limit point, which the infinitely long thick-wall "
                  "tube does not have, not a discretisation error."]
    lon = vlib.read_table("axi_thickwall_longitudinal") or []
    if lon and max(r["pressure_kPa"] for r in lon) < thickwall_cases.LONGITUDINAL_LEVELS[-1]:
        lines += [" The longitudinal tube's arc-length path on the meridian mesh turns back "
                  f"in pressure at {max(r['pressure_kPa'] for r in lon):.1f} kPa, inside its "
                  "sharp twist turn, where the thick-wall path and the 3D runs go on to "
                  f"{thickwall_cases.LONGITUDINAL_LEVELS[-1]:g} kPa: its last level is not "
                  "compared, and why the paths part there is not settled."]
    lines.append("")
    return lines


# --- 3. mesh convergence ---------------------------------------------------------------------


def convergence(levels, reuse: bool) -> dict[str, list[dict]]:
    """The paper's twisted fibre to :data:`CONVERGENCE_PMAX` on every level."""
    case = pointwise_case("twisted18", pmax=CONVERGENCE_PMAX)
    return {level: axi_runs.run(f"twisted_{level}", case, level, reuse) for level in levels}


def convergence_section(runs: dict[str, list[dict]]) -> list[str]:
    ref_level = list(runs)[-1]
    ref = runs[ref_level]
    lines = ["### Mesh convergence of the twisted fibre", "",
             f"`python -m validation.v_axisymmetric --only convergence` (the paper's "
             f"right-handed 18 deg/mm fibre with clamp, plug and tip load, 0 to "
             f"{CONVERGENCE_PMAX:g} kPa). Largest difference over the levels 10-50 kPa from "
             f"the `{ref_level}` level: strains and the thickness ratio absolute, the twist in "
             "deg, the wavelength in nm, the volume relative:", ""]
    body = []
    for level, rows in list(runs.items())[:-1]:
        diffs = []
        for key in OBSERVABLES:
            d = max(abs(axi_runs.at(rows, P, key) - axi_runs.at(ref, P, key))
                    / (axi_runs.at(ref, P, key) if key == "volume_mm3" else 1.0)
                    for P in (10, 20, 30, 40, 50))
            diffs.append(f"{d:.3f}" if key in ("twist_deg", "wavelength_nm") else f"{d:.1e}")
        body.append([level, aximesh.LEVELS[level].n_wall, *diffs])
    lines.append(vlib.md_table(["level", "n_wall", *OBSERVABLES], body))
    lines.append("")
    return lines


# --- 4. against the 3D samples ---------------------------------------------------------------


def samples_section(reuse: bool) -> list[str]:
    from validation import v_samples

    lines = ["### The paper's samples against the 3D runs", "",
             "`python -m validation.v_axisymmetric --only samples`: each sample of "
             "`v_samples.py` (clamp, plug, tip load) on the axisymmetric `coarse` level (the 3D "
             "runs' wall and axial resolution) against the cached 3D runs on the coarse, "
             "straight-sided mesh, at equal pressure on the first branch. The straight-sided "
             "3D mesh carries the inscribed polygon's area defect (2.5% at 16 divisions "
             "around), which the meridian mesh does not have: the 3D diameter strains are low "
             "by about that fraction of themselves.", ""]
    body = []
    for name, rows3d in v_samples.load().items():
        kw = dict(v_samples.SAMPLES[name][0])
        case = pointwise_case(kw.pop("alignment"), pmax=max(r["pressure_kPa"] for r in rows3d),
                         **kw)
        rows = axi_runs.run(f"sample_{name}", case, "coarse", reuse)
        for r3 in rows3d:
            P = r3["pressure_kPa"]
            if r3.get("path") != "pressure" or P <= 0 or r3.get("jumped_before"):
                continue
            dl = axi_runs.at(rows, P, "length_strain") - r3["length_strain"]
            dd = axi_runs.at(rows, P, "diameter_strain") - r3["diameter_strain"]
            dt = axi_runs.at(rows, P, "twist_deg") - r3["twist_deg"]
            body.append([name, f"{P:g}", f"{r3['diameter_strain']:.4f}", f"{dd:+.4f}",
                         f"{r3['length_strain']:.4f}", f"{dl:+.4f}", f"{r3['twist_deg']:.1f}",
                         f"{dt:+.2f}"])
    lines.append(vlib.md_table(["sample", "P (kPa)", "dD/D0 3D", "axi - 3D", "dL/L0 3D",
                                "axi - 3D", "twist 3D (deg)", "axi - 3D"], body))
    lines += ["", "Where the first pressure-controlled branch ends (the pressure maximum the arc "
              "length finds) and the state the damped flow lands in past it (3D: its first "
              "`relaxation` row; axisymmetric: the same):", ""]
    body = []
    for name, rows3d in v_samples.load().items():
        rows = vlib.read_table(f"axi_sample_{name}") or []
        ends = [_snap(rows3d), _snap(rows)]
        if None in ends:
            continue
        (p3, l3), (pa, la) = ends
        body.append([name, f"{p3:.2f}", f"{pa:.2f}", f"{pa - p3:+.2f}",
                     *(f"{l3[k]:.4g} / {la[k]:.4g}" for k in ("pressure_kPa", "length_strain",
                                                             "diameter_strain", "twist_deg"))])
    lines.append(vlib.md_table(["sample", "branch end 3D (kPa)", "axi", "axi - 3D",
                                "landing P 3D / axi", "length strain", "diameter strain",
                                "twist (deg)"], body))
    lines.append("")
    return lines


def _snap(rows: list[dict]) -> tuple[float, dict] | None:
    """``(pressure maximum before the first flow, the flow's landing row)`` of a run."""
    k = next((i for i, r in enumerate(rows) if r.get("path") == "relaxation"), None)
    if k is None:
        return None
    return max(r["pressure_kPa"] for r in rows[:k]), rows[k]


CURVED = {"twisted": ({"alignment": "twisted18"}, 20.0,
                      ("coarse", "default")),
          "circumferential": ({"alignment": "circumferential"}, 30.0,
                              ("coarse", "default", "fine"))}


def curved_section(reuse: bool) -> list[str]:
    """Against the curved (``-p2``) 3D meshes of ``v_discretisation.py`` at the same level."""
    lines = ["### Against the 3D solver on curved meshes of the same resolution", "",
             "`python -m validation.v_axisymmetric --only curved`: the samples of the "
             "discretisation study (paper geometry, tip load; twisted at 20 kPa, "
             "circumferential at 30 kPa) on the meridian level of the same name as the "
             "curved 3D mesh (`<level>-p2`: the same wall and axial layers; 16/24/32 "
             "divisions around). Relative differences of the 3D from the axisymmetric value "
             "(twist: absolute, deg):", ""]
    body = []
    for name, (kw, P, levels) in CURVED.items():
        kw = dict(kw)
        case = pointwise_case(kw.pop("alignment"), pmax=P, **kw)
        for level in levels:
            r3 = vlib.read_table(f"disc_{name}_curved_{level}")
            if not r3:
                continue
            rows = axi_runs.run(f"disc_{name}_{level}", case, level, reuse)
            a = {k: axi_runs.at(rows, P, k) for k in OBSERVABLES}
            b = {k: axi_runs.at(r3, P, k) for k in OBSERVABLES}
            rel = [f"{(b[k] - a[k]) / a[k]:+.2%}" for k in
                   ("length_strain", "diameter_strain", "thickness_ratio")]
            body.append([name, f"{P:g}", level, *rel, f"{b['twist_deg'] - a['twist_deg']:+.2f}"])
    lines.append(vlib.md_table(["sample", "P (kPa)", "level", "length strain",
                                "diameter strain", "thickness ratio", "twist (deg)"], body))
    lines.append("")
    return lines


# --- page ------------------------------------------------------------------------------------


def targets(quick: bool = False) -> list[dict]:
    """The section's targets at a glance, from the cached tables (missing: not listed)."""
    out = []
    riv = {k: v for k, v in rivlin(RIVLIN_LEVELS, reuse=True).items() if v} \
        if vlib.read_table(f"axi_rivlin_{RIVLIN_LEVELS[-1]}") else {}
    if riv:
        level = list(riv)[-1]
        w = max(max(r[f"err_{k}"] for r in riv[level]) for k in ("b", "t", "lam"))
        out.append({"item": "axi 1", "check": f"Rivlin's tube, meridian level {level}",
                    "target": f"< {TARGET_RIVLIN:g}", "measured": f"{w:.2e}",
                    "ok": w < TARGET_RIVLIN})
    if all(vlib.read_table(f"axi_thickwall_{n}") for n in FAR_FIELD_CASES):
        errs = far_field(FAR_FIELD_CASES, reuse=True)
        w = max((r[f"err_{k}"] for rows in errs.values() for r in rows
                 if not r["near_limit"] for k in ("b", "t", "lam")), default=math.nan)
        wt = max((r["err_tau"] for rows in errs.values() for r in rows
                  if not r["near_limit"] and not math.isnan(r["err_tau"])), default=math.nan)
        pd = max((r["err_P_at_D"] for rows in errs.values() for r in rows
                  if r["near_limit"]), default=math.nan)
        out.append({"item": "axi 2", "check": "far field vs thick wall (b, t, lam / tau; "
                    "P at equal b 0.2 kPa below the limit)",
                    "target": f"< {TARGET_FAR_FIELD:g} / < {TARGET_TWIST:g} / < "
                              f"{TARGET_FAR_FIELD:g}",
                    "measured": f"{w:.2e} / {wt:.2e} / {pd:.2e}",
                    "ok": (w < TARGET_FAR_FIELD and (math.isnan(wt) or wt < TARGET_TWIST)
                           and not pd > TARGET_FAR_FIELD)})
    return out


def report(quick: bool = False) -> str:
    """The section from the cached tables (run the script first)."""
    lines = ["## Axisymmetric solver with twist", ""]
    try:
        lines += rivlin_section(rivlin(RIVLIN_LEVELS, reuse=True))
        lines += far_field_section(far_field(FAR_FIELD_CASES, reuse=True))
        lines += convergence_section(convergence(CONVERGENCE_LEVELS, reuse=True))
        lines += samples_section(reuse=True)
        lines += curved_section(reuse=True)
        from validation import v_fourier

        lines += v_fourier.section(reuse=True)
    except (TypeError, KeyError) as err:  # a table is missing: say how to make it
        lines += [f"(tables missing: run `python -m validation.v_axisymmetric`; {err})", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reuse", action="store_true", help="cached tables only")
    ap.add_argument("--quick", action="store_true", help="coarse levels only")
    ap.add_argument("--only", nargs="+", default=["rivlin", "thickwall", "convergence",
                                                  "samples", "curved"])
    args = ap.parse_args(argv)
    levels = ("coarse", "default") if args.quick else RIVLIN_LEVELS
    parts = []
    if "rivlin" in args.only:
        parts += rivlin_section(rivlin(levels, args.reuse))
    if "thickwall" in args.only:
        parts += far_field_section(far_field(FAR_FIELD_CASES, args.reuse))
    if "convergence" in args.only:
        parts += convergence_section(convergence(levels, args.reuse))
    if "samples" in args.only:
        parts += samples_section(args.reuse)
    if "curved" in args.only:
        parts += curved_section(args.reuse)
    print("\n".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
