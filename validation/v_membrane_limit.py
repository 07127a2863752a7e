"""The thin-membrane limit (item 3 of the validation report).

The circumferential fibre (paper material, model 1) with inner radius ``Rin = 1`` mm and wall
``t = w Rin`` for ``w = t/Rin`` from 0.5 down to 0.02, a long tube (``L0 = 20 Rout``), no tip load,
at the pressure ``P = PHAT mu w`` (kPa; the membrane's load parameter ``P Rin/(mu t)`` is then
the same for every wall, so the states are comparable). The paper's membrane model
(:mod:`clce_fem.reduced.membrane`) is compared with

* the thick-wall model (:mod:`clce_fem.reduced.thickwall`) for every ``w`` (**a proxy for 3D**: it
is
  exact for a long tube and item 2 checks it against 3D), and
* the 3D far field for the thicker walls (``w >= 0.1``; at ``w = 0.1`` the element aspect
  ratio near 4 takes 72 126 cells, 376 077 unknowns, ~3 min; every halving of ``w`` needs 4x
  the cells, so ``w = 0.05`` would take ~1.5e6 unknowns: not attempted).

Errors: the membrane's hoop strain ``eta - 1`` against the outer- and the mean-radius diameter
strain of the reference, and its axial strain against ``lam - 1``; the log-log slope against
``w`` is the rate (expected 1: the membrane drops O(t/R) terms).

    python -m validation.v_membrane_limit [--quick] [--reuse] [--no-3d]

Outputs ``data/v_membrane_limit.csv``, ``data/v_membrane_limit_3d_<w>.csv``,
``figures/v_membrane_limit.png``. Runtime: reduced models seconds; 3D ~6 min.
"""

from __future__ import annotations

import argparse
import math
import sys

from clce_fem.fem.mesh import MeshSizes
from validation import vlib, vrun
from validation.vlib import pointwise_case

RIN = 1.0
WALLS = (0.5, 0.35, 0.2, 0.1, 0.05, 0.02)
WALLS_3D = (0.5, 0.35, 0.2, 0.1)
PHAT = 0.2
ALIGNMENT = "circumferential"


def wall_case(w: float):
    rout = RIN * (1 + w)
    from clce_fem.model import presets

    P = PHAT * presets.MU[ALIGNMENT] * w
    return pointwise_case(ALIGNMENT, rin=RIN, rout=rout, length=float(math.ceil(20 * rout)),
                     tip_load=False, pmax=P, dp=P)


def mesh_for(w: float) -> MeshSizes:
    """Two tets through the wall; circumferential and axial sizes at most 4x the radial one
    (coarse-level values as the upper bounds)."""
    t = w * RIN
    hr = t / 2
    n_circ = max(16, 4 * math.ceil(2 * math.pi * RIN * (1 + w / 2) / (4 * hr) / 4))
    axial = min(1.0, 4 * hr)
    return MeshSizes(n_wall=2, n_circ=n_circ, axial_size=axial, end_axial_size=axial / 2)


def reduced_rows() -> list[dict]:
    rows = []
    for w in WALLS:
        case = wall_case(w)
        P = case.loading.pmax
        m = vrun.reduced_sweep(case, "membrane", [P])[-1]
        t = vrun.reduced_sweep(case, "thickwall", [P])[-1]
        mean_dd = 0.5 * (t["diameter_strain"] + t["inner_diameter_strain"])
        rows.append({"w": w, "pressure_kPa": P, "memb_eta_m1": m["diameter_strain"],
                     "memb_lam_m1": m["length_strain"], "tw_outer_dD": t["diameter_strain"],
                     "tw_inner_dD": t["inner_diameter_strain"], "tw_mean_dD": mean_dd,
                     "tw_lam_m1": t["length_strain"],
                     "err_dD_outer": vlib.rel_err(m["diameter_strain"], t["diameter_strain"]),
                     "err_dD_mean": vlib.rel_err(m["diameter_strain"], mean_dd),
                     "err_dL": vlib.rel_err(m["length_strain"], t["length_strain"])})
    return rows


def run(quick: bool, reuse: bool, with_3d: bool) -> None:
    if not (reuse and vlib.read_table("membrane_limit")):
        vlib.write_table("membrane_limit", reduced_rows())
    if not with_3d:
        return
    for w in ((0.35,) if quick else WALLS_3D):
        vrun.run_3d(f"membrane_limit_3d_{w:g}" + ("_quick" if quick else ""), wall_case(w),
                    mesh_for(w), reuse=reuse, extra={"w": w})


def rows_3d(quick: bool) -> list[dict]:
    out = []
    red = {r["w"]: r for r in vlib.read_table("membrane_limit") or []}
    for w in WALLS_3D:
        rows = vlib.read_table(f"membrane_limit_3d_{w:g}" + ("_quick" if quick else ""))
        if not rows or w not in red or rows[-1]["pressure_kPa"] <= 0:
            continue
        r, m = rows[-1], red[w]
        mean_dd = 0.5 * (r["diameter_strain"] + r["inner_diameter_strain"])
        out.append({"w": w, "3d_outer_dD": r["diameter_strain"], "3d_mean_dD": mean_dd,
                    "3d_lam_m1": r["lam_ff"] - 1,
                    "err_dD_outer": vlib.rel_err(m["memb_eta_m1"], r["diameter_strain"]),
                    "err_dD_mean": vlib.rel_err(m["memb_eta_m1"], mean_dd),
                    "err_dL": vlib.rel_err(m["memb_lam_m1"], r["lam_ff"] - 1),
                    # proxy check in item 2's convention: error of the outer radius
                    "tw_vs_3d_dD": (abs(m["tw_outer_dD"] - r["diameter_strain"])
                                    / (1 + r["diameter_strain"])),
                    "max_J_error": r["max_J_error"]})
    return out


def targets(quick: bool = False) -> list[dict]:
    """Item 3: the membrane model converges to the thick-wall one at rate ~1 in t/R."""
    red = vlib.read_table("membrane_limit")
    if not red:
        return []
    w = [r["w"] for r in red]
    rate = vlib.fit_rate(w, [r["err_dD_outer"] for r in red])
    out = [{"item": "3", "check": f"membrane vs thick wall (proxy for 3D), t/Rin "
            f"{max(w):g} -> {min(w):g}: rate of the diameter-strain error", "target": "~1",
            "measured": f"{rate:.2f} (error {red[-1]['err_dD_outer']:.1e} at {min(w):g})",
            "ok": abs(rate - 1) < 0.2}]
    d3 = rows_3d(quick)
    if d3:
        worst = max(r["tw_vs_3d_dD"] for r in d3)
        out.append({"item": "3", "check": "thick wall vs 3D at t/Rin = " + ", ".join(
            f"{r['w']:g}" for r in d3) + " (rel. error of the outer radius)",
            "target": "proxy valid",
            "measured": f"{worst:.2e}", "ok": None})
    return out


def report(quick: bool = False) -> str:
    head = "## 3. Thin-membrane limit"
    red = vlib.read_table("membrane_limit")
    if not red:
        return head + "\n\nNo cached results: run `validation/v_membrane_limit.py`.\n"
    d3 = rows_3d(quick)
    plt = vlib.pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    rates = {}
    w = [r["w"] for r in red]
    for k, (key, lab) in enumerate((("err_dD_outer", "hoop strain vs outer dD/D0"),
                                    ("err_dD_mean", "hoop strain vs mean-radius strain"),
                                    ("err_dL", "axial strain"))):
        e = [r[key] for r in red]
        rates[key] = vlib.fit_rate(w, e)
        ax.loglog(w, e, "o-", color=f"C{k}",
                  label=f"membrane vs thick wall (proxy): {lab}, rate {rates[key]:.2f}")
        if d3:
            ax.loglog([r["w"] for r in d3], [r[key] for r in d3], "s", ms=8, mfc="none",
                      color=f"C{k}", label=f"membrane vs 3D: {lab}")
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks(list(WALLS), [f"{x:g}" for x in WALLS])
    ax.set_xlabel("wall / inner radius  t/Rin")
    ax.set_ylabel("relative error of the membrane model")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6)
    ax.set_title(f"thin-wall limit, circumferential LCE, P Rin/(mu t) = {PHAT:g}", fontsize=9)
    fig.tight_layout()
    vlib.savefig(fig, "membrane_limit")
    body = [[vlib.fmt(r["w"]), vlib.fmt(r["pressure_kPa"], ".4g"),
             vlib.fmt(r["memb_eta_m1"], ".5f"), vlib.fmt(r["tw_outer_dD"], ".5f"),
             vlib.fmt(r["tw_mean_dD"], ".5f"), vlib.fmt(r["memb_lam_m1"], ".5f"),
             vlib.fmt(r["tw_lam_m1"], ".5f"), vlib.fmt(r["err_dD_outer"], ".2e"),
             vlib.fmt(r["err_dD_mean"], ".2e"), vlib.fmt(r["err_dL"], ".2e")] for r in red]
    lines = [head, "", "Command: `python -m validation.v_membrane_limit` (cached: `--reuse`). "
             f"Circumferential LCE, Rin = {RIN:g} mm, L0 = 20 Rout, no tip load, "
             f"P = {PHAT:g} mu t/Rin. Reference: **the thick-wall model as a proxy for 3D** "
             "for all walls (exact for a long tube; item 2 checks it against 3D), and the 3D "
             f"far field for t/Rin >= {min(WALLS_3D):g} (squares in the figure; for an "
             "element aspect ratio of 4 every halving of the wall needs 4x the cells: "
             "~1.5e6 unknowns at 0.05, not attempted).", "",
             vlib.md_table(["t/Rin", "P (kPa)", "membrane eta-1", "thick dD/D0 outer",
                            "thick mean-radius strain", "membrane lam-1", "thick lam-1",
                            "err vs outer", "err vs mean", "err axial"], body), "",
             "Fitted rates (log-log, all walls): " + ", ".join(
                 f"{k} {v:.2f}" for k, v in rates.items()) + " (expected 1).", ""]
    if d3:
        body = [[vlib.fmt(r["w"]), vlib.fmt(r["3d_outer_dD"], ".5f"),
                 vlib.fmt(r["3d_lam_m1"], ".5f"), vlib.fmt(r["err_dD_outer"], ".2e"),
                 vlib.fmt(r["err_dL"], ".2e"), vlib.fmt(r["tw_vs_3d_dD"], ".2e"),
                 vlib.fmt(r["max_J_error"], ".2e")] for r in d3]
        lines += [vlib.md_table(["t/Rin", "3D dD/D0 outer", "3D lam-1", "membrane err vs 3D "
                                 "outer", "membrane err axial", "thick wall vs 3D (outer radius)",
                                 "max abs(J-1)"], body), ""]
    lines += [vlib.figure_link("membrane_limit", "membrane-model error against wall/radius"), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--no-3d", action="store_true")
    args = ap.parse_args(argv)
    run(args.quick, args.reuse, not args.no_3d)
    if vlib.is_root():
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
