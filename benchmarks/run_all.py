"""Run every benchmark and regenerate ``benchmarks/RESULTS.md`` and ``benchmarks/figures/``.

Each benchmark prints ratios against a baseline timed in the same process (the machine is
shared, so bare seconds are only indicative). Modes:

    python benchmarks/run_all.py            # ~20-25 min on 2 shared cores (up to 8.7e4 dofs)
    python benchmarks/run_all.py --quick    # ~8 min: coarse meshes, one repeat
    python benchmarks/run_all.py --full     # + the fine mesh (2.4e5 dofs) in the size
                                            #   scaling, MPI and end-to-end runs, and the
                                            #   twisted fibre's iterations
    python benchmarks/run_all.py --only large --large-sizes fine   # whole load steps, MUMPS
                                            #   LU against GMRES + lagged LU, on those meshes
    python benchmarks/run_all.py --only twisted   # the twisted fibre's Newton iterations
                                            #   (and other SNES types on its steps; alone:
                                            #   --only snes)
    python benchmarks/run_all.py --only linesearch   # SNES line searches along whole paths
    python benchmarks/run_all.py --report-only DIR   # rewrite RESULTS.md from --keep DIR

The raw results of a run are kept as JSON in a temporary directory (``--keep DIR`` to keep
them; a later run with the same ``--keep``, e.g. ``--full --only extras``, adds to them);
RESULTS.md is written from them.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIG = HERE / "figures"
PY = sys.executable
MPIEXEC = str(Path(PY).parent / "mpiexec")


def mode_config(mode: str) -> dict:
    quick = mode == "quick"
    full = mode == "full"
    return {
        "kernel": ["--n", "5000", "--repeat", "3"] if quick else [],
        "ratio": ["--part", "ratio", "--mesh", "coarse", "--repeat", "1" if quick else "3",
                  "--pressures", "10", "--check-baseline", "--update-costs"]
        + ([] if quick else ["--variants", "--linesearch"]),
        "iterations": ["--part", "iterations", "--iter-mesh", "coarse",
                       "--iter-alignments", "circumferential,twisted" if full
                       else "circumferential",
                       "--iter-pmax", "20" if quick else "40", "--iter-dp", "10",
                       "--frozen-pmax", "0" if quick else "10", "--frozen-max-it", "25"],
        "sizes": ["--part", "sizes", "--repeat", "1" if quick else "2",
                  "--sizes", "xcoarse,coarse" if quick else "xcoarse,coarse,medium,default"
                  + (",fine" if full else ""),
                  "--newton-iterative", "15000", "--fieldsplit-max-dofs",
                  "30000" if quick else "60000"],
        "mpi_size": "coarse" if quick else "fine" if full else "default",
        # whole load steps, MUMPS LU against GMRES + lagged LU, one process per mesh
        "large_sizes": "xcoarse,coarse" if quick else "xcoarse,coarse,medium,default"
        + (",fine" if full else ""),
        "large": ["--part", "sizes", "--repeat", "1", "--kinds", "mumps_lu,gmres_lagged_lu",
                  "--fieldsplit-max-dofs", "0", "--newton-iterative", "100000000",
                  "--step-pressures", "10,20"],
        "e2e": ["--part", "e2e", "--e2e-levels",
                "coarse" if quick else "coarse,default" + (",fine" if full else ""),
                "--e2e-args=--alignment circumferential --pmax 20 --dp 10 --no-stability "
                "--quiet"],
        # the twisted fibre (the entry point's default alignment), to 20 kPa (its default run
        # to 140 kPa is beyond the fibre's pressure maximum), mesh level one down and one up
        "e2e_twisted": ["--part", "e2e", "--e2e-levels",
                        "coarse" if quick else "coarse,default,fine",
                        "--e2e-args=--alignment twisted --pmax 20 --dp 10 --no-stability "
                        "--quiet"],
        "jit": ["--part", "jit", "--jit-repeat", "1" if quick else "2"],
        "profile": ["--part", "profile", "--profile-mesh", "coarse", "--profile-its", "3",
                    "--profile-rate", "100"],
    }


def run(cmd: list[str], log: list) -> int:
    """Run and echo a command; keep its exact command line, wall time and output."""
    text = " ".join(shlex.quote(c) for c in cmd)
    print(f"$ {text}", flush=True)
    t0 = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    out = "\n".join(line for line in proc.stdout.splitlines() if not line.startswith("[0]"))
    print(out, flush=True)
    if proc.returncode:
        print(proc.stderr[-3000:], file=sys.stderr, flush=True)
    log.append({"command": _display(cmd), "rc": proc.returncode,
                "wall_s": time.perf_counter() - t0, "stdout": out})
    return proc.returncode


def _display(cmd: list[str]) -> str:
    """The command as the reader types it (repository-relative, `python`, no --json)."""
    out, skip = [], False
    for c in cmd:
        if skip:
            skip = False
            continue
        if c == "--json":
            skip = True
            continue
        c = c.replace(PY, "python").replace(MPIEXEC, "mpiexec").replace(str(ROOT) + "/", "")
        out.append(shlex.quote(c))
    return " ".join(out)


# --- the report ------------------------------------------------------------------------------
def _cmd(log: list, needle: str, last: bool = False) -> str:
    """The first (``last``: the latest) logged command containing ``needle``."""
    for entry in (reversed(log) if last else log):
        if needle in entry["command"]:
            return entry["command"]
    return "(not run)"


def _machine(results: dict) -> dict:
    for r in results.values():
        if isinstance(r, dict) and "machine" in r:
            return r["machine"]
    return {}


def _loads(r: dict) -> str:
    m = r.get("machine", {})
    a, b = m.get("load_avg_1_5_15", ["?"])[0], m.get("load_avg_end", ["?"])[0]
    return f"load average (1 min) {a} at start, {b} at end, on {m.get('cores', '?')} cores"


def _f(x, nd=3) -> str:
    return "-" if x is None else f"{x:.{nd}f}"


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
    lce, nh = d["median"]["lce"], d["median"]["neo_hookean"]
    L = ["| per Newton iteration | LCE (s) | neo-Hookean (s) | LCE / neo-Hookean |",
         "|---|---:|---:|---:|"]
    for k, name in RATIO_ROWS:
        ratio = d["ratio"].get(k)
        L.append(f"| {name} | {_f(lce[k])} | {_f(nh[k])} | "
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
            cells += [_f(b[who][k]), _f(a[who][k]), "-" if q is None else f"{q:.2f}"]
        L.append(f"| {name} | " + " | ".join(cells) + " |")
    return L


def _section_ratio(r: dict, log: list, figs: list) -> list[str]:
    rr = r["ratio"]
    p = rr["package"]
    L = ["## 1. Newton iteration: LCE against a plain neo-Hookean solve", "",
         f"`{_cmd(log, '--part ratio')}`  ",
         f"{rr['alignment']} fibre, mesh `{rr['mesh']}` ({p['cells']} cells, {p['dofs']} dofs, "
         f"{p['quadrature_points']} quadrature points), load path {rr['pressures']} kPa from "
         f"the reference state (tip load included); the setups below are built in one process "
         f"and solved interleaved (order reversed every other repeat), {rr['repeat']} "
         f"repeat{'s' if rr['repeat'] != 1 else ''}; "
         f"{_loads(r)}.", "",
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
        lce, nh = d["median"]["lce"], d["median"]["neo_hookean"]
        L += [f"**{RATIO_TITLES[label]}**", ""] + _ratio_table(d) + [""]
        reuse = d.get("directors_reuse")
        L += [f"Goal LCE/neo-Hookean per iteration <= 1.5: **{d['ratio']['total']:.2f}, "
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
                 f"(all repeats)." if reuse else ""), ""]
        if label == "before" and "fixes" in rr:
            fx = rr["fixes"]["lce"]
            L += ["Before / now, the same process, mesh and load path (paired per repeat):", ""]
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
            L += [f"The applied fixes make an LCE Newton iteration **{fx['total']:.2f}x** "
                  f"faster (assembly {fx['assembly']:.2f}x: residuals "
                  f"{fx['assembly_residual']:.1f}x, Jacobian {fx['assembly_jacobian']:.2f}x; "
                  f"update with tangent {fx['update_tangent']:.2f}x: directors reused and no "
                  f"penalty term) and a neo-Hookean one "
                  f"{rr['fixes']['neo_hookean']['total']:.2f}x.", ""]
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
        u = r["update_costs"]
        L += ["### Where the material update spends its time", "",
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
        L.append("")
    if "linesearch" in r:
        ls = r["linesearch"]
        L += ["### SNES line search", "",
              "Same command (`--linesearch`): the LCE path with each line search (one run "
              "each, interleaved); `cp` is the package's.", "",
              "| line search | Newton its | residual evaluations | converged | time / cp |",
              "|---|---|---:|---|---:|"]
        for k, d in ls.items():
            x = d["runs"][-1]
            L.append(f"| {k} | {x['its']} | {x['residuals']} | {x['ok']} | "
                     f"{d['time_ratio_to_cp']:.2f} |")
        L.append("")
    return L


def _extrapolated_its(step: dict, rtol: float = 1e-9) -> float | None:
    """Iterations a linearly converging solve would need to reach ``rtol`` at its last
    contraction factor."""
    import math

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


def _section_iterations(r: dict, log: list, figs: list) -> list[str]:
    L = ["## 2. Newton iterations per load step", "",
         f"`{_cmd(log, '--part iterations')}`  ",
         f"Coarse mesh; {_loads(r)}. First the package's own load stepping (`Inflation`: "
         "adaptive steps, secant predictor, no stability check, consistent tangent); then plain "
         "steps (the tip load at 0 kPa from the reference state, then each level from the "
         "previous converged state, no predictor) with the consistent tangent and with the "
         "frozen-director Jacobian (`C` from `isochoric_response(..., relax=False)`, a subclass "
         "in the benchmark; same residual). A frozen step that fails is redone with the "
         "consistent tangent so that both runs step from the same states.", ""]
    for extra in r.get("extra_runs", []):
        L[-2:-1] = [L[-2], f"The twisted fibre: `{_cmd(log, '--iter-alignments twisted', True)}` "
                    f"(package stepping only); {_loads(extra)}. Its stepping runs the working "
                    "tree's `loading.py` of that date."]
    for it in r["iterations"]:
        st = it["stepping"]
        lev = ", ".join(f"{x['pressure']:g}: {x['newton_its']}" for x in st["levels"])
        sol = ", ".join(f"{x['pressure']:g}: {x['its']}" + ("" if x["ok"] else " (failed)")
                        for x in st["solves"])
        paper = it.get("alpha_is_paper", True)
        name = it["alignment"] + " fibre" + ("" if paper else f" with alpha = {it['alpha']:g}")
        L += [f"**{name}, package stepping** ({st['status']}, "
              f"{st['wall_s']:.0f} s): Newton iterations per level {lev}; per SNES solve "
              f"(target kPa: its) {sol}.", ""]
        its = [x["its"] for x in st["solves"] if x["ok"]]
        fails = [x for x in st["solves"] if not x["ok"]]
        if its and not paper:
            L += [_softness_note(it, its, fails, r["iterations"]), ""]
        elif its:
            L += [f"Goal <= 6 Newton iterations per load step away from snaps "
                  f"({it['alignment']}, consistent tangent): at most {max(its)} per converged "
                  f"solve (mean {sum(its) / len(its):.1f}), "
                  f"{len(fails)} failed solve(s) ({sum(x['its'] for x in fails)} iterations) "
                  f"before step cuts, **{'met' if max(its) <= 6 and not fails else 'not met'}"
                  "**.", ""]
        if "consistent" in it and "frozen" in it:
            L += ["| step (kPa) | consistent: its | frozen: its | frozen: last contraction | "
                  "frozen: extrapolated its to rtol 1e-9 |", "|---:|---:|---:|---:|---:|"]
            for c, f in zip(it["consistent"]["steps"], it["frozen"]["steps"], strict=True):
                ext = _extrapolated_its(f)
                fi = f"{f['its']}" + ("" if f["ok"] else " (not converged)")
                L.append(f"| {c['pressure']:g} | {c['its']} | {fi} | "
                         f"{_f(f['contraction'], 3)} | {'-' if ext is None else f'~{ext:.0f}'} |")
            wc, wf = it["consistent"]["wall_s"], it["frozen"]["wall_s"]
            L += ["", f"Wall time of the plain steps: consistent {wc:.0f} s, frozen {wf:.0f} s "
                  f"(including the consistent redo of failed steps; ratio {wf / wc:.1f}). "
                  f"Without the director-relaxation term Newton converges only linearly, "
                  f"with a contraction close to 1: the term is what makes the method usable "
                  f"here (the LCE's soft director rotation is far softer than the "
                  f"frozen-director stiffness).", ""]
    if figs:
        L += [f"![residual histories]({figs[0]})", ""]
    return L


def _section_e2e(r: dict, log: list, title: str = "## 3. End to end: `demos/inflate.py`",
                 needle: str = "--alignment circumferential --pmax 20") -> list[str]:
    e = r["e2e"]
    L = [title, "",
         f"`{_cmd(log, needle)}`  ",
         f"Each level in its own process: `python demos/inflate.py --mesh LEVEL "
         f"{' '.join(e['args'])} --output TMP`; wall time and peak resident memory from the "
         f"child's `os.wait4` rusage; ratios to the first level; {_loads(r)}.", "",
         "| mesh | dofs | wall (s) | wall ratio | CPU (s) | peak RSS (MB) | memory ratio | "
         "Newton its per level | status | load at start |",
         "|---|---:|---:|---:|---:|---:|---:|---|---|---:|"]
    for row in e["rows"]:
        L.append(f"| {row['level']} | {row['dofs']} | {row['wall_s']:.0f} | "
                 f"{row['wall_ratio']:.2f} | {row['cpu_s']:.0f} | {row['peak_rss_mb']:.0f} | "
                 f"{row['mem_ratio']:.2f} | {row['newton_its']} | {row['status']} | "
                 f"{row['load_avg_start'][0]:.1f} |")
    return L + [""]


def _fit(xs, ys):
    import numpy as np

    if len(xs) < 2:
        return None
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def _section_sizes(r: dict, log: list, figs: list, mpi: dict) -> list[str]:
    sz = r["sizes"]
    L = ["## 4. Scaling with problem size; direct against iterative linear solvers", "",
         f"`{_cmd(log, '--part sizes')}`  ",
         "Circumferential fibre, two Newton iterations into the 10 kPa step with the package's "
         "MUMPS LU (per-iteration split), then the same Jacobian and residual solved by each "
         f"linear solver, interleaved (median of repeats); {_loads(r)}. `gmres_lagged_lu`: "
         "GMRES preconditioned by the LU of the previous iterate's Jacobian, per Newton "
         f"iteration = Krylov solve + factorisation / {sz[0]['lag']} (the lag). "
         "`fieldsplit_gamg`: FGMRES + full Schur fieldsplit, GAMG with the rigid-body "
         "near-nullspace on the displacement block, `-1/mu` pressure mass matrix for the Schur "
         "complement; `fieldsplit, exact u-block`: the same with MUMPS on the displacement "
         "block (both only once, on the small meshes). Per-iteration times are from the two "
         "Newton iterations of each mesh (one sample each: noisy).", "",
         "| mesh | dofs | s / Newton it (MUMPS LU) | assembly | update | linear LU | "
         "LDL^T / LU | lagged LU / LU (Krylov its) | fieldsplit-GAMG / LU (its, rel. diff) | "
         "fieldsplit, exact u-block / LU (its) | MUMPS memory (MB) | peak RSS (MB) |",
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for s in sz:
        nw, med, ra = s["newton"], s["linear_median"], s["linear_ratio_to_lu"]
        def nc(k, med=med):
            return "" if med[k]["reason"] > 0 else ", not converged"

        fs = (f"{ra['fieldsplit_gamg']:.1f} ({med['fieldsplit_gamg']['its']:.0f}, "
              f"{med['fieldsplit_gamg']['rel_diff_to_lu']:.0e}{nc('fieldsplit_gamg')})"
              if "fieldsplit_gamg" in ra else "-")
        fe = (f"{ra['fieldsplit_exact_u']:.1f} ({med['fieldsplit_exact_u']['its']:.0f}"
              f"{nc('fieldsplit_exact_u')})" if "fieldsplit_exact_u" in ra else "-")
        lag = s["per_iteration_model"]["gmres_lagged_lu"] - (nw["assembly"] + nw["update"]
                                                             + nw["other"])
        L.append(f"| {s['name']} | {s['dofs']} | {nw['total']:.2f} | {nw['assembly']:.2f} | "
                 f"{nw['update']:.2f} | {nw['linear']:.2f} | {ra['mumps_ldlt']:.2f} | "
                 f"{lag / med['mumps_lu']['total']:.2f} ({med['gmres_lagged_lu']['its']:.0f}) "
                 f"| {fs} | {fe} | {med['mumps_lu'].get('mumps_mem_mb_total', 0):.0f} | "
                 f"{s['peak_rss_mb_rank0']:.0f} |")
    xs = [s["dofs"] for s in sz]
    slopes = {k: _fit(xs, [s["newton"][k] for s in sz])
              for k in ("total", "assembly", "update", "linear")}
    L += ["", "Fitted exponents of time against dofs (log-log slope): "
          + ", ".join(f"{k} {v:.2f}" for k, v in slopes.items() if v is not None) + ".", ""]
    for s in sz:
        if "newton_step" in s:
            ns = s["newton_step"]
            lu, lg = ns["runs"]["mumps_lu"][-1], ns["runs"]["gmres_lagged_lu"][-1]
            kry = (f" ({lg['krylov_its']} Krylov iterations in all)" if lg["krylov_its"] > 0
                   else "")
            L += [f"Whole load steps (0 -> 10 -> 20 kPa) on `{s['name']}`: MUMPS LU "
                  f"{lu['its']} Newton iterations, GMRES + lagged LU (lag {ns['lag']}) "
                  f"{lg['its']}{kry}; time ratio lagged / LU "
                  f"{ns['time_ratio_lagged_to_lu']:.2f} (median of the interleaved repeats)"
                  + ("." if "state_rel_diff" in ns else
                     "; that earlier version of the benchmark timed the lagged solver in a "
                     "second problem whose first set-up (MUMPS's symbolic factorisation, the "
                     "first use of its quadrature Expressions) fell inside its time: see "
                     "*Whole load steps* below for the like-for-like comparison."), ""]
    if figs:
        L += [f"![time per Newton iteration against dofs]({figs[0]})", ""]
    return L


def _large_rows(results: dict) -> list[dict]:
    """The whole-load-step comparisons (part `large`), one per mesh, smallest first."""
    rows = []
    for key, r in results.items():
        if key.startswith("large_") and r.get("sizes") and "newton_step" in r["sizes"][0]:
            rows.append({**r["sizes"][0], "machine": r.get("machine", {})})
    return sorted(rows, key=lambda s: s["dofs"])


def _step_numbers(s: dict) -> dict:
    """Whole-step figures of one mesh: Newton its, seconds, s per Newton it, ratio."""
    ns = s["newton_step"]
    lu, lg = ns["runs"]["mumps_lu"][0], ns["runs"]["gmres_lagged_lu"][0]
    n_lu, n_lg = sum(lu["its"]), sum(lg["its"])
    return {"lu": lu, "lag": lg, "its_lu": n_lu, "its_lag": n_lg,
            "it_lu": lu["time"] / max(n_lu, 1), "it_lag": lg["time"] / max(n_lg, 1),
            "ratio": ns["time_ratio_lagged_to_lu"], "diff": ns.get("state_rel_diff")}


def _memory_note(rows: list[dict]) -> str:
    """The peak-memory growth of the two largest meshes, extrapolated to 1.3x their dofs."""
    import math

    if len(rows) < 2:
        return ""
    (n0, m0), (n1, m1) = [(s["dofs"], s["peak_rss_mb_rank0"]) for s in rows[-2:]]
    e = math.log(m1 / m0) / math.log(n1 / n0)
    return (f", ~n^{e:.1f} between the two largest meshes: 1.3x the dofs would need "
            f"~{m1 * 1.3**e / 1024:.0f} GiB, over the ~14 GiB kept free on this shared machine")


def _crossover(rows: list[dict]) -> tuple[str, float | None]:
    """Where the lagged LU becomes faster per whole load step for good (ratio < 1 on that mesh
    and every larger one), log-log interpolated between the meshes around it."""
    import math

    if not rows:
        return "not measured", None
    r = [_step_numbers(s)["ratio"] for s in rows]
    k = len(r)
    while k > 0 and r[k - 1] < 1.0:
        k -= 1
    if k == len(r):
        return f"none up to {rows[-1]['dofs']} dofs", None
    if k == 0:
        return f"below the smallest mesh measured ({rows[0]['dofs']} dofs)", rows[0]["dofs"]
    x0, x1 = math.log(rows[k - 1]["dofs"]), math.log(rows[k]["dofs"])
    y0, y1 = math.log(r[k - 1]), math.log(r[k])
    x = math.exp(x0 + (0 - y0) * (x1 - x0) / (y1 - y0))
    return (f"~{x:.3g} dofs (between {rows[k - 1]['dofs']} and {rows[k]['dofs']}, log-log "
            "interpolated)"), x


def _lagged_threshold() -> int | None:
    """``LAGGED_LU_MIN_DOFS`` of ``clce_fem/linsolve.py`` (read, not imported: no PETSc here)."""
    import re

    m = re.search(r"^LAGGED_LU_MIN_DOFS: int = ([\d_]+)", (ROOT / "clce_fem" / "linsolve.py")
                  .read_text(), re.M)
    return int(m.group(1).replace("_", "")) if m else None


def _section_large(results: dict, log: list) -> list[str]:
    rows = _large_rows(results)
    if not rows:
        return []
    cmds = [e["command"] for e in log if "--newton-iterative 100000000" in e["command"]]
    seen, uniq = set(), []
    for s in rows:  # the last command of each mesh (a rerun replaces the JSON)
        c = [x for x in cmds if x.endswith(f"--sizes {s['name']}")]
        if c and c[-1] not in seen:
            seen.add(c[-1])
            uniq.append(c[-1])
    ps = rows[0]["newton_step"]["pressures"]
    lag = rows[0]["newton_step"]["lag"]
    cross, _ = _crossover(rows)
    L = ["### Whole load steps: MUMPS LU against GMRES + lagged LU", "",
         "  \n".join(f"`{c}`" for c in uniq) + "  ",
         "Each mesh in its own process (`python benchmarks/run_all.py --only large`); the "
         "circumferential fibre from the reference state through the load steps of the "
         f"*steps* column (kPa; tip load included; {' -> '.join(f'{p:g}' for p in ps)} unless "
         "the largest mesh's time did not allow), once with the "
         "package's SNES and `SolverOptions(lag_factorisation=1)` (MUMPS LU every Newton "
         f"iteration), once with `lag_factorisation={lag}` (GMRES to `rtol 1e-10` "
         f"preconditioned by a MUMPS LU refactorised every {lag}rd Jacobian, the count kept "
         "across the steps); a fresh SNES for each run, its first factorisation (with "
         "MUMPS's symbolic one) before the timing, one factorisation in memory at a time; "
         "LU first, then lagged (one repeat: noisy). *s / Newton it*: whole-step time over "
         "the Newton iterations; *one-system model*: the lagged/LU ratio of the table above "
         "(a Krylov solve + a third of a factorisation against a factorisation, plus the "
         "measured assembly and update). Peak RSS: the whole process (`getrusage`). "
         "Load average (1 min) at the start and end of each mesh's run in the last column, "
         "on 2 cores shared with a 3D job.", "",
         "| mesh | dofs | steps | Newton its LU / lagged | factorisations LU / lagged | Krylov its "
         "(lagged) | s / Newton it LU | s / Newton it lagged | **lagged / LU, whole steps** | "
         "lagged / LU, one-system model | final states, rel. diff | MUMPS LU memory (MB) | "
         "peak RSS (MB) | load |",
         "|---|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for s in rows:
        n = _step_numbers(s)
        model = (s["per_iteration_model"]["gmres_lagged_lu"]
                 / s["per_iteration_model"]["mumps_lu"])
        la, lb = s.get("load_avg_start", ["?"])[0], s.get("load_avg_end", ["?"])[0]
        diff = "-" if n["diff"] is None else f"{n['diff']:.1e}"
        steps = ", ".join(f"{p:g}" for p in s["newton_step"]["pressures"])
        L.append(f"| {s['name']} | {s['dofs']} | {steps} | {n['lu']['its']} / {n['lag']['its']} | "
                 f"{n['lu']['factorisations']} / {n['lag']['factorisations']} | "
                 f"{n['lag']['krylov_its']} | {n['it_lu']:.2f} | {n['it_lag']:.2f} | "
                 f"**{n['ratio']:.2f}** | {model:.2f} | {diff} | "
                 f"{s['linear_median']['mumps_lu'].get('mumps_mem_mb_total', 0):.0f} | "
                 f"{s['peak_rss_mb_rank0']:.0f} | {la} - {lb} |")
    r = [_step_numbers(s)["ratio"] for s in rows]
    k = len(r)
    while k > 0 and r[k - 1] <= 0.9:
        k -= 1
    gain = (f"a gain of at least 10 % from {rows[k]['dofs']} dofs on" if k < len(r)
            else "no gain of 10 % on any mesh")
    L += ["", f"Crossover (lagged LU faster per whole load step on that mesh and every larger "
          f"one): {cross}; {gain} (one repeat: a few % are load noise). The package's "
          f"automatic choice (`SolverOptions(lag_factorisation=None)`) takes the lagged LU "
          f"from `LAGGED_LU_MIN_DOFS` = {_lagged_threshold()} global dofs.", ""]
    return L


def _section_mpi(mpi: dict, log: list) -> list[str]:
    if "mpi1" not in mpi or "mpi2" not in mpi:
        return []
    a, b = mpi["mpi1"]["sizes"][0], mpi["mpi2"]["sizes"][0]
    L = ["## 5. MPI: 1 against 2 ranks", "",
         f"`{_cmd(log, 'mpiexec -n 2')}` and `{_cmd(log, 'mpiexec -n 1')}` (run right "
         f"after each other); mesh `{a['name']}`, {a['dofs']} dofs. Load average (1 min) "
         f"{mpi['mpi2']['machine']['load_avg_1_5_15'][0]} before the 2-rank run and "
         f"{mpi['mpi1']['machine']['load_avg_1_5_15'][0]} before the 1-rank run, on 2 cores "
         "shared with other jobs: two ranks compete with them for the same two cores, so the "
         "efficiency below is a lower bound of what an idle machine gives.", "",
         "| per Newton iteration | 1 rank (s) | 2 ranks (s) | speed-up | parallel efficiency |",
         "|---|---:|---:|---:|---:|"]
    for k in ("assembly", "update", "linear", "total"):
        t1, t2 = a["newton"][k], b["newton"][k]
        L.append(f"| {k} | {t1:.2f} | {t2:.2f} | {t1 / t2:.2f} | {t1 / (2 * t2):.0%} |")
    t1, t2 = a["linear_median"]["mumps_lu"]["total"], b["linear_median"]["mumps_lu"]["total"]
    L += [f"| MUMPS LU alone (separate solve) | {t1:.2f} | {t2:.2f} | {t1 / t2:.2f} | "
          f"{t1 / (2 * t2):.0%} |", ""]
    return L


def ckernel_used(results: dict) -> bool:
    """Whether the ratio part ran the compiled kernel (it has the *numpy_kernel* setup)."""
    return "numpy_kernel" in results.get("ratio", {}).get("ratio", {})


def _section_verbatim(log: list, script: str, title: str, note: str) -> list[str]:
    for entry in reversed(log):  # the latest run of the script
        if script in entry["command"]:
            return [title, "", f"`{entry['command']}` ({entry['wall_s']:.0f} s). {note}", "",
                    "```", entry["stdout"].strip(), "```", ""]
    return []


def _section_snes(r: dict, log: list) -> list[str]:
    """Other SNES types on the twisted fibre's steps (``bench_snes.py``)."""
    sys.path.insert(0, str(HERE))
    import bench_snes

    return ["### Other nonlinear solvers on the twisted fibre's steps", "",
            f"`{_cmd(log, 'bench_snes.py', True)}`. The same consistent Jacobian and MUMPS LU; "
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


def _section_jit(r: dict, log: list) -> list[str]:
    j = r["jit"]
    c, w, q = j["cold"], j["warm_median"], j["cold_over_warm"]
    L = ["## 7. Form compilation (JIT)", "",
         f"`{_cmd(log, '--part jit')}`  ",
         "A fresh process with `XDG_CACHE_HOME` pointing to a new, empty temporary directory "
         "(so FFCx/DOLFINx compile everything), then the same with that cache warm "
         f"(median of {len(j['runs']) - 1}); coarse mesh; {_loads(r)}. "
         f"{j['compiled_modules']} modules compiled.", "",
         "| step | cold (s) | warm (s) | cold / warm |", "|---|---:|---:|---:|"]
    for k, name in (("import_s", "imports"), ("lce_forms_s", "FibreProblem (LCE forms)"),
                    ("lce_first_eval_s", "first residual + Jacobian (Expressions)"),
                    ("lce_total_s", "LCE total"),
                    ("neo_hookean_forms_s", "neo-Hookean baseline forms (UFL J^-2/3)"),
                    ("process_s", "whole process")):
        L.append(f"| {name} | {c[k]:.1f} | {w[k]:.1f} | {q.get(k, 0):.1f} |")
    return L + [""]


def _section_profile(r: dict, log: list) -> list[str]:
    p = r["profile"]
    L = ["## 8. Profile of Newton iterations (py-spy)", "",
         f"`{_cmd(log, '--part profile')}`  ",
         f"Command inside: `{p['command']}`. Only the samples inside the profiled iterations "
         f"count ({p['samples']} samples); {_loads(r)}.", "",
         "Phases: " + ", ".join(f"{f} {pct:.1f} %" for f, pct in p.get("phases", [])) + ".",
         "",
         "| hot spot (named native region, else innermost package function) | share |",
         "|---|---:|"]
    L += [f"| {name} | {pct:.1f} % |" for name, pct in p["hot_spots"][:10]]
    L += ["", "| function (own time, native frames included) | share |", "|---|---:|"]
    L += [f"| `{name}` | {pct:.1f} % |" for name, pct in p["own"][:8]]
    return L + [""]


def _save(fig, fig_dir: Path, name: str) -> str:
    """Write and close a figure; its path as RESULTS.md links it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(fig_dir / name, dpi=120)
    plt.close(fig)
    return f"figures/{name}"


def _plots(results: dict, fig_dir: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_dir.mkdir(parents=True, exist_ok=True)
    figs: dict[str, list] = {}
    if "ratio" in results:
        rr = results["ratio"]["ratio"]
        labels, parts = [], {k: [] for k in ("assembly", "update", "linear", "other")}
        for lab in ("before", "package", "proposed"):
            if lab not in rr:
                continue
            for who in ("lce", "neo_hookean"):
                labels.append(f"{'LCE' if who == 'lce' else 'NH'}\n{lab}")
                for k in parts:
                    parts[k].append(rr[lab]["median"][who][k])
        fig, ax = plt.subplots(figsize=(7.5, 3.8))
        bottom = [0.0] * len(labels)
        for k, vals in parts.items():
            ax.bar(labels, vals, bottom=bottom, label=k)
            bottom = [b + v for b, v in zip(bottom, vals, strict=True)]
        ax.set_ylabel("s per Newton iteration")
        ax.set_title("Newton iteration split (coarse mesh, 2 shared cores)")
        ax.legend()
        figs["ratio"] = [_save(fig, fig_dir, "newton_split.png")]
    if "iterations" in results:
        its = results["iterations"]["iterations"]
        fig, axes = plt.subplots(1, len(its), figsize=(5.5 * len(its), 3.8), squeeze=False)
        for ax, it in zip(axes[0], its, strict=True):
            for label, style in (("consistent", "-o"), ("frozen", "--x")):
                if label not in it:
                    continue
                for k, step in enumerate(it[label]["steps"][:4]):
                    ax.semilogy(step["history"], style, ms=3, color=f"C{k}",
                                label=f"{label}, {step['pressure']:g} kPa step")
            if "consistent" not in it:  # no plain steps: the package stepping's solves
                st = it["stepping"]
                for k, (h, sv) in enumerate(zip(st["residual_histories"], st["solves"],
                                                strict=False)):
                    if k < 10:
                        ax.semilogy(h, "-o" if sv["ok"] else ":x", ms=3, color=f"C{k}",
                                    label=f"to {sv['pressure']:.4g} kPa"
                                    + ("" if sv["ok"] else " (failed)"))
            ax.set_xlabel("Newton iteration")
            ax.set_ylabel("residual norm")
            ax.set_title(f"{it['alignment']} fibre, coarse mesh"
                         + ("" if it.get("alpha_is_paper", True) else f", alpha {it['alpha']:g}"))
            ax.legend(fontsize=7)
        figs["iterations"] = [_save(fig, fig_dir, "newton_histories.png")]
    if "sizes" in results:
        sz = results["sizes"]["sizes"]
        xs = [s["dofs"] for s in sz]
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        for k, style in (("total", "-o"), ("assembly", "-s"), ("update", "-^"),
                         ("linear", "-v")):
            ax.loglog(xs, [s["newton"][k] for s in sz], style,
                      label=f"{k} (MUMPS LU)" if k != "total" else "per Newton it, MUMPS LU")
        for k, style in (("mumps_ldlt", ":d"), ("gmres_lagged_lu", ":p")):
            ax.loglog(xs, [s["per_iteration_model"][k] for s in sz], style,
                      label=f"per Newton it, {k}")
        fsx = [s["dofs"] for s in sz if "fieldsplit_gamg" in s["per_iteration_model"]]
        if fsx:
            ax.loglog(fsx, [s["per_iteration_model"]["fieldsplit_gamg"] for s in sz
                            if "fieldsplit_gamg" in s["per_iteration_model"]], "x:",
                      label="per Newton it, fieldsplit-GAMG")
        big = _large_rows(results)
        if big:
            for key, style, lab in (("it_lu", "-o", "MUMPS LU"),
                                    ("it_lag", "-p", "GMRES + lagged LU")):
                ax.loglog([s["dofs"] for s in big], [_step_numbers(s)[key] for s in big],
                          style, mfc="none", ms=9, lw=2,
                          label=f"whole load steps, {lab} (s / Newton it)")
            thr = _lagged_threshold()
            if thr:
                ax.axvline(thr, color="0.5", ls="--", lw=1)
                ax.text(thr * 1.05, ax.get_ylim()[0] * 1.5, "package: lagged LU from here",
                        fontsize=7, color="0.3", rotation=90)
        for name in ("mpi2",):
            if name in results:
                s = results[name]["sizes"][0]
                ax.loglog([s["dofs"]], [s["newton"]["total"]], "k*", ms=10,
                          label="per Newton it, 2 MPI ranks")
        ax.set_xlabel("dofs (P2-P1)")
        ax.set_ylabel("s")
        ax.set_title("LCE fibre: cost per Newton iteration (2 shared cores)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        figs["sizes"] = [_save(fig, fig_dir, "scaling.png")]
    return figs


def _default_line_search() -> str | None:
    """``DEFAULT_LINE_SEARCH`` of ``clce_fem/presets.py`` (read, like :func:`_lagged_threshold`)."""
    import re

    m = re.search(r'^DEFAULT_LINE_SEARCH: str = "(\w+)"', (ROOT / "clce_fem" / "presets.py")
                  .read_text(), re.M)
    return m.group(1) if m else None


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
            f"`{_default_line_search()}` (`clce_fem.presets.DEFAULT_LINE_SEARCH`; `--line-search` "
            "selects another per run).")


def _summary(results: dict, meta: dict) -> list[str]:
    """The goals of the issue and the recommendations, with the numbers of this run."""
    L = ["## Summary", "", "| goal | measured | met? |", "|---|---|---|"]
    rec = []
    applied = []
    r = results.get("ratio", {}).get("ratio", {})
    if "package" in r:
        p, q = r["package"], r.get("proposed")

        def yn(d, key):
            close = key == "goal_ratio_met" and abs(d["ratio"]["total"] / 1.5 - 1) < 0.05
            return ("yes" if d[key] else "no") + (" (within the load noise)" if close else "")

        extra = (f"; with the remaining proposal (`bt` line search) {q['ratio']['total']:.2f}"
                 if q else "")
        met = yn(p, "goal_ratio_met") + (f" as is, {yn(q, 'goal_ratio_met')} with `bt`"
                                         if q else "")
        L.append(f"| LCE / neo-Hookean time per Newton iteration <= 1.5 (coarse) | "
                 f"{p['ratio']['total']:.2f} as is{extra} | {met} |")
        extra = (f"; with `bt` {100 * q['update_fraction']:.0f} %" if q else "")
        met = yn(p, "goal_update_met") + (f" as is, {yn(q, 'goal_update_met')} with `bt`"
                                          if q else "")
        L.append(f"| director update <= 15 % of an iteration | "
                 f"{100 * p['update_fraction']:.0f} % as is{extra} | {met} |")
        if "before" in r and "fixes" in r:
            b, fx = r["before"], r["fixes"]
            lb, la = b["median"]["lce"], p["median"]["lce"]
            applied.append(
                f"**Facet integrals at `FACET_DEGREE = 4` (UFL estimated 22) and the residual "
                f"without BC lifting** (`solver.py`): LCE assembly per Newton iteration "
                f"{lb['assembly']:.2f} -> {la['assembly']:.2f} s, **{fx['lce']['assembly']:.2f}x** "
                f"(residuals {fx['lce']['assembly_residual']:.1f}x, Jacobian "
                f"{fx['lce']['assembly_jacobian']:.2f}x); neo-Hookean baseline assembly "
                f"{fx['neo_hookean']['assembly']:.2f}x.")
            u = results.get("ratio", {}).get("update_costs", {})
            kap = next((x for name, x in u.items() if "penalty" in name), None)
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
            applied.append(
                f"**The Jacobian's material update reuses the directors the residual's update "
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
            applied.append(
                "**Zero penalty tangent skipped when `bulk_ratio == 0`** (`solver.py`)"
                + (f": timed alone the term costs {kap['s']:.3f} s, "
                   f"{kap['of_tangent_update']:.0%} of a tangent update (`--update-costs`)"
                   if kap else "") + ".")
            if "kernel" in r and "numpy_kernel" in r:
                rk, nk = r["kernel"]["lce"], r["numpy_kernel"]["median"]["lce"]
                applied.append(
                    f"**Compiled material kernel** (`clce_fem/kernel.c`, loaded by "
                    f"`clce_fem/ckernel.py`: stress, consistent tangent, isochoric pull-back, "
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
            grows = p["update_fraction"] > b["update_fraction"]
            applied.append(
                f"Together (all four): an LCE Newton iteration {lb['total']:.2f} -> "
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
    it = results.get("iterations", {}).get("iterations", [])
    for x in it:
        if not x.get("alpha_is_paper", True):
            continue  # the diagnosis run (another alpha), no goal of its own
        its = [s["its"] for s in x["stepping"]["solves"] if s["ok"]]
        fails = [s for s in x["stepping"]["solves"] if not s["ok"]]
        if its:
            lev = [r["newton_its"] for r in x["stepping"]["levels"]]
            L.append(f"| <= 6 Newton iterations per load step away from snaps "
                     f"({x['alignment']}, consistent tangent, coarse, up to "
                     f"{x['stepping']['pmax']:g} kPa) | at most {max(its)} per converged solve, "
                     f"{len(fails)} failed solves; per {x['dp']:g} kPa level {lev}"
                     + ("; the cause and the other SNES types tried: section 2"
                        if x["alignment"] == "twisted" and "snes" in results else "")
                     + f" | {'yes' if max(its) <= 6 and not fails else 'no'} |")
        solves = x["stepping"]["solves"]
        if len(solves) > 2 and solves[1]["pressure"] < 0.5 * x["dp"]:
            first = [s for s in solves[1:] if s["pressure"] <= x["dp"] + 1e-9]
            rec.append(f"**Load stepping (`loading.py`): the first pressure step is "
                       f"{solves[1]['pressure']:g} kPa, not dp = {x['dp']:g}.** The tip-load "
                       f"ramp stores its own step (a fraction of the load, 1.0 grown to 1.5) "
                       f"in `self._step`, and the pressure ramp starts from it, so the first "
                       f"level takes {len(first)} SNES solves and "
                       f"{sum(s['its'] for s in first)} iterations "
                       f"(targets {[s['pressure'] for s in first]} kPa) instead of one. Reset "
                       f"`self._step = dp` after `_tip_load`.")
        if "frozen" in x:
            f = x["frozen"]["steps"]
            rec.append(f"**Keep the consistent tangent.** The frozen-director Jacobian does "
                       f"not converge in {x['frozen']['max_it']} iterations on any plain step "
                       f"(contraction per iteration {_f(f[0]['contraction'], 2)}), against "
                       f"{[s['its'] for s in x['consistent']['steps']]} with the "
                       f"director-relaxation term.")
    if "full" not in meta.get("modes", []) and it and all(x["alignment"] != "twisted"
                                                           for x in it):
        L.append("| <= 6 Newton iterations per load step away from snaps (twisted) | not "
                 "measured in this run (`python benchmarks/run_all.py --only twisted`) "
                 "| - |")
    large = _large_rows(results)
    if large:
        top = large[-1]["dofs"]
        L.append("| scaling ~1e4 -> ~1e6 dofs, direct (MUMPS LU) against iterative, crossover, "
                 "the faster one the default above it | whole load steps lagged-LU GMRES / LU "
                 + ", ".join(f"{_step_numbers(x)['ratio']:.2f} at {x['dofs']}" for x in large)
                 + f" dofs (section 4); crossover {_crossover(large)[0]}; package default "
                 f"from {_lagged_threshold()} dofs | "
                 + ("yes" if top >= 9e5 else f"partly: up to {top} dofs (peak RSS "
                    f"{large[-1]['peak_rss_mb_rank0'] / 1024:.1f} GiB{_memory_note(large)})")
                 + " |")
    sz = results.get("sizes", {}).get("sizes", [])
    if sz:
        big = sz[-1]
        fs = [s for s in sz if "fieldsplit_gamg" in s["linear_ratio_to_lu"]]
        lag = [s["per_iteration_model"]["gmres_lagged_lu"] / s["per_iteration_model"]["mumps_lu"]
               for s in sz]
        cross = [s["dofs"] for s in sz if any(
            s["per_iteration_model"][k] < s["per_iteration_model"]["mumps_lu"]
            for k in ("fieldsplit_gamg",) if k in s["per_iteration_model"])]
        large, thr = _large_rows(results), _lagged_threshold()
        if large and thr:
            txt = (f"**Linear solver: MUMPS LU below {thr} dofs, GMRES + lagged LU from there** "
                   "(the package's automatic choice, `SolverOptions(lag_factorisation=None)`, "
                   f"`LAGGED_LU_MIN_DOFS` in `linsolve.py`; whole load steps measured up to "
                   f"{large[-1]['dofs']} dofs). ")
        else:
            txt = (f"**Linear solver: keep MUMPS LU as the default** (up to {big['dofs']} dofs "
                   f"measured). ")
        if fs:
            txt += ("The block-preconditioned Krylov solver (FGMRES + Schur fieldsplit, GAMG "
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
        if large:
            txt += (". Whole load steps "
                    "(section 4, *Whole load steps*, one process per mesh): lagged / LU "
                    + ", ".join(f"{_step_numbers(x)['ratio']:.2f} at {x['dofs']}"
                                for x in large)
                    + " dofs, the same Newton iterations on every mesh: "
                    + ("yes" if all(_step_numbers(x)["its_lu"] == _step_numbers(x)["its_lag"]
                               for x in large) else "no")
                    + f"; crossover {_crossover(large)[0]}.")
        else:
            txt += (": a cheap option (`-snes_lag_preconditioner 3 "
                    "-snes_lag_preconditioner_persists -ksp_type gmres`) once factorisations "
                    "dominate, i.e. on the finer meshes.")
        rec.append(txt)
    u = results.get("ratio", {}).get("update_costs")
    p = r.get("package")
    if u and p and REF_UPDATE in u:
        lp = p["median"]["lce"]
        ks = u["kernel isochoric_response, tangent, directors given"]["of_tangent_update"]
        v = u["solver: volumetric tangent p d2J/dF2"]["of_tangent_update"]
        ms = u["update_material(tangent=False)"]["s"]
        d = u["director minimisation (material._directors)"]["s"]
        rest = lp["total"] - lp["update"]
        need = lp["update"] / (0.15 / 0.85 * rest)
        head = ("**Material update: the compiled kernel** (`clce_fem/kernel.c`, the default "
                "where a C compiler is found; `CLCE_FEM_KERNEL=numpy` selects the NumPy "
                "reference). " if ckernel_used(results) else
                "**Material update: a compiled or fused kernel** (`material.py`). ")
        rec.append(
            head + f"With the "
            f"directors reused the update is {100 * p['update_fraction']:.0f} % of an "
            f"LCE iteration ({lp['update_tangent']:.3f} s with tangent + "
            f"{lp['update_stress']:.3f} s stress-only per iteration, "
            f"{lp['residuals_per_it']:.2f} residuals per iteration): of the tangent update the "
            f"kernel with known directors is {ks:.0%} and the solver's volumetric tangent "
            f"{v:.0%}; of a stress-only update ({ms:.3f} s) the director minimisation takes "
            f"{d:.3f} s. "
            + (f"The 15 % goal needs the update ~{need:.1f}x faster." if need > 1 else
               "The 15 % goal is met."))
    ls = results.get("ratio", {}).get("linesearch")
    q = r.get("proposed")
    if ls or q:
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
            rec.append(txt + "Measured on the circumferential path only; check the twisted "
                       "fibre before changing it.")
        else:
            rec.append(txt + _linesearch_paths(paths))
    t = meta["first_total_s"]
    L.append(f"| `{meta['command']}` under ~20 min | {t / 60:.1f} min | "
             f"{'yes' if t < 1260 else 'no'} |")
    facts = []
    e2t = results.get("e2e_twisted", {}).get("e2e", {}).get("rows", [])
    if e2t:
        facts.append("End to end, the twisted fibre (`demos/inflate.py --alignment twisted "
                     "--pmax 20`): " + "; ".join(
                     f"{x['level']} {x['dofs']} dofs {x['wall_s']:.0f} s ({x['wall_ratio']:.1f}x),"
                     f" {x['peak_rss_mb']:.0f} MB ({x['mem_ratio']:.1f}x)" for x in e2t) + ".")
    e2e = results.get("e2e", {}).get("e2e", {}).get("rows", [])
    if e2e:
        facts.append("End to end (`demos/inflate.py`, circumferential, 20 kPa): " + "; ".join(
            f"{x['level']} {x['dofs']} dofs {x['wall_s']:.0f} s ({x['wall_ratio']:.1f}x), "
            f"{x['peak_rss_mb']:.0f} MB ({x['mem_ratio']:.1f}x)" for x in e2e) + ".")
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
    L += [""] + [f"- {x}" for x in facts]
    if applied:
        L += ["", "### Applied fixes: before / after (one process, same mesh)", ""]
        L += [f"- {x}" for x in applied]
    L += ["", "### Recommendations for the package", ""]
    L += [f"{i}. {t}" for i, t in enumerate(rec, 1)]
    return L + [""]


def _merge(results: dict) -> dict:
    """Fold the --full additions (``*_extra``) into the main results."""
    import copy

    res = copy.deepcopy(results)
    for key in ("sizes", "iterations"):
        extra = res.pop(f"{key}_extra", None)
        if extra:
            if key in res:
                res[key][key] += extra[key]
                res[key].setdefault("extra_runs", []).append({"machine": extra["machine"]})
            else:
                res[key] = extra
    extra = res.pop("e2e_extra", None)
    if extra:
        if "e2e" in res:
            res["e2e"]["e2e"]["rows"] += extra["e2e"]["rows"]
        else:
            res["e2e"] = extra
    for key in ("e2e", "e2e_twisted"):
        if key not in res:
            continue
        rows = res[key]["e2e"]["rows"]
        for row in rows:  # ratios to the first (coarsest) level, also across runs
            row["wall_ratio"] = row["wall_s"] / rows[0]["wall_s"]
            row["mem_ratio"] = row["peak_rss_mb"] / rows[0]["peak_rss_mb"]
    if "mpi1_extra" in res and "mpi2_extra" in res:  # the biggest mesh wins
        res["mpi1"], res["mpi2"] = res.pop("mpi1_extra"), res.pop("mpi2_extra")
    return res


def write_report(results: dict, log: list, runs: list, path: Path, fig_dir: Path) -> None:
    results = _merge(results)
    m = _machine(results)
    figs = _plots(results, fig_dir)
    meta = {**runs[0], "total_s": sum(r["total_s"] for r in runs),
            "load_start": runs[0]["load_start"], "load_end": runs[-1]["load_end"]}
    first = runs[0]
    how = "; then ".join(f"`{r['command']}` on {r['date']} ({r['total_s'] / 60:.1f} min)"
                         for r in runs)
    meta["first_total_s"] = first["total_s"]
    meta["modes"] = [r["mode"] for r in runs]
    L = ["# Benchmarks", "",
         f"Generated by {how}. Machine: {m.get('cores', '?')} cores "
         f"({m.get('host_cpu', '')}) **shared with other engineers' 3D solves**: load average "
         f"{meta['load_start'][0]:.1f} at the start and {meta['load_end'][0]:.1f} at the end, so "
         "bare seconds are indicative only; every comparison is a ratio measured in one "
         "process (interleaved repeats, median). Versions: DOLFINx "
         f"{m.get('dolfinx')}, basix {m.get('basix')}, FFCx {m.get('ffcx')}, UFL "
         f"{m.get('ufl')}, PETSc {m.get('petsc')} (MUMPS from the wheel), NumPy "
         f"{m.get('numpy')}, Python {m.get('python')}.", "",
         "Regenerate: `python benchmarks/run_all.py` (`--quick` for a short version, `--full` "
         "for the fine mesh and the twisted fibre); each section gives its own command.", ""]
    L += _summary(results, meta)
    if "ratio" in results:
        L += _section_ratio(results["ratio"], log, figs.get("ratio"))
    if "iterations" in results:
        L += _section_iterations(results["iterations"], log, figs.get("iterations"))
    if "snes" in results:
        L += _section_snes(results["snes"], log)
    if "e2e" in results:
        L += _section_e2e(results["e2e"], log)
    if "e2e_twisted" in results:
        L += _section_e2e(results["e2e_twisted"], log, "### The twisted fibre, mesh level one "
                          "down and one up (`--only e2e_twisted`)",
                          "--alignment twisted --pmax 20")
        L += ["The entry point's default run (`--alignment twisted`, to 140 kPa) does not end: "
              "the fibre balloons past its pressure maximum near 57 kPa (issue 4), so the "
              "comparison is made on its first two levels.", ""]
    if "sizes" in results:
        L += _section_sizes(results["sizes"], log, figs.get("sizes"), results)
    L += _section_large(results, log)
    L += _section_mpi(results, log)
    L += _section_verbatim(log, "bench_reduced.py", "## 6. Reduced models: membrane and "
                           "thick-wall sweeps 0-200 kPa",
                           "Best of 3 sweeps (10 kPa steps); ratio to the neo-Hookean tube's "
                           "sweep in the same process. Targets (issue 3): membrane < 0.5 s, "
                           "thick wall < 3 s.")
    L += _section_verbatim(log, "bench_kernel.py", "### The material kernel",
                           "Best of the repeats, the NumPy reference kernel and the compiled "
                           "one (`clce_fem/kernel.c`) on the same points in one process; "
                           "ratios to the neo-Hookean `P = mu F`, `C = mu I (x) I` there, and "
                           "C's speed-up over NumPy. Model 2's director minimisation (a "
                           "Riemannian Newton search in NumPy) is not compiled, so its rows "
                           "gain little.")
    L += _section_verbatim(log, "bench_linesearch.py", "### Line searches along whole load "
                           "paths", "The package's driver to 40 kPa (coarse mesh), each SNES "
                           "line search in turn in one process; counts are exact, time ratios "
                           "see the machine's load.")
    if "jit" in results:
        L += _section_jit(results["jit"], log)
    if "profile" in results and "hot_spots" in results["profile"].get("profile", {}):
        L += _section_profile(results["profile"], log)
    path.write_text("\n".join(L).rstrip() + "\n")



def _load_dir(d: Path) -> tuple[dict, list, list]:
    results, log, runs = {}, [], []
    for f in sorted(d.glob("*.json")):
        with open(f) as fh:
            data = json.load(fh)
        if f.stem == "log":
            log, runs = data["log"], data.get("runs") or [data["meta"]]
        else:
            results[f.stem] = data
    return results, log, runs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true")
    g.add_argument("--full", action="store_true")
    ap.add_argument("--keep", help="keep the JSON results in this directory (a later run with "
                                   "the same --keep adds to them)")
    ap.add_argument("--only", help="comma-separated subset: kernel,reduced,ratio,iterations,"
                                   "e2e_twisted,"
                                   "sizes,large,mpi,e2e,jit,profile,twisted,snes,linesearch,"
                                   "extras (extras: the --full additions, twisted, snes and "
                                   "linesearch included; twisted includes snes)")
    ap.add_argument("--large-sizes", help="the meshes of the `large` part (whole load steps, "
                                          "LU against lagged LU), comma separated")
    ap.add_argument("--large-steps", help="the load levels (kPa) of the `large` part's steps "
                                          "(default 10,20)")
    ap.add_argument("--report-only", metavar="DIR",
                    help="only rewrite RESULTS.md from the JSON results kept in DIR (--keep)")
    args = ap.parse_args()
    if args.report_only:
        results, log, runs = _load_dir(Path(args.report_only))
        write_report(results, log, runs, HERE / "RESULTS.md", FIG)
        print(f"wrote {HERE / 'RESULTS.md'} from {args.report_only}")
        return 0
    mode = "quick" if args.quick else "full" if args.full else "default"
    cfg = mode_config(mode)
    out_dir = Path(args.keep or tempfile.mkdtemp(prefix="clce-bench-"))
    out_dir.mkdir(parents=True, exist_ok=True)
    only = set(args.only.split(",")) if args.only else None
    _, log, runs = _load_dir(out_dir) if (out_dir / "log.json").exists() else ({}, [], [])
    rc = 0
    t_start = time.perf_counter()
    load_start = os.getloadavg()

    def want(name):
        return (only is None and (name not in ("extras", "twisted", "snes", "linesearch",
                                               "e2e_twisted")
                                  or mode == "full")) or (
            only is not None and name in only)

    def mpi_pair(size: str, suffix: str) -> int:
        code = 0
        for n in (2, 1):  # the 1-rank run right after the 2-rank one: a same-load pair
            code |= run([MPIEXEC, "-n", str(n), PY, bs, "--part", "sizes", "--sizes", size,
                         "--repeat", "1", "--fieldsplit-max-dofs", "0",
                         "--json", str(out_dir / f"mpi{n}{suffix}.json")], log)
        return code

    bn, bs = str(HERE / "bench_newton.py"), str(HERE / "bench_scaling.py")
    if want("kernel"):
        rc |= run([PY, str(HERE / "bench_kernel.py"), *cfg["kernel"]], log)
    if want("reduced"):
        rc |= run([PY, str(HERE / "bench_reduced.py")], log)
    for name, script in (("ratio", bn), ("iterations", bn), ("sizes", bs), ("e2e", bs),
                         ("e2e_twisted", bs), ("jit", bs), ("profile", bs)):
        if want(name):
            rc |= run([PY, script, *cfg[name], "--json", str(out_dir / f"{name}.json")], log)
        if name == "sizes" and want("mpi"):
            rc |= mpi_pair(cfg["mpi_size"], "")
        if name == "sizes" and want("large"):
            for size in (args.large_sizes or cfg["large_sizes"]).split(","):
                steps = ["--step-pressures", args.large_steps] if args.large_steps else []
                rc |= run([PY, bs, *cfg["large"], *steps, "--sizes", size,
                           "--json", str(out_dir / f"large_{size.replace(':', '-')}.json")], log)
    if want("extras") or want("twisted"):  # the twisted fibre's iterations (--full)
        rc |= run([PY, bn, "--part", "iterations", "--iter-mesh", "coarse",
                   "--iter-alignments", "twisted", "--iter-pmax", "40", "--iter-dp", "10",
                   "--iter-alpha", "paper,0.5", "--frozen-pmax", "-1",
                   "--json", str(out_dir / "iterations_extra.json")], log)
    if want("extras") or want("twisted") or want("snes"):  # other SNES types, twisted steps
        rc |= run([PY, str(HERE / "bench_snes.py"), "--json", str(out_dir / "snes.json")], log)
    if want("extras") or want("linesearch"):  # line searches along whole paths (--full)
        rc |= run([PY, str(HERE / "bench_linesearch.py"), "--alignments",
                   "circumferential,twisted", "--pmax", "40", "--dp", "10",
                   "--json", str(out_dir / "linesearch.json")], log)
    if want("extras"):  # the fine mesh (--full)
        rc |= run([PY, bs, "--part", "sizes", "--sizes", "fine", "--repeat", "1",
                   "--fieldsplit-max-dofs", "0", "--json", str(out_dir / "sizes_extra.json")],
                  log)
        rc |= mpi_pair("fine", "_extra")
        rc |= run([PY, bs, "--part", "e2e", "--e2e-levels", "fine",
                   "--e2e-args=--alignment circumferential --pmax 20 --dp 10 --no-stability "
                   "--quiet", "--json", str(out_dir / "e2e_extra.json")], log)
    total = time.perf_counter() - t_start
    runs.append({"mode": mode, "only": args.only, "total_s": total, "load_start": load_start,
                 "load_end": os.getloadavg(),
                 "date": datetime.now().isoformat(timespec="minutes"),
                 "command": "python benchmarks/run_all.py"
                 + {"quick": " --quick", "full": " --full", "default": ""}[mode]
                 + (f" --only {args.only}" if args.only else "")
                 + (f" --large-sizes {args.large_sizes}" if args.large_sizes else "")
                 + (f" --large-steps {args.large_steps}" if args.large_steps else "")})
    with open(out_dir / "log.json", "w") as fh:
        json.dump({"runs": runs, "log": log}, fh, indent=1)
    results, log, runs = _load_dir(out_dir)
    write_report(results, log, runs, HERE / "RESULTS.md", FIG)
    print(f"wrote {HERE / 'RESULTS.md'} ({total / 60:.1f} min; raw results in {out_dir})")
    return rc


if __name__ == "__main__":
    sys.exit(main())
