"""Item 2's section of the report (``v_thickwall.report``) and its figure
``figures/v_thickwall.png``, from the cached tables; the section's observations are in
:mod:`thickwall_notes`."""

from __future__ import annotations

import math

from clce_fem.fem.mesh import level_names
from clce_fem.model.presets import DEFAULT_LINE_SEARCH
from validation import thickwall_notes as notes
from validation import vlib
from validation.thickwall_cases import (
    CASES,
    NEAR_LIMIT_KPA,
    TARGET_REL_ERR,
    compare,
    first_limit,
    load,
    long_case,
    pressure_at_diameter,
    quick_pressures,
    reference,
    worst_errors,
)

#: Where the runs with the default `basic` line search stopped, for the tubes whose tables were
#: then made with another one (``--line-search``): (case, mesh level) -> what happened.
BASIC_STOPPED: dict[tuple[str, str], str] = {
    ("twisted_left", "default"): "38.0 kPa (run of 2026-12-16; near 38 kPa every cut pressure "
                                 "step failed after 1-2 Newton iterations with an inverted "
                                 "element)",
    ("twisted_right", "default-p2"): "42.0 kPa (run of 2026-12-17; from 30 kPa on most of its "
                                     "steps failed after 2-6 Newton iterations with an "
                                     "inverted element, the last cut to 0.75 kPa after 15)"}

PANELS = (("diameter_strain", "diameter_strain", "outer diameter strain (mid-length)"),
          ("lam_ff", "length_strain", "far-field axial strain lam - 1"),
          ("twist_ff_deg", "twist_deg", "far-field twist x L0 (deg)"),
          ("thickness_ratio", "thickness_ratio", "thickness ratio (mid-length)"))


def figure(tables, quick: bool) -> None:
    """Draw ``figures/v_thickwall.png``: the 3D far field of ``tables`` (:func:`load`) against
    the thick-wall references, one row of panels per case."""
    plt = vlib.pyplot()
    names = sorted({n for n, _ in tables}, key=list(CASES).index)
    if not names:
        return
    fig, axes = plt.subplots(len(names), 4, figsize=(15, 3.0 * len(names)), squeeze=False)
    for i, name in enumerate(names):
        ref = reference(name, quick)
        P = [r["pressure_kPa"] for r in ref]
        for j, (k3, kt, lab) in enumerate(PANELS):
            ax = axes[i, j]
            ax.plot(P, [r[kt] for r in ref], "k-", lw=1.2, label="thick wall")
            for m, level in enumerate(level_names()):
                rows = tables.get((name, level))
                if not rows:
                    continue
                v = [r[k3] - (1 if k3 == "lam_ff" else 0) for r in rows]
                ax.plot([r["pressure_kPa"] for r in rows], v, "osd^v<"[m], ms=5, mfc="none",
                        color=f"C{m}", label=f"3D {level}")
            ax.set_title(f"{name}: {lab}", fontsize=8)
            ax.grid(alpha=0.3)
            if i == len(names) - 1:
                ax.set_xlabel("pressure (kPa)")
        axes[i, 0].legend(fontsize=7)
    fig.suptitle("long tubes (L0/Rout >= 20): 3D far field vs thick-wall model", fontsize=10)
    fig.tight_layout()
    vlib.savefig(fig, "thickwall")


def report(quick: bool = False) -> str:
    """Markdown section from the cached tables (draws the figure)."""
    tables = load(quick)
    head = "## 2. Thick-wall LCE model against 3D (long tubes)\n\n"
    if not tables:
        return head + "No cached results: run `validation/v_thickwall.py`.\n"
    figure(tables, quick)
    log = vlib.run_log()
    lines = [head.strip(), "",
             "Command: `python -m validation.v_thickwall` (cached: `--reuse`). Paper "
             "material (model 1, r = 5.5, alpha = 0.05, Ns = 8), long tubes (L0: polydomain "
             "22, longitudinal 18, circumferential 30, twisted 17 mm; L0/Rout >= 20), no tip "
             "load, helix angles biased by the 3D solver's imperfection (1e-3 rad) in both "
             "models (the twist of the untwisted alignments is imperfection-driven). Errors "
             "relative to the thick-wall values of b (outer radius), t (wall thickness), lam "
             "(far-field axial stretch) and tau (far-field twist density; only where "
             "|tau| L0 > 5 deg).", ""]
    body = []
    other_ls: list[tuple[str, str, str]] = []
    worst_default = 0.0
    for (name, level), rows in tables.items():
        case = long_case(name, quick_pressures(name) if quick else None)
        c = compare(rows, reference(name, quick), case,
                    None if quick else pressure_at_diameter(name))
        info = log.get(f"thickwall_{name}_{level}" + ("_quick" if quick else ""), {})
        mx = worst_errors(name, level, rows, quick)
        if level == "default":
            worst_default = max([worst_default, *[v for v in mx.values() if not math.isnan(v)]])
        pmax = max((r["pressure_kPa"] for r in rows), default=0)
        ls = rows[-1].get("line_search") or DEFAULT_LINE_SEARCH
        if ls != DEFAULT_LINE_SEARCH:
            other_ls.append((name, level, ls))
        body.append([name, level + ("" if ls == DEFAULT_LINE_SEARCH else f" (line search {ls})"),
                     f"{pmax:g}", info.get("status", "interrupted (no run log)")[:40],
                     *[vlib.fmt(mx[k], ".2e") for k in ("b", "t", "lam", "tau")],
                     vlib.fmt(max((r["J_err_max"] for r in c), default=math.nan), ".2e"),
                     vlib.fmt(max((r["J_err_mid_max"] for r in c), default=math.nan), ".2e"),
                     vlib.fmt(max((r["err_P_at_D"] for r in c), default=math.nan), ".2e"),
                     info.get("newton_its", "-"), info.get("run_s", "-")])
    lines += [vlib.md_table(["case", "mesh", "P reached (kPa)", "status", "max err b",
                             "max err t", "max err lam", "max err tau", "max abs(J-1)",
                             "mid-third abs(J-1)", "max err P at equal b", "Newton its",
                             "time (s)"], body), ""]
    lines.append("*err P at equal b*: the relative difference between the 3D pressure and the "
                 "thick-wall pressure that gives the same mid-length outer radius (its branch, "
                 "0.2 kPa steps, interpolated). Near a limit point b(P) is steep, so a small "
                 "difference in the limit pressure shows as a large error of b at equal P, "
                 "while the pressure at equal b stays well-conditioned. At small pressures it "
                 "is the other way round (the pressure at equal b is then the relative error "
                 "of a small strain), so the targets use it only from "
                 f"{NEAR_LIMIT_KPA:g} kPa below the limit point on; the column gives its "
                 "maximum over the whole range.")
    lines.append("")
    for name, level, ls in other_ls:
        why = BASIC_STOPPED.get((name, level))
        lines.append(f"{name} on the {level} mesh ran with the `{ls}` line search "
                     f"(`--line-search {ls}`)"
                     + (f": with the default `basic` it stopped at {why}." if why else "."))
    if other_ls:
        lines.append("")
    on_default = [name for name, level in tables if level == "default"]
    missing = [name for name in CASES if name not in on_default]
    if on_default:
        lines.append(f"**Target** < 1% on the default mesh ({', '.join(on_default)}): worst "
                     f"{worst_default:.2e}: {vlib.verdict(worst_default < TARGET_REL_ERR)}.")
    cut = [f"{n} ({lv} mesh, last complete level "
           f"{max(r['pressure_kPa'] for r in rows):g} kPa)" for (n, lv), rows in tables.items()
           if f"thickwall_{n}_{lv}" + ("_quick" if quick else "") not in log]
    if cut:
        lines.append("Interrupted before its last level (no run-log entry; stopped on "
                     "2026-12-16 when the machine was needed for other work): "
                     + ", ".join(cut) + "; its rows are the levels it completed.")
    if missing:
        lines.append(f"Not run on the default mesh (compute budget of the validation runs; coarse "
                     f"only): {', '.join(missing)}. Coarse-mesh errors above are upper "
                     "bounds of the default ones if the mesh convergence of section 1 holds.")
        if "twisted_right" in missing and ("longitudinal", "default") in tables:
            info = log.get("thickwall_longitudinal_default", {})
            lines.append("On 2026-12-16 twisted_right was not started on the default mesh: at "
                         f"the longitudinal default run's rate ({info.get('newton_its', '?')} "
                         f"Newton iterations in {info.get('run_s', '?')} s) its coarse run's "
                         f"{log.get('thickwall_twisted_right_coarse', {}).get('newton_its', '?')}"
                         " iterations would not have finished before the machine was needed "
                         "for other work.")
    lines += notes.twist(tables, quick) + notes.geometry(tables, quick)
    if not quick:
        reach, short = [], []
        for name in CASES:
            lim = first_limit(name)
            got = max((max(r["pressure_kPa"] for r in rows) for (n, lv), rows in tables.items()
                       if n == name and lv == "default"), default=None)
            if lim is not None and lim[0] == "jump" and (got is None or got < lim[1] - 1e-6):
                short.append(name)
            where = ("not run on the default mesh" if got is None
                     else f"default mesh to {got:g} kPa")
            what = ("no jump or maximum below 1.5x the last level" if lim is None else
                    f"first {'snap' if lim[0] == 'jump' else 'pressure maximum'} between "
                    f"{lim[1]:g} and {lim[2]:g} kPa")
            reach.append(f"{name}: {where}; thick wall {what}")
        lines += ["", "**Range.** The target asks for the whole pressure range up to the first "
                  "jump. Thick-wall branch (3D solver's imperfection, 0.2 kPa steps) against "
                  "the 3D range: " + "; ".join(reach) + ". At a pressure maximum the "
                  "pressure-controlled 3D branch must stop short of it. "
                  + (f"Not covered up to the thick-wall snap (MISSED in the targets table): "
                     f"{', '.join(short)}"
                     + ("; the longitudinal tube's 3D pressure-controlled branch ends near 40 "
                        "kPa (its twist instability, 'Findings'); on the coarse mesh the arc "
                        "length (`--snap arc-length`, every state checked stable) follows the "
                        "path from there to 49 kPa, on which the tube twists fast at slowly "
                        "rising pressure, as the thick-wall tube does; the default mesh has not "
                        "been run that way yet" if "longitudinal" in short
                        else "") + "." if short else "")]
    lines += notes.stability(tables)
    lines += ["", vlib.figure_link("thickwall", "3D far field (markers) against the thick-wall "
                                   "model (lines), long tubes"), "",
              "End effects at the paper's real lengths (clamp, plug, tip load): section 7, "
              "figure `v_end_effects.png`.", ""]
    return "\n".join(lines)
