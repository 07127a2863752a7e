"""Cost of a Newton iteration of the 3D LCE solver against a plain neo-Hookean solve.

Two parts (``--part``):

* ``ratio``: the LCE fibre (model 1, ``Ns = 8``, :class:`~clce_fem.fem.fibre.FibreProblem`) and a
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
  (:class:`~clce_fem.solvers.inflation.Inflation`, secant predictor, no stability check, consistent
  tangent); then plain steps (tip load, then each level from the previous converged state)
  with the consistent tangent and with the frozen-director Jacobian (the kernel's
  ``relax=False``: the director-relaxation term left out of ``C``; same residual, so the same
  solution; a frozen step that fails is redone with the consistent tangent).
* ``--update-costs``, ``--linesearch`` (with ``ratio``): where ``update_material`` spends its
  time (including the tangent update with and without the reused directors, at the same
  state: the reuse alone); the LCE path with the SNES line searches cp / bt / basic.

    PYTHONPATH=. python -m benchmarks.bench_newton [--part ratio,iterations] [--mesh coarse]
        [--repeat 3] [--pressures 10] [--variants] [--json out.json]

The parts live in modules named after what they hold: :mod:`newton_baseline` (the neo-Hookean
baseline and its check), :mod:`newton_setups` (the set-ups compared), :mod:`newton_ratio` (the
ratio part and the line searches), :mod:`newton_update_costs` (``--update-costs``) and
:mod:`newton_iterations` (the iterations part); this script parses the command line and writes
the JSON.
"""

from __future__ import annotations

import argparse
import sys

from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

from benchmarks.bench_common import machine_info, say, write_results
from benchmarks.newton_baseline import NeoHookeanBaseline, check_baseline
from benchmarks.newton_iterations import run_iterations
from benchmarks.newton_ratio import run_linesearch, run_ratio
from benchmarks.newton_update_costs import run_update_costs
from clce_fem.fem import gmshmesh as geo
from validation.vlib import pointwise_case

#: ``NeoHookeanBaseline`` stays importable from here: the JIT child of ``bench_scaling.py``
#: imports it from this script (its import time is part of what that child measures).
__all__ = ["NeoHookeanBaseline", "main"]


def main(argv: list[str] | None = None) -> int:
    """Parse the command line, run the parts asked for, write the JSON."""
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
        case = pointwise_case(args.alignment, pmax=200.0)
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
