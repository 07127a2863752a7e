"""The summary at the top of RESULTS.md: the performance goals against this run's numbers (one
table row per goal), the applied fixes before / after, the facts worth quoting and the
recommendations for the package."""

from __future__ import annotations

from benchmarks import report_recommendations as recommend
from benchmarks.report_newton import NO_REUSE_UPDATE, REF_UPDATE
from benchmarks.report_package import lagged_threshold
from benchmarks.report_scaling import crossover, large_rows, memory_note, step_numbers


# --- the goals: one table row each -------------------------------------------------------------
def _yn(d: dict, key: str) -> str:
    """Whether the setup ``d`` met goal ``key``, flagged when the ratio is within 5 % of 1.5."""
    close = key == "goal_ratio_met" and abs(d["ratio"]["total"] / 1.5 - 1) < 0.05
    return ("yes" if d[key] else "no") + (" (within the load noise)" if close else "")


def _ratio_goals(r: dict) -> list[str]:
    """The goals of section 1: LCE / neo-Hookean <= 1.5, the director update <= 15 %."""
    if "package" not in r:
        return []
    p, q = r["package"], r.get("proposed")
    extra = (f"; with the remaining proposal (`bt` line search) {q['ratio']['total']:.2f}"
             if q else "")
    met = _yn(p, "goal_ratio_met") + (f" as is, {_yn(q, 'goal_ratio_met')} with `bt`"
                                      if q else "")
    L = [f"| LCE / neo-Hookean time per Newton iteration <= 1.5 (coarse) | "
         f"{p['ratio']['total']:.2f} as is{extra} | {met} |"]
    extra = (f"; with `bt` {100 * q['update_fraction']:.0f} %" if q else "")
    met = _yn(p, "goal_update_met") + (f" as is, {_yn(q, 'goal_update_met')} with `bt`"
                                       if q else "")
    return L + [f"| director update <= 15 % of an iteration | "
                f"{100 * p['update_fraction']:.0f} % as is{extra} | {met} |"]


def _iteration_goal(x: dict, results: dict) -> list[str]:
    """The goal of <= 6 Newton iterations per load step, for one fibre of section 2."""
    its = [s["its"] for s in x["stepping"]["solves"] if s["ok"]]
    fails = [s for s in x["stepping"]["solves"] if not s["ok"]]
    if not its:
        return []
    lev = [r["newton_its"] for r in x["stepping"]["levels"]]
    return [f"| <= 6 Newton iterations per load step away from snaps "
            f"({x['alignment']}, consistent tangent, coarse, up to "
            f"{x['stepping']['pmax']:g} kPa) | at most {max(its)} per converged solve, "
            f"{len(fails)} failed solves; per {x['dp']:g} kPa level {lev}"
            + ("; the cause and the other SNES types tried: section 2"
               if x["alignment"] == "twisted" and "snes" in results else "")
            + f" | {'yes' if max(its) <= 6 and not fails else 'no'} |"]


def _scaling_goal(results: dict) -> list[str]:
    """The goal of section 4: direct against iterative from ~1e4 to ~1e6 dofs."""
    large = large_rows(results)
    if not large:
        return []
    top = large[-1]["dofs"]
    return ["| scaling ~1e4 -> ~1e6 dofs, direct (MUMPS LU) against iterative, crossover, "
            "the faster one the default above it | whole load steps lagged-LU GMRES / LU "
            + ", ".join(f"{step_numbers(x)['ratio']:.2f} at {x['dofs']}" for x in large)
            + f" dofs (section 4); crossover {crossover(large)[0]}; package default "
            f"from {lagged_threshold()} dofs | "
            + ("yes" if top >= 9e5 else f"partly: up to {top} dofs (peak RSS "
               f"{large[-1]['peak_rss_mb_rank0'] / 1024:.1f} GiB{memory_note(large)})")
            + " |"]


def _iterations(results: dict, meta: dict) -> tuple[list[str], list[str]]:
    """Section 2's goal rows (the paper's material per fibre) and its recommendations."""
    rows, rec = [], []
    it = results.get("iterations", {}).get("iterations", [])
    for x in it:
        if not x.get("alpha_is_paper", True):
            continue  # the diagnosis run (another alpha), no goal of its own
        rows += _iteration_goal(x, results)
        rec += [t for t in (recommend.first_step(x), recommend.tangent(x)) if t]
    if "full" not in meta.get("modes", []) and it and all(x["alignment"] != "twisted"
                                                           for x in it):
        rows.append("| <= 6 Newton iterations per load step away from snaps (twisted) | not "
                    "measured in this run (`python -m benchmarks.run_all --only twisted`) "
                    "| - |")
    return rows, rec


def _runtime_goal(meta: dict) -> str:
    """The goal of the benchmark itself: its first run under ~20 min."""
    t = meta["first_total_s"]
    return (f"| `{meta['command']}` under ~20 min | {t / 60:.1f} min | "
            f"{'yes' if t < 1260 else 'no'} |")


# --- the applied fixes, before / after -------------------------------------------------------
def _facet_fix(r: dict) -> str:
    """Facet quadrature degree and the residual without BC lifting."""
    lb, la = r["before"]["median"]["lce"], r["package"]["median"]["lce"]
    fx = r["fixes"]
    return (f"**Facet integrals at `FACET_DEGREE = 4` (UFL estimated 22) and the residual "
            f"without BC lifting** (`solver.py`): LCE assembly per Newton iteration "
            f"{lb['assembly']:.2f} -> {la['assembly']:.2f} s, **{fx['lce']['assembly']:.2f}x** "
            f"(residuals {fx['lce']['assembly_residual']:.1f}x, Jacobian "
            f"{fx['lce']['assembly_jacobian']:.2f}x); neo-Hookean baseline assembly "
            f"{fx['neo_hookean']['assembly']:.2f}x.")


def _reuse_fix(r: dict, u: dict) -> str:
    """The Jacobian's update reusing the residual's directors."""
    b, p, fx = r["before"], r["package"], r["fixes"]
    lb, la = b["median"]["lce"], p["median"]["lce"]
    rb, ra = b.get("directors_reuse", {}), p.get("directors_reuse", {})
    alone = (f"; at one state, timed alone (`--update-costs`), the tangent update "
             f"{u[NO_REUSE_UPDATE]['s']:.3f} -> {u[REF_UPDATE]['s']:.3f} s, "
             f"{u['reuse_speedup']:.2f}x" if "reuse_speedup" in u else "")
    solo = ""
    if "reuse" in r and "no_reuse" in r:
        ru, nr = r["reuse"]["lce"], r["no_reuse"]["median"]["lce"]
        solo = (f"the reuse alone (setup *no_reuse*, same process): update with "
                f"tangent per iteration {nr['update_tangent']:.3f} -> "
                f"{la['update_tangent']:.3f} s, **{ru['update_tangent']:.2f}x**, the LCE "
                f"iteration **{ru['total']:.2f}x**; ")
    return (f"**The Jacobian's material update reuses the directors the residual's update "
            f"found at the same `F`** (`solver.py` keeps `_last_F`/`_last_directors`, "
            f"cleared by `commit()`; `isochoric_response(..., directors=)` in "
            f"`material.py` then skips the local minimisation): reused in "
            f"{ra.get('reused', 0)} of {ra.get('reused', 0) + ra.get('minimised', 0)} "
            f"LCE Jacobian updates (before: {rb.get('reused', 0)}); {solo}with the "
            f"penalty fix {'and the compiled kernel ' if 'kernel' in r else ''}below, "
            f"before -> now, update with tangent "
            f"{lb['update_tangent']:.3f} -> {la['update_tangent']:.3f} s, "
            f"{fx['lce']['update_tangent']:.2f}x, "
            f"against {fx['lce']['update_stress']:.2f}x for the stress-only update, which "
            + ("only the kernel touches" if "kernel" in r else
               "neither fix touches (so differences of a few % are load noise)")
            + f"{alone}.")


def _penalty_fix(u: dict) -> str:
    """The zero penalty tangent no longer computed."""
    kap = next((x for name, x in u.items() if "penalty" in name), None)
    return ("**Zero penalty tangent skipped when `bulk_ratio == 0`** (`solver.py`)"
            + (f": timed alone the term costs {kap['s']:.3f} s, "
               f"{kap['of_tangent_update']:.0%} of a tangent update (`--update-costs`)"
               if kap else "") + ".")


def _kernel_fix(r: dict) -> str:
    """The compiled material kernel against the NumPy reference (setup *numpy_kernel*)."""
    p, la = r["package"], r["package"]["median"]["lce"]
    rk, nk = r["kernel"]["lce"], r["numpy_kernel"]["median"]["lce"]
    return (f"**Compiled material kernel** (`clce_fem/model/kernel.c`, loaded by "
            f"`clce_fem/model/ckernel.py`: stress, consistent tangent, isochoric pull-back, "
            f"model 1's director and the volumetric terms in C, equal to the NumPy "
            f"reference to ~1e-14, `tests/test_ckernel.py`); the kernel alone (setup "
            f"*numpy_kernel*, same process): update with tangent per iteration "
            f"{nk['update_tangent']:.3f} -> {la['update_tangent']:.3f} s "
            f"(**{rk['update_tangent']:.2f}x**), stress only "
            f"{nk['update_stress']:.3f} -> {la['update_stress']:.3f} s "
            f"(**{rk['update_stress']:.2f}x**), the LCE iteration "
            f"{nk['total']:.3f} -> {la['total']:.3f} s (**{rk['total']:.2f}x**); "
            f"with it LCE / neo-Hookean {r['numpy_kernel']['ratio']['total']:.2f} -> "
            f"{p['ratio']['total']:.2f}, director update "
            f"{100 * r['numpy_kernel']['update_fraction']:.0f} % -> "
            f"{100 * p['update_fraction']:.0f} % of an iteration; final state vs the "
            f"NumPy kernel's {r['numpy_kernel']['state_diff_to_package']:.0e}.")


def _all_fixes(r: dict) -> str:
    """All the fixes together, before -> now."""
    b, p, fx = r["before"], r["package"], r["fixes"]
    lb, la = b["median"]["lce"], p["median"]["lce"]
    grows = p["update_fraction"] > b["update_fraction"]
    return (f"Together (all four): an LCE Newton iteration {lb['total']:.2f} -> "
            f"{la['total']:.2f} s, "
            f"**{fx['lce']['total']:.2f}x** faster (the neo-Hookean one, given the same "
            f"facet and lifting fixes, {fx['neo_hookean']['total']:.2f}x); LCE / neo-Hookean "
            f"{b['ratio']['total']:.2f} before, {p['ratio']['total']:.2f} now; director "
            f"update {100 * b['update_fraction']:.0f} % -> "
            f"{100 * p['update_fraction']:.0f} % of an iteration (the update itself "
            f"{fx['lce']['update']:.2f}x faster"
            + ("; its share grows because the rest sped up more" if grows else "")
            + "); "
            f"same solution (relative difference "
            f"{b['state_diff_to_package']:.0e}). Before/after ratios of one process: "
            f"`bench_newton.py --part ratio` rebuilds the old behaviour by monkeypatching "
            f"(section 1).")


def _applied_fixes(results: dict) -> list[str]:
    """The applied fixes, each before -> now (section 1's *before* setup)."""
    r = results.get("ratio", {}).get("ratio", {})
    if not ("package" in r and "before" in r and "fixes" in r):
        return []
    u = results.get("ratio", {}).get("update_costs", {})
    applied = [_facet_fix(r), _reuse_fix(r, u), _penalty_fix(u)]
    if "kernel" in r and "numpy_kernel" in r:
        applied.append(_kernel_fix(r))
    return applied + [_all_fixes(r)]


# --- the facts worth quoting ---------------------------------------------------------------
def _e2e_fact(rows: list) -> str:
    """One end-to-end run per mesh level: dofs, wall time, memory and their ratios."""
    return "; ".join(f"{x['level']} {x['dofs']} dofs {x['wall_s']:.0f} s ({x['wall_ratio']:.1f}x),"
                     f" {x['peak_rss_mb']:.0f} MB ({x['mem_ratio']:.1f}x)" for x in rows) + "."


def _facts(results: dict) -> list[str]:
    """End to end, per Newton iteration, MPI, JIT and profile, one sentence each."""
    facts = []
    e2t = results.get("e2e_twisted", {}).get("e2e", {}).get("rows", [])
    if e2t:
        facts.append("End to end, the twisted fibre (`demos/inflate.py --alignment twisted "
                     "--pmax 20`): " + _e2e_fact(e2t))
    e2e = results.get("e2e", {}).get("e2e", {}).get("rows", [])
    if e2e:
        facts.append("End to end (`demos/inflate.py`, circumferential, 20 kPa): "
                     + _e2e_fact(e2e))
    sz = results.get("sizes", {}).get("sizes", [])
    if sz:
        f0 = sz[0]["newton"]["linear"] / sz[0]["newton"]["total"]
        f1 = sz[-1]["newton"]["linear"] / sz[-1]["newton"]["total"]
        facts.append("Per Newton iteration with MUMPS LU: " + ", ".join(
            f"{s['dofs']} dofs {s['newton']['total']:.2f} s" for s in sz)
            + f"; the linear solve grows from {f0:.0%} to {f1:.0%} of an iteration.")
    if "mpi1" in results and "mpi2" in results:
        a, b = results["mpi1"]["sizes"][0], results["mpi2"]["sizes"][0]
        sp = a["newton"]["total"] / b["newton"]["total"]
        facts.append(f"MPI on {a['dofs']} dofs: 2 ranks {sp:.2f}x faster per Newton iteration "
                     f"(parallel efficiency {sp / 2:.0%}) with load average "
                     f"{results['mpi2']['machine']['load_avg_1_5_15'][0]} from other jobs.")
    j = results.get("jit", {}).get("jit")
    if j:
        facts.append(f"First-run JIT (empty cache): the LCE problem "
                     f"{j['cold']['lce_total_s']:.1f} s against "
                     f"{j['warm_median']['lce_total_s']:.1f} s warm "
                     f"({j['cold_over_warm']['lce_total_s']:.0f}x); the neo-Hookean UFL "
                     f"baseline's forms {j['cold']['neo_hookean_forms_s']:.1f} s.")
    pr = results.get("profile", {}).get("profile")
    if pr and "hot_spots" in pr:
        facts.append("Profile (py-spy, coarse): " + ", ".join(
            f"{name} {pct:.0f} %" for name, pct in pr["hot_spots"][:5]) + ".")
    return facts


def summary(results: dict, meta: dict) -> list[str]:
    """The performance goals and the recommendations, with the numbers of this run."""
    it_rows, rec = _iterations(results, meta)
    rows = (_ratio_goals(results.get("ratio", {}).get("ratio", {})) + it_rows
            + _scaling_goal(results) + [_runtime_goal(meta)])
    rec += [t for t in (recommend.linear_solver(results), recommend.material_update(results),
                        recommend.line_search(results)) if t]
    L = ["## Summary", "", "| goal | measured | met? |", "|---|---|---|"] + rows
    L += [""] + [f"- {x}" for x in _facts(results)]
    applied = _applied_fixes(results)
    if applied:
        L += ["", "### Applied fixes: before / after (one process, same mesh)", ""]
        L += [f"- {x}" for x in applied]
    L += ["", "### Recommendations for the package", ""]
    L += [f"{i}. {t}" for i, t in enumerate(rec, 1)]
    return L + [""]
