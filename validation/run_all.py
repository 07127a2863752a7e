"""Regenerate the validation material: the reduced-model comparison page and its figures, the
programming page (``v_programming.py``), the slow 3D validations of the test suite
(``pytest -m slow``), the validation scripts
(``v_*.py``, 3D against exact and reduced models, each caching its tables in
``validation/data/v_*.csv``) and the page ``validation/REPORT.md`` built from those tables.

    python -m validation.run_all            # everything (hours on a 2-core machine)
    python -m validation.run_all --reuse    # only REPORT.md (and figures) from cached tables
    python -m validation.run_all --quick    # coarse, few steps: minutes (the tests' version)
"""

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: The validation scripts of ``REPORT.md``, in the report's order.
VALIDATIONS = ("v_rivlin.py", "v_thickwall.py", "v_penalty.py", "v_membrane_limit.py",
               "v_discretisation.py", "v_parallel.py", "v_samples.py", "v_thin_walls.py",
               "v_landing.py")


def main() -> int:
    ap = argparse.ArgumentParser(description="regenerate the validation material")
    ap.add_argument("--quick", action="store_true", help="coarse meshes, few steps")
    ap.add_argument("--reuse", action="store_true",
                    help="no computation: rebuild REPORT.md from the cached tables")
    args = ap.parse_args()
    flags = [f for f, on in (("--quick", args.quick), ("--reuse", args.reuse)) if on]
    steps = [[sys.executable, str(HERE / "reduced_models.py")],
             [sys.executable, str(HERE / "gent.py")],  # validation/gent.md (the Gent energy)
             # validation/programming.md (the simulated programming; its 3D table is reused)
             [sys.executable, str(HERE / "v_programming.py")],
             [sys.executable, "-m", "pytest", "-q", "-m", "slow", str(HERE.parent / "tests")]]
    if args.quick or args.reuse:
        steps = []
    if not args.reuse:
        steps += [[sys.executable, str(HERE / script), *flags] for script in VALIDATIONS]
    steps.append([sys.executable, str(HERE / "report.py"), *(["--quick"] if args.quick
                                                             else [])])
    for cmd in steps:
        print("$", " ".join(cmd), flush=True)
        rc = subprocess.call(cmd, cwd=HERE.parent)
        if rc != 0:
            return rc
    return 0


if __name__ == "__main__":
    sys.exit(main())
