"""The per-Newton-iteration comparison of ``bench_newton.py --part ratio``: every set-up of
:mod:`newton_setups` (LCE and neo-Hookean baseline) solved interleaved along the same load
path, the per-iteration time split and the paired ratios between set-ups; and the LCE path with
the SNES line searches cp, bt and basic (``--linesearch``)."""

from __future__ import annotations

import statistics
import time

from benchmarks.bench_common import (
    PARTS,
    Instrumented,
    dofs,
    per_iteration,
    relative_difference,
    reset_problem,
    say,
    warm_up,
)
from benchmarks.newton_setups import SETUPS, build_pair
from clce_fem.fem.fibre import FibreProblem, SolverOptions

#: The paired ratios between set-ups: result key, numerator set-up, denominator set-up (the
#: applied fixes, the directors reuse alone, the compiled kernel alone, the proposal).
COMPARISONS = (("fixes", "before", "package"), ("reuse", "no_reuse", "package"),
               ("kernel", "numpy_kernel", "package"), ("proposals", "package", "proposed"))

#: The parts of an iteration the set-ups are compared by.
KEYS = PARTS + ("assembly_residual", "assembly_jacobian", "update_stress", "update_tangent")


def _paired(a: list[dict], b: list[dict], keys) -> dict:
    """Median over repeats of the per-repeat ratios ``a[k] / b[k]``."""
    return {k: statistics.median(x[k] / y[k] for x, y in zip(a, b, strict=True) if y[k] > 0)
            for k in keys if any(y[k] > 0 for y in b)}


def _setup_result(label: str, probes: dict, reps: dict, fibre, repeat: int) -> dict:
    """Medians, LCE / neo-Hookean paired ratios, goals and final-state difference to the
    package of one set-up; printed."""
    r_lce, r_nh = reps[label, "lce"], reps[label, "neo_hookean"]
    med = {n: {k: statistics.median(r[k] for r in rr) for k in rr[0] if k != "steps"}
           for n, rr in (("lce", r_lce), ("neo_hookean", r_nh))}
    ratios = _paired(r_lce, r_nh, ("assembly", "linear", "total", "assembly_residual",
                                   "assembly_jacobian"))
    frac = statistics.median(r["update"] / r["total"] for r in r_lce)
    res = {
        "title": SETUPS[label], "dofs": dofs(probes[label, "lce"].pb.W),
        "quadrature_points": probes[label, "lce"].pb.rule.num_points,
        "cells": fibre.num_cells, "repeats": {"lce": r_lce, "neo_hookean": r_nh},
        "median": med, "ratio": ratios, "update_fraction": frac,
        "goal_ratio_met": ratios["total"] <= 1.5, "goal_update_met": frac <= 0.15,
        "its": {"lce": [r["its"] for r in r_lce], "neo_hookean": [r["its"] for r in r_nh]},
        "converged": all(s["ok"] for rr in (r_lce, r_nh) for r in rr for s in r["steps"]),
    }
    if label != "package":
        res["state_diff_to_package"] = relative_difference(
            probes["package", "lce"].pb.w.x.array, probes[label, "lce"].pb.w.x.array)
    res["directors_reuse"] = {  # Jacobian updates of the LCE, all repeats
        k: sum(r[f"directors_{k}"] for r in r_lce) for k in ("reused", "minimised")}
    say(f"[{label}] per Newton iteration (median of {repeat}): LCE "
        f"{med['lce']['total']:.3f} s, neo-Hookean {med['neo_hookean']['total']:.3f} s; "
        f"paired ratio total {ratios['total']:.2f} (goal <= 1.5), assembly "
        f"{ratios['assembly']:.2f}, linear {ratios['linear']:.2f}; director update "
        f"{frac:.1%} of an LCE iteration (goal <= 15%); Jacobian updates with the "
        f"directors reused {res['directors_reuse']['reused']}, minimised again "
        f"{res['directors_reuse']['minimised']}"
        + (f"; final state vs package {res['state_diff_to_package']:.1e}"
           if label != "package" else ""))
    return res


def run_ratio(case, fibre, pressures: list[float], repeat: int, variants: bool) -> dict:
    """Every set-up (``proposed`` with ``variants``) built, warmed up and solved along
    ``pressures`` ``repeat`` times, interleaved (the order reversed every other repeat): per
    set-up its results (:func:`_setup_result`), then the paired ratios of
    :data:`COMPARISONS`."""
    labels = (["package", "before", "no_reuse", "numpy_kernel"]
              + (["proposed"] if variants else []))
    probes = {}
    for label in labels:
        t0 = time.perf_counter()
        lce, base = build_pair(case, fibre, label)
        say(f"[{label}] problems built in {time.perf_counter() - t0:.1f} s; "
            f"{dofs(lce.W)} dofs, {lce.rule.num_points} quadrature points")
        for p in (lce, base):
            warm_up(p)
        probes[label, "lce"] = Instrumented(lce, "lce")
        probes[label, "neo_hookean"] = Instrumented(base, "nh")
    reps: dict = {key: [] for key in probes}
    order = list(probes)
    for rep in range(repeat):
        for key in (order if rep % 2 == 0 else order[::-1]):
            label, name = key
            reset_problem(probes[key].pb)
            recs = [probes[key].solve(P) for P in pressures]
            if not all(r["ok"] for r in recs):
                say(f"  [{label}] {name} did not converge: {[r['reason'] for r in recs]}")
            pit = per_iteration(recs)
            pit["steps"] = [{k: r[k] for k in ("pressure", "its", "ok")} for r in recs]
            reps[key].append(pit)
            say(f"  [{label}] rep {rep} {name:11s} its {pit['its']:3d}  per it: "
                + "  ".join(f"{k} {pit[k]:.3f}" for k in PARTS) + " s")
    results = {label: _setup_result(label, probes, reps, fibre, repeat) for label in labels}
    for key, a, b in COMPARISONS:  # paired per repeat, for both solvers
        if a in labels and b in labels:
            results[key] = {name: _paired(reps[a, name], reps[b, name], KEYS)
                            for name in ("lce", "neo_hookean")}
    fx = results["fixes"]["lce"]
    say(f"[fixes] before / package, LCE per Newton iteration: total {fx['total']:.2f}, "
        f"assembly {fx['assembly']:.2f} (residuals {fx['assembly_residual']:.2f}, Jacobian "
        f"{fx['assembly_jacobian']:.2f}), update with tangent {fx['update_tangent']:.2f}; "
        f"neo-Hookean total {results['fixes']['neo_hookean']['total']:.2f}")
    for key, a, b in COMPARISONS[1:3]:
        r = results[key]["lce"]
        say(f"[{key}] {a} / {b}, LCE per Newton iteration: total {r['total']:.2f}, "
            f"update with tangent {r['update_tangent']:.2f}, stress only "
            f"{r['update_stress']:.2f}")
    for p in probes.values():
        p.pb.snes.destroy()
    return results


def run_linesearch(case, fibre, pressures: list[float], repeat: int) -> dict:
    """The LCE load path with SNES line searches cp (the package's), bt and basic (full
    Newton step), interleaved: iterations, residual evaluations and time ratio to cp."""
    kinds = ("cp", "bt", "basic")
    probes = {}
    for kind in kinds:
        pb = FibreProblem(case, fibre, SolverOptions())
        pb.snes.getLineSearch().setType(kind)
        warm_up(pb)
        probes[kind] = Instrumented(pb, kind)
    runs: dict[str, list] = {k: [] for k in kinds}
    for rep in range(repeat):
        for kind in (kinds if rep % 2 == 0 else kinds[::-1]):
            reset_problem(probes[kind].pb)
            recs = [probes[kind].solve(P) for P in pressures]
            runs[kind].append({"its": [r["its"] for r in recs], "ok": all(r["ok"] for r in recs),
                               "residuals": sum(r["n_residual"] for r in recs),
                               "time": sum(r["total"] for r in recs)})
    out = {}
    for kind in kinds:
        ratio = statistics.median(a["time"] / b["time"] for a, b in
                                  zip(runs[kind], runs["cp"], strict=True))
        out[kind] = {"runs": runs[kind], "time_ratio_to_cp": ratio}
        last = runs[kind][-1]
        say(f"line search {kind:5s}: its {last['its']}, {last['residuals']} residuals, "
            f"converged {last['ok']}, time / cp {ratio:.2f}")
    for p in probes.values():
        p.pb.snes.destroy()
    return out
