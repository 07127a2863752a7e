"""Sections 1 and 2 of RESULTS.md, the Newton iteration: its cost against a plain neo-Hookean
solve (``bench_newton.py --part ratio``), the iterations per load step (``--part iterations``)
and the other SNES types on the twisted fibre's steps (``bench_snes.py``)."""

from __future__ import annotations

import math

from benchmarks import bench_snes
from benchmarks.report_format import fmt, loads, logged

#: The setups of ``bench_newton.py --part ratio``, in the order of the report.
RATIO_SETUPS = ("package", "before", "numpy_kernel", "proposed")
RATIO_TITLES = {
    "package": "the package as it is",
    "before": "the package before its applied fixes (facet integrals at UFL's estimated "
              "degree, residual with BC lifting, zero penalty tangent computed, directors "
              "minimised again in the Jacobian's update, NumPy material kernel; monkeypatched "
              "in the benchmark, the baseline likewise)",
    "no_reuse": "the package with only the directors reuse undone, monkeypatched in the "
                "benchmark",
    "numpy_kernel": "the package with only the compiled material kernel undone (the NumPy "
                    "reference kernel), monkeypatched in the benchmark",
    "proposed": "with the proposal not applied yet (`bt` line search; in the benchmark only, "
                "the baseline with `bt` too)",
}
#: Keys of ``bench_newton.py --update-costs``: the tangent update with the residual's
#: directors reused (as Newton's Jacobian calls it) and with them minimised again (before).
REF_UPDATE = "update_material(tangent=True), directors reused (Newton's Jacobian)"
NO_REUSE_UPDATE = "update_material(tangent=True), directors minimised again (before)"
#: Rows of the per-iteration tables: (key, name).
RATIO_ROWS = (("assembly", "assembly (residual + Jacobian)"),
              ("assembly_residual", "  of which residuals"),
              ("assembly_jacobian", "  of which Jacobian"),
              ("update", "local director update (`update_material`)"),
              ("update_tangent", "  of which with tangent (Jacobian)"),
              ("update_stress", "  of which stress only (residuals)"),
              ("linear", "linear solve (factorisation + solve)"),
              ("other", "other (line search, vectors)"),
              ("total", "**total**"))


def _ratio_table(d: dict) -> list[str]:
    """One setup's per-iteration table: LCE and neo-Hookean medians and their ratios."""
    lce, nh = d["median"]["lce"], d["median"]["neo_hookean"]
    L = ["| per Newton iteration | LCE (s) | neo-Hookean (s) | LCE / neo-Hookean |",
         "|---|---:|---:|---:|"]
    for k, name in RATIO_ROWS:
        ratio = d["ratio"].get(k)
        L.append(f"| {name} | {fmt(lce[k])} | {fmt(nh[k])} | "
                 f"{'-' if ratio is None else f'{ratio:.2f}'} |")
    return L + [f"| Newton iterations of the path | {lce['its']:.0f} | {nh['its']:.0f} | "
                f"{lce['its'] / nh['its']:.2f} |",
                f"| residual evaluations per iteration | {lce['residuals_per_it']:.2f} | "
                f"{nh['residuals_per_it']:.2f} | |"]


def _fixes_table(rr: dict) -> list[str]:
    """Before / after of the applied fixes: both setups' medians and the paired ratios."""
    b, a, fx = rr["before"]["median"], rr["package"]["median"], rr["fixes"]
    L = ["| per Newton iteration | LCE before (s) | LCE now (s) | LCE before / now | "
         "neo-Hookean before (s) | neo-Hookean now (s) | neo-Hookean before / now |",
         "|---|---:|---:|---:|---:|---:|---:|"]
    for k, name in RATIO_ROWS:
        if k == "other":
            continue
        cells = []
        for who in ("lce", "neo_hookean"):
            q = fx[who].get(k)
            cells += [fmt(b[who][k]), fmt(a[who][k]), "-" if q is None else f"{q:.2f}"]
        L.append(f"| {name} | " + " | ".join(cells) + " |")
    return L


def _setup_goals(d: dict) -> str:
    """The goals' verdict of one setup of the ratio part, and its per-step cost."""
    lce, nh = d["median"]["lce"], d["median"]["neo_hookean"]
    reuse = d.get("directors_reuse")
    return (f"Goal LCE/neo-Hookean per iteration <= 1.5: **{d['ratio']['total']:.2f}, "
            f"{'met' if d['goal_ratio_met'] else 'not met'}**. Goal director update <= 15 % "
            f"of an iteration: **{100 * d['update_fraction']:.0f} %, "
            f"{'met' if d['goal_update_met'] else 'not met'}**. Per load step (iterations x "
            f"time) the LCE costs {d['ratio']['total'] * lce['its'] / nh['its']:.1f}x the "
            f"baseline."
            + ("" if d.get("converged", True) else " **Some solves did not converge.**")
            + (f" Final LCE state against the package's: relative difference "
               f"{d['state_diff_to_package']:.1e}." if "state_diff_to_package" in d else "")
            + (f" Jacobian updates of the LCE fibre with the residual's directors reused: "
               f"{reuse.get('reused', 0)}, minimised again: {reuse.get('minimised', 0)} "
               f"(all repeats)." if reuse else ""))


def _fixes(rr: dict) -> list[str]:
    """The applied fixes, before / now, after the *before* setup's table."""
    fx = rr["fixes"]["lce"]
    L = ["Before / now, the same process, mesh and load path (paired per repeat):", ""]
    L += _fixes_table(rr) + [""]
    if "reuse" in rr and "no_reuse" in rr:
        ru, nr = rr["reuse"]["lce"], rr["no_reuse"]["median"]["lce"]
        pk = rr["package"]["median"]["lce"]
        L += [f"The directors reuse alone (setup *no_reuse*: {RATIO_TITLES['no_reuse']}, "
              f"solved interleaved with the others): update with tangent "
              f"{nr['update_tangent']:.3f} -> {pk['update_tangent']:.3f} s per "
              f"iteration (**{ru['update_tangent']:.2f}x**), stress-only updates "
              f"{ru['update_stress']:.2f}x (untouched: load noise), the LCE iteration "
              f"{nr['total']:.2f} -> {pk['total']:.2f} s (**{ru['total']:.2f}x**); "
              f"LCE / neo-Hookean {rr['no_reuse']['ratio']['total']:.2f} without it.",
              ""]
    return L + [f"The applied fixes make an LCE Newton iteration **{fx['total']:.2f}x** "
                f"faster (assembly {fx['assembly']:.2f}x: residuals "
                f"{fx['assembly_residual']:.1f}x, Jacobian {fx['assembly_jacobian']:.2f}x; "
                f"update with tangent {fx['update_tangent']:.2f}x: directors reused and no "
                f"penalty term) and a neo-Hookean one "
                f"{rr['fixes']['neo_hookean']['total']:.2f}x.", ""]


def _update_costs(rr: dict, u: dict) -> list[str]:
    """The pieces of the material update at one state (``--update-costs``)."""
    L = ["### Where the material update spends its time", "",
         f"Same command (`--update-costs`): at the converged {rr['pressures'][0]:g} kPa "
         f"state, {u['points']} points, median of {u.get('repeat', 5)} (interleaved), each "
         f"piece timed alone; the tangent "
         f"update as Newton's Jacobian calls it (right after the residual's update at "
         f"the same `F`, whose directors it reuses) and with the cache dropped (the "
         f"directors minimised again, as before the reuse).", "",
         "| piece | s | x the tangent update with the directors reused |",
         "|---|---:|---:|"]
    L += [f"| {k} | {d['s']:.3f} | {d['of_tangent_update']:.2f} |" for k, d in u.items()
          if isinstance(d, dict)]
    if "reuse_speedup" in u:
        L += ["", f"The reuse alone: the tangent update {u[NO_REUSE_UPDATE]['s']:.3f} -> "
              f"{u[REF_UPDATE]['s']:.3f} s, **{u['reuse_speedup']:.2f}x** faster."]
    return L + [""]


def _line_searches(ls: dict) -> list[str]:
    """The LCE path with each SNES line search (``--linesearch``)."""
    L = ["### SNES line search", "",
         "Same command (`--linesearch`): the LCE path with each line search (one run "
         "each, interleaved); `cp` is the package's.", "",
         "| line search | Newton its | residual evaluations | converged | time / cp |",
         "|---|---|---:|---|---:|"]
    for k, d in ls.items():
        x = d["runs"][-1]
        L.append(f"| {k} | {x['its']} | {x['residuals']} | {x['ok']} | "
                 f"{d['time_ratio_to_cp']:.2f} |")
    return L + [""]


def section_ratio(r: dict, log: list, figs: list | None) -> list[str]:
    """Section 1: the time per Newton iteration, LCE against neo-Hookean, per setup; the
    applied fixes before / after; the material update's pieces; the SNES line searches."""
    rr = r["ratio"]
    p = rr["package"]
    L = ["## 1. Newton iteration: LCE against a plain neo-Hookean solve", "",
         f"`{logged(log, '--part ratio')}`  ",
         f"{rr['alignment']} fibre, mesh `{rr['mesh']}` ({p['cells']} cells, {p['dofs']} dofs, "
         f"{p['quadrature_points']} quadrature points), load path {rr['pressures']} kPa from "
         f"the reference state (tip load included); the setups below are built in one process "
         f"and solved interleaved (order reversed every other repeat), {rr['repeat']} "
         f"repeat{'s' if rr['repeat'] != 1 else ''}; "
         f"{loads(r)}.", "",
         "Times per Newton iteration (median over repeats, s) and ratios (median of the "
         "per-repeat paired ratios). *assembly*: residual + Jacobian callbacks minus the "
         "material update inside them; *update*: `update_material` (F and p at the points, "
         "director minimisation, stress, tangent); *linear*: PETSc `PCSetUp` + `KSPSolve` "
         "(MUMPS numeric factorisation + solves; the symbolic factorisation, once per run, is "
         "done before the timing); *other*: line search and vector work. The baseline uses "
         "the package's facet quadrature degree and residual assembly.", ""]
    for label in RATIO_SETUPS:
        if label not in rr:
            continue
        d = rr[label]
        L += [f"**{RATIO_TITLES[label]}**", ""] + _ratio_table(d) + [""]
        L += [_setup_goals(d), ""]
        if label == "before" and "fixes" in rr:
            L += _fixes(rr)
    if "baseline_check" in r:
        c = r["baseline_check"]
        L += [f"Baseline check: the package's own solver with `r = 1, alpha = 0` (the "
              f"neo-classical energy is then neo-Hookean) and the UFL baseline reach the same "
              f"state at {c['pressure']:g} kPa to a relative difference of "
              f"{c['relative_difference']:.1e} ({c['its'][0]} and {c['its'][1]} iterations): "
              f"the baseline is the same discrete problem.", ""]
    if figs:
        L += [f"![per-iteration split]({figs[0]})", ""]
    if "update_costs" in r:
        L += _update_costs(rr, r["update_costs"])
    if "linesearch" in r:
        L += _line_searches(r["linesearch"])
    return L


def _extrapolated_its(step: dict, rtol: float = 1e-9) -> float | None:
    """Iterations a linearly converging solve would need to reach ``rtol`` at its last
    contraction factor."""
    h, q = step["history"], step["contraction"]
    if step["ok"] or q is None or not 0 < q < 1:
        return None
    return len(h) - 1 + math.log(rtol * h[0] / h[-1]) / math.log(q)


def _softness_note(it: dict, its: list, fails: list, runs: list) -> str:
    """The diagnosis run: the same fibre with another non-ideality ``alpha``."""
    ref = next((x for x in runs if x["alignment"] == it["alignment"]
                and x.get("alpha_is_paper", True)), None)
    txt = (f"A diagnosis, not the goal (the paper's material is fixed): the same stepping with "
           f"alpha = {it['alpha']:g} takes at most {max(its)} iterations per converged solve "
           f"(mean {sum(its) / len(its):.1f}) and {len(fails)} failed solve(s)")
    if ref is not None:
        rits = [x["its"] for x in ref["stepping"]["solves"] if x["ok"]]
        rf = [x for x in ref["stepping"]["solves"] if not x["ok"]]
        txt += (f", against {max(rits)} (mean {sum(rits) / len(rits):.1f}) and {len(rf)} with "
                f"the paper's alpha = {ref['alpha']:g}")
    return (txt + ". Same mesh, solver, tangent and step control: what the twisted fibre "
            "costs Newton is the semi-soft material (small alpha: a soft director-rotation "
            "shear whose stiffness changes fast with strain, so the linearisation at the last "
            "state holds only over small increments), not the solver.")


def _stepping(it: dict, runs: list) -> list[str]:
    """One fibre's package load stepping: its iterations and the goal of <= 6 per step (or,
    for another alpha, the diagnosis)."""
    st = it["stepping"]
    lev = ", ".join(f"{x['pressure']:g}: {x['newton_its']}" for x in st["levels"])
    sol = ", ".join(f"{x['pressure']:g}: {x['its']}" + ("" if x["ok"] else " (failed)")
                    for x in st["solves"])
    paper = it.get("alpha_is_paper", True)
    name = it["alignment"] + " fibre" + ("" if paper else f" with alpha = {it['alpha']:g}")
    L = [f"**{name}, package stepping** ({st['status']}, "
         f"{st['wall_s']:.0f} s): Newton iterations per level {lev}; per SNES solve "
         f"(target kPa: its) {sol}.", ""]
    its = [x["its"] for x in st["solves"] if x["ok"]]
    fails = [x for x in st["solves"] if not x["ok"]]
    if its and not paper:
        L += [_softness_note(it, its, fails, runs), ""]
    elif its:
        L += [f"Goal <= 6 Newton iterations per load step away from snaps "
              f"({it['alignment']}, consistent tangent): at most {max(its)} per converged "
              f"solve (mean {sum(its) / len(its):.1f}), "
              f"{len(fails)} failed solve(s) ({sum(x['its'] for x in fails)} iterations) "
              f"before step cuts, **{'met' if max(its) <= 6 and not fails else 'not met'}"
              "**.", ""]
    return L


def _plain_steps(it: dict) -> list[str]:
    """The plain steps of one fibre, consistent against frozen-director tangent."""
    L = ["| step (kPa) | consistent: its | frozen: its | frozen: last contraction | "
         "frozen: extrapolated its to rtol 1e-9 |", "|---:|---:|---:|---:|---:|"]
    for c, f in zip(it["consistent"]["steps"], it["frozen"]["steps"], strict=True):
        ext = _extrapolated_its(f)
        fi = f"{f['its']}" + ("" if f["ok"] else " (not converged)")
        L.append(f"| {c['pressure']:g} | {c['its']} | {fi} | "
                 f"{fmt(f['contraction'], 3)} | {'-' if ext is None else f'~{ext:.0f}'} |")
    wc, wf = it["consistent"]["wall_s"], it["frozen"]["wall_s"]
    return L + ["", f"Wall time of the plain steps: consistent {wc:.0f} s, frozen {wf:.0f} s "
                f"(including the consistent redo of failed steps; ratio {wf / wc:.1f}). "
                f"Without the director-relaxation term Newton converges only linearly, "
                f"with a contraction close to 1: the term is what makes the method usable "
                f"here (the LCE's soft director rotation is far softer than the "
                f"frozen-director stiffness).", ""]


def section_iterations(r: dict, log: list, figs: list | None) -> list[str]:
    """Section 2: the Newton iterations of the package's load stepping per fibre, and the
    plain steps with the consistent against the frozen-director tangent."""
    L = ["## 2. Newton iterations per load step", "",
         f"`{logged(log, '--part iterations')}`  ",
         f"Coarse mesh; {loads(r)}. First the package's own load stepping (`Inflation`: "
         "adaptive steps, secant predictor, no stability check, consistent tangent); then plain "
         "steps (the tip load at 0 kPa from the reference state, then each level from the "
         "previous converged state, no predictor) with the consistent tangent and with the "
         "frozen-director Jacobian (`C` from `isochoric_response(..., relax=False)`, a subclass "
         "in the benchmark; same residual). A frozen step that fails is redone with the "
         "consistent tangent so that both runs step from the same states.", ""]
    for extra in r.get("extra_runs", []):  # a line of its own, before the closing ""
        L.insert(-1, f"The twisted fibre: `{logged(log, '--iter-alignments twisted', True)}` "
                 f"(package stepping only); {loads(extra)}. Its stepping runs the working "
                 "tree's `loading.py` of that date.")
    for it in r["iterations"]:
        L += _stepping(it, r["iterations"])
        if "consistent" in it and "frozen" in it:
            L += _plain_steps(it)
    if figs:
        L += [f"![residual histories]({figs[0]})", ""]
    return L


def section_snes(r: dict, log: list) -> list[str]:
    """Other SNES types on the twisted fibre's steps (``bench_snes.py``)."""
    return ["### Other nonlinear solvers on the twisted fibre's steps", "",
            f"`{logged(log, 'bench_snes.py', True)}`. The same consistent Jacobian and MUMPS LU; "
            "ngmres and anderson right-preconditioned by one Newton step (set-up: the "
            "benchmark's docstring). " + bench_snes.heading(r) + " per step outer iterations "
            "/ Jacobian assemblies (one LU each) / residual evaluations; time a ratio to the "
            "package's solver in the same process.", "", bench_snes.table(r), "",
            bench_snes.verdict(r), "", bench_snes.path_table(r), "", _snes_note(r), ""]


def _snes_note(r: dict) -> str:
    """What the SNES comparison says about the twisted fibre's goal of 6 its per step."""
    six = [v for v, steps in r["variants"].items()
           if all(s["ok"] and s["its"] <= 6 for s in steps)]
    text = ("No variant converges every step in at most 6 iterations." if not six else
            f"At most 6 iterations on every step: {', '.join(six)}.")
    paths = r.get("paths", {})
    pkg, ng = paths.get("newtonls + basic (package)"), paths.get("ngmres(newton)")
    if pkg and ng:
        text += (f" Along the whole stepping ngmres(newton) needs {ng['jacobians']} Jacobians "
                 f"and {ng['failed']} step cuts against the package's {pkg['jacobians']} and "
                 f"{pkg['failed']}" + (", so the package's solver stays." if
                                       ng["jacobians"] >= pkg["jacobians"] else "."))
    return text


