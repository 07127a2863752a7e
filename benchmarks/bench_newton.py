"""Cost of a Newton iteration of the 3D LCE solver against a plain neo-Hookean solve.

Two parts (``--part``):

* ``ratio``: the LCE fibre (model 1, ``Ns = 8``, :class:`~clce_fem.solver.FibreProblem`) and a
  near-incompressible neo-Hookean baseline on the **same** mixed space ``problem.W`` (P2-P1), the
  same quadrature, follower pressure from the enclosed volume, tip load, clamp BCs and SNES
  (newtonls + cp line search + MUMPS LU). The baseline's forms are plain UFL:
  ``Pi = int mu/2 (J^-2/3 tr C - 3) + p (J - 1) dX - P V(u) - f_tip . u_tip`` with the plug 10x
  stiffer, as in the package. Both solve the same load path (``--pressures``) from the
  reference state, **interleaved** (LCE, baseline, baseline, LCE, ...) ``--repeat`` times; each
  Newton iteration is split into assembly (residual + Jacobian callbacks minus the material
  update inside them), the local director update (``update_material``), the linear solve
  (PETSc events PCSetUp + KSPSolve: factorisation + triangular solves) and the rest (line
  search vector work). Reported: medians of the per-iteration times and of the per-repeat
  paired LCE/baseline ratios, so a shared machine's load cancels to first order.
  With ``--variants`` the same is done for the package with two measured fixes applied by
  monkeypatching in this file (exact facet quadrature, residual without BC lifting; see
  :func:`patched_package`).
* ``iterations``: Newton iterations per load step along the package's own load stepping
  (:class:`~clce_fem.loading.Inflation`, secant predictor, no stability check, consistent
  tangent); then plain steps (tip load, then each level from the previous converged state)
  with the consistent tangent and with the frozen-director Jacobian (the kernel's
  ``relax=False``: the director-relaxation term left out of ``C``; same residual, so the same
  solution; a frozen step that fails is redone with the consistent tangent).
* ``--update-costs``, ``--linesearch`` (with ``ratio``): where ``update_material`` spends its
  time; the LCE path with the SNES line searches cp / bt / basic.

    PYTHONPATH=. python benchmarks/bench_newton.py [--part ratio,iterations] [--mesh coarse]
        [--repeat 3] [--pressures 10] [--variants] [--json out.json]
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import os
import platform
import statistics
import sys
import time
from collections import Counter
from datetime import datetime

from mpi4py import MPI

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

import clce_fem.solver as solver_mod
from clce_fem import geometry as geo
from clce_fem.loading import Inflation, StepControl
from clce_fem.params import make_case
from clce_fem.quadrature import assign
from clce_fem.solver import FibreProblem, SolverOptions

PETSc.Log.begin()  # the linear solve is read off PETSc's PCSetUp and KSPSolve events
LINEAR_EVENTS = ("PCSetUp", "KSPSolve")


# --- machine and versions --------------------------------------------------------------------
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


def dofs(W) -> int:
    return W.dofmap.index_map.size_global * W.dofmap.index_map_bs


def say(*args, **kw) -> None:
    if MPI.COMM_WORLD.rank == 0:
        print(*args, **kw, flush=True)


# --- the baseline ----------------------------------------------------------------------------
class NeoHookeanBaseline:
    """Near-incompressible neo-Hookean fibre on ``problem.W`` with the problem's tags, BCs,
    quadrature, follower pressure, tip load and solver: the forms are derived by UFL from
    ``Pi = int mu/2 (J^-2/3 tr C - 3) + p (J - 1) dX - P V(u) - f_tip . u_tip``."""

    def __init__(self, problem: FibreProblem, ds_metadata: dict | None = None,
                 lift: bool = True):
        pb = problem
        self.lift = lift
        msh, tags = pb.fibre.mesh, pb.fibre.facet_tags
        self.comm, self.W, self.opts = pb.comm, pb.W, pb.opts
        self.w = fem.Function(pb.W, name="baseline")
        u, p = ufl.split(self.w)
        wt, dw = ufl.TestFunction(pb.W), ufl.TrialFunction(pb.W)
        Q0 = fem.functionspace(msh, ("DG", 0))
        mu = fem.Function(Q0)
        mu.x.array[:] = pb.case.material.mu
        cap = pb.fibre.cell_tags.find(geo.CAP)
        mu.x.array[Q0.dofmap.list[cap].reshape(-1)] = pb.opts.cap_ratio * pb.case.material.mu
        F = ufl.Identity(3) + ufl.grad(u)
        J = ufl.det(F)
        psi = mu / 2 * (J ** (-2 / 3) * ufl.tr(F.T * F) - 3) + p * (J - 1)
        dx = ufl.Measure("dx", domain=msh, metadata=pb.rule.measure_metadata)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags, metadata=ds_metadata or {})
        X, N = ufl.SpatialCoordinate(msh), ufl.FacetNormal(msh)
        self.pressure = fem.Constant(msh, 0.0)
        self.tip_traction = fem.Constant(msh, float(pb.tip_traction.value))
        cof = J * ufl.inv(F).T
        loaded = ds(geo.INNER) + ds(geo.CAP_INNER)
        pi = psi * dx + (self.pressure * ufl.dot(X + u, cof * N) / 3 * loaded
                         - self.tip_traction * u[2] * ds(geo.TIP))
        R = ufl.derivative(pi, self.w, wt)
        self.residual = fem.form(R)
        self.jacobian = fem.form(ufl.derivative(R, self.w, dw))
        self.bcs = pb.bcs  # the same clamp dofs of problem.W
        self.A = fem_petsc.create_matrix(self.jacobian)
        self.b = fem_petsc.create_vector(pb.W)
        self.x = fem_petsc.create_vector(pb.W)
        snes = PETSc.SNES().create(self.comm)
        snes.setFunction(self._residual, self.b)
        snes.setJacobian(self._jacobian, self.A, self.A)
        snes.setType("newtonls")
        snes.getLineSearch().setType("cp")
        snes.setTolerances(rtol=pb.opts.rtol, atol=pb.opts.atol, max_it=pb.opts.max_it)
        ksp = snes.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType(pb.opts.linear_solver)
        self.snes = snes

    def _residual(self, snes, x, b) -> None:
        if self.lift:
            fem_petsc.assemble_residual(snes, x, b, self.w, self.residual, self.jacobian,
                                        self.bcs)
        else:
            assemble_residual_no_lift(x, b, self.w, self.residual, self.bcs)

    def _jacobian(self, snes, x, A, P) -> None:
        fem_petsc.assemble_jacobian(snes, x, A, P, self.w, self.jacobian, None, self.bcs)

    def solve(self, pressure: float) -> tuple[bool, int, str]:
        self.pressure.value = pressure
        fem_petsc.assign(self.w, self.x)
        self.snes.solve(None, self.x)
        reason = self.snes.getConvergedReason()
        fem_petsc.assign(self.x, self.w)
        self.w.x.scatter_forward()
        return reason > 0, self.snes.getIterationNumber(), str(reason)

    def commit(self) -> None:
        pass

    def reset(self) -> None:
        self.w.x.array[:] = 0.0
        self.w.x.scatter_forward()
        self.pressure.value = 0.0


def reset_problem(pb) -> None:
    """Back to the reference state (zero displacement and multiplier, programmed directors)."""
    if isinstance(pb, NeoHookeanBaseline):
        pb.reset()
        return
    pb.w.x.array[:] = 0.0
    pb.w.x.scatter_forward()
    pb.pressure.value = 0.0
    pb.directors_converged = pb.n0.copy()
    assign(pb.directors, pb.n0)


# --- variants of the package, in this benchmark only -----------------------------------------
class FrozenDirectorProblem(FibreProblem):
    """The package's problem with the frozen-director Jacobian: ``C`` without the
    director-relaxation term (``isochoric_response(..., relax=False)``); same residual.
    ``frozen = False`` switches back to the consistent tangent."""

    frozen = True

    def update_material(self, tangent: bool = True) -> None:
        if not self.frozen:
            return super().update_material(tangent)
        original = solver_mod.isochoric_response
        solver_mod.isochoric_response = functools.partial(original, relax=False)
        try:
            super().update_material(tangent)
        finally:
            solver_mod.isochoric_response = original


def assemble_residual_no_lift(x, b, w, residual, bcs) -> None:
    """``assemble_residual`` without ``apply_lifting`` (exact for a homogeneous BC that the
    iterate satisfies: the lifting ``A (g - x)`` vanishes); ``set_bc`` writes ``x - g``."""
    x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
    fem_petsc.assign(x, w)
    with b.localForm() as bl:
        bl.set(0.0)
    fem_petsc.assemble_vector(b, residual)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    fem_petsc.set_bc(b, bcs, x0=x, alpha=-1.0)
    b.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)


class NoLiftProblem(FibreProblem):
    """Residual without ``apply_lifting``: the clamp BC is homogeneous and every Newton iterate
    satisfies it, so the lifting term ``A (g - x)`` is exactly zero (set_bc still writes
    ``x - g`` into the BC rows). Saves assembling Jacobian element matrices of the clamp cells
    and facets at every residual."""

    def _residual(self, snes, x, b) -> None:
        if self._al is not None:
            self.pressure.value = self._al["p0"] + self._al["dp"] * snes.getNewtonALLoadParameter()
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        self._update_guarded(tangent=False)
        assemble_residual_no_lift(x, b, self.w, self.residual, self.bcs)


#: Exact quadrature degree of the follower-pressure surface integrals: ``(X + u) . cof(F) N``
#: is ``2 + 2`` in ``u`` (P2: cofactor entries are quadratic in ``grad u``, which is P1), and
#: its first and second variations have the same degree; UFL estimates 22 for the Jacobian.
FACET_DEGREE = 4


@contextlib.contextmanager
def patched_package(facet_degree: int | None = FACET_DEGREE):
    """While constructing a :class:`FibreProblem` (or baseline): every ``ufl.Measure("ds")``
    without metadata gets ``quadrature_degree = facet_degree``. Monkeypatch, this file only."""
    original = ufl.Measure

    def measure(integral_type, *args, **kw):
        if integral_type == "ds" and facet_degree and not kw.get("metadata"):
            kw["metadata"] = {"quadrature_degree": facet_degree}
        return original(integral_type, *args, **kw)

    ufl.Measure = measure
    try:
        yield
    finally:
        ufl.Measure = original


# --- instrumentation -------------------------------------------------------------------------
class Instrumented:
    """Times the SNES callbacks of a problem (FibreProblem or baseline), its material update and
    PETSc's linear-solve events, per :meth:`solve`."""

    def __init__(self, pb, name: str):
        self.pb, self.name = pb, name
        self.t: Counter = Counter()
        res_cb, jac_cb = pb._residual, pb._jacobian
        if isinstance(pb, FibreProblem):
            update = pb.update_material

            def timed_update(tangent: bool = True):
                t0 = time.perf_counter()
                update(tangent=tangent)
                self.t["update_tangent" if tangent else "update_stress"] += \
                    time.perf_counter() - t0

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

        pb.snes.setFunction(residual, pb.b)
        pb.snes.setJacobian(jacobian, pb.A, pb.A)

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
               "n_residual": int(d["n_residual"]), "n_jacobian": int(d["n_jacobian"])}
        rec["other"] = total - assembly - update - linear
        # the slowest rank decides the wall time
        for k in ("total", "assembly", "assembly_residual", "assembly_jacobian", "update",
                  "update_stress", "update_tangent", "linear", "other"):
            rec[k] = self.pb.comm.allreduce(rec[k], op=MPI.MAX)
        self.pb.commit()
        return rec


PARTS = ("assembly", "update", "linear", "other", "total")


def per_iteration(recs: list[dict]) -> dict:
    """Times per Newton iteration (s) over the load steps of one repeat."""
    its = sum(r["its"] for r in recs)
    out = {k: sum(r[k] for r in recs) / max(its, 1) for k in PARTS + (
        "assembly_residual", "assembly_jacobian", "update_stress", "update_tangent")}
    out["its"] = its
    out["residuals_per_it"] = sum(r["n_residual"] for r in recs) / max(its, 1)
    return out


# --- part 1: LCE vs neo-Hookean per Newton iteration ------------------------------------------
def build_pair(case, fibre, patched: bool):
    ctx = patched_package() if patched else contextlib.nullcontext()
    with ctx:
        lce = (NoLiftProblem if patched else FibreProblem)(case, fibre, SolverOptions())
        base = NeoHookeanBaseline(lce, {"quadrature_degree": FACET_DEGREE} if patched else None,
                                  lift=not patched)
    return lce, base


def run_ratio(case, fibre, pressures, repeat: int, variants: bool) -> dict:
    setups = [("package", False)] + ([("patched", True)] if variants else [])
    results, final = {}, {}
    for label, patched in setups:
        t0 = time.perf_counter()
        lce, base = build_pair(case, fibre, patched)
        say(f"[{label}] problems built in {time.perf_counter() - t0:.1f} s; "
            f"{dofs(lce.W)} dofs, {lce.rule.num_points} quadrature points")
        for p in (lce, base):  # warm-up: first-use compilation of the quadrature Expressions
            p._residual(None, p.x, p.b)
            p._jacobian(None, p.x, p.A, p.A)
        probes = {"lce": Instrumented(lce, "lce"), "neo_hookean": Instrumented(base, "nh")}
        reps: dict[str, list] = {"lce": [], "neo_hookean": []}
        for rep in range(repeat):
            order = ("lce", "neo_hookean") if rep % 2 == 0 else ("neo_hookean", "lce")
            for name in order:
                reset_problem(probes[name].pb)
                recs = [probes[name].solve(P) for P in pressures]
                if not all(r["ok"] for r in recs):
                    say(f"  {name} did not converge: {[r['reason'] for r in recs]}")
                pit = per_iteration(recs)
                pit["steps"] = [{k: r[k] for k in ("pressure", "its", "ok")} for r in recs]
                reps[name].append(pit)
                say(f"  [{label}] rep {rep} {name:11s} its {pit['its']:3d}  per it: "
                    + "  ".join(f"{k} {pit[k]:.3f}" for k in PARTS) + " s")
        med = {n: {k: statistics.median(r[k] for r in reps[n]) for k in reps[n][0]
                   if k != "steps"} for n in reps}
        ratios = {k: statistics.median(a[k] / b[k] for a, b in zip(reps["lce"],
                                                                   reps["neo_hookean"],
                                                                   strict=True) if b[k] > 0)
                  for k in ("assembly", "linear", "total", "assembly_residual",
                            "assembly_jacobian")}
        lce_it = med["lce"]
        results[label] = {
            "dofs": dofs(lce.W), "quadrature_points": lce.rule.num_points,
            "cells": fibre.num_cells, "repeats": reps, "median": med, "ratio": ratios,
            "update_fraction": statistics.median(r["update"] / r["total"] for r in reps["lce"]),
            "goal_ratio_met": ratios["total"] <= 1.5,
            "goal_update_met": statistics.median(
                r["update"] / r["total"] for r in reps["lce"]) <= 0.15,
            "its": {n: [r["its"] for r in reps[n]] for n in reps},
        }
        say(f"[{label}] per Newton iteration (median of {repeat}): LCE {lce_it['total']:.3f} s,"
            f" neo-Hookean {med['neo_hookean']['total']:.3f} s; paired ratio total "
            f"{ratios['total']:.2f} (goal <= 1.5), assembly {ratios['assembly']:.2f}, linear "
            f"{ratios['linear']:.2f}; director update {results[label]['update_fraction']:.1%} "
            f"of an LCE iteration (goal <= 15%)")
        final[label] = lce.w.x.array.copy()
        for p in (lce, base):
            p.snes.destroy()
    if "patched" in final:  # the fixes must not change the solution
        a, b = final["package"], final["patched"]
        diff = np.sqrt(MPI.COMM_WORLD.allreduce(float(np.sum((a - b) ** 2))))
        norm = np.sqrt(MPI.COMM_WORLD.allreduce(float(np.sum(a**2))))
        results["patched"]["state_diff_to_package"] = diff / norm
        say(f"[patched] final state against the package's: relative difference {diff / norm:.1e}")
    return results


def run_linesearch(case, fibre, pressures, repeat: int) -> dict:
    """The LCE load path with SNES line searches cp (the package's), bt and basic (full
    Newton step), interleaved: iterations, residual evaluations and time ratio to cp."""
    kinds = ("cp", "bt", "basic")
    probes = {}
    for kind in kinds:
        pb = FibreProblem(case, fibre, SolverOptions())
        pb.snes.getLineSearch().setType(kind)
        pb._residual(None, pb.x, pb.b)
        pb._jacobian(None, pb.x, pb.A, pb.A)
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


def check_baseline(case_kw: dict, mesh, pressure: float) -> dict:
    """The UFL baseline against the package's own solver with r = 1, alpha = 0 (the
    neo-classical energy is then neo-Hookean): same discrete problem, so the same solution."""
    case = make_case(**case_kw, r=1.0, alpha=0.0)
    pb = FibreProblem(case, mesh)
    base = NeoHookeanBaseline(pb)
    ok1, its1, _ = pb.solve(pressure)
    ok2, its2, _ = base.solve(pressure)
    nu = pb.W.dofmap.index_map.size_local * pb.W.dofmap.index_map_bs
    a, b = pb.w.x.array[:nu], base.w.x.array[:nu]
    diff = np.sqrt(pb.comm.allreduce(float(np.sum((a - b) ** 2))))
    norm = np.sqrt(pb.comm.allreduce(float(np.sum(a**2))))
    out = {"pressure": pressure, "converged": [bool(ok1), bool(ok2)], "its": [its1, its2],
           "relative_difference": diff / norm}
    say(f"baseline check at {pressure:g} kPa: package solver with r=1, alpha=0 vs UFL "
        f"neo-Hookean: relative difference {out['relative_difference']:.2e} "
        f"(its {its1} vs {its2})")
    return out


# --- part 2: Newton iterations per load step ------------------------------------------------
def _solve_logged(pb, pressure: float) -> dict:
    t0 = time.perf_counter()
    ok, its, reason = pb.solve(pressure)
    hist = pb.iterations[-1]
    return {"pressure": pressure, "ok": bool(ok), "its": int(its), "reason": reason,
            "wall_s": time.perf_counter() - t0,
            "contraction": hist[-1] / hist[-2] if len(hist) > 2 and hist[-2] > 0 else None,
            "history": list(hist)}


def manual_path(pb, levels: list[float], tip: bool = True) -> list[dict]:
    """Tip load at P = 0 from the reference state, then each level from the previous converged
    state (no predictor). A frozen-director step that fails is redone with the consistent
    tangent, so that every step starts from the same converged state in both runs."""
    steps = []
    for P in ([0.0] if tip else []) + list(levels):
        rec = _solve_logged(pb, P)
        if not rec["ok"] and getattr(pb, "frozen", False):
            pb.frozen = False
            rec["recovered_its"] = _solve_logged(pb, P)["its"]
            pb.frozen = True
        steps.append(rec)
        pb.commit()
    return steps


def run_iterations(alignment: str, mesh_level: str, pmax: float, dp: float, frozen_pmax: float,
                   frozen_max_it: int) -> dict:
    """(1) the package's own stepping (Inflation, secant predictor) with the consistent tangent;
    (2) the same levels up to ``frozen_pmax`` as plain steps from the previous converged state,
    consistent against frozen-director Jacobian."""
    out = {"alignment": alignment, "mesh": mesh_level, "dp": dp}
    case = make_case(alignment, pmax=pmax, dp=dp)
    fibre = geo.build_mesh(case.geometry, mesh_level)
    pb = FibreProblem(case, fibre, SolverOptions())
    solves: list[dict] = []
    solve = pb.solve

    def logged(pressure):  # which pressure each SNES solve of the stepping targets
        res = solve(pressure)
        solves.append({"pressure": round(float(pressure), 6), "ok": bool(res[0]),
                       "its": int(res[1])})
        return res

    pb.solve = logged
    inf = Inflation(pb, None, StepControl(stability=False), progress=None)
    t0 = time.perf_counter()
    result = inf.run()
    wall = time.perf_counter() - t0
    rows = [{"pressure": r["pressure_kPa"], "newton_its": r["newton_its"]} for r in result.rows]
    out["stepping"] = {"pmax": pmax, "status": result.status, "wall_s": wall, "levels": rows,
                       "solves": solves, "residual_histories": pb.iterations}
    say(f"{alignment} {mesh_level} package stepping: {result.status}; levels "
        f"{[(r['pressure'], r['newton_its']) for r in rows]}; SNES solves "
        f"{[(x['pressure'], x['its']) for x in solves]}; {wall:.0f} s")
    pb.snes.destroy()
    if frozen_pmax >= 0:  # 0: the tip-load step only
        levels = (make_case(alignment, pmax=frozen_pmax, dp=dp).loading.pressures()
                  if frozen_pmax > 0 else [])
        for label, cls, max_it in (("consistent", FibreProblem, frozen_max_it),
                                   ("frozen", FrozenDirectorProblem, frozen_max_it)):
            pb = cls(case, fibre, SolverOptions(max_it=max_it))
            t0 = time.perf_counter()
            steps = manual_path(pb, levels)
            out[label] = {"max_it": max_it, "steps": steps, "wall_s": time.perf_counter() - t0}
            say(f"{alignment} {mesh_level} plain steps, {label:10s} Jacobian: "
                + ", ".join(f"{s['pressure']:g} kPa {s['its']} its"
                            + ("" if s["ok"] else f" (FAILED {s['reason']}; consistent "
                               f"{s.get('recovered_its')})") for s in steps)
                + f"; {out[label]['wall_s']:.0f} s")
            pb.snes.destroy()
    return out


def run_update_costs(case, fibre, pressure: float, repeat: int) -> dict:
    """Where ``update_material`` spends its time, at a deformed state (after the step to
    ``pressure``): the kernel alone, its director minimisation alone, and the solver-side
    volumetric terms (including the penalty term, which is computed even at ``kappa = 0``)."""
    from clce_fem.material import _directors, isochoric_response

    pb = FibreProblem(case, fibre)
    pb.solve(pressure)
    pb.commit()
    F = pb.rule.evaluate(pb.F)
    m = pb.in_fibre
    Ff, n0, nprev = F[m], pb.n0[m], pb.directors_converged[m]
    J = np.linalg.det(Ff)
    Fb = (J ** (-1 / 3))[:, None, None] * Ff
    v = n0 @ Fb.transpose(0, 2, 1)

    def vol():
        FiT = np.linalg.inv(F).transpose(0, 2, 1)
        Jf = np.linalg.det(F)
        return (Jf[:, None, None, None, None] * (
            FiT[:, :, :, None, None] * FiT[:, None, None, :, :]
            - FiT[:, :, None, None, :] * FiT.transpose(0, 2, 1)[:, None, :, :, None]))

    def kappa_term():
        cof = np.linalg.det(F)[:, None, None] * np.linalg.inv(F).transpose(0, 2, 1)
        return pb.kappa[:, None, None, None, None] * (cof[:, :, :, None, None]
                                                      * cof[:, None, None, :, :])

    tasks = {
        "update_material(tangent=True)": lambda: pb.update_material(tangent=True),
        "update_material(tangent=False)": lambda: pb.update_material(tangent=False),
        "kernel isochoric_response, tangent": lambda: isochoric_response(
            Ff, n0, case.material, n_prev=nprev, tangent=True),
        "kernel isochoric_response, stress only": lambda: isochoric_response(
            Ff, n0, case.material, n_prev=nprev, tangent=False),
        "director minimisation (material._directors)": lambda: _directors(
            Fb, n0, v, case.material, nprev),
        "solver: volumetric tangent p d2J/dF2": vol,
        "solver: penalty kappa cof (x) cof (kappa = 0)": kappa_term,
    }
    times: dict[str, list] = {k: [] for k in tasks}
    for _ in range(repeat):
        for k, fn in tasks.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    ref = statistics.median(times["update_material(tangent=True)"])
    out = {k: {"s": statistics.median(v), "of_tangent_update": statistics.median(v) / ref}
           for k, v in times.items()}
    out["points"] = int(len(F))
    say(f"update_material at {pressure:g} kPa ({len(F)} points, median of {repeat}):")
    for k, d in out.items():
        if isinstance(d, dict):
            say(f"  {k:48s} {d['s']:.3f} s  = {d['of_tangent_update']:.2f} x "
                f"update_material(tangent=True)")
    pb.snes.destroy()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="ratio,iterations")
    ap.add_argument("--alignment", default="circumferential")
    ap.add_argument("--mesh", default="coarse", help="mesh level of the ratio part")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--pressures", default="10", help="load path of the ratio part (kPa)")
    ap.add_argument("--variants", action="store_true",
                    help="also time the package with the proposed fixes (monkeypatched)")
    ap.add_argument("--check-baseline", action="store_true")
    ap.add_argument("--update-costs", action="store_true",
                    help="also split update_material into kernel, directors, volumetric terms")
    ap.add_argument("--linesearch", action="store_true",
                    help="also compare the SNES line searches cp, bt, basic on the LCE path")
    ap.add_argument("--iter-alignments", default="circumferential")
    ap.add_argument("--iter-mesh", default="coarse")
    ap.add_argument("--iter-pmax", type=float, default=30.0)
    ap.add_argument("--iter-dp", type=float, default=10.0)
    ap.add_argument("--frozen-pmax", type=float, default=10.0,
                    help="plain steps to here: consistent vs frozen (0: tip load only, <0: skip)")
    ap.add_argument("--frozen-max-it", type=int, default=40)
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    parts = args.part.split(",")
    out = {"machine": machine_info(), "command": " ".join([sys.executable] + sys.argv)}
    say(f"machine: {out['machine']}")
    if "ratio" in parts:
        case = make_case(args.alignment, pmax=200.0)
        fibre = geo.build_mesh(case.geometry, args.mesh)
        pressures = [float(p) for p in args.pressures.split(",")]
        out["ratio"] = {"alignment": args.alignment, "mesh": args.mesh, "pressures": pressures,
                        "repeat": args.repeat,
                        **run_ratio(case, fibre, pressures, args.repeat, args.variants)}
        if args.update_costs:
            out["update_costs"] = run_update_costs(case, fibre, pressures[0], 5)
        if args.linesearch:
            out["linesearch"] = run_linesearch(case, fibre, pressures, 1)
        if args.check_baseline:
            out["baseline_check"] = check_baseline({"alignment": args.alignment}, fibre,
                                                   pressures[0])
    if "iterations" in parts:
        out["iterations"] = [run_iterations(a, args.iter_mesh, args.iter_pmax, args.iter_dp,
                                            args.frozen_pmax, args.frozen_max_it)
                             for a in args.iter_alignments.split(",")]
    out["machine"]["load_avg_end"] = [round(x, 2) for x in os.getloadavg()]
    if args.json and MPI.COMM_WORLD.rank == 0:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
