"""The relaxed (laminate) energy against the pointwise one, in one process.

    python -m benchmarks.bench_relaxation [--mesh LEVEL] [--samples a,b] [--out FILE]

Two measurements, each with both energies one after the other in this process, so that their
ratios hold on a shared machine:

* **The local solver's cost per Newton iteration**: the twisted sample (axisymmetric, the given
  meridian level) brought by pressure steps to 50 kPa, where part of its wall is laminated;
  there, the material update of a residual (``tangent=False``) and of a Jacobian
  (``tangent=True``) repeated :data:`REPEATS` times, interleaved, median per energy.
* **The whole programmes**: the paper's four samples, axisymmetric, to the end of their
  programmes: status, jumps, states, Newton iterations (per state) and wall time.

Results in ``benchmarks/data/relaxation.json`` (rendered into RESULTS.md by run_all.py).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ("polydomain", "longitudinal", "circumferential", "twisted18")
ENERGIES = ("none", "laminate")
REPEATS = 5


def update_costs(mesh: str) -> dict:
    """Per energy: the material update's median time at the twisted sample's 50 kPa state."""
    from clce_fem import make_case
    from clce_fem.solvers.runner import build_problem

    problems = {}
    for relaxation in ENERGIES:
        pb = build_problem(make_case("twisted18", relaxation=relaxation), "axisymmetric", mesh)
        for P in (10.0, 20.0, 30.0, 40.0, 45.0, 50.0):
            ok, _, reason = pb.solve(P)
            if not ok:
                raise RuntimeError(f"{relaxation}: no equilibrium at {P} kPa ({reason})")
            pb.commit()
        problems[relaxation] = pb
    times = {(e, t): [] for e in ENERGIES for t in (False, True)}
    for _ in range(REPEATS):
        for e in ENERGIES:
            for tangent in (False, True):
                problems[e]._last_F = None  # a new state: every local problem solved again
                problems[e].restart_internal()
                t0 = time.perf_counter()
                problems[e].update_material(tangent=tangent)
                times[(e, tangent)].append(time.perf_counter() - t0)
    lam = problems["laminate"].laminate
    out = {"points": int(problems["none"].in_fibre.sum()),
           "laminated": int(lam.active[problems["laminate"].in_fibre].sum())}
    for e in ENERGIES:
        out[e] = {"residual_s": statistics.median(times[(e, False)]),
                  "jacobian_s": statistics.median(times[(e, True)])}
    return out


def programme(sample: str, relaxation: str, mesh: str) -> dict:
    """One whole programme: what it found and what it cost."""
    from clce_fem import inflate, make_case

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = inflate(make_case(sample, relaxation=relaxation), "axisymmetric", mesh,
                      Path(tmp) / "run", progress=None)
        wall = time.perf_counter() - t0
    its = int(sum(r["newton_its"] for r in run.rows))
    return {"status": run.status, "last_kPa": round(run.rows[-1]["pressure_kPa"], 3),
            "states": len(run.rows), "newton_its": its,
            "its_per_state": round(its / len(run.rows), 2),
            "jumps": [round(j["pressure_kPa"], 2) for j in run.jumps if j.get("snap", True)],
            "wall_s": round(wall, 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default="fine", help="the axisymmetric meridian level")
    ap.add_argument("--samples", default=",".join(SAMPLES))
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "data" / "relaxation.json"))
    args = ap.parse_args(argv)
    from clce_fem import make_case
    from clce_fem.solvers.runner import build_problem

    build_problem(make_case("twisted"), "axisymmetric", "coarse")  # JIT before the clocks
    result = {"mesh": args.mesh, "command": "python -m benchmarks.bench_relaxation --mesh "
              f"{args.mesh}", "updates": update_costs(args.mesh), "programmes": {}}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    for sample in args.samples.split(","):
        result["programmes"][sample] = {e: programme(sample, e, args.mesh) for e in ENERGIES}
        print(sample, result["programmes"][sample], flush=True)
        Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
