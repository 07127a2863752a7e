"""The 3D solver against the thick-wall semi-inverse model for the LCE (item 2 of the
validation report).

Each alignment (and both hands of the twisted fibre) as a **long tube** (``L0/Rout >= 20``: the
paper's length or ``20 Rout`` rounded up, :func:`vlib.long_length`), paper material (model 1,
``Ns = 8``), no tip load, inflated in 3D along the thick-wall model's pressure range up to its
first snap (polydomain: to 100 kPa, below its pressure maximum at 120 kPa; longitudinal: to 49,
snap at 49.0-49.2 without the tip load, the 3D pressure-controlled branch ends near 40 and the
arc length (``--snap arc-length``) goes on from there; circumferential: to 60,
pressure maximum at 69.6-69.8; twisted: to 52.8 kPa, the last thick-wall level before its
snap at 52.8-53.0; thick-wall values with the 3D solver's imperfection, 0.2 kPa steps,
:func:`first_limit`). Near such a limit point the pressure that reaches the 3D run's diameter
(:func:`pressure_at_diameter`) is compared as well.
At every level the mid- length outer radius ``b``, wall thickness ``t``, the far-field axial
stretch ``lam`` and twist density ``tau`` (two cross-sections, :class:`vlib.FarField`) are
compared with :func:`vrun.reduced_sweep` of :class:`clce_fem.reduced.thickwall.ThickWallModel` at
the same pressures. Target: relative error < 1% on the default mesh (for ``tau``: of the twist
density itself).

    python -m validation.v_thickwall [--quick] [--reuse] [--levels coarse,default]
                                     [--cases polydomain,longitudinal,...] [--pmax 40]
                                     [--snap arc-length] [--line-search cp]

``--levels`` takes any mesh level, curved ones too (``default-p2``); ``--pmax`` runs each
case's levels up to that pressure only (e.g. the fine mesh below the longitudinal tube's
twist onset).

Outputs ``data/v_thickwall_<case>_<level>.csv`` and ``figures/v_thickwall.png``. Runtime on
the coarse mesh 1-5 min per case (twisted slowest); default ~5x.
"""

from __future__ import annotations

import argparse
import sys

from clce_fem.fem.fibre import SolverOptions
from clce_fem.model.params import ParameterError
from clce_fem.model.presets import LINE_SEARCHES, SNAP_METHODS
from validation import vlib, vrun
from validation.thickwall_cases import (
    CASES,
    DEFAULT_LEVELS,
    compare,
    first_limit,
    long_case,
    pressure_at,
    pressure_at_diameter,
    quick_pressures,
    reference,
)
from validation.thickwall_report import report
from validation.thickwall_targets import targets

#: Item 2's names that the other scripts and the tests use, re-exported (the cases and their
#: comparison: :mod:`thickwall_cases`; the targets: :mod:`thickwall_targets`; the section and
#: its figure: :mod:`thickwall_report`).
__all__ = ["CASES", "compare", "first_limit", "long_case", "main", "pressure_at",
           "pressure_at_diameter", "quick_pressures", "reference", "report", "run", "targets"]


def run(cases: list[str], levels: list[str] | None, quick: bool, reuse: bool,
        line_search: str | None = None, snap: str | None = None,
        pmax: float | None = None) -> None:
    """The 3D runs; ``line_search``: the SNES line search instead of the default (recorded in
    each row's ``line_search`` column); ``snap``: how the end of a pressure-controlled branch is
    passed (:func:`vrun.run_3d`; None: the run stops there); ``pmax`` (kPa): only the case's
    levels up to it."""
    opts = SolverOptions(**({} if line_search is None else {"line_search": line_search}))
    for name in cases:
        pressures = quick_pressures(name) if quick else CASES[name][1]
        if pmax is not None:
            pressures = [p for p in pressures if p <= pmax]
            if not pressures:
                raise ParameterError(f"pmax = {pmax:g} kPa is out of range for {name}: allowed "
                                     f">= its first level, {CASES[name][1][0]:g} kPa")
        case = long_case(name, pressures)
        for level in (["coarse"] if quick else levels or DEFAULT_LEVELS[name]):
            vrun.run_3d(f"thickwall_{name}_{level}" + ("_quick" if quick else ""), case, level,
                        opts, reuse=reuse, snap=snap, stability=snap is not None,
                        extra={"level": level, "line_search": opts.line_search})


def main(argv: list[str] | None = None) -> int:
    """The command line: run the 3D tubes, then print the section."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--levels", default=None, help="comma list (default: per case)")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--line-search", default=None, choices=LINE_SEARCHES,
                    help="SNES line search of the 3D runs (default: the package's)")
    ap.add_argument("--snap", default=None, choices=SNAP_METHODS,
                    help="pass the end of a pressure-controlled branch this way, with the "
                         "stability of every state checked (default: the run stops there)")
    ap.add_argument("--pmax", type=float, default=None,
                    help="run each case's levels up to this pressure only (kPa)")
    args = ap.parse_args(argv)
    cases = ["circumferential"] if args.quick else args.cases.split(",")
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        ap.error(f"--cases {','.join(unknown)}: unknown; allowed {', '.join(CASES)}")
    low = [c for c in cases if args.pmax is not None and args.pmax < CASES[c][1][0]]
    if low:
        ap.error(f"--pmax {args.pmax:g} is out of range: allowed >= the first level of "
                 + ", ".join(f"{c} ({CASES[c][1][0]:g} kPa)" for c in low))
    run(cases, args.levels.split(",") if args.levels else None, args.quick, args.reuse,
        args.line_search, args.snap, args.pmax)
    if vlib.is_root():
        for name in cases:
            reference(name, args.quick)
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
