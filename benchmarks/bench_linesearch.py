"""The SNES line search along whole load paths: cp (the reference) against bt and basic.

The ``cp`` (critical point) line search minimises the energy along each Newton step and costs
two residual evaluations per iteration; ``bt`` backtracks on the residual norm and costs one
unless it has to cut; ``basic`` takes the full step. Each residual evaluation runs the local
director update, so a line search that evaluates fewer residuals makes an LCE iteration cheaper
(section 1 of RESULTS.md, *proposed*). Whether it also keeps Newton's iteration count and the
load stepping's robustness is a property of the whole path, which is measured here: the
package's own driver (:class:`~clce_fem.solvers.inflation.Inflation`: secant predictor, adaptive
steps, no stability check) to ``--pmax`` in ``--dp`` levels, one fibre per alignment, each line
search in turn in one process on the same mesh.

Printed per line search: the driver's status, Newton iterations (total, and per converged
SNES solve: max and mean), SNES solves and how many failed (each failure is a step cut),
residual evaluations, and the wall time as a ratio to cp's (the runs are sequential, so a
change of the machine's load between them enters the ratio; the counts do not depend on it).
The final states are compared (length, diameter strain, twist), so a faster path that lands
elsewhere is seen.

    python -m benchmarks.bench_linesearch [--alignments circumferential,twisted] [--mesh coarse]
        [--pmax 40] [--dp 10] [--json out.json]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from benchmarks.bench_common import machine_info, say, write_results
from clce_fem.fem import gmshmesh as geo
from clce_fem.fem.fibre import FibreProblem, SolverOptions
from clce_fem.model.presets import DEFAULT_PREDICTOR, LINE_SEARCHES
from clce_fem.solvers.inflation import Inflation, StepControl
from validation.vlib import pointwise_case

OBSERVED = ("length_strain", "diameter_strain", "twist_deg")


def run_path(alignment: str, fibre, pmax: float, dp: float, kind: str) -> dict:
    """One load path with ``kind`` = a line search, or ``line search/predictor`` (e.g.
    ``basic/tangent``; the predictor of :class:`~clce_fem.solvers.inflation.StepControl`, default
    :data:`~clce_fem.model.presets.DEFAULT_PREDICTOR`), either with ``+guard`` for the inversion
    guard (``SolverOptions(guard_steps=True)``): counts, wall time and the final state."""
    case = pointwise_case(alignment, pmax=pmax, dp=dp)
    kind, guard = kind.removesuffix("+guard"), kind.endswith("+guard")
    line_search, _, predictor = kind.partition("/")
    pb = FibreProblem(case, fibre, SolverOptions(line_search=line_search, guard_steps=guard))
    solves: list[dict] = []
    counts = {"residuals": 0}
    solve, update = pb.solve, pb.update_material

    def logged(pressure):
        res = solve(pressure)
        solves.append({"pressure": float(pressure), "ok": bool(res[0]), "its": int(res[1])})
        return res

    def counted(tangent: bool = True):
        counts["residuals"] += not tangent
        return update(tangent)

    pb.solve, pb.update_material = logged, counted
    t0 = time.perf_counter()
    control = StepControl(stability=False, predictor=predictor or DEFAULT_PREDICTOR)
    result = Inflation(pb, None, control, progress=None).run()
    wall = time.perf_counter() - t0
    halved = sum(h > 0 for h in pb.guard.halvings) if pb.guard is not None else 0
    pb.snes.destroy()
    ok = [s["its"] for s in solves if s["ok"]]
    last = result.rows[-1] if result.rows else {k: math.nan for k in ("pressure_kPa", *OBSERVED)}
    return {"status": result.status, "wall_s": wall, "newton_its": sum(s["its"] for s in solves),
            "solves": len(solves), "failed": sum(not s["ok"] for s in solves),
            "max_its": max(ok, default=0), "mean_its": sum(ok) / max(len(ok), 1),
            "residuals": counts["residuals"], "halved_updates": halved,
            "last_pressure": last["pressure_kPa"],
            "final": {k: last[k] for k in OBSERVED}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--alignments", default="circumferential,twisted")
    ap.add_argument("--mesh", default="coarse")
    ap.add_argument("--pmax", type=float, default=40.0)
    ap.add_argument("--dp", type=float, default=10.0)
    ap.add_argument("--kinds", default="cp,bt,basic",
                    help=f"line searches, the first the reference (of {', '.join(LINE_SEARCHES)}"
                         "), each optionally with a predictor (basic/tangent) and the "
                         "inversion guard (basic+guard)")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    out = {"machine": machine_info(), "command": " ".join([sys.executable] + sys.argv),
           "paths": {}}
    say(f"machine: {out['machine']}")
    kinds = args.kinds.split(",")
    for alignment in args.alignments.split(","):
        fibre = geo.build_mesh(pointwise_case(alignment).geometry, args.mesh)
        runs = {kind: run_path(alignment, fibre, args.pmax, args.dp, kind) for kind in kinds}
        out["paths"][alignment] = runs
        ref = runs[kinds[0]]
        say(f"{alignment}, mesh {args.mesh}, 0 -> {args.pmax:g} kPa in {args.dp:g} kPa levels:")
        for kind, r in runs.items():
            diff = max(abs(r["final"][k] - ref["final"][k]) for k in OBSERVED)
            say(f"  {kind:13s}: {r['newton_its']:3d} Newton its in {r['solves']:2d} SNES solves "
                f"({r['failed']} failed; per converged solve max {r['max_its']}, mean "
                f"{r['mean_its']:.1f}), {r['residuals']:3d} residuals, time / {kinds[0]} "
                f"{r['wall_s'] / ref['wall_s']:.2f}; reached {r['last_pressure']:g} kPa "
                f"({r['status']}); final state - {kinds[0]}'s: {diff:.1e}"
                + (f"; {r['halved_updates']} updates halved" if kind.endswith("+guard")
                   else ""))
    write_results(out, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
