"""The 3D solver against Rivlin's exact solution, and conservation (items 1 and 4 of the
validation report).

A long closed neo-Hookean tube (``r = 1``, ``alpha = 0``; the longitudinal sample's cross-section
``Rin = 0.5``, ``Rout = 0.85`` mm and length 18 mm, ``L0/Rout = 21``; ``mu = 350`` kPa; no tip
load) is inflated in 3D up to 95% of the pressure maximum (limit point) of the exact solution
:mod:`clce_fem.reduced.rivlin`, on the mesh levels coarse, default, fine and one finer level, each
also with curved (quadratic) geometry (``coarse-p2``, ...: ``--levels`` selects). At every
pressure the mid-length outer radius ``b``, the far-field axial stretch ``lam`` (two
cross-sections, :class:`vlib.FarField`) and the wall thickness ``b - a`` are compared with the
exact values; the error at fixed pressure against the through-wall element size ``h = wall /
n_wall`` gives the convergence rate (``n_circ`` and the axial size are refined with it). Near
the limit point the state is ill-conditioned in ``P`` (``da/dP -> inf``), so the table also has
the *pressure residual* ``P_exact(a_3D, lam_3D)/P - 1``, which stays well-conditioned.

Conservation (item 4): ``max |J - 1|`` at the quadrature points (everywhere, and in the middle
third of the tube), and the work of the pressure ``int P dV`` along the path against the stored
energy ``int W dX`` (fibre + plug) of the final state.

    python -m validation.v_rivlin [--quick] [--reuse] [--levels coarse,default,fine,finer]
    python -m validation.v_rivlin --levels coarse-p2,default-p2,fine-p2

Outputs: ``data/v_rivlin_<level>.csv`` (one row per pressure), ``figures/v_rivlin.png``,
``figures/v_rivlin_convergence.png``. Runtime (2-core machine, shared): coarse ~1 min, default
~15 min, fine (4 pressures) ~25 min, finer (0.5 P_max only) ~30 min.
"""

from __future__ import annotations

import sys

from clce_fem.fem.numerics import DEGREES
from validation import vlib, vrun
from validation.rivlin_report import report
from validation.rivlin_targets import targets
from validation.rivlin_tube import (
    DP_FRACTION,
    LEVEL_NAMES,
    PMAX_FRACTION,
    QUANTITIES,
    base_level,
    compare,
    exact_tube,
    exact_work_check,
    load,
    sizes_of,
    table_name,
    tube_case,
    work_check,
)

#: Items 1 and 4's names that the other scripts and the tests use, re-exported (the tube and
#: its comparison: :mod:`rivlin_tube`; the figures: :mod:`rivlin_figures`; the targets:
#: :mod:`rivlin_targets`; the section: :mod:`rivlin_report`).
__all__ = ["LEVEL_NAMES", "QUANTITIES", "compare", "exact_tube", "exact_work_check", "load",
           "main", "report", "run", "table_name", "targets", "tube_case", "work_check"]


def run(levels: list[str], quick: bool, reuse: bool, degree: int = 2, bulk: float = 0.0
        ) -> None:
    """Run (or with ``reuse`` load) each level; ``degree``: the displacement's (P3-P2 for 3);
    ``bulk``: the volumetric penalty ``kappa / mu`` (``SolverOptions.bulk_ratio``)."""
    from clce_fem.fem.fibre import SolverOptions

    tube = exact_tube()
    _, p_lim = tube.limit_point()
    for level in levels:
        dpf, pmf = ((0.25, 0.5) if quick else (DP_FRACTION[base_level(level)],
                                                PMAX_FRACTION[base_level(level)]))
        case = tube_case(pmf * p_lim, dpf * p_lim)
        sizes = sizes_of(level)
        h = case.geometry.wall / sizes.n_wall
        vrun.run_3d(table_name(level, quick, degree, bulk), case, sizes,
                    SolverOptions(degree=degree, bulk_ratio=bulk), reuse=reuse,
                    extra={"h_mm": h, "level": level, "degree": degree, "bulk_ratio": bulk})


def main(argv: list[str] | None = None) -> int:
    """The command line: run the levels, then print the section."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--levels", default="coarse,default,fine,finer")
    ap.add_argument("--degree", type=int, default=2, choices=DEGREES,
                    help="displacement degree: 2 (P2-P1, the package's) or 3 (P3-P2)")
    ap.add_argument("--bulk-ratio", type=float, default=0.0,
                    help="volumetric penalty kappa/mu on top of the multiplier (default 0)")
    args = ap.parse_args(argv)
    levels = ["coarse"] if args.quick else args.levels.split(",")
    run(levels, args.quick, args.reuse, args.degree, args.bulk_ratio)
    if vlib.is_root():
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
