"""Sections 3 to 5 of RESULTS.md, the cost against the problem's size: end to end per mesh
level (``bench_scaling.py --part e2e``), per Newton iteration per mesh and linear solver
(``--part sizes``), whole load steps with MUMPS LU against GMRES + lagged LU (``run_all.py
--only large``), 1 against 2 MPI ranks; and the whole-step numbers the summary and the
scaling figure share."""

from __future__ import annotations

import math

import numpy as np

from benchmarks.report_format import loads, logged
from benchmarks.report_package import lagged_threshold


def _e2e_table(r: dict, log: list, title: str, needle: str) -> list[str]:
    """One end-to-end run of ``demos/inflate.py`` per mesh level, its command found in the
    log by ``needle``."""
    e = r["e2e"]
    L = [title, "",
         f"`{logged(log, needle)}`  ",
         f"Each level in its own process: `python demos/inflate.py --mesh LEVEL "
         f"{' '.join(e['args'])} --output TMP`; wall time and peak resident memory from the "
         f"child's `os.wait4` rusage; ratios to the first level; {loads(r)}.", "",
         "| mesh | dofs | wall (s) | wall ratio | CPU (s) | peak RSS (MB) | memory ratio | "
         "Newton its per level | status | load at start |",
         "|---|---:|---:|---:|---:|---:|---:|---|---|---:|"]
    for row in e["rows"]:
        L.append(f"| {row['level']} | {row['dofs']} | {row['wall_s']:.0f} | "
                 f"{row['wall_ratio']:.2f} | {row['cpu_s']:.0f} | {row['peak_rss_mb']:.0f} | "
                 f"{row['mem_ratio']:.2f} | {row['newton_its']} | {row['status']} | "
                 f"{row['load_avg_start'][0]:.1f} |")
    return L + [""]


def section_e2e(r: dict, log: list) -> list[str]:
    """Section 3: ``demos/inflate.py`` end to end, the circumferential fibre."""
    return _e2e_table(r, log, "## 3. End to end: `demos/inflate.py`",
                      "--alignment circumferential --pmax 20")


def section_e2e_twisted(r: dict, log: list) -> list[str]:
    """Section 3, the twisted fibre on its first two levels (``--only e2e_twisted``)."""
    return _e2e_table(r, log, "### The twisted fibre, mesh level one down and one up "
                      "(`--only e2e_twisted`)", "--alignment twisted --pmax 20") + [
        "The entry point's default run (`--alignment twisted`, to 140 kPa) goes through a "
        "snap near 57 kPa and a cascade of small ones before it balloons (the section on "
        "the axisymmetric solver), so the comparison is made on its first two levels.", ""]


def _fit(xs: list, ys: list) -> float | None:
    """The log-log slope of ``ys`` against ``xs`` (None below two points)."""
    if len(xs) < 2:
        return None
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def _sizes_row(s: dict) -> str:
    """One mesh of the sizes table: the per-iteration split and each solver's ratio to LU."""
    nw, med, ra = s["newton"], s["linear_median"], s["linear_ratio_to_lu"]

    def nc(k: str) -> str:
        return "" if med[k]["reason"] > 0 else ", not converged"

    fs = (f"{ra['fieldsplit_gamg']:.1f} ({med['fieldsplit_gamg']['its']:.0f}, "
          f"{med['fieldsplit_gamg']['rel_diff_to_lu']:.0e}{nc('fieldsplit_gamg')})"
          if "fieldsplit_gamg" in ra else "-")
    fe = (f"{ra['fieldsplit_exact_u']:.1f} ({med['fieldsplit_exact_u']['its']:.0f}"
          f"{nc('fieldsplit_exact_u')})" if "fieldsplit_exact_u" in ra else "-")
    lag = s["per_iteration_model"]["gmres_lagged_lu"] - (nw["assembly"] + nw["update"]
                                                         + nw["other"])
    return (f"| {s['name']} | {s['dofs']} | {nw['total']:.2f} | {nw['assembly']:.2f} | "
            f"{nw['update']:.2f} | {nw['linear']:.2f} | {ra['mumps_ldlt']:.2f} | "
            f"{lag / med['mumps_lu']['total']:.2f} ({med['gmres_lagged_lu']['its']:.0f}) "
            f"| {fs} | {fe} | {med['mumps_lu'].get('mumps_mem_mb_total', 0):.0f} | "
            f"{s['peak_rss_mb_rank0']:.0f} |")


def _newton_step_note(s: dict) -> str:
    """The whole load steps an earlier version of ``--part sizes`` ran on one mesh."""
    ns = s["newton_step"]
    lu, lg = ns["runs"]["mumps_lu"][-1], ns["runs"]["gmres_lagged_lu"][-1]
    kry = (f" ({lg['krylov_its']} Krylov iterations in all)" if lg["krylov_its"] > 0
           else "")
    return (f"Whole load steps (0 -> 10 -> 20 kPa) on `{s['name']}`: MUMPS LU "
            f"{lu['its']} Newton iterations, GMRES + lagged LU (lag {ns['lag']}) "
            f"{lg['its']}{kry}; time ratio lagged / LU "
            f"{ns['time_ratio_lagged_to_lu']:.2f} (median of the interleaved repeats)"
            + ("." if "state_rel_diff" in ns else
               "; that earlier version of the benchmark timed the lagged solver in a "
               "second problem whose first set-up (MUMPS's symbolic factorisation, the "
               "first use of its quadrature Expressions) fell inside its time: see "
               "*Whole load steps* below for the like-for-like comparison."))


def section_sizes(r: dict, log: list, figs: list | None) -> list[str]:
    """Section 4: the time per Newton iteration per mesh, and each linear solver on the same
    system against MUMPS LU."""
    sz = r["sizes"]
    L = ["## 4. Scaling with problem size; direct against iterative linear solvers", "",
         f"`{logged(log, '--part sizes')}`  ",
         "Circumferential fibre, two Newton iterations into the 10 kPa step with the package's "
         "MUMPS LU (per-iteration split), then the same Jacobian and residual solved by each "
         f"linear solver, interleaved (median of repeats); {loads(r)}. `gmres_lagged_lu`: "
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
    L += [_sizes_row(s) for s in sz]
    xs = [s["dofs"] for s in sz]
    slopes = {k: _fit(xs, [s["newton"][k] for s in sz])
              for k in ("total", "assembly", "update", "linear")}
    L += ["", "Fitted exponents of time against dofs (log-log slope): "
          + ", ".join(f"{k} {v:.2f}" for k, v in slopes.items() if v is not None) + ".", ""]
    for s in sz:
        if "newton_step" in s:
            L += [_newton_step_note(s), ""]
    if figs:
        L += [f"![time per Newton iteration against dofs]({figs[0]})", ""]
    return L


def large_rows(results: dict) -> list[dict]:
    """The whole-load-step comparisons (part `large`), one per mesh, smallest first."""
    rows = []
    for key, r in results.items():
        if key.startswith("large_") and r.get("sizes") and "newton_step" in r["sizes"][0]:
            rows.append({**r["sizes"][0], "machine": r.get("machine", {})})
    return sorted(rows, key=lambda s: s["dofs"])


def step_numbers(s: dict) -> dict:
    """Whole-step figures of one mesh: Newton its, seconds, s per Newton it, ratio."""
    ns = s["newton_step"]
    lu, lg = ns["runs"]["mumps_lu"][0], ns["runs"]["gmres_lagged_lu"][0]
    n_lu, n_lg = sum(lu["its"]), sum(lg["its"])
    return {"lu": lu, "lag": lg, "its_lu": n_lu, "its_lag": n_lg,
            "it_lu": lu["time"] / max(n_lu, 1), "it_lag": lg["time"] / max(n_lg, 1),
            "ratio": ns["time_ratio_lagged_to_lu"], "diff": ns.get("state_rel_diff")}


def memory_note(rows: list[dict]) -> str:
    """The peak-memory growth of the two largest meshes, extrapolated to 1.3x their dofs."""
    if len(rows) < 2:
        return ""
    (n0, m0), (n1, m1) = [(s["dofs"], s["peak_rss_mb_rank0"]) for s in rows[-2:]]
    e = math.log(m1 / m0) / math.log(n1 / n0)
    return (f", ~n^{e:.1f} between the two largest meshes: 1.3x the dofs would need "
            f"~{m1 * 1.3**e / 1024:.0f} GiB, over the ~14 GiB kept free on this shared machine")


def crossover(rows: list[dict]) -> tuple[str, float | None]:
    """Where the lagged LU becomes faster per whole load step for good (ratio < 1 on that mesh
    and every larger one), log-log interpolated between the meshes around it."""
    if not rows:
        return "not measured", None
    r = [step_numbers(s)["ratio"] for s in rows]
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


def _large_row(s: dict) -> str:
    """One mesh of the whole-load-steps table."""
    n = step_numbers(s)
    model = (s["per_iteration_model"]["gmres_lagged_lu"]
             / s["per_iteration_model"]["mumps_lu"])
    la, lb = s.get("load_avg_start", ["?"])[0], s.get("load_avg_end", ["?"])[0]
    diff = "-" if n["diff"] is None else f"{n['diff']:.1e}"
    steps = ", ".join(f"{p:g}" for p in s["newton_step"]["pressures"])
    return (f"| {s['name']} | {s['dofs']} | {steps} | {n['lu']['its']} / {n['lag']['its']} | "
            f"{n['lu']['factorisations']} / {n['lag']['factorisations']} | "
            f"{n['lag']['krylov_its']} | {n['it_lu']:.2f} | {n['it_lag']:.2f} | "
            f"**{n['ratio']:.2f}** | {model:.2f} | {diff} | "
            f"{s['linear_median']['mumps_lu'].get('mumps_mem_mb_total', 0):.0f} | "
            f"{s['peak_rss_mb_rank0']:.0f} | {la} - {lb} |")


def section_large(results: dict, log: list) -> list[str]:
    """Section 4, whole load steps (``--only large``): MUMPS LU against GMRES + lagged LU per
    mesh, and the crossover; nothing if they were not run."""
    rows = large_rows(results)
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
    cross, _ = crossover(rows)
    L = ["### Whole load steps: MUMPS LU against GMRES + lagged LU", "",
         "  \n".join(f"`{c}`" for c in uniq) + "  ",
         "Each mesh in its own process (`python -m benchmarks.run_all --only large`); the "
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
    L += [_large_row(s) for s in rows]
    r = [step_numbers(s)["ratio"] for s in rows]
    k = len(r)
    while k > 0 and r[k - 1] <= 0.9:
        k -= 1
    gain = (f"a gain of at least 10 % from {rows[k]['dofs']} dofs on" if k < len(r)
            else "no gain of 10 % on any mesh")
    L += ["", f"Crossover (lagged LU faster per whole load step on that mesh and every larger "
          f"one): {cross}; {gain} (one repeat: a few % are load noise). The package's "
          f"automatic choice (`SolverOptions(lag_factorisation=None)`) takes the lagged LU "
          f"from `LAGGED_LU_MIN_DOFS` = {lagged_threshold()} global dofs.", ""]
    return L


def section_mpi(mpi: dict, log: list) -> list[str]:
    """Section 5: 1 against 2 MPI ranks from the results ``mpi1`` and ``mpi2`` of ``mpi``
    (all results); nothing if either is missing."""
    if "mpi1" not in mpi or "mpi2" not in mpi:
        return []
    a, b = mpi["mpi1"]["sizes"][0], mpi["mpi2"]["sizes"][0]
    L = ["## 5. MPI: 1 against 2 ranks", "",
         f"`{logged(log, 'mpiexec -n 2', True)}` and `{logged(log, 'mpiexec -n 1', True)}` "
         f"(run right after each other); mesh `{a['name']}`, {a['dofs']} dofs. Load average "
         f"(1 min) {mpi['mpi2']['machine']['load_avg_1_5_15'][0]} before the 2-rank run and "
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
