"""Cost of the 3D solver against problem size, linear solver, MPI ranks; end-to-end runs; JIT.

Parts (``--part``, comma separated):

* ``sizes``: for each mesh of ``--sizes`` (level names or ``n_wall:n_circ:axial:end``), the LCE
  circumferential fibre is taken two Newton iterations into the 10 kPa step with the package's
  solver (MUMPS LU), timed per iteration as in ``bench_newton.py`` (assembly, material update,
  linear solve). At that state the **same** Jacobian and residual are then solved by each linear
  solver, interleaved and ``--repeat`` times (median):

  - ``mumps_lu``: the package default (preonly + LU, MUMPS), factorisation + solve;
  - ``mumps_ldlt``: preonly + Cholesky, MUMPS symmetric-indefinite LDL^T (the Jacobian is
    symmetric);
  - ``gmres_lagged_lu``: GMRES(100) to ``rtol 1e-10`` preconditioned by the MUMPS LU of the
    *previous* Newton iterate's Jacobian (``-snes_lag_preconditioner``); per Newton iteration
    it costs the Krylov solve plus the factorisation divided by the lag (``--lag``);
  - ``fieldsplit_gamg``: FGMRES to ``rtol 1e-8`` (<= 300 iterations) with a full Schur-complement
    fieldsplit: GAMG (one V-cycle, rigid-body near-nullspace, threshold 0.02, SOR smoothing) on
    the displacement block and the pressure mass matrix scaled by ``-1/mu`` for the Schur
    complement.

  - ``fieldsplit_exact_u``: the same with an exact (MUMPS LU) displacement-block solve: the
    iterations left are those of the Schur-complement approximation alone.

  Each line: time (s), Krylov iterations, relative difference to the LU solution, and the ratio
  to ``mumps_lu`` measured in the same process (``--kinds``: which of the first three; the
  fieldsplit ones up to ``--fieldsplit-max-dofs``). ``--newton-iterative N`` also solves whole
  load steps (``--step-pressures``, default 10 then 20 kPa, from the reference state) on meshes
  up to N dofs with the package's own SNES, ``SolverOptions(lag_factorisation=1)`` (MUMPS LU)
  and ``lag_factorisation=--lag`` (GMRES + lagged LU), interleaved, a fresh SNES per run on the
  same problem (one factorisation in memory at a time): Newton and Krylov iterations, numeric
  factorisations, time, and the final states' difference.
* ``e2e``: ``demos/inflate.py`` (``--e2e-args``) on the levels of ``--e2e-levels``, each in its
  own process: wall time and peak memory (``os.wait4`` rusage), as ratios to the first level.
* ``jit``: the first-run form compilation: a fresh process builds the problem (and the
  neo-Hookean baseline of ``bench_newton.py``) and does one residual + Jacobian with an **empty**
  FFCx/DOLFINx cache (``XDG_CACHE_HOME`` pointed at a new temporary directory), then again with
  that cache warm; reported as cold/warm ratios.
* ``profile``: ``py-spy record --native`` of a process that does ``--profile-its`` Newton
  iterations on ``--profile-mesh`` after its setup; the samples inside those iterations only are
  summarised: the top functions by own time and the package-level frames by inclusive time.

    PYTHONPATH=. python benchmarks/bench_scaling.py --part sizes,e2e,jit,profile [--json out]
    mpiexec -n 2 python benchmarks/bench_scaling.py --part sizes --sizes default
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import itertools
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from mpi4py import MPI

import numpy as np
import ufl
from bench_common import (
    Instrumented,
    dofs,
    machine_info,
    per_iteration,
    reset_problem,
    say,
    warm_up,
    write_results,
)
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem import geometry as geo
from clce_fem.params import make_case
from clce_fem.solver import FibreProblem, SolverOptions

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PY = sys.executable

#: The mesh sizes of the scaling study (about 1e4 to 2.4e5 dofs on the paper's fibre).
SIZES = {"xcoarse": geo.MeshSizes(1, 16, 1.0, 0.5), "coarse": "coarse",
         "medium": geo.MeshSizes(2, 24, 0.7, 0.35), "default": "default", "fine": "fine"}


def mesh_sizes(name: str):
    if name in SIZES:
        return SIZES[name]
    if ":" in name:
        nw, nc, ax, end = name.split(":")
        return geo.MeshSizes(int(nw), int(nc), float(ax), float(end))
    return name


def peak_rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# --- linear solvers on one assembled system -------------------------------------------------
def fieldsplit_setup(pb: FibreProblem):
    """Index sets of the displacement and multiplier dofs of ``pb.W`` (owned, global), the
    rigid-body near-nullspace composed on the displacement set (PCFIELDSPLIT hands it to the
    sub-matrix) and the form ``-1/mu p q dx`` (Schur-complement preconditioner block)."""
    W, msh = pb.W, pb.fibre.mesh
    imap = W.dofmap.index_map
    n_own, r0 = imap.size_local * W.dofmap.index_map_bs, imap.local_range[0]
    V, umap = W.sub(0).collapse()
    Q, pmap = W.sub(1).collapse()
    umap, pmap = np.asarray(umap).ravel(), np.asarray(pmap).ravel()
    nV = V.dofmap.index_map.size_local
    uloc, ploc = umap[: 3 * nV], pmap[: Q.dofmap.index_map.size_local]
    assert np.all(uloc < n_own) and np.all(ploc < n_own)
    is_u = PETSc.IS().createGeneral((uloc + r0).astype(PETSc.IntType), comm=pb.comm)
    is_u.setBlockSize(3)
    is_p = PETSc.IS().createGeneral((ploc + r0).astype(PETSc.IntType), comm=pb.comm)
    xyz = V.tabulate_dof_coordinates()[:nV]
    vecs = []
    for k in range(6):
        m = np.zeros((nV, 3))
        if k < 3:
            m[:, k] = 1.0
        else:
            i, j = (k - 2) % 3, (k - 1) % 3
            m[:, i], m[:, j] = -xyz[:, j], xyz[:, i]
        v = PETSc.Vec().createMPI((3 * nV, PETSc.DECIDE), bsize=3, comm=pb.comm)
        v.array[:] = m.ravel()
        for w in vecs:
            v.axpy(-v.dot(w), w)
        v.normalize()
        vecs.append(v)
    is_u.compose("nearnullspace", PETSc.NullSpace().create(vectors=vecs, comm=pb.comm))
    Q0 = fem.functionspace(msh, ("DG", 0))
    inv_mu = fem.Function(Q0)
    inv_mu.x.array[:] = 1 / pb.case.material.mu
    cap = pb.fibre.cell_tags.find(geo.CAP)
    inv_mu.x.array[Q0.dofmap.list[cap].ravel()] = 1 / (pb.opts.cap_ratio * pb.case.material.mu)
    _, dp = ufl.split(ufl.TrialFunction(W))
    _, q = ufl.split(ufl.TestFunction(W))
    mass = fem.form(-inv_mu * dp * q * ufl.dx(domain=msh, metadata={"quadrature_degree": 2}))
    return is_u, is_p, mass, vecs


FIELDSPLIT = {"ksp_type": "fgmres", "ksp_rtol": 1e-8, "ksp_max_it": 300,
              "ksp_gmres_restart": 300, "pc_fieldsplit_type": "schur",
              "pc_fieldsplit_schur_fact_type": "full",
              "pc_fieldsplit_schur_precondition": "a11",
              "fieldsplit_u_ksp_type": "preonly", "fieldsplit_u_pc_type": "gamg",
              "fieldsplit_u_pc_gamg_threshold": 0.02, "fieldsplit_u_mg_levels_pc_type": "sor",
              "fieldsplit_u_mg_levels_ksp_max_it": 3, "fieldsplit_p_ksp_type": "preonly",
              "fieldsplit_p_pc_type": "jacobi"}


_SERIAL = itertools.count()


def timed_ksp(comm, A, P, b, kind: str, fs=None) -> tuple[dict, PETSc.Vec]:
    """Set up and solve ``A x = b`` with the solver ``kind``; times (s) and iterations."""
    ksp = PETSc.KSP().create(comm)
    prefix = f"bs{next(_SERIAL)}_"
    ksp.setOptionsPrefix(prefix)
    ksp.setOperators(A, P)
    pc = ksp.getPC()
    info = {}
    if kind in ("mumps_lu", "mumps_ldlt"):
        ksp.setType("preonly")
        pc.setType("lu" if kind == "mumps_lu" else "cholesky")
        pc.setFactorSolverType("mumps")
    elif kind == "gmres_lagged_lu":
        ksp.setType("gmres")
        ksp.setGMRESRestart(100)
        ksp.setTolerances(rtol=1e-10, atol=1e-14, max_it=100)
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
    elif kind.startswith("fieldsplit"):
        is_u, is_p, _, _ = fs
        opts = PETSc.Options()
        settings = dict(FIELDSPLIT)
        if kind == "fieldsplit_exact_u":
            settings = {k: v for k, v in settings.items() if "_pc_gamg" not in k
                        and "_mg_levels" not in k}
            settings.update({"fieldsplit_u_pc_type": "lu",
                             "fieldsplit_u_pc_factor_mat_solver_type": "mumps"})
        for k, v in settings.items():
            opts[prefix + k] = v
        pc.setType("fieldsplit")
        pc.setFieldSplitIS(("u", is_u), ("p", is_p))
        ksp.setFromOptions()
    x = b.duplicate()
    comm.barrier()
    t0 = time.perf_counter()
    ksp.setUp()
    t1 = time.perf_counter()
    ksp.solve(b, x)
    t2 = time.perf_counter()
    info = {"setup": t1 - t0, "solve": t2 - t1, "total": t2 - t0,
            "its": ksp.getIterationNumber(), "reason": int(ksp.getConvergedReason())}
    if kind.startswith("mumps"):
        Fm = pc.getFactorMatrix()
        info["mumps_mem_mb_total"] = int(Fm.getMumpsInfog(22))  # INFOG(22): MB, all ranks
    for k in ("setup", "solve", "total"):
        info[k] = comm.allreduce(info[k], op=MPI.MAX)
    ksp.destroy()
    return info, x


ALL_KINDS = ("mumps_lu", "mumps_ldlt", "gmres_lagged_lu")


def run_size(name: str, repeat: int, lag: int, newton_iterative: int,
             fieldsplit_max_dofs: int, kinds: tuple[str, ...] = ALL_KINDS,
             step_pressures: tuple[float, ...] = (10.0, 20.0)) -> dict:
    case = make_case("circumferential", pmax=200.0)
    t0 = time.perf_counter()
    fibre = geo.build_mesh(case.geometry, mesh_sizes(name))
    t_mesh = time.perf_counter() - t0
    pb = FibreProblem(case, fibre, SolverOptions(lag_factorisation=1))  # LU whatever the size
    t_setup = time.perf_counter() - t0 - t_mesh
    n = dofs(pb.W)
    load0 = [round(x, 2) for x in os.getloadavg()]
    say(f"[{name}] {fibre.num_cells} cells, {n} dofs, {pb.rule.num_points} quadrature points "
        f"(rank 0) on {pb.comm.size} rank(s); mesh {t_mesh:.1f} s, problem {t_setup:.1f} s")
    warm_up(pb)
    ins = Instrumented(pb, "lce")

    def two_iterations(pressure):  # SNES itself, two Newton iterations, no backup/restore
        pb.pressure.value = pressure
        pb.iterations.append([])  # the problem's monitor records the residual history here
        pb.snes.solve(None, pb.x)
        return True, pb.snes.getIterationNumber(), "two iterations"

    # two Newton iterations into the 10 kPa step: the per-iteration split, a deformed state
    pb.snes.setTolerances(max_it=2)
    fem_petsc.assign(pb.w, pb.x)
    rec = ins.solve(10.0, two_iterations)
    A_prev = pb.A.copy()  # the Jacobian at the first iterate: the lagged preconditioner
    pb.x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
    fem_petsc.assign(pb.x, pb.w)
    pb.snes.setTolerances(max_it=pb.opts.max_it)
    newton = per_iteration([rec])
    b = pb.b.copy()
    pb._residual(None, pb.x, b)
    pb._jacobian(None, pb.x, pb.A, pb.A)
    A = pb.A
    fs = fieldsplit_setup(pb)
    P = A.copy()
    fem_petsc.assemble_matrix(P, fs[2])
    P.assemble()
    kinds = ("mumps_lu",) + tuple(k for k in kinds if k != "mumps_lu")
    if n <= fieldsplit_max_dofs:  # hundreds of Krylov iterations: once, small meshes only
        kinds += ("fieldsplit_gamg", "fieldsplit_exact_u")
    runs: dict[str, list] = {k: [] for k in kinds}
    for rep in range(repeat):
        order = kinds if rep % 2 == 0 else kinds[::-1]
        if rep > 0:
            order = tuple(k for k in order if not k.startswith("fieldsplit"))
        x_lu = None
        sols = {}
        for kind in order:
            Pk = (P if kind.startswith("fieldsplit") else A_prev if kind == "gmres_lagged_lu"
                  else A)
            info, x = timed_ksp(pb.comm, A, Pk, b, kind, fs)
            sols[kind] = x
            runs[kind].append(info)
        x_lu = sols["mumps_lu"]
        for kind in sols:
            runs[kind][-1]["rel_diff_to_lu"] = (sols[kind] - x_lu).norm() / x_lu.norm()
    med = {k: {f: statistics.median(r[f] for r in runs[k]) for f in runs[k][0]
               if isinstance(runs[k][0][f], float | int)} for k in kinds}
    ratio = {k: statistics.median(r["total"] / lu["total"] for r, lu in
                                  zip(runs[k], runs["mumps_lu"], strict=False)) for k in kinds}
    # per Newton iteration with each solver: assembly + update measured above, plus its solve
    # (the lagged LU: the Krylov solve plus one factorisation per `lag` iterations)
    base = newton["assembly"] + newton["update"] + newton["other"]
    lin = {k: med[k]["total"] for k in kinds}
    lin["gmres_lagged_lu"] = med["gmres_lagged_lu"]["solve"] + med["mumps_lu"]["setup"] / lag
    per_it = {k: base + lin[k] for k in kinds}
    out = {"name": name, "sizes": str(mesh_sizes(name)), "cells": fibre.num_cells, "dofs": n,
           "ranks": pb.comm.size, "mesh_s": t_mesh, "setup_s": t_setup, "newton": newton,
           "linear": runs, "linear_median": med, "linear_ratio_to_lu": ratio,
           "per_iteration_model": per_it, "lag": lag,
           "peak_rss_mb_rank0": peak_rss_mb(), "load_avg_start": load0}
    for k in kinds:
        say(f"  [{name}] {k:16s} {med[k]['total']:8.3f} s (setup {med[k]['setup']:.3f}, solve "
            f"{med[k]['solve']:.3f}), {med[k]['its']:4.0f} its, diff to LU "
            f"{med[k]['rel_diff_to_lu']:.1e}, x LU {ratio[k]:5.2f}")
    say(f"  [{name}] per Newton iteration (package, MUMPS LU): {newton['total']:.3f} s = "
        f"assembly {newton['assembly']:.3f} + update {newton['update']:.3f} + linear "
        f"{newton['linear']:.3f}; peak RSS {out['peak_rss_mb_rank0']:.0f} MB (rank 0)")
    if newton_iterative and n <= newton_iterative:
        out["newton_step"] = newton_step_compare(pb, ins, lag, repeat, step_pressures)
        out["peak_rss_mb_rank0"] = peak_rss_mb()
    out["load_avg_end"] = [round(x, 2) for x in os.getloadavg()]
    pb.snes.destroy()
    return out


def use_solver(pb: FibreProblem, ins: Instrumented, lag: int) -> None:
    """A new SNES for ``pb`` from the package's own ``SolverOptions(lag_factorisation=lag)``
    (1: MUMPS LU every Newton iteration; ``lag > 1``: GMRES preconditioned by a MUMPS LU rebuilt
    every ``lag`` Jacobians, kept across load steps), timed by ``ins``, its first factorisation
    (with MUMPS's symbolic one) done before the timing as for every other solver here."""
    pb.snes.destroy()
    pb.opts.lag_factorisation = lag
    pb._setup_snes()
    ins.attach()
    warm_up(pb)


def _factorisations() -> int:
    return PETSc.Log.Event("MatLUFactorNum").getPerfInfo()["count"]


def newton_step_compare(pb, ins, lag: int, repeat: int,
                        pressures: tuple[float, ...] = (10.0, 20.0)) -> dict:
    """Whole load steps from the reference state (tip load + ``pressures[0]`` kPa, then the
    next levels) with MUMPS LU and with GMRES + lagged LU, interleaved: the same problem, a
    fresh SNES of the package for each run (one factorisation in memory at a time)."""
    res: dict[str, list] = {"mumps_lu": [], "gmres_lagged_lu": []}
    for rep in range(repeat):
        order = (("mumps_lu", 1), ("gmres_lagged_lu", lag))
        for name, k in (order if rep % 2 == 0 else order[::-1]):
            use_solver(pb, ins, k)
            reset_problem(pb)
            recs, krylov, f0 = [], 0, _factorisations()
            for P in pressures:
                recs.append(ins.solve(P))
                krylov += pb.snes.getLinearSolveIterations()  # of the last SNES solve
            res[name].append({"its": [r["its"] for r in recs], "ok": [r["ok"] for r in recs],
                              "time": sum(r["total"] for r in recs), "krylov_its": krylov,
                              "linear": sum(r["linear"] for r in recs),
                              "assembly": sum(r["assembly"] for r in recs),
                              "update": sum(r["update"] for r in recs),
                              "factorisations": _factorisations() - f0,
                              "state": pb.w.x.array.copy()})
            say(f"  {name}: steps {pressures} kPa, Newton its {res[name][-1]['its']}, "
                f"{res[name][-1]['time']:.1f} s, {res[name][-1]['factorisations']} "
                f"factorisations, {krylov} Krylov its, load {os.getloadavg()[0]:.2f}")
    diff = max(float(np.linalg.norm(a["state"] - b["state"]) / np.linalg.norm(b["state"]))
               for a, b in zip(res["gmres_lagged_lu"], res["mumps_lu"], strict=True))
    for runs in res.values():
        for r in runs:
            del r["state"]
    ratio = statistics.median(a["time"] / b["time"] for a, b in
                              zip(res["gmres_lagged_lu"], res["mumps_lu"], strict=True))
    say(f"  Newton steps {pressures} kPa: MUMPS LU {res['mumps_lu'][-1]['its']} its, GMRES + "
        f"lagged LU (lag {lag}) {res['gmres_lagged_lu'][-1]['its']} its "
        f"({res['gmres_lagged_lu'][-1]['krylov_its']} Krylov); time ratio lagged/LU "
        f"{ratio:.2f}; final states differ by {diff:.1e}")
    use_solver(pb, ins, 1)
    return {"runs": res, "time_ratio_lagged_to_lu": ratio, "lag": lag,
            "pressures": list(pressures), "state_rel_diff": diff}


# --- end to end -------------------------------------------------------------------------------
def run_e2e(levels: list[str], extra: list[str]) -> dict:
    rows = []
    for level in levels:
        out_dir = tempfile.mkdtemp(prefix=f"clce-e2e-{level}-")
        cmd = [PY, str(ROOT / "demos" / "inflate.py"), "--mesh", level, "--output", out_dir,
               *extra]
        load0 = os.getloadavg()
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)
        text = proc.stdout.read()
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        rc = os.waitstatus_to_exitcode(status)
        record, its = {}, []
        with contextlib.suppress(OSError, ValueError):
            with open(Path(out_dir) / "run.json") as fh:
                record = json.load(fh)
            with open(Path(out_dir) / "results.csv") as fh:
                its = [int(float(r["newton_its"])) for r in csv.DictReader(fh)]
        shutil.rmtree(out_dir, ignore_errors=True)
        row = {"level": level, "command": " ".join(cmd), "rc": rc, "wall_s": wall,
               "output_tail": text.strip().splitlines()[-3:],
               "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mb": usage.ru_maxrss / 1024,
               "dofs": record.get("mesh", {}).get("dofs"),
               "cells": record.get("mesh", {}).get("cells"),
               "status": record.get("status"), "newton_its": its,
               "setup_s": record.get("setup_s"), "load_avg_start": load0,
               "load_avg_end": os.getloadavg()}
        rows.append(row)
        say(f"[e2e] {level}: {row['dofs']} dofs, rc {rc}, {wall:.1f} s wall, {row['cpu_s']:.1f} s "
            f"CPU, peak RSS {row['peak_rss_mb']:.0f} MB, Newton per level {its}, "
            f"status {row['status']}")
    for row in rows:
        row["wall_ratio"] = row["wall_s"] / rows[0]["wall_s"]
        row["mem_ratio"] = row["peak_rss_mb"] / rows[0]["peak_rss_mb"]
    return {"args": extra, "rows": rows}


# --- JIT ---------------------------------------------------------------------------------------
JIT_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from mpi4py import MPI
sys.path.insert(0, {here!r})
from bench_newton import NeoHookeanBaseline
from clce_fem import geometry as geo
from clce_fem.params import make_case
from clce_fem.solver import FibreProblem
t_import = time.perf_counter() - t0
case = make_case("circumferential", pmax=10.0)
fibre = geo.build_mesh(case.geometry, "coarse")
t1 = time.perf_counter()
pb = FibreProblem(case, fibre)
t2 = time.perf_counter()
pb._residual(None, pb.x, pb.b)  # the quadrature Expressions compile on first use
pb._jacobian(None, pb.x, pb.A, pb.A)
t3 = time.perf_counter()
base = NeoHookeanBaseline(pb)
t4 = time.perf_counter()
print(json.dumps({{"import_s": t_import, "lce_forms_s": t2 - t1, "lce_first_eval_s": t3 - t2,
                  "lce_total_s": t3 - t1, "neo_hookean_forms_s": t4 - t3}}))
"""


def run_jit(repeat: int) -> dict:
    cache = tempfile.mkdtemp(prefix="clce-jit-")
    env = {**os.environ, "XDG_CACHE_HOME": cache}
    code = JIT_CHILD.format(here=str(HERE))
    runs = []
    try:
        for label in ["cold"] + ["warm"] * repeat:
            t0 = time.perf_counter()
            res = subprocess.run([PY, "-c", code], cwd=ROOT, env=env, capture_output=True,
                                 text=True, check=True)
            data = json.loads(res.stdout.strip().splitlines()[-1])
            data["process_s"] = time.perf_counter() - t0
            data["label"] = label
            runs.append(data)
            say(f"[jit] {label}: LCE forms {data['lce_forms_s']:.1f} s + first residual/Jacobian"
                f" {data['lce_first_eval_s']:.1f} s; neo-Hookean baseline forms "
                f"{data['neo_hookean_forms_s']:.1f} s; process {data['process_s']:.1f} s")
        n_files = sum(1 for _ in Path(cache).rglob("*.so"))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    cold = runs[0]
    warm = {k: statistics.median(r[k] for r in runs[1:]) for k in cold if k != "label"}
    ratio = {k: cold[k] / warm[k] for k in warm if warm[k] > 0}
    say(f"[jit] cold/warm: LCE {ratio['lce_total_s']:.1f}x, baseline "
        f"{ratio['neo_hookean_forms_s']:.1f}x, process {ratio['process_s']:.1f}x; "
        f"{n_files} compiled modules")
    return {"runs": runs, "cold": cold, "warm_median": warm, "cold_over_warm": ratio,
            "compiled_modules": n_files, "cache": "XDG_CACHE_HOME=<new temporary directory>"}


# --- profile -------------------------------------------------------------------------------
PROFILE_CHILD = r"""
import sys
from mpi4py import MPI
from dolfinx.fem import petsc as fem_petsc
from clce_fem import geometry as geo
from clce_fem.params import make_case
from clce_fem.solver import FibreProblem
case = make_case("circumferential", pmax=10.0)
pb = FibreProblem(case, geo.build_mesh(case.geometry, {mesh!r}))
pb.snes.setTolerances(max_it=1)
pb.solve(10.0)  # warm-up iteration (first-use compilation, symbolic factorisation)

def profiled_newton_iterations():  # SNES itself: no state backup or restore
    pb.snes.setTolerances(max_it={its})
    fem_petsc.assign(pb.w, pb.x)
    pb.snes.solve(None, pb.x)

profiled_newton_iterations()
"""


def classify(frames: list[str]) -> str:
    """The hot spot a py-spy stack (root first) belongs to: a native region we can name (FFCx
    kernels, MUMPS, PETSc matrix insertion), else the innermost Python function (no line)."""
    leaf, stack = frames[-1], ";".join(frames)
    if "tabulate_tensor" in leaf:
        kind = "facet (triangle)" if "triangle" in leaf else "cell (tetrahedron)"
        return f"FFCx {kind} integral kernels"
    for key, name in (("FactorNumeric", "MUMPS numeric factorisation"),
                      ("FactorSymbolic", "MUMPS symbolic factorisation"),
                      ("MatSolve", "MUMPS triangular solves"),
                      ("MatSetValues", "PETSc MatSetValues (insertion)"),
                      ("MatAssembly", "PETSc MatAssembly")):
        if key in stack:
            return name
    py = ([f for f in frames if "clce_fem/" in f or "bench_" in f]
          or [f for f in frames if ".py:" in f])
    if not py:
        return _short(leaf)
    m = re.match(r"(.*?) \((.*?):\d+\)", _short(py[-1]))
    return f"{m.group(1)} ({m.group(2)})" if m else _short(py[-1])


def phase(stack: str) -> str:
    """Which part of a Newton iteration a sample belongs to."""
    if "update_material" in stack:
        return "material update (update_material)"
    if "PCSetUp" in stack or "KSPSolve" in stack:
        return "linear solve (MUMPS)"
    if "_residual" in stack or "_jacobian" in stack:
        return "assembly (residual + Jacobian, without the update)"
    return "other (SNES, line search, vectors)"


def summarise_profile(raw: Path, marker: str = "profiled_newton_iterations") -> dict:
    own, spots, phases = Counter(), Counter(), Counter()
    total = 0
    for line in raw.read_text().splitlines():
        stack, _, n = line.rpartition(" ")
        if marker not in stack:
            continue
        n = int(n)
        total += n
        frames = stack.split(";")
        own[_short(frames[-1])] += n
        spots[classify(frames)] += n
        phases[phase(stack)] += n

    def top(c, k=12):
        return [(f, round(100 * v / max(total, 1), 1)) for f, v in c.most_common(k)]

    return {"samples": total, "own": top(own), "hot_spots": top(spots, 15),
            "phases": top(phases, 4)}


def _short(frame: str) -> str:
    frame = re.sub(r"\(/.*?site-packages/", "(", frame)
    frame = re.sub(r"\(/work/main/", "(", frame)
    frame = re.sub(r"\(lib\w+forms_[0-9a-f]+\S*\)", "(ffcx form)", frame)
    frame = re.sub(r"integral_[0-9a-f]{10,}", "integral", frame)
    frame = re.sub(r"^0x[0-9a-f]+ \((lib[\w.]+)\)", r"<\1>", frame)
    return frame


def run_profile(mesh: str, its: int, rate: int) -> dict:
    pyspy = shutil.which("py-spy") or str(Path(PY).parent / "py-spy")
    if not Path(pyspy).exists():
        say("[profile] skipped: py-spy not found (`pip install py-spy` into this environment)")
        return {"skipped": "py-spy not installed"}
    tmp = Path(tempfile.mkdtemp(prefix="clce-prof-"))
    script = tmp / "profile_child.py"
    script.write_text(PROFILE_CHILD.format(mesh=mesh, its=its))
    raw = tmp / "profile.txt"
    cmd = [pyspy, "record", "--native", "-r", str(rate), "-f", "raw", "-o", str(raw), "--",
           PY, str(script)]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if "Error" in res.stderr or not raw.exists():
        raise RuntimeError(f"profiled process failed: {res.stderr[-2000:]}")
    out = summarise_profile(raw)
    out.update({"mesh": mesh, "iterations": its, "rate_hz": rate,
                "command": f"py-spy record --native -r {rate} -f raw -o profile.txt -- python "
                           f"<child: setup, 1 warm-up iteration, then {its} profiled Newton "
                           f"iterations at 10 kPa on {mesh}>",
                "wall_s": time.perf_counter() - t0})
    shutil.rmtree(tmp, ignore_errors=True)
    say(f"[profile] {out['samples']} samples in the profiled iterations; phases: "
        + ", ".join(f"{f} {p:.1f} %" for f, p in out["phases"]))
    say("  own time:")
    for f, pct in out["own"][:8]:
        say(f"   {pct:5.1f} %  {f}")
    say("  hot spots (named native region, else innermost Python function):")
    for f, pct in out["hot_spots"][:8]:
        say(f"   {pct:5.1f} %  {f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="sizes")
    ap.add_argument("--sizes", default="xcoarse,coarse,medium,default")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--lag", type=int, default=3)
    ap.add_argument("--newton-iterative", type=int, default=0,
                    help="compare whole Newton steps with GMRES + lagged LU up to this many dofs")
    ap.add_argument("--kinds", default=",".join(ALL_KINDS),
                    help="linear solvers timed on the assembled system (mumps_lu always)")
    ap.add_argument("--step-pressures", default="10,20",
                    help="load levels (kPa) of the whole-step comparison (--newton-iterative)")
    ap.add_argument("--fieldsplit-max-dofs", type=int, default=60000,
                    help="time the fieldsplit/GAMG solver on meshes up to this many dofs")
    ap.add_argument("--e2e-levels", default="coarse,default")
    ap.add_argument("--e2e-args", default="--alignment circumferential --pmax 20 --dp 10 "
                                          "--no-stability --quiet")
    ap.add_argument("--jit-repeat", type=int, default=1)
    ap.add_argument("--profile-mesh", default="coarse")
    ap.add_argument("--profile-its", type=int, default=3)
    ap.add_argument("--profile-rate", type=int, default=50)
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    parts = args.part.split(",")
    out = {"machine": machine_info(), "command": " ".join([PY] + sys.argv)}
    say(f"machine: {out['machine']}")
    if "sizes" in parts:
        kinds = tuple(args.kinds.split(","))
        steps = tuple(float(p) for p in args.step_pressures.split(","))
        out["sizes"] = [run_size(s, args.repeat, args.lag, args.newton_iterative,
                                 args.fieldsplit_max_dofs, kinds, steps)
                        for s in args.sizes.split(",")]
    if MPI.COMM_WORLD.size == 1:
        if "e2e" in parts:
            out["e2e"] = run_e2e(args.e2e_levels.split(","), args.e2e_args.split())
        if "jit" in parts:
            out["jit"] = run_jit(args.jit_repeat)
        if "profile" in parts:
            out["profile"] = run_profile(args.profile_mesh, args.profile_its, args.profile_rate)
    write_results(out, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
