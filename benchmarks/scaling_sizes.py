"""The mesh sizes of the scaling study and the ``sizes`` part of ``bench_scaling.py``: per mesh,
two Newton iterations timed per iteration, then the same assembled system solved by each
linear solver of :mod:`scaling_solvers` (and, up to ``--newton-iterative`` dofs, whole load
steps of :mod:`scaling_steps`)."""

from __future__ import annotations

import os
import statistics
import time

from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from benchmarks.bench_common import Instrumented, dofs, per_iteration, say, warm_up
from benchmarks.scaling_solvers import ALL_KINDS, fieldsplit_setup, timed_ksp
from benchmarks.scaling_steps import newton_step_compare
from clce_fem.fem import mesh as geo
from clce_fem.fem.fibre import FibreProblem, SolverOptions
from clce_fem.fem.gmshmesh import build_mesh
from validation.vlib import pointwise_case

#: The mesh sizes of the scaling study (about 1e4 to 2.4e5 dofs on the paper's fibre).
SIZES = {"xcoarse": geo.MeshSizes(1, 16, 1.0, 0.5), "coarse": "coarse",
         "medium": geo.MeshSizes(2, 24, 0.7, 0.35), "default": "default", "fine": "fine"}


def mesh_sizes(name: str) -> geo.MeshSizes | str:
    """The mesh of ``name``: a size of :data:`SIZES`, ``n_wall:n_circ:axial:end``, else a level
    name of :func:`clce_fem.fem.gmshmesh.build_mesh`."""
    if name in SIZES:
        return SIZES[name]
    if ":" in name:
        nw, nc, ax, end = name.split(":")
        return geo.MeshSizes(int(nw), int(nc), float(ax), float(end))
    return name


def peak_rss_mb() -> float:
    """Peak resident memory of this process (MB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run_size(name: str, repeat: int, lag: int, newton_iterative: int,
             fieldsplit_max_dofs: int, kinds: tuple[str, ...] = ALL_KINDS,
             step_pressures: tuple[float, ...] = (10.0, 20.0)) -> dict:
    """One mesh ``name``: two Newton iterations into the 10 kPa step timed per iteration, then
    the assembled system at that state solved by ``kinds`` (and the fieldsplit solvers up to
    ``fieldsplit_max_dofs`` dofs), interleaved ``repeat`` times; whole load steps
    (:func:`scaling_steps.newton_step_compare`) up to ``newton_iterative`` dofs."""
    case = pointwise_case("circumferential", pmax=200.0)
    t0 = time.perf_counter()
    fibre = build_mesh(case.geometry, mesh_sizes(name))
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
