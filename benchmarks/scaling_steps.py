"""Whole load steps with the package's own SNES, MUMPS LU against GMRES + lagged LU
(``bench_scaling.py --newton-iterative``): a fresh SNES of the package per run on the same
problem, interleaved; Newton and Krylov iterations, factorisations, time, final states."""

from __future__ import annotations

import os
import statistics

from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

import numpy as np
from petsc4py import PETSc

from benchmarks.bench_common import Instrumented, reset_problem, say, warm_up
from clce_fem.fem.fibre import FibreProblem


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
    """Numeric LU factorisations so far (the PETSc event ``MatLUFactorNum``)."""
    return PETSc.Log.Event("MatLUFactorNum").getPerfInfo()["count"]


def newton_step_compare(pb: FibreProblem, ins: Instrumented, lag: int, repeat: int,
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
