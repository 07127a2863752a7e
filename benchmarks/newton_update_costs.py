"""Where ``update_material`` spends its time (``bench_newton.py --part ratio --update-costs``):
the tangent update with the residual's directors reused and minimised again, the kernel alone,
its director minimisation, the solver-side volumetric terms and the penalty tangent, at one
deformed state."""

from __future__ import annotations

import statistics
import time

from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

import numpy as np

import clce_fem.fem.fibre as solver_mod
from benchmarks.bench_common import say
from clce_fem.fem.fibre import FibreProblem

#: Result keys (``report_newton.py`` reads them): the tangent update as Newton's Jacobian
#: calls it, the same with the directors minimised again, the volumetric terms with a penalty
#: tangent, and that tangent alone.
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
    from clce_fem.model.energy import _directors
    from clce_fem.model.material import isochoric_response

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
