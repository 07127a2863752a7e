"""What ``bench_newton.py`` and ``bench_scaling.py`` (and their modules) share: the paths of the
child processes, machine and version facts, rank-0 printing, the per-Newton-iteration
instrumentation of a problem's SNES callbacks, resetting a problem to its reference state, and
writing a benchmark's JSON.

Importing this module starts PETSc's event log: the linear-solve time is read off the PETSc
events ``PCSetUp`` and ``KSPSolve``.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import sys
import time
from collections import Counter
from datetime import datetime
from pathlib import Path

from mpi4py import MPI

import numpy as np
import ufl
from petsc4py import PETSc

import clce_fem.fem.fibre as solver_mod
from clce_fem.fem.fibre import FibreProblem
from clce_fem.fem.quadrature import assign

PETSc.Log.begin()
LINEAR_EVENTS = ("PCSetUp", "KSPSolve")

#: The benchmarks' folder, the repository root (where the child processes run) and the Python
#: that runs them.
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PY = sys.executable

#: The parts of a Newton iteration that :class:`Instrumented` times (s).
PARTS = ("assembly", "update", "linear", "other", "total")


# --- machine, printing, output ---------------------------------------------------------------
def machine_info() -> dict:
    """Versions, cores, load average and date: printed with every table."""
    import basix
    import dolfinx
    import ffcx

    cpu = ""
    with contextlib.suppress(OSError):
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    return {"date": datetime.now().isoformat(timespec="seconds"), "host_cpu": cpu,
            "cores": os.cpu_count(), "load_avg_1_5_15": [round(x, 2) for x in os.getloadavg()],
            "mpi_ranks": MPI.COMM_WORLD.size, "python": platform.python_version(),
            "dolfinx": dolfinx.__version__, "basix": basix.__version__,
            "ffcx": ffcx.__version__, "ufl": ufl.__version__,
            "petsc": ".".join(map(str, PETSc.Sys.getVersion())), "numpy": np.__version__}


def say(*args, **kw) -> None:
    """``print`` on rank 0, flushed."""
    if MPI.COMM_WORLD.rank == 0:
        print(*args, **kw, flush=True)


def write_results(out: dict, path: str | None) -> None:
    """Add the end-of-run load average to ``out["machine"]`` and write ``out`` as JSON to
    ``path`` (rank 0; nothing without a path)."""
    out["machine"]["load_avg_end"] = [round(x, 2) for x in os.getloadavg()]
    if path and MPI.COMM_WORLD.rank == 0:
        with open(path, "w") as fh:
            json.dump(out, fh, indent=1, default=str)


# --- problems ------------------------------------------------------------------------------
def dofs(W) -> int:
    """Global number of dofs of a (mixed) function space."""
    return W.dofmap.index_map.size_global * W.dofmap.index_map_bs


def warm_up(pb) -> None:
    """One residual, one Jacobian and the LU set-up of the problem's SNES at the current state,
    so that the first-use compilation of the quadrature Expressions and MUMPS's symbolic
    factorisation (once per run: the sparsity pattern never changes) stay out of the timed
    solves, which then compare like with like however many iterations they take."""
    pb._residual(None, pb.x, pb.b)
    pb._jacobian(None, pb.x, pb.A, pb.A)
    ksp = pb.snes.getKSP()
    ksp.setOperators(pb.A, pb.A)
    ksp.setUp()


def reset_problem(pb) -> None:
    """Back to the reference state: zero displacement and multiplier, zero pressure and, for a
    :class:`FibreProblem`, the programmed directors (a baseline resets itself: ``pb.reset``)."""
    if not isinstance(pb, FibreProblem):
        pb.reset()
        return
    pb.w.x.array[:] = 0.0
    pb.w.x.scatter_forward()
    pb.pressure.value = 0.0
    pb.directors_converged = pb.n0.copy()
    pb._last_F = None  # the cached directors belong to the old starting directors
    assign(pb.directors, pb.n0)


def relative_difference(a: np.ndarray, b: np.ndarray, comm=MPI.COMM_WORLD) -> float:
    """``|a - b| / |a|`` of two rank-local arrays, over all ranks."""
    diff = np.sqrt(comm.allreduce(float(np.sum((a - b) ** 2))))
    norm = np.sqrt(comm.allreduce(float(np.sum(a**2))))
    return diff / norm


# --- instrumentation -------------------------------------------------------------------------
class Instrumented:
    """Times the SNES callbacks of a problem (FibreProblem or baseline), its material update and
    PETSc's linear-solve events, per :meth:`solve`; for a FibreProblem also counts the
    Jacobian's LCE material updates that reused the residual's directors (``directors=``
    passed to ``isochoric_response``) and those that minimised them again."""

    def __init__(self, pb, name: str):
        self.pb, self.name = pb, name
        self.t: Counter = Counter()
        res_cb, jac_cb = pb._residual, pb._jacobian
        if isinstance(pb, FibreProblem):
            update = pb.update_material

            def timed_update(tangent: bool = True):
                original = solver_mod.isochoric_response

                def counted(F, n0, mat, n_prev=None, tangent=True, relax=True, directors=None,
                            into=None):
                    if tangent and n_prev is not None:  # the LCE fibre (the plug has none)
                        self.t["directors_reused" if directors is not None
                               else "directors_minimised"] += 1
                    return original(F, n0, mat, n_prev, tangent, relax, directors, into)

                solver_mod.isochoric_response = counted
                t0 = time.perf_counter()
                try:
                    update(tangent=tangent)
                finally:
                    self.t["update_tangent" if tangent else "update_stress"] += \
                        time.perf_counter() - t0
                    solver_mod.isochoric_response = original

            pb.update_material = timed_update

        def residual(snes, x, b):
            t0 = time.perf_counter()
            res_cb(snes, x, b)
            self.t["residual_cb"] += time.perf_counter() - t0
            self.t["n_residual"] += 1

        def jacobian(snes, x, A, P):
            t0 = time.perf_counter()
            jac_cb(snes, x, A, P)
            self.t["jacobian_cb"] += time.perf_counter() - t0
            self.t["n_jacobian"] += 1

        self._callbacks = (residual, jacobian)
        self.attach()

    def attach(self) -> None:
        """Time the callbacks of ``pb.snes`` (again: after the problem made a new SNES)."""
        residual, jacobian = self._callbacks
        self.pb.snes.setFunction(residual, self.pb.b)
        self.pb.snes.setJacobian(jacobian, self.pb.A, self.pb.A)

    def solve(self, pressure: float, solve=None) -> dict:
        """One load step (``solve(pressure)``, default the problem's own ``solve``); returns its
        iterations and the time split (s)."""
        before = Counter(self.t)
        ev0 = {e: PETSc.Log.Event(e).getPerfInfo()["time"] for e in LINEAR_EVENTS}
        self.pb.comm.barrier()
        t0 = time.perf_counter()
        ok, its, reason = (solve or self.pb.solve)(pressure)
        total = time.perf_counter() - t0
        d = Counter(self.t)
        d.subtract(before)
        linear = sum(PETSc.Log.Event(e).getPerfInfo()["time"] - ev0[e] for e in LINEAR_EVENTS)
        update = d["update_tangent"] + d["update_stress"]
        assembly = d["residual_cb"] + d["jacobian_cb"] - update
        rec = {"pressure": pressure, "ok": bool(ok), "its": int(its), "reason": reason,
               "total": total, "assembly": assembly,
               "assembly_residual": d["residual_cb"] - d["update_stress"],
               "assembly_jacobian": d["jacobian_cb"] - d["update_tangent"],
               "update": update, "update_stress": d["update_stress"],
               "update_tangent": d["update_tangent"], "linear": linear,
               "n_residual": int(d["n_residual"]), "n_jacobian": int(d["n_jacobian"]),
               "directors_reused": int(d["directors_reused"]),
               "directors_minimised": int(d["directors_minimised"])}
        rec["other"] = total - assembly - update - linear
        # the slowest rank decides the wall time
        for k in ("total", "assembly", "assembly_residual", "assembly_jacobian", "update",
                  "update_stress", "update_tangent", "linear", "other"):
            rec[k] = self.pb.comm.allreduce(rec[k], op=MPI.MAX)
        self.pb.commit()
        return rec


def per_iteration(recs: list[dict]) -> dict:
    """Times per Newton iteration (s) over the load steps of one repeat."""
    its = sum(r["its"] for r in recs)
    out = {k: sum(r[k] for r in recs) / max(its, 1) for k in PARTS + (
        "assembly_residual", "assembly_jacobian", "update_stress", "update_tangent")}
    out["its"] = its
    for k in ("directors_reused", "directors_minimised"):
        out[k] = sum(r.get(k, 0) for r in recs)
    out["residuals_per_it"] = sum(r["n_residual"] for r in recs) / max(its, 1)
    return out
