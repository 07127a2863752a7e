"""Landing past a snap: the path followed in volume against the damped flow, in one process.

    python -m benchmarks.bench_landing [--cases a,b] [--mesh LEVEL] [--out FILE]

Per case (the paper's four samples with their tip load, and the neo-Hookean Gent tube of
``validation/gent.md`` at ``Jm`` 30, no tip load, to 250 kPa), the axisymmetric whole programme
twice, one after the other in this process: ``snap="path"`` (the default: the equilibrium path
in volume to the landing state, the flow where it cannot be followed) and ``snap="relax"`` (the
damped flow at once). Per landing: the method that found it, its Newton iterations and its
wall time (from the branch's end to the landing state, from the rows' clocks); per run: its
status, jumps, total Newton iterations and wall time. Both are timed in the same process, so
their ratio holds on a shared machine. Results in ``benchmarks/data/landing.json`` (rendered
into RESULTS.md by run_all.py).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The cases: a name -> (alignment, make_case overrides).
CASES: dict[str, tuple[str, dict]] = {
    "polydomain": ("polydomain", {}),
    "longitudinal": ("longitudinal", {}),
    "circumferential": ("circumferential", {}),
    "twisted": ("twisted", {}),
    "gent30": ("longitudinal", {"r": 1.0, "alpha": 0.0, "mu": 350.0, "energy": "gent",
                                "jm": 30.0, "tip_load": False, "pmax": 250.0}),
}
METHODS = ("path", "relax")


def landings(rows: list[dict], jumps: list[dict]) -> list[dict]:
    """Per jump: its pressure, method, Newton iterations and wall time from the branch's end
    (the last row at or below the jump's pressure before its landing row) to the landing."""
    out = []
    times = [r["wall_time_s"] for r in rows]
    for j in jumps:
        to = next((k for k, r in enumerate(rows) if r is j["to"] or r == j["to"]), None)
        start = next((k for k, r in enumerate(rows) if r == j["from"]), None)
        if to is not None and start is not None:
            # the branch's end: the last pressure step's row before the path or the flow
            while start > 0 and rows[start].get("path") not in ("pressure", None):
                start -= 1
        out.append({"pressure_kPa": round(j["pressure_kPa"], 3),
                    "to_pressure_kPa": round(j["to_pressure_kPa"], 3),
                    "method": j.get("method", j.get("via")),
                    "newton_its": j.get("newton_its"),
                    "residual_mN": j.get("residual_mN"),
                    "wall_s": (round(times[to] - times[start], 2)
                               if to is not None and start is not None else None)})
    return out


def run_case(name: str, mesh: str) -> dict:
    from clce_fem import inflate
    from clce_fem.solvers.control import StepControl
    from validation.vlib import pointwise_case

    alignment, over = CASES[name]
    case = pointwise_case(alignment, **over)
    out = {}
    for method in METHODS:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run = inflate(case, "axisymmetric", mesh, Path(tmp) / "run", progress=None,
                          control=StepControl(snap=method))
            wall = time.perf_counter() - t0
        out[method] = {
            "status": run.status, "stop_reason": run.stop_reason,
            "last_kPa": round(run.rows[-1]["pressure_kPa"], 3), "states": len(run.rows),
            "newton_its": int(sum(r["newton_its"] for r in run.rows)),
            "wall_s": round(wall, 2), "jumps": landings(run.rows, run.jumps)}
        print(f"{name:16s} {method:5s} {run.status[:40]:40s} {wall:7.1f} s "
              f"{len(run.jumps)} jumps", flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--mesh", default="default", help="the axisymmetric mesh level")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "data" / "landing.json"))
    args = ap.parse_args(argv)
    from clce_fem.solvers.runner import build_problem
    from validation.vlib import pointwise_case

    build_problem(pointwise_case("twisted"), "axisymmetric", "coarse")  # JIT before the clocks
    result = {"mesh": args.mesh, "command": "python -m benchmarks.bench_landing --mesh "
              f"{args.mesh}", "cases": {}}
    for name in args.cases.split(","):
        result["cases"][name] = run_case(name, args.mesh)
        Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
