"""The non-axisymmetric (Fourier-mode) stability of the axisymmetric solver against the 3D
inertia, and the axisymmetric bulge of Rivlin's tube against its closed-form onset.

    python -m validation.v_fourier [--reuse]

1. The paper's twisted fibre (clamp, plug, tip load) on the meridian ``coarse`` level to 85 kPa,
   through its snaps; at states before, at and after the pressure maximum and past the snaps, the
   counts ``n_m`` of unstable modes of wavenumber ``m = 0..8``, and the 3D inertia of the same
   state: revolved onto the 3D ``coarse`` mesh (16 divisions around: ``m <= 8``), converged by
   3D Newton at the same pressure, its negative eigenvalues counted. An axisymmetric state's
   3D count is ``n_0 + 2 sum_m n_m`` (every non-axisymmetric mode comes with its copy turned by
   a quarter wave). Table ``data/v_axi_fourier.csv``.
2. Rivlin's neo-Hookean tube (closed, no tip load): a localised axisymmetric bulge sets in
   where ``det d(P, N)/d(a, lam) = 0`` along the uniform inflation (``P`` the pressure, ``N``
   the axial force, both in closed form, :mod:`clce_fem.reduced.rivlin`). For this tube the
   determinant stays positive, so no bulge precedes the pressure maximum: the meridian
   solver's ``m = 0`` count must stay 0 up to the exact limit pressure and turn positive past
   it. Table ``data/v_axi_bulge.csv``.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from clce_fem.fem import gmshmesh as geometry
from clce_fem.fem import meridian as aximesh
from clce_fem.fem.axisymmetric import AxisymmetricProblem
from clce_fem.fem.fibre import FibreProblem
from clce_fem.fem.fourier import FourierStability
from clce_fem.solvers.inflation import Inflation, StepControl
from clce_fem.solvers.seed import AxisymmetricPath, Revolver
from validation import vlib
from validation.vlib import pointwise_case

WAVENUMBERS = tuple(range(1, 9))
PMAX = 85.0
#: The meridian level of the compared states: the 3D mesh's own wall and axial resolution, so
#: that the revolved state is the 3D mesh's (a finer meridian state does not fit its elements).
LEVEL = "coarse"


def fourier_vs_3d(reuse: bool) -> list[dict]:
    """Rows per compared state: pressure, path, ``n_m``, the predicted and the 3D count."""
    if reuse and (rows := vlib.read_table("axi_fourier")) is not None:
        return rows
    case = pointwise_case("twisted18", pmax=PMAX)
    axi = AxisymmetricProblem(case, aximesh.build_mesh(case.geometry, LEVEL))
    path = AxisymmetricPath(axi)
    Inflation(axi, None, StepControl(stability=True), progress=None, observers=(path,)).run()
    p3 = FibreProblem(case, geometry.build_mesh(case.geometry, "coarse"))
    revolver = Revolver(axi, p3)
    fourier = FourierStability(axi)
    rows = []
    for k, P in enumerate(path.pressures):
        if P < 30.0:
            continue
        axi.w.x.array[:] = path.states[k]
        axi.w.x.scatter_forward()
        axi.pressure.value = P
        counts = {0: axi.num_negative_modes(), **{m: fourier.count(m) for m in WAVENUMBERS}}
        p3.w.x.array[:] = revolver.unknowns(path.states[k])
        p3.w.x.scatter_forward()
        t0 = time.perf_counter()
        ok, its, reason = p3.solve(P)
        n3 = p3.num_negative_modes() if ok else ""
        rows.append({"pressure_kPa": P, "state": k, "axi_stable": path.stable[k],
                     **{f"n_m{m}": n for m, n in counts.items()},
                     "predicted_3d": counts[0] + 2 * sum(counts[m] for m in WAVENUMBERS),
                     "count_3d": n3, "newton_3d": its, "converged_3d": ok,
                     "time_3d_s": round(time.perf_counter() - t0, 1)})
        print(rows[-1], flush=True)
    vlib.write_table("axi_fourier", rows)
    return rows


def bulge_check(reuse: bool) -> dict:
    """Rivlin's tube: the smallest ``det d(P, N)/d(a, lam)`` along the uniform inflation up to
    three times the limit point's inner radius (positive: no bulge sets in before the
    pressure maximum), the exact limit pressure, and the meridian solver's run past it: its
    branch end and its ``m = 0`` counts before and after."""
    from validation import rivlin_tube

    tube = rivlin_tube.exact_tube()

    def force(a: float, lam: float) -> float:  # N = (N - P pi a^2) + P pi a^2 (mN)
        return tube.reduced_axial_force(a, lam) + math.pi * a * a * tube.pressure(a, lam)

    def det(a: float) -> float:
        lam, h = tube.stretch(a), 1e-6
        d = [(f(a + h, lam) - f(a - h, lam)) / (2 * h) for f in (tube.pressure, force)]
        e = [(f(a, lam + h) - f(a, lam - h)) / (2 * h) for f in (tube.pressure, force)]
        return d[0] * e[1] - e[0] * d[1]

    a_lim, p_lim = tube.limit_point()
    dets = [det(a) for a in np.linspace(tube.A * 1.001, 3 * a_lim, 400)]
    rows = vlib.read_table("axi_bulge") if reuse else None
    if rows is None:
        # levels that do not fall on the limit pressure: the arc length must find it
        case = rivlin_tube.tube_case(1.05 * p_lim, 0.07 * p_lim)
        axi = AxisymmetricProblem(case, aximesh.build_mesh(case.geometry, "fine"))
        run = Inflation(axi, None, StepControl(stability=True), progress=None)
        result = run.run()
        rows = [{k: r[k] for k in ("pressure_kPa", "path", "negative_modes_m0",
                                   "diameter_strain")} for r in result.rows]
        rows.append({"pressure_kPa": result.limit_kPa or math.nan, "path": "limit",
                     "negative_modes_m0": "", "diameter_strain": math.nan})
        vlib.write_table("axi_bulge", rows)
    limit = rows[-1]["pressure_kPa"]
    before = [r["negative_modes_m0"] for r in rows[:-1]
              if r["path"] == "pressure" and r["pressure_kPa"] <= limit]
    after = [r["negative_modes_m0"] for r in rows[:-1]
             if r["path"] == "arc-length" and r["pressure_kPa"] < limit]
    return {"min_det": min(dets), "p_lim_exact": p_lim, "p_lim_axi": limit,
            "m0_before": int(max(before)), "m0_after_max": int(max(after, default=-1))}


def section(reuse: bool = True) -> list[str]:
    """The report's Fourier subsection from the cached tables."""
    rows = fourier_vs_3d(reuse) if reuse and vlib.read_table("axi_fourier") else None
    lines = ["### Non-axisymmetric stability against the 3D inertia", "",
             "`python -m validation.v_fourier` (the paper's twisted fibre with clamp, plug and "
             f"tip load, meridian level `{LEVEL}`, 0 to {PMAX:g} kPa through its snaps; every "
             "recorded state from 30 kPa on, revolved onto the 3D `coarse` mesh and converged "
             "there by 3D Newton at the same pressure). `n_m`: unstable complex modes of "
             "wavenumber m; predicted 3D count `n_0 + 2 sum n_m` (m <= 8, what 16 divisions "
             "around resolve):", ""]
    if rows is None:
        return lines + ["(table missing: run `python -m validation.v_fourier`)", ""]
    keys = ["pressure_kPa", *[f"n_m{m}" for m in range(9)], "predicted_3d", "count_3d",
            "newton_3d"]
    lines.append(vlib.md_table(keys, [[vlib.fmt(r[k], ".4g") for k in keys] for r in rows]))
    done = [r for r in rows if str(r["converged_3d"]) in ("True", "1", "1.0")]
    agree = sum(int(float(r["predicted_3d"])) == int(float(r["count_3d"])) for r in done)
    zero = [r for r in rows if int(float(r["predicted_3d"])) == 0]
    past = [r for r in done if r["pressure_kPa"] > 57.0]
    same = {id(r) for r in done} == {id(r) for r in zero}
    lines += ["", f"The 3D Newton converged from the revolved state at {len(done)} of the "
              f"{len(rows)} states ({len(past)} of them past the first snap); there the "
              f"predicted and the 3D counts agree at {agree} (every one of them zero). "
              + ("It converged exactly at the states the Fourier analysis finds stable: "
                 "from every state with a negative mode in some m it fails within a few "
                 "iterations, since the 3D problem has no nearby equilibrium it can reach "
                 "with that mode unstable. " if same else "")
              + "Past the snap the negative modes appear in many wavenumbers at once "
              "and at the highest ones resolved (m = 5..8), the mark of a short-wavelength "
              "material instability of the soft, slightly non-ideal energy rather than of "
              "one structural mode; the states in the cascade of small snaps after the main "
              "one are unstable in 3D, which is why the coarse 3D run past the snap lands in "
              "a bent, oval state. Nonzero 3D counts could not be compared: they need a 3D "
              "equilibrium at an unstable axisymmetric state.", ""]
    fine = vlib.read_table("axi_fourier_fine")
    if fine:
        lines += ["The same states on the converged `fine` meridian level (table "
                  "`data/v_axi_fourier_fine.csv`, the same script with `LEVEL = \"fine\"`; "
                  "its revolved states do not fit the coarse 3D elements, so no 3D count): "
                  + _fine_summary(fine), ""]
    b = bulge_check(True) if vlib.read_table("axi_bulge") else None
    if b is not None:
        lines += ["Rivlin's tube, the axisymmetric bulge (`python -m validation.v_fourier`, "
                  "meridian level `fine`): the smallest `det d(P, N)/d(a, lam)` along the "
                  f"uniform inflation is {b['min_det']:.3g} > 0, so no bulge sets in before "
                  f"the pressure maximum, {b['p_lim_exact']:.3f} kPa exactly; the meridian "
                  f"solver's branch ends at {b['p_lim_axi']:.3f} kPa, its m = 0 count is "
                  f"{b['m0_before']} on the branch before and {b['m0_after_max']} past it.", ""]
    return lines


def _fine_summary(rows: list[dict]) -> str:
    """One sentence on the fine level's counts: where each state range has negative modes."""
    def n(r: dict) -> list[int]:
        return [int(float(r[f"n_m{m}"])) for m in range(9)]

    flags = [any(n(r)) for r in rows]
    if not any(flags):
        return "every state is stable in every m <= 8."
    k, last = flags.index(True), len(flags) - 1 - flags[::-1].index(True)
    worst = max((r for r, f in zip(rows, flags, strict=True) if f), key=lambda r: sum(n(r)))
    text = (f"the states up to {rows[k - 1]['pressure_kPa']:.2f} kPa are stable in every "
            f"m <= 8" if k else "the first state is already unstable")
    text += (f"; from {rows[k]['pressure_kPa']:.2f} kPa on, "
             f"{sum(flags)} of the {len(rows) - k} states have negative modes, at most "
             f"{sum(n(worst))} complex modes (at {worst['pressure_kPa']:.2f} kPa, in m = "
             f"{', '.join(str(m) for m in range(9) if n(worst)[m])})")
    if last < len(rows) - 1:
        text += (f"; past the cascade of small snaps, from {rows[last + 1]['pressure_kPa']:.2f}"
                 " kPa, every state is stable again")
    return text + "."


def main(argv: list[str] | None = None) -> int:
    reuse = "--reuse" in (argv or sys.argv[1:])
    if "--bulge-only" not in (argv or sys.argv[1:]):
        rows = fourier_vs_3d(reuse)
        print(vlib.md_table(list(rows[0]), [[r[k] for k in rows[0]] for r in rows]))
    print(bulge_check(reuse))
    return 0


if __name__ == "__main__":
    sys.exit(main())
