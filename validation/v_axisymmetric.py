"""The axisymmetric solver with twist: exact solutions, the thick-wall far field, its own mesh
convergence and its agreement with the 3D solver.

    python validation/v_axisymmetric.py [--quick] [--reuse] [--only NAME ...]

Sections (tables ``figures/v_axi_*.csv``):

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

import axi_runs
import rivlin_tube
import thickwall_cases
import vlib

from clce_fem import aximesh, make_case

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
             "`python validation/v_axisymmetric.py --only rivlin` (neo-Hookean, the longitudinal "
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
    """The long tubes' far-field errors against the thick-wall references."""
    out = {}
    for name in names:
        case = thickwall_cases.long_case(name)
        rows = axi_runs.run(f"thickwall_{name}", case, FAR_FIELD_LEVEL, reuse)
        ref = {round(r["pressure_kPa"], 6): r for r in thickwall_cases.reference(name)}
        g = case.geometry
        cmp = []
        for r in rows:
            e = ref.get(round(r["pressure_kPa"], 6))
            if r["pressure_kPa"] <= 0 or e is None or r.get("path") == "arc-length":
                continue
            b_ref = g.rout * (1 + e["diameter_strain"])
            tau_ref = -math.radians(e["twist_deg"]) / g.length
            cmp.append({"pressure_kPa": r["pressure_kPa"],
                        "err_b": vlib.rel_err(r["b_mm"], b_ref),
                        "err_t": vlib.rel_err(r["t_mm"], e["thickness_ratio"] * g.wall),
                        "err_lam": vlib.rel_err(r["lam_ff"], 1 + e["length_strain"]),
                        "err_tau": (vlib.rel_err(r["tau_ff"], tau_ref)
                                    if abs(tau_ref) * g.length > thickwall_cases.TWIST_FLOOR
                                    else math.nan)})
        out[name] = cmp
    return out


def far_field_section(errs: dict[str, list[dict]]) -> list[str]:
    lines = ["### The far field against the thick-wall model", "",
             f"`python validation/v_axisymmetric.py --only thickwall` (the long tubes of the "
             f"thick-wall section, meridian level `{FAR_FIELD_LEVEL}`, no tip load; sections "
             "at L0/2 -+ L0/6). Worst relative error over the common pressure levels (the "
             "thick-wall sweeps' own, up to their first limit point):", ""]
    body, ok = [], True
    for name, rows in errs.items():
        if not rows:
            body.append([name, "-", "-", "-", "-", "no common levels"])
            continue
        w = {k: max((r[f"err_{k}"] for r in rows if not math.isnan(r[f"err_{k}"])),
                    default=math.nan) for k in ("b", "t", "lam", "tau")}
        ok &= all(w[k] < TARGET_FAR_FIELD for k in ("b", "t", "lam"))
        ok &= math.isnan(w["tau"]) or w["tau"] < TARGET_TWIST
        body.append([name, *(vlib.fmt(w[k], ".2e") for k in ("b", "t", "lam", "tau")),
                     f"{rows[0]['pressure_kPa']:g}-{rows[-1]['pressure_kPa']:g} kPa"])
    lines.append(vlib.md_table(["tube", "b", "t", "lam", "tau", "pressures"], body))
    lines += ["", f"Targets: < {TARGET_FAR_FIELD:g} in b, t, lam and < {TARGET_TWIST:g} in "
              f"the twist density (below a 5 deg twist not compared): {vlib.verdict(ok)}.", ""]
    return lines


# --- 3. mesh convergence ---------------------------------------------------------------------


def convergence(levels, reuse: bool) -> dict[str, list[dict]]:
    """The paper's twisted fibre to :data:`CONVERGENCE_PMAX` on every level."""
    case = make_case("twisted", pmax=CONVERGENCE_PMAX)
    return {level: axi_runs.run(f"twisted_{level}", case, level, reuse) for level in levels}


def convergence_section(runs: dict[str, list[dict]]) -> list[str]:
    ref_level = list(runs)[-1]
    ref = runs[ref_level]
    lines = ["### Mesh convergence of the twisted fibre", "",
             f"`python validation/v_axisymmetric.py --only convergence` (the paper's "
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
    import v_samples

    lines = ["### The paper's samples against the 3D runs", "",
             "`python validation/v_axisymmetric.py --only samples`: each sample of "
             "`v_samples.py` (clamp, plug, tip load) on the axisymmetric `coarse` level (the 3D "
             "runs' wall and axial resolution) against the cached 3D runs on the coarse, "
             "straight-sided mesh, at equal pressure on the first branch. The straight-sided "
             "3D mesh carries the inscribed polygon's area defect (2.5% at 16 divisions "
             "around), which the meridian mesh does not have: the diameter strains differ by "
             "about that much of (1 + strain).", ""]
    body = []
    for name, rows3d in v_samples.load().items():
        kw = dict(v_samples.SAMPLES[name][0])
        case = make_case(kw.pop("alignment"), pmax=max(r["pressure_kPa"] for r in rows3d),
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
                 for k in ("b", "t", "lam")), default=math.nan)
        wt = max((r["err_tau"] for rows in errs.values() for r in rows
                  if not math.isnan(r["err_tau"])), default=math.nan)
        out.append({"item": "axi 2", "check": "far field vs thick wall (b, t, lam / tau)",
                    "target": f"< {TARGET_FAR_FIELD:g} / < {TARGET_TWIST:g}",
                    "measured": f"{w:.2e} / {wt:.2e}",
                    "ok": w < TARGET_FAR_FIELD and (math.isnan(wt) or wt < TARGET_TWIST)})
    return out


def report(quick: bool = False) -> str:
    """The section from the cached tables (run the script first)."""
    lines = ["## Axisymmetric solver with twist", ""]
    try:
        lines += rivlin_section(rivlin(RIVLIN_LEVELS, reuse=True))
        lines += far_field_section(far_field(FAR_FIELD_CASES, reuse=True))
        lines += convergence_section(convergence(CONVERGENCE_LEVELS, reuse=True))
        lines += samples_section(reuse=True)
        import v_fourier

        lines += v_fourier.section(reuse=True)
    except (TypeError, KeyError) as err:  # a table is missing: say how to make it
        lines += [f"(tables missing: run `python validation/v_axisymmetric.py`; {err})", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reuse", action="store_true", help="cached tables only")
    ap.add_argument("--quick", action="store_true", help="coarse levels only")
    ap.add_argument("--only", nargs="+", default=["rivlin", "thickwall", "convergence",
                                                  "samples"])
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
    print("\n".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
