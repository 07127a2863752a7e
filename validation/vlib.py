"""Shared helpers of the validation scripts: paths and command line, result caching
in ``validation/data/v_*.csv`` and a run log, and small helpers for errors, convergence
rates, figures and Markdown tables. The 3D runs and reduced-model sweeps are in :mod:`vrun`,
the far-field observables of a 3D state in :mod:`far_field` (:class:`FarField`, re-exported).

Every script in ``validation/`` (``v_*.py``) computes with :func:`vrun.run_3d` (or a reduced
model), caches its tables as ``data/v_<name>.csv`` and has a ``report()`` that turns the
cached tables into a Markdown section without computing anything; ``run_all.py`` collects them
into ``REPORT.md``. Units: mm, kPa, mN, uJ (= kPa mm^3), deg.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from validation.far_field import (
    FarField as FarField,  # re-exported: the reports cite `vlib.FarField`
)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
#: Where the tables and figures go: ``$CLCE_VALIDATION_FIGURES`` if set (the tests point it at
#: a temporary directory), else ``validation/figures``; a ``--quick`` run never writes there
#: (its coarse results would overwrite the real figures) but into a temporary folder.
_QUICK_DIR = Path(tempfile.gettempdir()) / "clce-validation-quick" / "figures"
FIG = Path(os.environ.get("CLCE_VALIDATION_FIGURES",
                          _QUICK_DIR if "--quick" in sys.argv else HERE / "figures"))
#: Shortest length over outer radius of a "long" tube (for the far-field checks).
LONG_RATIO: float = 20.0

if str(ROOT) not in sys.path:  # run from a checkout without an install: clce_fem importable
    sys.path.insert(0, str(ROOT))


def pointwise_case(alignment: str = "twisted", **kwargs):
    """:func:`clce_fem.make_case` with the paper's pointwise energy unless told: the sections
    measured before the relaxed energy became the default keep measuring what they measured
    (the relaxed energy's own sections say ``relaxation`` themselves)."""
    from clce_fem.model.params import make_case

    kwargs.setdefault("relaxation", "none")
    return make_case(alignment, **kwargs)


def cli(description: str, argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The options every validation script takes: ``--quick`` (coarse mesh, few steps: the
    test-suite version) and ``--reuse`` (use cached tables, only redraw and report)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--quick", action="store_true", help="coarse mesh and few steps only")
    ap.add_argument("--reuse", action="store_true",
                    help="reuse cached tables in validation/figures (no recomputation)")
    return ap.parse_args(argv)


def long_length(alignment: str, ratio: float = LONG_RATIO) -> float:
    """Length (mm) of the "long tube" version of a sample: the paper's length, or
    ``ratio * Rout`` rounded up to whole mm if that is longer."""
    from clce_fem.model import presets

    g = presets.GEOMETRY[presets.SAMPLES[alignment]["alignment"]]  # a sample's alignment
    return float(max(g["length"], math.ceil(ratio * g["rout"])))


# --- tables --------------------------------------------------------------------------------


#: The incompressibility target, max |J - 1| (item 4, conservation).
TARGET_J = 1e-3


def variant_name(base: str, quick: bool = False, degree: int = 2, bulk: float = 0.0) -> str:
    """``<base>[_u<degree>][_k<bulk>][_quick]``: the table of a run with solver options other
    than the package's defaults (P2-P1, no volumetric penalty), which carry no suffix."""
    return (base + ("" if degree == 2 else f"_u{degree}") + ("" if bulk == 0 else f"_k{bulk:g}")
            + ("_quick" if quick else ""))


def data_path(name: str = "") -> Path:
    """``validation/data/<name>``: the cached tables and records, beside :data:`FIG` (so that a
    test pointing :data:`FIG` at a temporary folder moves both); the folder is made if absent."""
    folder = FIG.parent / "data"
    folder.mkdir(parents=True, exist_ok=True)
    return folder / name


def table_path(name: str) -> Path:
    """``validation/data/v_<name>.csv``."""
    return data_path(f"v_{name}.csv")


def read_table(name: str) -> list[dict] | None:
    """Cached table ``v_<name>.csv`` as rows of floats/strings, or ``None`` if missing."""
    from clce_fem.output.tables import read_csv

    path = table_path(name)
    return read_csv(path) if path.exists() else None


def write_table(name: str, rows: list[dict]) -> Path:
    """Write rows to ``v_<name>.csv`` (atomic). Returns the path."""
    from clce_fem.output.tables import write_csv

    path = table_path(name)
    write_csv(path, rows, columns=_columns(rows))
    return path


def _columns(rows: list[dict]) -> list[str]:
    cols: list[str] = []
    for row in rows:
        cols += [k for k in row if k not in cols]
    return cols


def log_run(name: str, info: dict) -> None:
    """Record (replace) the run ``name`` in ``v_runs.csv``: status, mesh, time, date."""
    rows = []
    if table_path("runs").exists():
        with open(table_path("runs"), newline="") as fh:
            rows = [r for r in csv.DictReader(fh) if r["name"] != name]
    rows.append({"name": name, **{k: v for k, v in info.items()}})
    write_table("runs", rows)


def run_log() -> dict[str, dict]:
    """``v_runs.csv`` as ``name -> row`` (strings)."""
    if not table_path("runs").exists():
        return {}
    with open(table_path("runs"), newline="") as fh:
        return {r["name"]: r for r in csv.DictReader(fh)}


# --- numbers -------------------------------------------------------------------------------


def rel_err(value: float, ref: float) -> float:
    """``|value - ref| / |ref|``."""
    return abs(value - ref) / abs(ref)


def fit_rate(h: Sequence[float], err: Sequence[float]) -> float:
    """Least-squares slope of ``log err`` against ``log h`` (the convergence rate)."""
    h, err = np.asarray(h, float), np.asarray(err, float)
    ok = err > 0
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(h[ok]), np.log(err[ok]), 1)[0])


def work_integral(P: Sequence[float], V: Sequence[float]) -> tuple[float, float]:
    """``int P dV`` (uJ) along a path sampled at ``(P, V)`` (kPa, mm^3): trapezoid, and the
    cumulative-Simpson-like estimate from a monotone cubic (PCHIP) of ``P(V)``."""
    from scipy.interpolate import PchipInterpolator

    P, V = np.asarray(P, float), np.asarray(V, float)
    trap = float(np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(V)))
    order = np.argsort(V)
    cubic = float(PchipInterpolator(V[order], P[order]).integrate(V[0], V[-1]))
    return trap, cubic


# --- report helpers ------------------------------------------------------------------------


def md_table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A Markdown table; floats as given (format them before)."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def fmt(x: object, spec: str = ".3g") -> str:
    """Number formatting for tables (``-`` for missing/NaN)."""
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return "-" if x in (None, "") else str(x)
    return "-" if math.isnan(v) else format(v, spec)


def verdict(ok: bool) -> str:
    """``met`` / ``**MISSED**``."""
    return "met" if ok else "**MISSED**"


def target_lines(targets: Sequence[dict]) -> list[str]:
    """A section's closing lines: each target (``check``, ``target``, ``measured``, ``ok``) and
    its verdict."""
    lines: list[str] = []
    for t in targets:
        lines += [f"Target ({t['check']}): {t['target']}; measured {t['measured']}: "
                  f"{verdict(t['ok'])}.", ""]
    return lines


def figure_link(name: str, caption: str) -> str:
    """Markdown image of ``figures/v_<name>.png``."""
    return f"![{caption}](figures/v_{name}.png)\n\n*{caption}*"


def savefig(fig, name: str) -> Path:
    """Save a matplotlib figure as ``figures/v_<name>.png`` (atomic) and close it."""
    import matplotlib.pyplot as plt

    FIG.mkdir(parents=True, exist_ok=True)
    path = FIG / f"v_{name}.png"
    tmp = path.with_name(f"{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path


def pyplot():
    """matplotlib.pyplot with the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def is_root() -> bool:
    """Rank 0 (or no MPI)."""
    try:
        from mpi4py import MPI
    except ImportError:
        return True
    return MPI.COMM_WORLD.rank == 0


def run_script(script: str, *args: str, ranks: int = 1) -> int:
    """Run ``validation/<script>`` in a fresh interpreter (optionally under mpiexec)."""
    cmd = [sys.executable, str(HERE / script), *args]
    if ranks > 1:
        mpiexec = Path(sys.executable).parent / "mpiexec"
        cmd = [str(mpiexec) if mpiexec.exists() else "mpiexec", "-n", str(ranks), *cmd]
    print("$", " ".join(cmd), flush=True)
    return subprocess.call(cmd, cwd=ROOT)
