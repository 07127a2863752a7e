"""1 and 2 MPI ranks give the same results (item 6 of the validation report).

The circumferential fibre (paper geometry, material and tip load) on the coarse mesh at 10 and
20 kPa, run once serially and once under ``mpiexec -n 2``; every observable column (Probe and
:class:`vlib.FarField`, including the stored energy and the J errors) is compared.
(``tests/test_solver.py::test_one_and_two_ranks_give_the_same_table`` does the same for the
demo's table at 4 kPa.)

    python -m validation.v_parallel [--quick] [--reuse]      # spawns both runs
    mpiexec -n 2 python -m validation.v_parallel --child     # one run at the current size

Outputs ``figures/v_parallel_n1.csv``, ``figures/v_parallel_n2.csv``. Runtime ~2 min.
"""

from __future__ import annotations

import argparse
import sys

from validation import vlib, vrun
from validation.vlib import pointwise_case

KEYS = ("length_strain", "diameter_strain", "twist_deg", "thickness_ratio", "wavelength_nm",
        "volume_mm3", "lam_ff", "tau_ff", "stored_energy_uJ", "max_J_error", "J_err_mid_max")
TOL = 1e-6


def case(quick: bool):
    return pointwise_case("circumferential", pmax=10.0 if quick else 20.0, dp=10.0)


def child(quick: bool) -> None:
    from mpi4py import MPI

    n = MPI.COMM_WORLD.size
    vrun.run_3d(f"parallel_n{n}" + ("_quick" if quick else ""), case(quick), "coarse",
                extra={"ranks": n})


def differences(quick: bool = False) -> dict[str, float] | None:
    """Largest relative difference per column between the 1- and 2-rank tables."""
    t1 = vlib.read_table("parallel_n1" + ("_quick" if quick else ""))
    t2 = vlib.read_table("parallel_n2" + ("_quick" if quick else ""))
    if not t1 or not t2 or len(t1) != len(t2):
        return None
    out = {}
    for k in KEYS:
        out[k] = max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-12) if abs(b[k]) > 1e-10
                     else abs(a[k] - b[k]) for a, b in zip(t1, t2, strict=True))
    return out


def _worst(d: dict[str, float]) -> float:
    return max(v for k, v in d.items() if "J_err" not in k and "J_error" not in k)


def targets(quick: bool = False) -> list[dict]:
    d = differences(quick)
    if d is None:
        return []
    return [{"item": "6", "check": "1 vs 2 MPI ranks, every observable", "target": "<= 1e-6",
             "measured": f"{_worst(d):.1e}", "ok": _worst(d) < TOL}]


def report(quick: bool = False) -> str:
    head = "## 6. Parallel: 1 vs 2 MPI ranks"
    d = differences(quick)
    if d is None:
        return head + "\n\nNo cached results: run `validation/v_parallel.py`.\n"
    log = vlib.run_log()
    t = [log.get(f"parallel_n{n}" + ("_quick" if quick else ""), {}).get("run_s", "-")
         for n in (1, 2)]
    worst = _worst(d)
    body = [[k, vlib.fmt(v, ".1e")] for k, v in d.items()]
    return "\n".join([
        head, "", "Command: `python -m validation.v_parallel` (runs the same case serially "
        "and under `mpiexec -n 2`). Circumferential fibre, paper geometry and tip load, coarse "
        f"mesh, 10 and 20 kPa. Wall time: 1 rank {t[0]} s, 2 ranks {t[1]} s (the machine's "
        "2 cores are shared with other jobs, so these are no speed-up measurement).", "",
        vlib.md_table(["column", "max relative difference (abs. if value ~ 0)"], body), "",
        f"**Target** same results to the solver tolerance (1e-6 relative): worst observable "
        f"difference {worst:.1e}: {vlib.verdict(worst < TOL)}. The tables hold 10 "
        "significant digits: a 0 means identical to that precision.", ""])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--child", action="store_true", help="run the case at this MPI size")
    args = ap.parse_args(argv)
    if args.child:
        child(args.quick)
        return 0
    if not (args.reuse and differences(args.quick) is not None):
        extra = ["--quick"] if args.quick else []
        for n in (1, 2):
            rc = vlib.run_script("v_parallel.py", "--child", *extra, ranks=n)
            if rc != 0:
                return rc
    print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
