"""Incompressibility of the LCE with the volumetric penalty (item 4 of the validation report).

The default mixed form enforces ``J = 1`` only weakly (``J - 1`` orthogonal to the P1
multiplier space), so ``J`` varies inside each element by about 1e-2 on the coarse mesh. The
option ``SolverOptions(bulk_ratio=k)`` (``--bulk-ratio k``) adds ``kappa/2 (J - 1)^2`` with
``kappa = k mu`` on top of the multiplier (an augmented Lagrangian). This script runs the long
tubes of item 2 (``v_thickwall.py``: L0/Rout >= 20, no tip load) with ``k = 100`` and sets them
beside the runs without it and the thick-wall model: does the penalty hold ``|J - 1|`` within
1e-3, and does it lock (stiffen) the fibre?

Then the penalty's strength itself: Rivlin's neo-Hookean tube (``v_rivlin.py``, default mesh)
for each ``kappa / mu`` whose table is cached (``--rivlin-kappas 300,1000`` runs more,
``--rivlin-levels fine`` on other meshes): how far
``|J - 1|`` falls, and how much the errors against the exact solution and the Newton
iterations rise.

    python -m validation.v_penalty [--quick] [--reuse] [--cases circumferential,...]
                                   [--levels coarse] [--snap arc-length]
                                   [--rivlin-kappas 100,300,1000]

Outputs ``data/v_thickwall_<case>_<level>_k100.csv``; the runs without the penalty are
``v_thickwall.py``'s own tables; the sweep's ``data/v_rivlin_default_k<kappa>.csv`` and
``figures/v_penalty_sweep.png``. Coarse mesh: 1-5 min per case; each Rivlin default-mesh run
8-10 min.
"""

from __future__ import annotations

import argparse
import math
import sys

from clce_fem.fem.fibre import SolverOptions
from clce_fem.fem.numerics import PENALTY_BULK_RATIO
from clce_fem.model.presets import SNAP_METHODS
from validation import v_rivlin as rv
from validation import v_thickwall as tw
from validation import vlib, vrun

#: The penalty over the fibre's shear modulus, ``kappa / mu``.
BULK = PENALTY_BULK_RATIO
#: The long tubes run (the twisted one, right-handed, for the fibres that twist).
CASES = ("circumferential", "polydomain", "twisted_right")
TARGET_J = vlib.TARGET_J
QUANTITIES = ("b", "t", "lam", "tau")


def table(name: str, level: str, quick: bool = False, bulk: float = BULK) -> str:
    """The table of case ``name`` on ``level`` (``bulk`` 0: ``v_thickwall.py``'s own run)."""
    return vlib.variant_name(f"thickwall_{name}_{level}", quick, bulk=bulk)


def run(cases: list[str], levels: list[str], quick: bool, reuse: bool,
        snap: str | None = None) -> None:
    """The long tubes with the penalty, each on each of ``levels``; ``snap``: as
    ``v_thickwall.py --snap`` (None: a run stops where its pressure steps stall)."""
    opts = SolverOptions(bulk_ratio=BULK)
    for name in cases:
        case = tw.long_case(name, tw.quick_pressures(name) if quick else None)
        for level in (["coarse"] if quick else levels):
            vrun.run_3d(table(name, level, quick), case, level, opts, reuse=reuse,
                        snap=snap, stability=snap is not None,
                        extra={"level": level, "bulk_ratio": BULK})


def summary(name: str, level: str, quick: bool = False) -> dict | None:
    """Worst errors against the thick-wall model with and without the penalty over their
    common pressures, ``|J - 1|`` (middle third, whole fibre) and the Newton iterations;
    None without both tables."""
    with_k = vlib.read_table(table(name, level, quick))
    without = vlib.read_table(table(name, level, quick, bulk=0.0))
    if not with_k or not without:
        return None
    log = vlib.run_log()
    common = ({round(r["pressure_kPa"], 6) for r in with_k}
              & {round(r["pressure_kPa"], 6) for r in without})
    out = {"pressures": sorted(p for p in common if p > 0),
           "status": log.get(table(name, level, quick), {}).get("status", "cached"),
           "reached": max(r["pressure_kPa"] for r in with_k)}
    if not out["pressures"]:
        return out
    case = tw.long_case(name, tw.quick_pressures(name) if quick else None)
    ref = tw.reference(name, quick)
    for key, rows, tag in (("k", with_k, table(name, level, quick)),
                           ("0", without, table(name, level, quick, bulk=0.0))):
        rows = [r for r in rows if round(r["pressure_kPa"], 6) in common]
        c = tw.compare(rows, ref, case)
        for q in QUANTITIES:
            vals = [x[f"err_{q}"] for x in c if not math.isnan(x[f"err_{q}"])]
            out[f"err_{q}_{key}"] = max(vals) if vals else math.nan
        out[f"J_mid_{key}"] = max(r["J_err_mid_max"] for r in rows if r["pressure_kPa"] > 0)
        out[f"J_all_{key}"] = max(r["max_J_error"] for r in rows if r["pressure_kPa"] > 0)
        out[f"its_{key}"] = log.get(tag, {}).get("newton_its", "-")
        out[f"dD_{key}"] = rows[-1]["diameter_strain"]
    return out


def _present(quick: bool) -> list[tuple[str, str, dict]]:
    found = []
    for name in CASES:
        for level in ("coarse", "default"):
            s = summary(name, level, quick)
            if s is not None:
                found.append((name, level, s))
    return found


def targets(quick: bool = False) -> list[dict]:
    """Item 4 with the penalty: ``|J - 1| <= 1e-3`` in the middle third of each long tube."""
    return [{"item": "4", "check": f"max abs(J - 1), middle third, {name} long tube, {level} "
             f"mesh, kappa = {BULK:g} mu (v_penalty.py)", "target": "<= 1e-3",
             "measured": (f"{s['J_mid_k']:.2e} (without: {s['J_mid_0']:.2e})" if "J_mid_k" in s
                          else f"run {s['status']} at {s['reached']:g} kPa"),
             "ok": "J_mid_k" in s and s["J_mid_k"] <= TARGET_J}
            for name, level, s in _present(quick)] + [
        {"item": "4", "check": f"max abs(J - 1), middle third, Rivlin tube, best of the "
         f"penalty sweep ({best['level']} mesh, kappa = {best['kappa']:g} mu; v_penalty.py)",
         "target": "<= 1e-3", "measured": f"{best['J_mid']:.2e}", "ok": best["J_mid"] <= TARGET_J}
        for best in [min((r for rows in sweeps(quick).values() for r in rows),
                         key=lambda r: r["J_mid"], default=None)] if best]


#: The mesh level of the penalty sweep on Rivlin's tube (the others are shown where cached).
SWEEP_LEVEL = "default"
#: Why a sweep run stopped short of 0.95 P_max: (mesh level, kappa / mu) -> what happened.
STOPPED: dict[tuple[str, float], str] = {
    ("fine", 1000.0): "stopped by hand on 2026-12-17 after 35 min: its step from 0.75 to 0.95 "
                      "P_max was cut twice (NaN after 2-3 Newton iterations, an inverted "
                      "element) and the third try had not converged after 9 more minutes"}


def rivlin_sweep(quick: bool = False, level: str = SWEEP_LEVEL,
                 incomplete: list | None = None) -> list[dict]:
    """Per cached ``kappa / mu`` (0: no penalty) of Rivlin's tube on ``level``: the worst
    relative error of b, lam, t up to 0.9 P_max, max ``|J - 1|`` in the middle third over all
    pressures and at 0.5 P_max, Newton iterations; sorted by kappa. Only complete runs (to
    0.95 P_max); the others are appended to ``incomplete`` if given."""
    tube = rv.exact_tube()
    base = rv.table_name(level, quick)
    kappas = {0.0} | {float(p.stem.removeprefix(f"v_{base}_k")) for p in
                      vlib.data_path().glob(f"v_{base}_k*.csv") if not p.stem.endswith("_quick")}
    out = []
    for k in sorted(kappas):
        name = rv.table_name(level, quick, bulk=k)
        c = rv.compare(vlib.read_table(name) or [], tube)
        if not c or max(r["p_fraction"] for r in c) < 0.95 - 1e-6:
            if c and incomplete is not None:
                incomplete.append({"level": level, "kappa": k, "J_mid": max(
                    r["J_err_mid_max"] for r in c), "reached": max(r["p_fraction"] for r in c),
                    "status": vlib.run_log().get(name, {}).get("status", "no run log")})
            continue
        half = [r["J_err_mid_max"] for r in c if abs(r["p_fraction"] - 0.5) < 1e-6]
        out.append({"level": level, "kappa": k,
                    "worst_err": max(r[f"err_{q}"] for r in c if r["p_fraction"] <= 0.9 + 1e-9
                                     for q, _ in rv.QUANTITIES),
                    "J_mid": max(r["J_err_mid_max"] for r in c),
                    "J_mid_half": half[0] if half else math.nan,
                    "its": vlib.run_log().get(name, {}).get("newton_its", "?")})
    return out


def sweeps(quick: bool = False, incomplete: list | None = None) -> dict[str, list[dict]]:
    """:func:`rivlin_sweep` of every straight-sided level with a penalty run cached (at least
    two kappas, the run without the penalty included); the runs short of 0.95 P_max are
    appended to ``incomplete`` if given."""
    out = {lv: rivlin_sweep(quick, lv, incomplete) for lv in rv.LEVEL_NAMES}
    return {lv: rows for lv, rows in out.items() if len(rows) >= 2}


def _saturation(rows: list[dict]) -> str:
    """How |J - 1| falls between the two largest kappas of the sweep, against 1/kappa."""
    k = [r for r in rows if r["kappa"] > 0]
    if len(k) < 2:
        return ""
    a, b = k[-2], k[-1]
    fall, ratio = a["J_mid"] / b["J_mid"], b["kappa"] / a["kappa"]
    text = (f"From kappa = {a['kappa']:g} to {b['kappa']:g} mu ({ratio:.3g}x) the middle-third "
            f"maximum goes {a['J_mid']:.2e} -> {b['J_mid']:.2e} and the worst error "
            f"{a['worst_err']:.2e} -> {b['worst_err']:.2e}")
    if fall < 0.5 * ratio:
        text += (": no longer like 1/kappa. The P2 displacement cannot make J = 1 at every "
                 "quadrature point of the tube's large, non-polynomial deformation")
        if b["worst_err"] > a["worst_err"]:
            text += (", so a stiffer penalty trades a small further fall of |J - 1| for a "
                     "stiffer tube (mild locking) and more Newton iterations")
    return text + "."


def sweep_lines(quick: bool = False) -> list[str]:
    """The kappa sweep's table, figure and target row text."""
    short: list[dict] = []
    found = sweeps(quick, short)
    rows = found.get(SWEEP_LEVEL, [])
    if len(rows) < 2:
        return []
    plt = vlib.pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4.0))
    for i, (level, lrows) in enumerate(found.items()):
        x = [max(r["kappa"], 1.0) for r in lrows]
        for key, lab, m in (("J_mid", "max |J - 1|, middle third, to 0.95 P_max", "o-"),
                            ("J_mid_half", "the same at 0.5 P_max", "s:"),
                            ("worst_err", "worst rel. error of b, lam, t", "d--")):
            ax.loglog(x, [r[key] for r in lrows], m, color=f"C{i}", mfc="none",
                      label=f"{level}: {lab}")
    ax.axhline(TARGET_J, color="k", lw=0.8, ls=":", label="item 4 target |J - 1| = 1e-3")
    ax.axhline(5e-3, color="C7", lw=0.8, ls=":", label="item 1 target error 0.5%")
    ax.set_xlabel("kappa / mu (0 plotted at 1)")
    ax.set_title("Rivlin's tube: the volumetric penalty", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    vlib.savefig(fig, "penalty_sweep")
    body = [[r["level"], f"{r['kappa']:g}", f"{r['worst_err']:.2e}", f"{r['J_mid']:.2e}",
             vlib.fmt(r["J_mid_half"], ".2e"), r["its"]]
            for lrows in found.values() for r in lrows]
    ks = ",".join(f"{r['kappa']:g}" for r in rows if r["kappa"] > 0)
    best = min((r for lrows in found.values() for r in lrows), key=lambda r: r["J_mid"])
    others = [lv for lv in found if lv != SWEEP_LEVEL]
    left_out = ("Left out, as they did not reach 0.95 P_max: " + "; ".join(
        f"{r['level']} mesh, kappa = {r['kappa']:g} mu ({r['status']} at "
        f"{r['reached']:.2f} P_max"
        + (f", {STOPPED[(r['level'], r['kappa'])]}" if (r["level"], r["kappa"]) in STOPPED
           else "")
        + f"; max |J - 1| in the middle third up to there {r['J_mid']:.2e})" for r in short)
        + ".") if short else ""
    return ["### The penalty's strength (Rivlin's tube)", "",
            f"Command: `python -m validation.v_penalty --rivlin-kappas {ks}` (runs "
            f"`v_rivlin.py --levels {SWEEP_LEVEL} --bulk-ratio K` for each"
            + (f"; `--rivlin-levels {','.join(others)}` the other meshes" if others else "")
            + "). Neo-Hookean tube of section 1, pressures to 0.95 P_max:", "",
            vlib.md_table(["mesh", "kappa / mu", "worst error of b, lam, t (P <= 0.9 P_max)",
                           "max abs(J-1) middle third, all P", "the same at 0.5 P_max",
                           "Newton its"], body), "",
            f"The smallest max |J - 1| in the middle third is {best['J_mid']:.2e} "
            f"({best['level']} mesh, kappa = {best['kappa']:g} mu): "
            f"{vlib.verdict(best['J_mid'] <= TARGET_J)} against {TARGET_J:g} at all pressures. "
            + _saturation(rows) + (" " + left_out if left_out else ""), "",
            vlib.figure_link("penalty_sweep", "max |J - 1| and the errors against the exact "
                             "solution against kappa / mu"), ""]


def report(quick: bool = False) -> str:
    """Markdown section from the cached tables."""
    found = _present(quick)
    head = "## 4b. Incompressibility of the LCE long tubes with the volumetric penalty"
    if not found:
        return (f"{head}\n\nNo cached results: run `python -m validation.v_penalty`"
                f"{' --quick' if quick else ''}.\n")
    body, stopped = [], []
    for name, level, s in found:
        if "J_mid_k" not in s:
            stopped.append(f"{name} ({level} mesh): {s['status']} (reached {s['reached']:g} "
                           "kPa)")
            continue
        errs = [f"{vlib.fmt(s[f'err_{q}_0'], '.2e')} -> {vlib.fmt(s[f'err_{q}_k'], '.2e')}"
                for q in QUANTITIES]
        body.append([name, level, f"{s['pressures'][0]:g}-{s['pressures'][-1]:g}", *errs,
                     f"{s['J_mid_0']:.2e} -> {s['J_mid_k']:.2e}",
                     f"{s['J_all_0']:.2e} -> {s['J_all_k']:.2e}",
                     f"{s['its_0']} -> {s['its_k']}"])
    lines = [head, "",
             f"Command: `python -m validation.v_penalty` (`--reuse`: from the tables). The long "
             f"tubes of section 2 (L0/Rout >= 20, no tip load) with `SolverOptions(bulk_ratio="
             f"{BULK:g})` (`--bulk-ratio {BULK:g}`: kappa/2 (J - 1)^2, kappa = {BULK:g} mu, on "
             "top of the P1 multiplier), against the runs without it (section 2's tables) and "
             "the thick-wall model, over their common pressure levels. Each cell: without -> "
             "with the penalty. Errors relative, as in section 2 (tau only where the tube "
             "twists by more than 5 deg).", "",
             vlib.md_table(["case", "mesh", "P (kPa)", "max err b", "max err t", "max err lam",
                            "max err tau", "max abs(J-1) middle third",
                            "max abs(J-1) whole fibre", "Newton its"], body), ""]
    if stopped:
        lines += ["Runs with the penalty that did not reach their first level: "
                  + "; ".join(stopped) + ".", ""]
    met = [s["J_mid_k"] <= TARGET_J for _, _, s in found if "J_mid_k" in s]
    lines.append(f"**Target** |J - 1| <= {TARGET_J:g} in the fibre's middle third with the "
                 f"penalty: {sum(met)} of {len(met)} runs "
                 f"({vlib.verdict(all(met))}). The whole-fibre maximum sits at the clamp and "
                 "plug corners (stress singularities). A locking penalty would stiffen the tube "
                 "and raise the errors against the thick-wall model; the columns above show "
                 "how much they move, and what the penalty costs in Newton iterations. It "
                 "stays an option (`--bulk-ratio`), off by default.")
    lines += ["", *sweep_lines(quick)]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--levels", default="coarse", help="comma list (default: coarse)")
    ap.add_argument("--snap", default=None, choices=SNAP_METHODS,
                    help="pass a stalled pressure-controlled branch this way (default: stop)")
    ap.add_argument("--rivlin-kappas", default="",
                    help="comma list of kappa/mu: Rivlin's tube on the default mesh with each "
                         "(the penalty sweep; default: none run, the cached ones reported)")
    ap.add_argument("--rivlin-levels", default=SWEEP_LEVEL,
                    help=f"comma list of meshes for --rivlin-kappas (default {SWEEP_LEVEL})")
    args = ap.parse_args(argv)
    bad = [lv for lv in args.rivlin_levels.split(",") if lv not in rv.LEVEL_NAMES]
    if bad:
        ap.error(f"--rivlin-levels {','.join(bad)}: unknown; allowed "
                 f"{', '.join(rv.LEVEL_NAMES)}")
    try:
        kappas = [float(k) for k in args.rivlin_kappas.split(",") if k]
    except ValueError:
        ap.error(f"--rivlin-kappas {args.rivlin_kappas!r}: expected numbers >= 0")
    if any(not k >= 0 for k in kappas):
        ap.error(f"--rivlin-kappas {args.rivlin_kappas}: kappa/mu out of range, allowed >= 0")
    cases = ["circumferential"] if args.quick else args.cases.split(",")
    if kappas:
        for k in kappas:
            rv.run(args.rivlin_levels.split(","), args.quick, args.reuse, bulk=k)
    else:
        run(cases, args.levels.split(","), args.quick, args.reuse, args.snap)
    if vlib.is_root():
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
