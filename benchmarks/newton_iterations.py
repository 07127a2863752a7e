"""Newton iterations per load step (``bench_newton.py --part iterations``): the package's own
load stepping, then plain steps with the consistent tangent and with the frozen-director
Jacobian (:class:`FrozenDirectorProblem`, in this benchmark only)."""

from __future__ import annotations

import functools
import time

import clce_fem.fem.fibre as solver_mod
from benchmarks.bench_common import say
from clce_fem.fem import gmshmesh as geo
from clce_fem.fem.fibre import FibreProblem, SolverOptions
from clce_fem.solvers.inflation import Inflation, StepControl
from validation.vlib import pointwise_case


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
    case = pointwise_case(alignment, pmax=pmax, dp=dp, alpha=alpha)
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
        levels = (pointwise_case(alignment, pmax=frozen_pmax, dp=dp).loading.pressures()
                  if frozen_pmax > 0 else [])
        for label, cls in (("consistent", FibreProblem), ("frozen", FrozenDirectorProblem)):
            pb = cls(case, fibre, SolverOptions(max_it=frozen_max_it))
            t0 = time.perf_counter()
            steps = manual_path(pb, levels)
            out[label] = {"max_it": frozen_max_it, "steps": steps,
                          "wall_s": time.perf_counter() - t0}
            say(f"{alignment} {mesh_level} plain steps, {label:10s} Jacobian: "
                + ", ".join(f"{s['pressure']:g} kPa {s['its']} its"
                            + ("" if s["ok"] else f" (FAILED {s['reason']}; consistent "
                               f"{s.get('recovered_its')})") for s in steps)
                + f"; {out[label]['wall_s']:.0f} s")
            pb.snes.destroy()
    return out
