"""Cost of a Newton iteration of the 3D LCE solver against a plain neo-Hookean solve.

Two parts (``--part``):

* ``ratio``: the LCE fibre (model 1, ``Ns = 8``, :class:`~clce_fem.solver.FibreProblem`) and a
  near-incompressible neo-Hookean baseline on the **same** mixed space ``problem.W`` (P2-P1), the
  same quadrature (facet integrals at the package's ``FACET_DEGREE``), follower pressure from the
  enclosed volume, tip load, clamp BCs, residual assembly (no lifting of the homogeneous clamp)
  and SNES (newtonls + the package's line search + MUMPS LU). The baseline's forms are plain UFL:
  ``Pi = int mu/2 (J^-2/3 tr C - 3) + p (J - 1) dX - P V(u) - f_tip . u_tip`` with the plug 10x
  stiffer, as in the package. Each Newton iteration is split into assembly (residual + Jacobian
  callbacks minus the material update inside them), the local director update
  (``update_material``), the linear solve (PETSc events PCSetUp + KSPSolve: factorisation +
  triangular solves) and the rest (line search vector work).

  Setups, all built in one process on the same mesh and solved **interleaved** (the order
  reversed every other repeat) ``--repeat`` times along the same load path (``--pressures``):

  - ``package``: the package as it is, against the baseline;
  - ``before``: the package **before its applied performance fixes**, rebuilt here by
    monkeypatching (:class:`BeforeFixesProblem`): facet integrals at UFL's estimated degree (no
    ``quadrature_degree`` metadata on ``ds``), the residual by
    ``dolfinx.fem.petsc.assemble_residual`` (with the BC lifting), the zero penalty tangent
    term computed although ``bulk_ratio == 0`` and the Jacobian's material update minimising
    the directors again instead of reusing those the residual's update found at the same
    ``F``; the baseline likewise (UFL degree, lifting). Reported as ``before / package`` ratios
    per part of an iteration;
  - ``no_reuse``: the package with only the directors reuse undone (:class:`NoReuseProblem`),
    against ``package``: the reuse alone (``no_reuse / package`` ratios);
  - ``numpy_kernel``: the package with the NumPy reference kernel instead of the compiled one
    (:class:`NumpyKernelProblem`): the compiled kernel alone (``numpy_kernel / package``);
  - ``proposed`` (``--variants``): the package with the proposal not applied yet, in this file
    only: the ``bt`` line search (both solvers).

  Every setup counts the Jacobian's LCE material updates that reused the residual's directors
  and those that minimised them again (``directors_reuse``).

  Reported: medians of the per-iteration times and of the per-repeat paired ratios, so a shared
  machine's load cancels to first order.
* ``iterations``: Newton iterations per load step along the package's own load stepping
  (:class:`~clce_fem.loading.Inflation`, secant predictor, no stability check, consistent
  tangent); then plain steps (tip load, then each level from the previous converged state)
  with the consistent tangent and with the frozen-director Jacobian (the kernel's
  ``relax=False``: the director-relaxation term left out of ``C``; same residual, so the same
  solution; a frozen step that fails is redone with the consistent tangent).
* ``--update-costs``, ``--linesearch`` (with ``ratio``): where ``update_material`` spends its
  time (including the tangent update with and without the reused directors, at the same
  state: the reuse alone); the LCE path with the SNES line searches cp / bt / basic.

    PYTHONPATH=. python benchmarks/bench_newton.py [--part ratio,iterations] [--mesh coarse]
        [--repeat 3] [--pressures 10] [--variants] [--json out.json]
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import statistics
import sys
import time

from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

import numpy as np
import ufl
from bench_common import (
    PARTS,
    Instrumented,
    dofs,
    machine_info,
    per_iteration,
    relative_difference,
    reset_problem,
    say,
    warm_up,
    write_results,
)
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

import clce_fem.solver as solver_mod
from clce_fem import ckernel
from clce_fem import geometry as geo
from clce_fem.arclength import assemble_clamped
from clce_fem.loading import Inflation, StepControl
from clce_fem.params import make_case
from clce_fem.solver import FibreProblem, SolverOptions


# --- the baseline ----------------------------------------------------------------------------
class NeoHookeanBaseline:
    """Near-incompressible neo-Hookean fibre on ``problem.W`` with the problem's tags, BCs,
    quadrature, follower pressure, tip load and solver: the forms are derived by UFL from
    ``Pi = int mu/2 (J^-2/3 tr C - 3) + p (J - 1) dX - P V(u) - f_tip . u_tip``.

    As the package: facet integrals at ``clce_fem.solver.FACET_DEGREE`` and the residual
    without BC lifting; ``before=True``: as the package was before those fixes (UFL's own
    facet degree, ``assemble_residual`` with lifting)."""

    def __init__(self, problem: FibreProblem, before: bool = False):
        pb = problem
        self.lift = before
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
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                         metadata={} if before else
                         {"quadrature_degree": solver_mod.FACET_DEGREE})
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
        snes.getLineSearch().setType(pb.snes.getLineSearch().getType())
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
            return
        # as the package: b = R(x), with x - g on the clamped rows (the lifting is zero)
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        assemble_clamped(b, self.residual, self.bcs, x0=x)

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


# --- the package before its applied fixes, rebuilt in this benchmark only ----------------------
@contextlib.contextmanager
def ufl_facet_degree():
    """While active, every ``ufl.Measure("ds", ...)`` loses its ``quadrature_degree``
    metadata, so UFL estimates the facet degree itself (22 for the load stiffness), as the
    package did before ``clce_fem.solver.FACET_DEGREE``."""
    original = ufl.Measure

    def measure(integral_type, *args, **kw):
        if integral_type == "ds" and kw.get("metadata"):
            kw["metadata"] = {k: v for k, v in kw["metadata"].items()
                              if k != "quadrature_degree"}
        return original(integral_type, *args, **kw)

    ufl.Measure = measure
    try:
        yield
    finally:
        ufl.Measure = original


class NoReuseProblem(FibreProblem):
    """The package's problem with only the directors reuse undone: the residual's cache
    ``_last_F`` is dropped before every material update, so the Jacobian's update minimises
    the directors again (as before the reuse). Same solution."""

    def update_material(self, tangent: bool = True) -> None:
        self._last_F = None
        super().update_material(tangent)


class NumpyKernelProblem(FibreProblem):
    """The package's problem with the NumPy reference kernel (material update and volumetric
    terms) instead of the compiled one (:mod:`clce_fem.ckernel`): the compiled kernel alone."""

    def update_material(self, tangent: bool = True) -> None:
        with ckernel.numpy_only():
            super().update_material(tangent)


class BeforeFixesProblem(NoReuseProblem):
    """The package's problem with its applied performance fixes undone (monkeypatched here):
    facet integrals at UFL's estimated degree, the residual by ``assemble_residual`` with the
    BC lifting (a Jacobian assembly over the clamp's cells at every residual), the penalty
    tangent ``kappa cof (x) cof`` computed although ``kappa = 0``, and the Jacobian's
    material update minimising the directors again (:class:`NoReuseProblem`), the NumPy
    material kernel instead of the compiled one (:class:`NumpyKernelProblem`). Same
    solution."""

    def __init__(self, *args, **kw):
        with ufl_facet_degree():
            super().__init__(*args, **kw)
        self._penalty = True

    def update_material(self, tangent: bool = True) -> None:
        with ckernel.numpy_only():
            super().update_material(tangent)

    def _residual(self, snes, x, b) -> None:  # the package's _residual before the fix
        self._al_pressure(snes)
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        self._update_guarded(tangent=False)
        fem_petsc.assemble_residual(snes, x, b, self.w, self.residual, self.jacobian, self.bcs)


# --- variants of the package, in this benchmark only ------------------------------------------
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


# --- part 1: LCE vs neo-Hookean per Newton iteration ------------------------------------------
SETUPS = {
    "package": "the package as it is",
    "before": "the package before its applied fixes (UFL's facet degree, residual with BC "
              "lifting, zero penalty tangent computed, directors minimised again in the "
              "Jacobian's update, NumPy material kernel), monkeypatched in the benchmark; the "
              "baseline likewise",
    "no_reuse": "the package with only the directors reuse undone (the Jacobian's update "
                "minimises the directors again), monkeypatched in the benchmark",
    "numpy_kernel": "the package with only the compiled material kernel undone (the NumPy "
                    "reference kernel), monkeypatched in the benchmark",
    "proposed": "the package with the proposal not applied yet (bt line search), in the "
                "benchmark only; the baseline with bt too",
}


def build_pair(case, fibre, label: str):
    """The LCE problem and its baseline of one setup."""
    if label == "before":
        lce = BeforeFixesProblem(case, fibre, SolverOptions())
        return lce, NeoHookeanBaseline(lce, before=True)
    if label == "no_reuse":
        lce = NoReuseProblem(case, fibre, SolverOptions())
        return lce, NeoHookeanBaseline(lce)
    if label == "numpy_kernel":
        lce = NumpyKernelProblem(case, fibre, SolverOptions())
        return lce, NeoHookeanBaseline(lce)
    if label == "proposed":
        lce = FibreProblem(case, fibre, SolverOptions())
        lce.snes.getLineSearch().setType("bt")
        return lce, NeoHookeanBaseline(lce)  # takes the LCE problem's line search
    lce = FibreProblem(case, fibre, SolverOptions())
    return lce, NeoHookeanBaseline(lce)


def _paired(a: list[dict], b: list[dict], keys) -> dict:
    """Median over repeats of the per-repeat ratios ``a[k] / b[k]``."""
    return {k: statistics.median(x[k] / y[k] for x, y in zip(a, b, strict=True) if y[k] > 0)
            for k in keys if any(y[k] > 0 for y in b)}


def run_ratio(case, fibre, pressures, repeat: int, variants: bool) -> dict:
    labels = (["package", "before", "no_reuse", "numpy_kernel"]
              + (["proposed"] if variants else []))
    probes = {}
    for label in labels:
        t0 = time.perf_counter()
        lce, base = build_pair(case, fibre, label)
        say(f"[{label}] problems built in {time.perf_counter() - t0:.1f} s; "
            f"{dofs(lce.W)} dofs, {lce.rule.num_points} quadrature points")
        for p in (lce, base):
            warm_up(p)
        probes[label, "lce"] = Instrumented(lce, "lce")
        probes[label, "neo_hookean"] = Instrumented(base, "nh")
    reps: dict = {key: [] for key in probes}
    order = list(probes)
    for rep in range(repeat):
        for key in (order if rep % 2 == 0 else order[::-1]):
            label, name = key
            reset_problem(probes[key].pb)
            recs = [probes[key].solve(P) for P in pressures]
            if not all(r["ok"] for r in recs):
                say(f"  [{label}] {name} did not converge: {[r['reason'] for r in recs]}")
            pit = per_iteration(recs)
            pit["steps"] = [{k: r[k] for k in ("pressure", "its", "ok")} for r in recs]
            reps[key].append(pit)
            say(f"  [{label}] rep {rep} {name:11s} its {pit['its']:3d}  per it: "
                + "  ".join(f"{k} {pit[k]:.3f}" for k in PARTS) + " s")
    results = {}
    split = ("assembly", "linear", "total", "assembly_residual", "assembly_jacobian")
    for label in labels:
        r_lce, r_nh = reps[label, "lce"], reps[label, "neo_hookean"]
        med = {n: {k: statistics.median(r[k] for r in rr) for k in rr[0] if k != "steps"}
               for n, rr in (("lce", r_lce), ("neo_hookean", r_nh))}
        ratios = _paired(r_lce, r_nh, split)
        frac = statistics.median(r["update"] / r["total"] for r in r_lce)
        results[label] = {
            "title": SETUPS[label], "dofs": dofs(probes[label, "lce"].pb.W),
            "quadrature_points": probes[label, "lce"].pb.rule.num_points,
            "cells": fibre.num_cells, "repeats": {"lce": r_lce, "neo_hookean": r_nh},
            "median": med, "ratio": ratios, "update_fraction": frac,
            "goal_ratio_met": ratios["total"] <= 1.5, "goal_update_met": frac <= 0.15,
            "its": {"lce": [r["its"] for r in r_lce], "neo_hookean": [r["its"] for r in r_nh]},
            "converged": all(s["ok"] for rr in (r_lce, r_nh) for r in rr for s in r["steps"]),
        }
        lce_pb = probes[label, "lce"].pb
        if label != "package":
            results[label]["state_diff_to_package"] = relative_difference(
                probes["package", "lce"].pb.w.x.array, lce_pb.w.x.array)
        results[label]["directors_reuse"] = {  # Jacobian updates of the LCE, all repeats
            k: sum(r[f"directors_{k}"] for r in r_lce) for k in ("reused", "minimised")}
        say(f"[{label}] per Newton iteration (median of {repeat}): LCE "
            f"{med['lce']['total']:.3f} s, neo-Hookean {med['neo_hookean']['total']:.3f} s; "
            f"paired ratio total {ratios['total']:.2f} (goal <= 1.5), assembly "
            f"{ratios['assembly']:.2f}, linear {ratios['linear']:.2f}; director update "
            f"{frac:.1%} of an LCE iteration (goal <= 15%); Jacobian updates with the "
            f"directors reused {results[label]['directors_reuse']['reused']}, minimised again "
            f"{results[label]['directors_reuse']['minimised']}"
            + (f"; final state vs package {results[label]['state_diff_to_package']:.1e}"
               if label != "package" else ""))
    # the applied fixes: before / package, paired per repeat, for both solvers
    keys = PARTS + ("assembly_residual", "assembly_jacobian", "update_stress", "update_tangent")
    results["fixes"] = {
        name: _paired(reps["before", name], reps["package", name], keys)
        for name in ("lce", "neo_hookean")}
    results["reuse"] = {  # the directors reuse alone: no_reuse / package
        name: _paired(reps["no_reuse", name], reps["package", name], keys)
        for name in ("lce", "neo_hookean")}
    results["kernel"] = {  # the compiled kernel alone: numpy_kernel / package
        name: _paired(reps["numpy_kernel", name], reps["package", name], keys)
        for name in ("lce", "neo_hookean")}
    if "proposed" in labels:  # the remaining proposal: package / proposed
        results["proposals"] = {
            name: _paired(reps["package", name], reps["proposed", name], keys)
            for name in ("lce", "neo_hookean")}
    fx = results["fixes"]["lce"]
    say(f"[fixes] before / package, LCE per Newton iteration: total {fx['total']:.2f}, "
        f"assembly {fx['assembly']:.2f} (residuals {fx['assembly_residual']:.2f}, Jacobian "
        f"{fx['assembly_jacobian']:.2f}), update with tangent {fx['update_tangent']:.2f}; "
        f"neo-Hookean total {results['fixes']['neo_hookean']['total']:.2f}")
    ru = results["reuse"]["lce"]
    say(f"[reuse] no_reuse / package, LCE per Newton iteration: total {ru['total']:.2f}, "
        f"update with tangent {ru['update_tangent']:.2f}, stress only {ru['update_stress']:.2f}")
    rk = results["kernel"]["lce"]
    say(f"[kernel] numpy_kernel / package, LCE per Newton iteration: total {rk['total']:.2f}, "
        f"update with tangent {rk['update_tangent']:.2f}, stress only {rk['update_stress']:.2f}")
    for p in probes.values():
        p.pb.snes.destroy()
    return results


def run_linesearch(case, fibre, pressures, repeat: int) -> dict:
    """The LCE load path with SNES line searches cp (the package's), bt and basic (full
    Newton step), interleaved: iterations, residual evaluations and time ratio to cp."""
    kinds = ("cp", "bt", "basic")
    probes = {}
    for kind in kinds:
        pb = FibreProblem(case, fibre, SolverOptions())
        pb.snes.getLineSearch().setType(kind)
        warm_up(pb)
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
    out = {"pressure": pressure, "converged": [bool(ok1), bool(ok2)], "its": [its1, its2],
           "relative_difference": relative_difference(pb.w.x.array[:nu], base.w.x.array[:nu],
                                                      pb.comm)}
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
                   frozen_max_it: int, alpha: float | None = None) -> dict:
    """(1) the package's own stepping (Inflation, secant predictor) with the consistent tangent;
    (2) the same levels up to ``frozen_pmax`` as plain steps from the previous converged state,
    consistent against frozen-director Jacobian. ``alpha``: the non-ideality instead of the
    paper's (a diagnosis: how much of the iteration count is the material's semi-softness)."""
    case = make_case(alignment, pmax=pmax, dp=dp, alpha=alpha)
    out = {"alignment": alignment, "mesh": mesh_level, "dp": dp, "alpha": case.material.alpha,
           "alpha_is_paper": alpha is None}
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
    say(f"{alignment} {mesh_level} alpha {case.material.alpha:g} package stepping: "
        f"{result.status}; levels "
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


REF_UPDATE = "update_material(tangent=True), directors reused (Newton's Jacobian)"
NO_REUSE_UPDATE = "update_material(tangent=True), directors minimised again (before)"


PENALTY_WITH = "solver: volumetric terms with a penalty tangent (kappa = 100 mu)"
PENALTY = "solver: penalty tangent (kappa = 0: skipped now)"


def run_update_costs(case, fibre, pressure: float, repeat: int) -> dict:
    """Where ``update_material`` spends its time, at a deformed state (after the step to
    ``pressure``): the tangent update as Newton calls it (after the residual's update at the
    same ``F``: the directors reused) and with the directors minimised again (the cache
    dropped: as before the reuse), the kernel alone with and without the known directors, its
    director minimisation alone, the solver-side volumetric terms (:func:`solver.volumetric`),
    and the penalty tangent ``kappa cof (x) cof`` alone, as the difference of the volumetric
    terms with and without it (the package skips it when ``kappa = 0``: this is the time that
    saves)."""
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

    p_eff = pb.rule.evaluate(pb.p)

    def vol():  # the package's volumetric terms (compiled when available)
        return solver_mod.volumetric(F, p_eff, None, True)

    def vol_penalty():  # the same with the penalty tangent kappa cof (x) cof
        return solver_mod.volumetric(F, p_eff, np.full(len(F), 100.0 * case.material.mu), True)

    def minimised_again():
        pb._last_F = None  # as before the reuse
        pb.update_material(tangent=True)

    n_min = isochoric_response(Ff, n0, case.material, n_prev=nprev, tangent=False).n
    tasks = {  # in this order: the stress-only update leaves the directors for the next one
        "update_material(tangent=False)": lambda: pb.update_material(tangent=False),
        REF_UPDATE: lambda: pb.update_material(tangent=True),
        NO_REUSE_UPDATE: minimised_again,
        "kernel isochoric_response, tangent": lambda: isochoric_response(
            Ff, n0, case.material, n_prev=nprev, tangent=True),
        "kernel isochoric_response, tangent, directors given": lambda: isochoric_response(
            Ff, n0, case.material, n_prev=nprev, tangent=True, directors=n_min),
        "kernel isochoric_response, stress only": lambda: isochoric_response(
            Ff, n0, case.material, n_prev=nprev, tangent=False),
        "director minimisation (material._directors)": lambda: _directors(
            Fb, n0, v, case.material, nprev),
        "solver: volumetric tangent p d2J/dF2": vol,
        PENALTY_WITH: vol_penalty,
    }
    times: dict[str, list] = {k: [] for k in tasks}
    for _ in range(repeat):
        for k, fn in tasks.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    ref = statistics.median(times[REF_UPDATE])
    out = {k: {"s": statistics.median(v), "of_tangent_update": statistics.median(v) / ref}
           for k, v in times.items()}
    # the penalty term alone: the volumetric terms with it minus without (paired per repeat)
    extra = statistics.median(a - b for a, b in zip(times[PENALTY_WITH],
                                                    times["solver: volumetric tangent p d2J/dF2"],
                                                    strict=True))
    out[PENALTY] = {"s": max(extra, 0.0), "of_tangent_update": max(extra, 0.0) / ref}
    out["points"], out["repeat"] = int(len(F)), repeat
    out["reuse_speedup"] = (statistics.median(times[NO_REUSE_UPDATE])
                            / statistics.median(times[REF_UPDATE]))
    say(f"update_material at {pressure:g} kPa ({len(F)} points, median of {repeat}):")
    for k, d in out.items():
        if isinstance(d, dict):
            say(f"  {k:66s} {d['s']:.3f} s  = {d['of_tangent_update']:.2f} x the reused one")
    say(f"  directors reused in the tangent update: {out['reuse_speedup']:.2f}x faster")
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
                    help="also time the proposal not in the package yet (the bt line search)")
    ap.add_argument("--check-baseline", action="store_true")
    ap.add_argument("--update-costs", action="store_true",
                    help="also split update_material into kernel, directors, volumetric terms")
    ap.add_argument("--update-repeat", type=int, default=11,
                    help="repeats of --update-costs (median)")
    ap.add_argument("--linesearch", action="store_true",
                    help="also compare the SNES line searches cp, bt, basic on the LCE path")
    ap.add_argument("--iter-alignments", default="circumferential")
    ap.add_argument("--iter-mesh", default="coarse")
    ap.add_argument("--iter-pmax", type=float, default=30.0)
    ap.add_argument("--iter-dp", type=float, default=10.0)
    ap.add_argument("--iter-alpha", default="",
                    help="comma list of non-ideality values alpha to run each alignment with "
                         "(a diagnosis; 'paper' or empty: the paper's)")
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
            out["update_costs"] = run_update_costs(case, fibre, pressures[0],
                                                   args.update_repeat)
        if args.linesearch:
            out["linesearch"] = run_linesearch(case, fibre, pressures, 1)
        if args.check_baseline:
            out["baseline_check"] = check_baseline({"alignment": args.alignment}, fibre,
                                                   pressures[0])
    if "iterations" in parts:
        alphas = [None if x in ("", "paper") else float(x)
                  for x in args.iter_alpha.split(",")]
        out["iterations"] = [run_iterations(a, args.iter_mesh, args.iter_pmax, args.iter_dp,
                                            args.frozen_pmax, args.frozen_max_it, alpha)
                             for a in args.iter_alignments.split(",") for alpha in alphas]
    write_results(out, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
