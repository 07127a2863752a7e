"""Items 1 and 4's section of the report (``v_rivlin.report``): Rivlin's exact tube against
3D per mesh level, the curved geometry and the solver variants, the spurious twist, and the
conservation checks, from the cached tables (draws the figures, :mod:`rivlin_figures`)."""

from __future__ import annotations

import math

from clce_fem.fem.mesh import CURVED_SUFFIX
from clce_fem.reduced.rivlin import Tube
from validation import vlib
from validation.rivlin_figures import figures
from validation.rivlin_tube import (
    LEVEL_NAMES,
    QUANTITIES,
    TARGET_J,
    TARGET_REL_ERR,
    VARIANTS,
    compare,
    exact_tube,
    exact_work_check,
    load,
    table_name,
    work_check,
)


def _variant_note(label: str, degree: int, bulk: float, flags: str, summary: dict,
                  tables: dict, tube: Tube, quick: bool) -> list[str]:
    """One solver variant's runs against the default runs of the same level."""
    parts = []
    for level, rows in load(quick, degree, bulk).items():
        c = compare(rows, tube)
        if not c:  # (a run in progress: its reference state only)
            continue
        low = [r for r in c if r["p_fraction"] <= 0.9 + 1e-9]
        worst = max(r[f"err_{k}"] for r in low for k, _ in QUANTITIES) if low else math.nan
        info = vlib.run_log().get(table_name(level, quick, degree, bulk), {})
        base = tables.get(level)
        p2 = max(summary[level].values()) if level in summary else math.nan
        j2 = max(r["J_err_mid_max"] for r in base) if base else math.nan
        a2 = max(r["max_J_error"] for r in base) if base else math.nan
        j3 = max(r["J_err_mid_max"] for r in c)
        a3 = max(r["J_err_max"] for r in c)
        its = (f", Newton {log_its(level, quick)} -> {info.get('newton_its', '?')}"
               if base else "")
        parts.append(f"{level} ({info.get('dofs', '?')} dofs): worst error of b, lam, t "
                     f"{p2:.2e} -> {worst:.2e}; max |J - 1| middle third {j2:.2e} -> {j3:.2e}, "
                     f"whole fibre {a2:.2e} -> {a3:.2e}{its}")
    if not parts:
        return []
    return [f"**{label}** (`python -m validation.v_rivlin --levels LEVEL {flags}`), the default "
            "P2-P1 without penalty -> the variant, same mesh and pressures: "
            + "; ".join(parts) + "."]


def log_its(level: str, quick: bool) -> str:
    """Newton iterations of the default run of ``level`` (from the run log)."""
    return str(vlib.run_log().get(table_name(level, quick), {}).get("newton_its", "?"))


def report(quick: bool = False) -> str:
    """Markdown section from the cached tables (draws the figures)."""
    tables = load(quick)
    if not tables:
        return "## 1. Rivlin's exact solution\n\nNo cached results: run `validation/v_rivlin.py`.\n"
    tube = exact_tube()
    a_lim, p_lim = tube.limit_point()
    by_geometry = figures(tables, tube)
    rates, curved = by_geometry["straight"], by_geometry["curved"]
    log = vlib.run_log()
    lines = ["## 1. Rivlin's exact solution (neo-Hookean closed tube) and conservation", "",
             "Command: `python -m validation.v_rivlin` (cached: `--reuse`). Tube: Rin 0.5, "
             "Rout 0.85, L0 18 mm (L0/Rout = 21), mu = 350 kPa, r = 1, alpha = 0, no tip "
             "load. Exact solution `clce_fem.reduced.rivlin` (closed-form equilibrium integrals, "
             f"independent of `thickwall`): limit point P_max = {p_lim:.3f} kPa at "
             f"a/Rin = {a_lim / 0.5:.4f}. `thickwall.equilibrium` with r = 1, alpha = 0 agrees "
             "with it to ~1e-10 (tests/test_validation.py). 3D values: mid-length outer/inner "
             "radii of the mesh nodes (Probe), axial stretch from the axial displacement of "
             "the sections at Z = L0/2 -+ L0/6.", ""]
    head = ["level", "cells", "dofs", "h (mm)", "levels", "max err b (P<=0.9Pl)",
            "max err lam", "max err t", "err b / lam / t at last P", "P residual max",
            "err strains dD/D0, dL/L0 at 0.5Pl", "max abs(J-1) all / mid-third", "Newton its",
            "time (s)"]
    body = []
    summary = {}
    for level, rows in tables.items():
        c = compare(rows, tube)
        low = [r for r in c if r["p_fraction"] <= 0.9 + 1e-9]
        last = c[-1]
        half = [r for r in c if abs(r["p_fraction"] - 0.5) < 1e-6]
        info = log.get(f"rivlin_{level}" + ("_quick" if quick else ""), {})
        mx = {k: max(r[f"err_{k}"] for r in low) if low else math.nan for k, _ in QUANTITIES}
        summary[level] = mx
        body.append([level, info.get("cells", "-"), info.get("dofs", "-"),
                     vlib.fmt(rows[-1]["h_mm"], ".4f"), len(c),
                     vlib.fmt(mx["b"], ".2e"), vlib.fmt(mx["lam"], ".2e"),
                     vlib.fmt(mx["t"], ".2e"),
                     f"{vlib.fmt(last['err_b'], '.1e')} / {vlib.fmt(last['err_lam'], '.1e')} / "
                     f"{vlib.fmt(last['err_t'], '.1e')} (P = {last['p_fraction']:.2f} Pl)",
                     vlib.fmt(max(abs(r["pressure_residual"]) for r in c), ".2e"),
                     (f"{vlib.fmt(half[0]['err_diameter_strain'], '.2e')}, "
                      f"{vlib.fmt(half[0]['err_length_strain'], '.2e')}") if half else "-",
                     f"{vlib.fmt(max(r['J_err_max'] for r in c), '.2e')} / "
                     f"{vlib.fmt(max(r['J_err_mid_max'] for r in c), '.2e')}",
                     info.get("newton_its", "-"), info.get("run_s", "-")])
    lines += [vlib.md_table(head, body), ""]
    if "default" in summary:
        worst = max(summary["default"].values())
        lines.append(f"**Target** relative error < 0.5% on the default mesh (b, lam, t, P <= "
                     f"0.9 P_max): worst {worst:.2e}: {vlib.verdict(worst < TARGET_REL_ERR)}.")
    rate_txt = ", ".join(f"{k} {v[0]:.2f}" for (k, _), v in rates.items())
    if rates:
        lines.append(f"Fitted convergence rates at 0.5 P_max (log-log least squares over the "
                     f"levels present): {rate_txt}. Expected: 2 (P2 displacements on a "
                     "polygonal, straight-sided boundary: the geometric error of the "
                     "inscribed polygon, O(h^2), dominates). Both radii come out too small "
                     "(b and a by -0.21% and -0.37% on the coarse mesh at 0.5 P_max, each "
                     "falling like h^2), so their errors largely cancel in t = b - a, whose "
                     "smaller remainder falls more slowly.")
    if curved:
        worst = {lv: max(v.values()) for lv, v in summary.items()}
        pairs = [f"{lv}: {worst[lv]:.2e} -> {worst[lv + CURVED_SUFFIX]:.2e}"
                 for lv in LEVEL_NAMES if lv in worst and lv + CURVED_SUFFIX in worst]
        lines.append("**Curved geometry** (levels `<level>-p2`: the same meshes with quadratic "
                     "tetrahedra whose edge midpoints lie on the cylinders, "
                     "`MeshSizes(order=2)`, `--mesh default-p2`): rates "
                     + ", ".join(f"{k} {v[0]:.2f}" for (k, _), v in curved.items())
                     + "; worst error of b, lam, t (P <= 0.9 P_max), straight -> curved: "
                     + "; ".join(pairs) + ". With the polygon's area defect gone, the errors "
                     "left are those of the P2 displacement field itself.")
    for variant in VARIANTS:
        lines += _variant_note(*variant, summary, tables, tube, quick)
    twist = {level: max(rows, key=lambda r: r["pressure_kPa"]) for level, rows in tables.items()}
    if twist:
        lines.append("Spurious twist (the exact tube has none): the tip turns by " + ", ".join(
            f"{abs(r['twist_deg']):.3g} deg ({level}, {r['pressure_kPa']:.0f} kPa)"
            for level, r in twist.items()) + ". The extruded tetrahedral mesh is not mirror "
            "symmetric (gmsh cuts each extruded prism into three tetrahedra, choosing the face "
            "diagonals by node order), so inflation couples to torsion at the level of the "
            "discretisation error; it falls with the mesh size. An anisotropic fibre can "
            "amplify it.")
    lines += ["", vlib.figure_link("rivlin", "3D vs exact: pressure against inner radius, "
                                   "relative errors of b and lam against P/P_max"), "",
              vlib.figure_link("rivlin_convergence", "relative error at 0.5 P_max against "
                               "the through-wall element size h (log-log) with fitted rates"),
              ""]
    # --- conservation
    lines += ["### Conservation (item 4)", "",
              "Work of the pressure `int P dV` (trapezoid and monotone cubic of P(V), over the "
              "recorded levels; V = the solver's enclosed-volume functional) against the stored "
              "energy `int W dX` (fibre + plug, the solver's quadrature rule, relative to the "
              "reference state) at the last level. The same two quadratures applied to the "
              "exact solution at the same pressures give the quadrature error to expect.", ""]
    body = []
    for level, rows in tables.items():
        wc = work_check(rows)
        ex = exact_work_check([r["pressure_kPa"] for r in rows], tube)
        body.append([level] + [vlib.fmt(wc[k], ".5g") for k in
                               ("stored_energy_uJ", "work_trapezoid_uJ", "work_pchip_uJ")]
                    + [vlib.fmt(d[k], ".2e") for d in (wc, ex)
                       for k in ("mismatch_trapezoid", "mismatch_pchip")])
    lines += [vlib.md_table(["level", "stored energy (uJ)", "work trapezoid", "work PCHIP",
                             "mismatch trap.", "mismatch PCHIP", "exact: trap. quadrature err",
                             "exact: PCHIP quadrature err"], body), ""]
    body = []
    for level, rows in tables.items():
        for r in rows:
            frac = r["pressure_kPa"] / p_lim
            if any(abs(frac - f) < 1e-6 for f in (0.5, 0.95)) or (
                    level == "finer" and r["pressure_kPa"] > 0):
                body.append([level, vlib.fmt(rows[-1]["h_mm"], ".4f"), f"{frac:.2f}",
                             vlib.fmt(r["max_J_error"], ".2e"), vlib.fmt(r["J_err_mid_max"], ".2e"),
                             vlib.fmt(r["J_err_mid_rms"], ".2e")])
    lines += ["Volume error |J - 1| at the quadrature points (degree 2) per mesh level:", "",
              vlib.md_table(["level", "h (mm)", "P / P_max", "max, whole fibre",
                             "max, middle third", "RMS, middle third"], body), ""]
    jmax = max(max(r["max_J_error"] for r in rows) for rows in tables.values())
    jmid = {lv: max(r["J_err_mid_max"] for r in rows) for lv, rows in tables.items()}
    lines += [f"**Incompressibility target** max |J - 1| <= {TARGET_J:g}: measured max over "
              f"the fibre up to {jmax:.2e} ({vlib.verdict(jmax <= TARGET_J)}); the maximum sits "
              "at the re-entrant corners (clamp edge, bond to the stiff plug). In the middle "
              "third: " + ", ".join(f"{lv} {v:.2e}" for lv, v in jmid.items()) + ". The "
              "constraint is weak (P1 multiplier): J - 1 is L2-orthogonal to P1 per element "
              "patch, not zero pointwise; its size at the quadrature points falls with h. The "
              "volumetric penalty (above) reduces it; its price: section 4b.", ""]
    return "\n".join(lines)
