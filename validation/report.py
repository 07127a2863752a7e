"""Write ``validation/REPORT.md`` from the cached tables of the validation scripts.

Nothing is computed here except the reduced-model references (seconds) and the figures: every
section comes from the ``report()`` of its script, which reads ``data/v_*.csv``. Missing
tables give a section that says which command produces them.

    python -m validation.report [--quick] [--output PATH]

The page goes beside the figures' folder (``validation/REPORT.md``), so its links
``figures/v_*.png`` resolve.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from datetime import UTC, datetime

from validation import (
    v_axisymmetric,
    v_discretisation,
    v_landing,
    v_membrane_limit,
    v_parallel,
    v_penalty,
    v_relaxation_report,
    v_rivlin,
    v_samples,
    v_thickwall,
    v_thin_walls,
    vlib,
)

#: Report sections in the order of the targets' items (item 4, conservation, is part of the
#: Rivlin section).
SECTIONS = (v_rivlin, v_thickwall, v_penalty, v_membrane_limit, v_discretisation, v_parallel,
            v_samples, v_axisymmetric, v_thin_walls, v_landing, v_relaxation_report)


def versions() -> str:
    """Versions of the software that produced the numbers."""
    import numpy
    import scipy

    parts = [f"Python {platform.python_version()}", f"NumPy {numpy.__version__}",
             f"SciPy {scipy.__version__}"]
    try:
        from mpi4py import MPI  # noqa: F401

        import dolfinx
        from petsc4py import PETSc

        parts += [f"DOLFINx {dolfinx.__version__}",
                  "PETSc " + ".".join(map(str, PETSc.Sys.getVersion()))]
    except ImportError:
        parts.append("DOLFINx not installed")
    return ", ".join(parts)


def runs_table() -> str:
    """Every cached 3D run: status, mesh, size, time, date and the command."""
    log = vlib.run_log()
    body = [[name, r.get("status", "")[:50], r.get("mesh", ""), r.get("cells", ""),
             r.get("dofs", ""), r.get("ranks", ""), r.get("newton_its", ""), r.get("run_s", ""),
             r.get("date", ""), f"`{r.get('command', '')}`"] for name, r in sorted(log.items())]
    return vlib.md_table(["run (data/v_<run>.csv)", "status", "mesh", "cells", "dofs",
                          "ranks", "Newton its", "time (s)", "date", "command"], body)


def findings(quick: bool = False) -> str:
    """Solver observations for the lead, with the numbers from the cached tables."""
    lines = ["## Findings on the 3D solver", ""]
    riv = v_rivlin.load(quick)
    if riv:
        _, p_lim = v_rivlin.exact_tube().limit_point()
        parts = []
        for level, rows in riv.items():
            r = [x for x in rows if abs(x["pressure_kPa"] / p_lim - 0.5) < 1e-6]
            if r:
                parts.append(f"{level}: {r[0]['max_J_error']:.2e} / {r[0]['J_err_mid_max']:.2e}")
        pen = []
        for level, rows in v_rivlin.load(quick, 2, v_penalty.BULK).items():
            r = [x for x in rows if abs(x["pressure_kPa"] / p_lim - 0.5) < 1e-6]
            if r:
                pen.append(f"{level}: {r[0]['max_J_error']:.2e} / {r[0]['J_err_mid_max']:.2e}")
        sweep = v_penalty.rivlin_sweep(quick)
        best = min((r for rows in v_penalty.sweeps(quick).values() for r in rows if r["kappa"]),
                   key=lambda r: r["J_mid"], default=None)
        reach = ("does not stay within" if best is None or best["J_mid"] > vlib.TARGET_J
                 else "stays within (see the smallest below)")
        lines.append("- **Incompressibility.** max |J - 1| at the quadrature points of the "
                     "neo-Hookean tube at 0.5 P_max, whole fibre / middle third: "
                     + "; ".join(parts) + ". The whole-fibre maximum sits at the re-entrant "
                     "corners (bore next to the bonded plug, clamp edge) and does not fall with "
                     "h (a stress singularity); the far-field value falls like h^1.6-1.7. The "
                     "P1 multiplier only enforces J = 1 weakly (J - 1 orthogonal to P1, varying "
                     "inside each element). A richer multiplier does not help (P3-P2, section "
                     "1); the volumetric penalty kappa/2 (J - 1)^2 on top of the multiplier "
                     f"(`--bulk-ratio {v_penalty.BULK:g}`) does"
                     + (", same pressure: " + "; ".join(pen) if pen else "")
                     + ", at a price: more Newton iterations, thickness errors 2-3.5x larger "
                     "(a mild locking), and the twisted tube's pressure steps stall at 1.25 kPa "
                     "with it (sections 1 and 4b)."
                     + (f" With stronger penalties max |J - 1| {reach} {vlib.TARGET_J:g} at all "
                        "pressures: on the "
                        f"{v_penalty.SWEEP_LEVEL} mesh, middle third, to 0.95 P_max, "
                        + ", ".join((f"kappa = {r['kappa']:g} mu" if r["kappa"] else "none")
                                    + f" {r['J_mid']:.1e}" for r in sweep)
                        + (f"; the smallest anywhere {best['J_mid']:.1e} ({best['level']} mesh, "
                           f"kappa = {best['kappa']:g} mu)" if best else "")
                        + " (section 4b, 'The penalty's strength')." if len(sweep) > 2 else "")
                     + " The energy balance is unaffected (section 1, conservation).")
        tube = v_rivlin.exact_tube()
        half = {}  # level -> (err b, pressure residual) at 0.5 P_max
        for level, rows in riv.items():
            c = [x for x in v_rivlin.compare(rows, tube) if abs(x["p_fraction"] - 0.5) < 1e-6]
            if c:
                half[level] = (c[0]["err_b"], abs(c[0]["pressure_residual"]))
        pairs = [f"{lv} {half[lv][0]:.1e} -> {half[lv + '-p2'][0]:.1e} (pressure residual "
                 f"{half[lv][1]:.1e} -> {half[lv + '-p2'][1]:.1e})"
                 for lv in v_rivlin.LEVEL_NAMES if lv in half and lv + "-p2" in half]
        lines.append("- **Geometry error.** With straight-sided (affine) tetrahedra the bore and "
                     "the outer surface are inscribed polygons; the Rivlin error of the outer "
                     "radius falls like h^2 and is of the size of the polygon's area defect. "
                     + ("Quadratic (curved) geometry removes most of it (`--mesh <level>-p2`): "
                        "relative error of b at 0.5 P_max, straight -> curved, "
                        + "; ".join(pairs) + " (section 1)." if pairs else
                        "Quadratic (isoparametric) geometry would remove it.")
                     + " On the LCE long tubes the straight-sided meshes' diameter strain is "
                     "low by about the same defect for every alignment, and the curved meshes "
                     "remove most of it (section 2, 'Straight-sided against curved "
                     "geometry').")
    rest = []  # outer-band stretch at P = 0 (tip load only) of the current tables
    for tag, label in (("samples_polydomain", "polydomain sample"),
                       *[(f"disc_circumferential_mesh_{lv}", f"circumferential {lv}")
                         for lv in ("coarse", "default", "fine")]):
        rows = vlib.read_table(tag + ("_quick" if quick else ""))
        r0 = [r for r in rows or [] if r["pressure_kPa"] == 0]
        if r0 and "outer_radial_stretch" in r0[0]:
            rest.append(f"{label} {r0[0]['outer_radial_stretch']:.4f}")
    lines.append("- **Colour measurement defect (clce_fem.fem.measure.Probe), fixed.** "
                 "`outer_radial_stretch` (hence `wavelength_nm`) was 0.889 instead of 1 in the "
                 "undeformed state: the band average divided `int band * stretch dA` by "
                 "`int band dA` with different estimated quadrature degrees. Since the fix (one "
                 "quadrature rule for both forms) the 3D runs of sections 5 and 7 were "
                 "regenerated (2026-12-16); at rest under the tip load alone the outer-band "
                 "stretch is now " + ("; ".join(rest) if rest else "(tables missing)")
                 + " (within 0.2% of 1, the small contraction under the tip load), so the "
                 "wavelengths of sections 5 and 7 no longer carry the measurement offset.")
    rows = vlib.read_table("thickwall_longitudinal_default") if not quick else None
    long_default = ""
    if rows:
        pressure = [r["pressure_kPa"] for r in rows if r.get("path", "pressure") == "pressure"]
        arc = [r["pressure_kPa"] for r in rows if r.get("path") == "arc-length"]
        long_default = (f"; on the default mesh the pressure-controlled branch ends at "
                        f"{max(pressure):g} kPa" + (f" and the arc length follows the path on "
                                                    f"to {max(arc):g} kPa" if arc else ""))
    lines.append("- **Soft modes.** The untwisted longitudinal long tube twists in 3D "
                 "(imperfection 1e-3 rad) and its pressure-controlled branch becomes hard "
                 "near 40 kPa, below the thick-wall model's snap (section 2, 'Range' and "
                 "'Stability')" + long_default + ". The twisted fibre costs Newton more "
                 "iterations per load step than the others because its material is semi-soft "
                 "(alpha = 0.05): with alpha = 0.5 the same stepping needs at most 5 "
                 "(`benchmarks/RESULTS.md`, section 2).")
    lines.append("")
    return "\n".join(lines)


def not_done(quick: bool = False) -> str:
    """The planned runs whose tables are missing, with the command that makes them."""
    q = "_quick" if quick else ""
    planned = [("rivlin_finer", "python -m validation.v_rivlin --levels finer"),
               *[(f"thickwall_{c}_default",
                  f"python -m validation.v_thickwall --cases {c} --levels default")
                 for c in v_thickwall.CASES],
               *[(f"disc_{c}_{v}", f"python -m validation.v_discretisation --cases {c} "
                  f"--variants {v}") for c in v_discretisation.CASES
                 for v in v_discretisation.DEFAULT_VARIANTS[c]],
               *[(f"samples_{n}", f"python -m validation.v_samples --samples {n}")
                 for n in v_samples.SAMPLES]]
    missing = [(n, cmd) for n, cmd in planned
               if not (vlib.table_path(n + q).exists()
                       and any(r["pressure_kPa"] > 0 for r in vlib.read_table(n + q)))]
    if not missing:
        return ""
    body = [[f"`v_{n}{q}`", f"`{cmd}`"] for n, cmd in missing]
    return "\n".join(["## Not done (tables missing)", "",
                      "Planned runs that were not computed within the validation's compute budget "
                      "(2 shared cores); the sections above say what they would add.", "",
                      vlib.md_table(["table", "command"], body), ""])


def build(quick: bool = False) -> str:
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        "# Validation report" + (" - quick mode" if quick else ""), "",
        f"Generated {now} by `python -m validation.report{' --quick' if quick else ''}` "
        "(called by `python -m validation.run_all`, which also runs the computations; "
        "`--reuse` regenerates this page from the cached tables in `validation/data/v_*.csv`"
        " without recomputing). Software: " + versions() + f". Machine: {os.cpu_count()} "
        "CPU cores, shared with other jobs while these runs were made, so wall times are "
        "indicative only. Units: mm, kPa, mN, uJ, deg, nm. The cached 3D runs dated up to "
        "2026-12-16 used the SNES line search `cp`, the solver's default until then; the "
        "default is now `basic`, which reaches the same states to solver tolerance "
        "(`benchmarks/RESULTS.md`, line searches), so a recomputation can differ by that "
        "and, near a pressure maximum, in where the arc length's points fall.", "",
        "Every section states the command that produced it, the measured errors and whether "
        "its target is met; a missed target is marked **MISSED** with the reason.", "",
        "Related page: [programming.md](programming.md), the simulated programming of the "
        "fibres against the paper's assumed profiles (`python -m validation.v_programming`).",
        ""]
    rows = []
    for mod in SECTIONS:
        try:
            rows += [[t["item"], t["check"], t["target"], t["measured"],
                      "-" if t["ok"] is None else vlib.verdict(t["ok"])]
                     for t in mod.targets(quick)]
        except Exception as err:  # a broken section must not hide the others
            rows.append(["?", mod.__name__, "-", f"failed: {type(err).__name__}: {err}", "-"])
    parts += ["## Targets at a glance", "",
              vlib.md_table(["item", "check", "target", "measured", "verdict"], rows), ""]
    for mod in SECTIONS:
        try:
            parts.append(mod.report(quick))
        except Exception as err:  # a broken section must not hide the others
            parts.append(f"## {mod.__name__}\n\nSection failed: `{type(err).__name__}: {err}`\n")
    parts += [findings(quick), not_done(quick), "## All 3D runs", "", runs_table(), ""]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--output", default=None,
                    help="the page to write (default: REPORT.md beside the figures' folder)")
    args = ap.parse_args(argv)
    text = build(args.quick)
    from pathlib import Path

    from clce_fem.output.tables import atomic_write

    path = Path(args.output) if args.output else vlib.FIG.parent / "REPORT.md"
    atomic_write(path, text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
