"""Write ``validation/REPORT.md`` from the cached tables of the validation scripts (issue 5).

Nothing is computed here except the reduced-model references (seconds) and the figures: every
section comes from the ``report()`` of its script, which reads ``figures/v_*.csv``. Missing
tables give a section that says which command produces them.

    python validation/report.py [--quick] [--output PATH]

The page goes beside the figures' folder (``validation/REPORT.md``), so its links
``figures/v_*.png`` resolve.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from datetime import UTC, datetime

import v_discretisation
import v_membrane_limit
import v_parallel
import v_rivlin
import v_samples
import v_thickwall
import vlib

#: Report sections in issue 5's order (item 4, conservation, is part of the Rivlin section).
SECTIONS = (v_rivlin, v_thickwall, v_membrane_limit, v_discretisation, v_parallel, v_samples)


def versions() -> str:
    """Versions of the software that produced the numbers."""
    import numpy
    import scipy

    parts = [f"Python {platform.python_version()}", f"NumPy {numpy.__version__}",
             f"SciPy {scipy.__version__}"]
    try:
        from mpi4py import MPI  # noqa: F401

        import dolfinx
        from petsc4py import PETSc

        parts += [f"DOLFINx {dolfinx.__version__}",
                  "PETSc " + ".".join(map(str, PETSc.Sys.getVersion()))]
    except ImportError:
        parts.append("DOLFINx not installed")
    return ", ".join(parts)


def runs_table() -> str:
    """Every cached 3D run: status, mesh, size, time, date and the command."""
    log = vlib.run_log()
    body = [[name, r.get("status", "")[:50], r.get("mesh", ""), r.get("cells", ""),
             r.get("dofs", ""), r.get("ranks", ""), r.get("newton_its", ""), r.get("run_s", ""),
             r.get("date", ""), f"`{r.get('command', '')}`"] for name, r in sorted(log.items())]
    return vlib.md_table(["run (figures/v_<run>.csv)", "status", "mesh", "cells", "dofs",
                          "ranks", "Newton its", "time (s)", "date", "command"], body)


def build(quick: bool = False) -> str:
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts = [
        "# Validation report (issue 5)" + (" - quick mode" if quick else ""), "",
        f"Generated {now} by `python validation/report.py{' --quick' if quick else ''}` "
        "(called by `python validation/run_all.py`, which also runs the computations; "
        "`--reuse` regenerates this page from the cached tables in `validation/figures/v_*.csv`"
        " without recomputing). Software: " + versions() + f". Machine: {os.cpu_count()} "
        "CPU cores, shared with other jobs while these runs were made, so wall times are "
        "indicative only. Units: mm, kPa, mN, uJ, deg, nm.", "",
        "Every section states the command that produced it, the measured errors and whether "
        "the issue's target is met; a missed target is marked **MISSED** with the reason.", ""]
    rows = []
    for mod in SECTIONS:
        try:
            rows += [[t["item"], t["check"], t["target"], t["measured"],
                      "-" if t["ok"] is None else vlib.verdict(t["ok"])]
                     for t in mod.targets(quick)]
        except Exception as err:  # a broken section must not hide the others
            rows.append(["?", mod.__name__, "-", f"failed: {type(err).__name__}: {err}", "-"])
    parts += ["## Targets at a glance", "",
              vlib.md_table(["item", "check", "target", "measured", "verdict"], rows), ""]
    for mod in SECTIONS:
        try:
            parts.append(mod.report(quick))
        except Exception as err:  # a broken section must not hide the others
            parts.append(f"## {mod.__name__}\n\nSection failed: `{type(err).__name__}: {err}`\n")
    parts += ["## All 3D runs", "", runs_table(), ""]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--output", default=None,
                    help="the page to write (default: REPORT.md beside the figures' folder)")
    args = ap.parse_args(argv)
    text = build(args.quick)
    from pathlib import Path

    from clce_fem.io import atomic_write

    path = Path(args.output) if args.output else vlib.FIG.parent / "REPORT.md"
    atomic_write(path, text)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
