"""Timing of the reduced models' pressure sweeps (0-200 kPa in 10 kPa steps).

Each line: the best of ``--repeat`` runs (absolute, s), the number of constitutive evaluations,
and the ratio to a baseline measured in the same process on the same model: the neo-Hookean
tube (r = 1, alpha = 0) over the same pressures, so the ratio does not depend on the machine.
Targets: membrane < 0.5 s, thick wall < 3 s for a sweep.

    PYTHONPATH=. python -m benchmarks.bench_reduced [--repeat 3] [--model2]
"""

from __future__ import annotations

import argparse
import time

from clce_fem.model.presets import ALIGNMENTS
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.study import make_model
from validation.vlib import pointwise_case


def timed(case, kinematics: str, repeat: int) -> tuple[float, int, str]:
    """Best wall time (s) of a 0-200 kPa sweep, its evaluation count and a note."""
    levels = [0.0] + case.loading.pressures()
    best, evals, note = float("inf"), 0, ""
    for _ in range(repeat):
        model = make_model(case, kinematics)
        t0 = time.perf_counter()
        sweep = pressure_sweep(model, levels)
        dt = time.perf_counter() - t0
        if dt < best:
            best, evals = dt, model.n_evaluations
        note = (f"snap {sweep.jumps[0].p_critical:.1f} kPa" if sweep.jumps else "") + (
            f" balloons {sweep.ballooning['p_critical']:.1f} kPa" if sweep.ballooning else "")
    return best, evals, note


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--model2", action="store_true", help="also time Theory-2 (slow kernel)")
    args = ap.parse_args()
    models = (1, 2) if args.model2 else (1,)
    print(f"{'kinematics':10s} {'case':22s} {'time_s':>8s} {'evals':>6s} {'x baseline':>10s}")
    for kinematics in ("membrane", "thickwall"):
        base = pointwise_case("longitudinal", r=1.0, alpha=0.0, pmax=200.0)
        t_base, n_base, _ = timed(base, kinematics, args.repeat)
        print(f"{kinematics:10s} {'neo-Hookean baseline':22s} {t_base:8.3f} {n_base:6d} "
              f"{1.0:10.2f}")
        for model in models:
            for alignment in ALIGNMENTS:
                case = pointwise_case(alignment, model=model, pmax=200.0)
                t, n, note = timed(case, kinematics, 1 if model == 2 else args.repeat)
                print(f"{kinematics:10s} {alignment + f' model {model}':22s} {t:8.3f} {n:6d} "
                      f"{t / t_base:10.2f}  {note}")


if __name__ == "__main__":
    main()
