"""The recommendations for the package at the end of RESULTS.md's summary, each from this
run's numbers: load stepping and tangent (section 2), linear solver (section 4), material
update and line search (section 1)."""

from __future__ import annotations

from benchmarks.report_format import fmt
from benchmarks.report_newton import REF_UPDATE
from benchmarks.report_package import default_line_search, lagged_threshold
from benchmarks.report_scaling import crossover, large_rows, step_numbers


def ckernel_used(results: dict) -> bool:
    """Whether the ratio part ran the compiled kernel (it has the *numpy_kernel* setup)."""
    return "numpy_kernel" in results.get("ratio", {}).get("ratio", {})


def first_step(x: dict) -> str | None:
    """The load stepping's first pressure step, when it is smaller than dp."""
    solves = x["stepping"]["solves"]
    if not (len(solves) > 2 and solves[1]["pressure"] < 0.5 * x["dp"]):
        return None
    first = [s for s in solves[1:] if s["pressure"] <= x["dp"] + 1e-9]
    return (f"**Load stepping (`loading.py`): the first pressure step is "
            f"{solves[1]['pressure']:g} kPa, not dp = {x['dp']:g}.** The tip-load "
            f"ramp stores its own step (a fraction of the load, 1.0 grown to 1.5) "
            f"in `self._step`, and the pressure ramp starts from it, so the first "
            f"level takes {len(first)} SNES solves and "
            f"{sum(s['its'] for s in first)} iterations "
            f"(targets {[s['pressure'] for s in first]} kPa) instead of one. Reset "
            f"`self._step = dp` after `_tip_load`.")


def tangent(x: dict) -> str | None:
    """The consistent tangent against the frozen-director one, on the plain steps."""
    if "frozen" not in x:
        return None
    f = x["frozen"]["steps"]
    return (f"**Keep the consistent tangent.** The frozen-director Jacobian does "
            f"not converge in {x['frozen']['max_it']} iterations on any plain step "
            f"(contraction per iteration {fmt(f[0]['contraction'], 2)}), against "
            f"{[s['its'] for s in x['consistent']['steps']]} with the "
            f"director-relaxation term.")


def _fieldsplit(sz: list, fs: list) -> str:
    """Why the block-preconditioned Krylov solver is no option, in its iteration counts."""
    cross = [s["dofs"] for s in sz if any(
        s["per_iteration_model"][k] < s["per_iteration_model"]["mumps_lu"]
        for k in ("fieldsplit_gamg",) if k in s["per_iteration_model"])]
    return ("The block-preconditioned Krylov solver (FGMRES + Schur fieldsplit, GAMG "
            "with the rigid-body near-nullspace, pressure mass matrix) needs "
            + ", ".join(f"{s['linear_median']['fieldsplit_gamg']['its']:.0f} "
                        f"iterations ({s['linear_ratio_to_lu']['fieldsplit_gamg']:.0f}x "
                        f"LU) at {s['dofs']} dofs" for s in fs)
            + ("; with an exact (LU) displacement-block solve it still needs "
               + ", ".join(f"{s['linear_median']['fieldsplit_exact_u']['its']:.0f}"
                           for s in fs if "fieldsplit_exact_u" in s["linear_median"])
               + " iterations" if any("fieldsplit_exact_u" in s["linear_median"]
                                      for s in fs) else "")
            + ": the soft, anisotropic LCE (and the 10x plug) make "
            "`-M_p/mu` a poor Schur-complement approximation, and GAMG on the "
            "displacement block multiplies that. No crossover in reach on this "
            f"machine{' (crossover at ' + str(cross) + ')' if cross else ''}. ")


def linear_solver(results: dict) -> str | None:
    """Which linear solver where: MUMPS LU, LDL^T, lagged LU, fieldsplit (section 4)."""
    sz = results.get("sizes", {}).get("sizes", [])
    if not sz:
        return None
    fs = [s for s in sz if "fieldsplit_gamg" in s["linear_ratio_to_lu"]]
    lag = [s["per_iteration_model"]["gmres_lagged_lu"] / s["per_iteration_model"]["mumps_lu"]
           for s in sz]
    large, thr = large_rows(results), lagged_threshold()
    if large and thr:
        txt = (f"**Linear solver: MUMPS LU below {thr} dofs, GMRES + lagged LU from there** "
               "(the package's automatic choice, `SolverOptions(lag_factorisation=None)`, "
               f"`LAGGED_LU_MIN_DOFS` in `linsolve.py`; whole load steps measured up to "
               f"{large[-1]['dofs']} dofs). ")
    else:
        txt = (f"**Linear solver: keep MUMPS LU as the default** (up to {sz[-1]['dofs']} dofs "
               f"measured). ")
    if fs:
        txt += _fieldsplit(sz, fs)
    txt += ("MUMPS LDL^T (symmetric) against LU: "
            + ", ".join(f"{s['linear_ratio_to_lu']['mumps_ldlt']:.2f}" for s in sz)
            + " (no gain worth the switch; the inertia check already uses it). GMRES "
              "preconditioned by a lagged LU (factorisation every 3rd Newton iteration, "
              "kept across steps) costs "
            + ", ".join(f"{x:.2f}" for x in lag)
            + " of an LU Newton iteration (model) from the smallest to the largest mesh")
    ns = [s["newton_step"] for s in sz if "newton_step" in s]
    if ns:
        txt += (", and whole load steps took " + ", ".join(
            f"{n['time_ratio_to_lu']:.2f}" if "time_ratio_to_lu" in n
            else f"{n['time_ratio_lagged_to_lu']:.2f}" for n in ns)
            + " of the LU time with the same Newton iterations"
            + (" (an earlier version of the benchmark, its lagged run's first set-up "
               "timed)" if large else ""))
    if not large:
        return txt + (": a cheap option (`-snes_lag_preconditioner 3 "
                      "-snes_lag_preconditioner_persists -ksp_type gmres`) once factorisations "
                      "dominate, i.e. on the finer meshes.")
    return txt + (". Whole load steps "
                  "(section 4, *Whole load steps*, one process per mesh): lagged / LU "
                  + ", ".join(f"{step_numbers(x)['ratio']:.2f} at {x['dofs']}"
                              for x in large)
                  + " dofs, the same Newton iterations on every mesh: "
                  + ("yes" if all(step_numbers(x)["its_lu"] == step_numbers(x)["its_lag"]
                                  for x in large) else "no")
                  + f"; crossover {crossover(large)[0]}.")


def material_update(results: dict) -> str | None:
    """Where the material update's time goes and what the 15 % goal needs."""
    u = results.get("ratio", {}).get("update_costs")
    p = results.get("ratio", {}).get("ratio", {}).get("package")
    if not (u and p and REF_UPDATE in u):
        return None
    lp = p["median"]["lce"]
    ks = u["kernel isochoric_response, tangent, directors given"]["of_tangent_update"]
    v = u["solver: volumetric tangent p d2J/dF2"]["of_tangent_update"]
    ms = u["update_material(tangent=False)"]["s"]
    d = u["director minimisation (material._directors)"]["s"]
    rest = lp["total"] - lp["update"]
    need = lp["update"] / (0.15 / 0.85 * rest)
    head = ("**Material update: the compiled kernel** (`clce_fem/model/kernel.c`, the default "
            "where a C compiler is found; `CLCE_FEM_KERNEL=numpy` selects the NumPy "
            "reference). " if ckernel_used(results) else
            "**Material update: a compiled or fused kernel** (`material.py`). ")
    return (head + f"With the "
            f"directors reused the update is {100 * p['update_fraction']:.0f} % of an "
            f"LCE iteration ({lp['update_tangent']:.3f} s with tangent + "
            f"{lp['update_stress']:.3f} s stress-only per iteration, "
            f"{lp['residuals_per_it']:.2f} residuals per iteration): of the tangent update the "
            f"kernel with known directors is {ks:.0%} and the solver's volumetric tangent "
            f"{v:.0%}; of a stress-only update ({ms:.3f} s) the director minimisation takes "
            f"{d:.3f} s. "
            + (f"The 15 % goal needs the update ~{need:.1f}x faster." if need > 1 else
               "The 15 % goal is met."))


def _linesearch_paths(paths: dict) -> str:
    """Recommendation text from ``bench_linesearch.py``'s whole load paths."""
    parts = []
    for alignment, runs in paths.items():
        parts.append(f"{alignment}: " + ", ".join(
            f"{k} {r['newton_its']} its / {r['residuals']} residuals / {r['failed']} failed "
            f"solves / time {r['wall_s'] / runs['cp']['wall_s']:.2f} x cp"
            + ("" if r["status"] == "completed" else f" (**{r['status']}**)")
            for k, r in runs.items()))
    kinds = next(iter(paths.values())).keys()
    done = [k for k in kinds if all(runs[k]["status"] == "completed" for runs in paths.values())]
    fails = [k for k in kinds if k not in done]
    return ("Whole load paths to 40 kPa (section *Line searches along whole load paths*): "
            + "; ".join(parts) + ". "
            + (f"{', '.join(fails)} did not complete every path, so it is no default. "
               if fails else "")
            + f"Completed every path: {', '.join(done)}. The package's default is "
            f"`{default_line_search()}` (`clce_fem.model.presets.DEFAULT_LINE_SEARCH`; "
            "`--line-search` selects another per run).")


def line_search(results: dict) -> str | None:
    """The line search: setup *proposed* (`bt`), the LCE path per line search
    (``--linesearch``) and the whole load paths of ``bench_linesearch.py``."""
    r = results.get("ratio", {}).get("ratio", {})
    ls = results.get("ratio", {}).get("linesearch")
    p, q = r.get("package"), r.get("proposed")
    if not (ls or q):
        return None
    txt = "**Line search** (the one proposal of section 1 not applied: `bt`). "
    if q and p:
        lq, lp = q["median"]["lce"], p["median"]["lce"]
        gain = r.get("proposals", {}).get("lce", {})
        txt += (f"Setup *proposed* (same process): {lp['residuals_per_it']:.2f} -> "
                f"{lq['residuals_per_it']:.2f} residuals per iteration, the stress-only "
                f"updates {lp['update_stress']:.3f} -> {lq['update_stress']:.3f} s per "
                f"iteration, the LCE iteration {lp['total']:.2f} -> {lq['total']:.2f} s"
                + (f" ({gain['total']:.2f}x)" if "total" in gain else "")
                + f"; LCE / neo-Hookean (both with `bt`) {q['ratio']['total']:.2f}, update "
                f"{100 * q['update_fraction']:.0f} % of an iteration. ")
    if ls:
        txt += ("Whole path (`--linesearch`): " + "; ".join(
            f"{k}: its {d['runs'][-1]['its']}, {d['runs'][-1]['residuals']} residuals, "
            f"time {d['time_ratio_to_cp']:.2f} x cp" for k, d in ls.items()) + ". ")
    paths = results.get("linesearch", {}).get("paths")
    if not paths:
        return txt + ("Measured on the circumferential path only; check the twisted "
                      "fibre before changing it.")
    return txt + _linesearch_paths(paths)
