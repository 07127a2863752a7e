"""Shared machinery of the validation scripts (issue 5): one 3D run with its far-field
observables and stored energy, result caching in ``validation/figures/v_*.csv``, a run log,
and small helpers for errors, convergence rates, figures and Markdown tables.

Every script in ``validation/`` (``v_*.py``) computes with :func:`run_3d` (or a reduced model),
caches its tables as ``figures/v_<name>.csv`` and has a ``report()`` that turns the cached
tables into a Markdown section without computing anything; ``run_all.py`` collects them into
``REPORT.md``. Units: mm, kPa, mN, uJ (= kPa mm^3), deg.

Far-field observables (added to the :class:`clce_fem.measure.Probe` columns): the tip-based
``length_strain`` includes the clamp and the cap, so the axial stretch ``lam_ff`` and the twist
density ``tau_ff`` (rad/mm, per reference length; ``twist_ff_deg = -deg(tau_ff L0)`` has the
sign convention of ``twist_deg``) are read from the mean axial displacement and the mean
rotation of two cross-sections at ``Z = L0/2 -+ L0/6``, which is what the thick-wall model's
``z = lam Z``, ``theta = Theta + tau Z`` describe. The mid-length radii come from the Probe
(``diameter_strain``, ``inner_diameter_strain``, ``thickness_ratio``).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
#: Where the tables and figures go: ``$CLCE_VALIDATION_FIGURES`` if set (the tests point it at
#: a temporary directory), else ``validation/figures``; a ``--quick`` run never writes there
#: (its coarse results would overwrite the real figures) but into a temporary folder.
_QUICK_DIR = Path(tempfile.gettempdir()) / "clce-validation-quick" / "figures"
FIG = Path(os.environ.get("CLCE_VALIDATION_FIGURES",
                          _QUICK_DIR if "--quick" in sys.argv else HERE / "figures"))
#: Far-field sections at ``L0/2 -+ SECTION_OFFSET * L0``.
SECTION_OFFSET: float = 1.0 / 6.0
#: Shortest length over outer radius of a "long" tube (issue 5: far-field checks).
LONG_RATIO: float = 20.0

if str(ROOT) not in sys.path:  # run from a checkout without an install: clce_fem importable
    sys.path.insert(0, str(ROOT))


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
    from clce_fem import presets

    g = presets.GEOMETRY[alignment]
    return float(max(g["length"], math.ceil(ratio * g["rout"])))


# --- tables --------------------------------------------------------------------------------


#: Issue 5's incompressibility target, max |J - 1| (item 4).
TARGET_J = 1e-3


def variant_name(base: str, quick: bool = False, degree: int = 2, bulk: float = 0.0) -> str:
    """``<base>[_u<degree>][_k<bulk>][_quick]``: the table of a run with solver options other
    than the package's defaults (P2-P1, no volumetric penalty), which carry no suffix."""
    return (base + ("" if degree == 2 else f"_u{degree}") + ("" if bulk == 0 else f"_k{bulk:g}")
            + ("_quick" if quick else ""))


def table_path(name: str) -> Path:
    """``validation/figures/v_<name>.csv``."""
    return FIG / f"v_{name}.csv"


def read_table(name: str) -> list[dict] | None:
    """Cached table ``v_<name>.csv`` as rows of floats/strings, or ``None`` if missing."""
    from clce_fem.io import read_csv

    path = table_path(name)
    return read_csv(path) if path.exists() else None


def write_table(name: str, rows: list[dict]) -> Path:
    """Write rows to ``v_<name>.csv`` (atomic). Returns the path."""
    from clce_fem.io import write_csv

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


# --- 3D runs -------------------------------------------------------------------------------


def _rotation(X: np.ndarray, x: np.ndarray, ref: np.ndarray | float) -> np.ndarray:
    """Rotation about +z (rad) of reference points ``X`` to ``x`` (N, 3) minus ``ref`` (rad),
    in (-pi, pi]: ``x`` is turned back by ``ref`` before the angle is taken."""
    c, s = np.cos(ref), np.sin(ref)
    x0, x1 = c * x[:, 0] + s * x[:, 1], -s * x[:, 0] + c * x[:, 1]
    return np.arctan2(X[:, 0] * x1 - X[:, 1] * x0, X[:, 0] * x0 + X[:, 1] * x1)


class FarField:
    """Far-field axial stretch and twist density of a :class:`~clce_fem.solver.FibreProblem`
    from two cross-sections, and the stored elastic energy (uJ) by the solver's own
    quadrature rule. MPI-safe (owned dofs, then allreduce)."""

    def __init__(self, problem, offset: float = SECTION_OFFSET) -> None:
        from dolfinx import fem

        self.problem = problem
        g = problem.case.geometry
        V = problem.V
        n_own = V.dofmap.index_map.size_local
        X = V.tabulate_dof_coordinates()[:n_own]
        self.X = X
        comm = problem.comm
        self.sections = []
        for target in (0.5 * g.length * (1 - 2 * offset), 0.5 * g.length * (1 + 2 * offset)):
            z_local = X[np.argmin(np.abs(X[:, 2] - target)), 2] if n_own else math.inf
            cand = comm.allgather(float(z_local))
            z = min(cand, key=lambda v: abs(v - target))
            self.sections.append((z, np.flatnonzero(np.abs(X[:, 2] - z) < 1e-9 * g.length)))
        self._phi = [0.0, 0.0]  # last rotation of each section (rad): the unwrapping reference
        self.u = fem.Function(V)
        self.energy_density = fem.Function(problem.rule.space(()))
        import ufl

        dx = ufl.Measure("dx", domain=problem.fibre.mesh,
                         metadata=problem.rule.measure_metadata)
        self._energy_form = fem.form(self.energy_density * dx)
        Xq = problem.rule.evaluate(ufl.SpatialCoordinate(problem.fibre.mesh))
        self.mid_points = problem.in_fibre & (np.abs(Xq[:, 2] - 0.5 * g.length)
                                              < offset * g.length)
        self.energy_offset = 0.0
        self.energy_offset = self.stored_energy()  # W(I) = 3 mu/2 is not zero: reference

    def _section(self, k: int) -> tuple[float, float]:
        """Mean axial displacement (mm) and rho^2-weighted mean rotation (rad, unwrapped) of
        section ``k``. The rotation is measured relative to the section's last one (as
        :class:`clce_fem.measure.Probe` does for the tip), so it has no branch cut at +-180 deg
        as long as a section turns by less than that between two calls."""
        from mpi4py import MPI

        idx = self.sections[k][1]
        X = self.X[idx]
        u = self.u.x.array.reshape(-1, 3)[idx]
        x = X + u
        rho2 = X[:, 0] ** 2 + X[:, 1] ** 2
        local = np.array([u[:, 2].sum(), len(idx), (rho2 * _rotation(X, x, self._phi[k])).sum(),
                          rho2.sum()])
        tot = self.problem.comm.allreduce(local, op=MPI.SUM)
        self._phi[k] += float(tot[2] / tot[3])
        return float(tot[0] / tot[1]), self._phi[k]

    def stored_energy(self) -> float:
        """``int Wbar(J^(-1/3) F) dX`` over fibre and plug (uJ) at the current state, with the
        converged directors as the start of the director minimisation."""
        from mpi4py import MPI

        from dolfinx import fem

        from clce_fem.material import isochoric_response
        from clce_fem.quadrature import assign

        p = self.problem
        F = p.rule.evaluate(p.F)
        W = np.zeros(len(F))
        for mask, mat in ((p.in_fibre, p.case.material), (p.in_cap, p.cap_material)):
            if not np.any(mask):
                continue
            lce = mat is p.case.material
            res = isochoric_response(F[mask], p.n0[mask] if lce else p.n0[mask][:, :1], mat,
                                     n_prev=p.directors_converged[mask] if lce else None,
                                     tangent=False)
            W[mask] = res.W
        assign(self.energy_density, W)
        return p.comm.allreduce(fem.assemble_scalar(self._energy_form), op=MPI.SUM)

    def volume_error_mid(self) -> tuple[float, float]:
        """``max |J - 1|`` and its RMS over the quadrature points of the middle third of the
        fibre (away from the clamp edge and the bonded plug, where the maximum sits)."""
        from mpi4py import MPI

        from clce_fem.quadrature import read

        dJ = read(self.problem.volume_change, ())[self.mid_points]
        comm = self.problem.comm
        mx = comm.allreduce(float(np.abs(dJ).max()) if dJ.size else 0.0, op=MPI.MAX)
        s = comm.allreduce(np.array([float((dJ**2).sum()), dJ.size]), op=MPI.SUM)
        return mx, float(math.sqrt(s[0] / max(s[1], 1)))

    def profile(self) -> list[dict] | None:
        """Axial profiles of the current state on rank 0 (``None`` elsewhere): per reference
        node plane ``Z`` (mm), the mean deformed outer radius ``r_out_mm`` (outer-surface
        vertices), the mean axial displacement ``uz_mm`` and the rho^2-weighted mean rotation
        ``rot_deg`` (about +z) of the plane. Call after :meth:`observables`."""
        g = self.problem.case.geometry
        X = self.X
        u = self.u.x.array.reshape(-1, 3)[: len(X)]
        x = X + u
        rho0 = np.hypot(X[:, 0], X[:, 1])
        rho2 = rho0**2
        # rotation relative to the sections' (linear in Z from the clamp, Z = 0), so planes that
        # turned by more than 180 deg are not wrapped
        (z1, _), (z2, _) = self.sections
        ref = np.interp(X[:, 2], [0.0, z1, z2], [0.0, *self._phi], left=0.0)
        beyond = X[:, 2] > z2
        ref[beyond] = self._phi[1] + (X[beyond, 2] - z2) * (self._phi[1] - self._phi[0]) / (z2 - z1)
        ang = ref + _rotation(X, x, ref)
        outer = np.abs(rho0 - g.rout) < 1e-9 * g.rout
        data = np.column_stack([X[:, 2], np.hypot(x[:, 0], x[:, 1]), u[:, 2], rho2 * ang, rho2,
                                outer.astype(float)])
        parts = self.problem.comm.gather(data, root=0)
        if self.problem.comm.rank != 0:
            return None
        d = np.concatenate(parts)
        keys = np.round(d[:, 0] / g.length, 9)
        rows = []
        for k in np.unique(keys):
            sel = keys == k
            o = sel & (d[:, 5] > 0)
            if not o.any():  # planes of edge midpoints between layers carry no outer vertex
                continue
            rows.append({"Z_mm": float(d[sel, 0].mean()), "r_out_mm": float(d[o, 1].mean()),
                         "uz_mm": float(d[sel, 2].mean()),
                         "rot_deg": math.degrees(d[sel, 3].sum() / d[sel, 4].sum())})
        return rows

    def observables(self) -> dict[str, float]:
        """``lam_ff``, ``tau_ff`` (rad/mm), ``twist_ff_deg``, ``stored_energy_uJ`` (relative to
        the reference state), ``J_err_mid_max``, ``J_err_mid_rms`` and the section positions
        ``z1_mm, z2_mm``."""
        self.u.interpolate(self.problem.w.sub(0))
        (z1, _), (z2, _) = self.sections
        (w1, a1), (w2, a2) = self._section(0), self._section(1)
        lam = 1 + (w2 - w1) / (z2 - z1)
        tau = (a2 - a1) / (z2 - z1)
        L0 = self.problem.case.geometry.length
        jmax, jrms = self.volume_error_mid()
        return {"lam_ff": lam, "tau_ff": tau, "twist_ff_deg": -math.degrees(tau * L0),
                "stored_energy_uJ": self.stored_energy() - self.energy_offset,
                "J_err_mid_max": jmax, "J_err_mid_rms": jrms, "z1_mm": z1, "z2_mm": z2}


@dataclass
class Run3D:
    """Rows (one per converged pressure level), status, mesh and timing of one 3D run."""

    rows: list[dict]
    status: str
    info: dict


def step_control(**kw):
    """:class:`clce_fem.loading.StepControl` with those of ``kw`` it has (the driver's options
    evolve; unknown ones are dropped)."""
    from dataclasses import fields

    from clce_fem.loading import StepControl

    names = {f.name for f in fields(StepControl)}
    return StepControl(**{k: v for k, v in kw.items() if k in names})


def run_3d(name: str, case, sizes, options=None, reuse: bool = False,
           progress: Callable[[str], None] | None = print, stability: bool = False,
           extra: dict | None = None, profile: bool = False, snap: str | None = None) -> Run3D:
    """Inflate ``case`` (its loading programme: levels ``dp`` apart up to ``pmax``, kPa) on
    the mesh ``sizes`` (a level name or :class:`clce_fem.geometry.MeshSizes`) with
    :class:`clce_fem.loading.Inflation`, recording the Probe columns plus :class:`FarField`'s
    at every level, into ``v_<name>.csv``; the run is logged in ``v_runs.csv``. With
    ``reuse`` and a cached table, nothing is computed. ``extra``: constant columns added to
    every row (e.g. the mesh size). ``profile``: also the axial profiles of every level
    (:meth:`FarField.profile`) into ``v_<name>_profile.csv``. ``snap``: how the driver passes
    the end of the pressure-controlled branch ("relax" or "arc-length"; None: the run stops
    there, for the validations that compare stable branches only). The table is rewritten after
    every level, so a failed run keeps what it computed."""
    if reuse:
        rows = read_table(name)
        if rows is not None:
            info = run_log().get(name, {})
            return Run3D(rows, info.get("status", "cached"), info)
    from mpi4py import MPI

    from clce_fem import geometry as geo
    from clce_fem.loading import Inflation
    from clce_fem.solver import FibreProblem

    comm = MPI.COMM_WORLD
    t0 = time.perf_counter()
    fibre = geo.build_mesh(case.geometry, sizes, comm=comm)
    problem = FibreProblem(case, fibre, options)
    t_setup = time.perf_counter() - t0
    far = FarField(problem)
    say = progress if comm.rank == 0 and progress else (lambda msg: None)
    extra = dict(extra or {})
    profiles: list[dict] = []

    class _Recorded(Inflation):
        def _record(self, pressure: float, its: int, *args, **kwargs) -> dict:
            row = super()._record(pressure, its, *args, **kwargs)
            row.update(far.observables())
            row.update(extra)
            if comm.rank == 0:
                write_table(name, self.result.rows)
            if profile:
                prof = far.profile()
                if prof is not None:
                    profiles.extend({"pressure_kPa": pressure, **r} for r in prof)
                    write_table(f"{name}_profile", profiles)
            return row

    say(f"[{name}] {fibre.num_cells} cells, "
        f"{problem.W.dofmap.index_map.size_global * problem.W.dofmap.index_map_bs} dofs, "
        f"set-up {t_setup:.1f} s")
    stop = {"snap": "arc-length", "arc_max_steps": 0}  # no steps: the run stops there
    control = step_control(stability=stability, **(stop if snap is None else {"snap": snap}))
    driver = _Recorded(problem, None, control, progress=lambda m: say(f"[{name}] {m}"))
    result = driver.run()
    sizes_obj = geo.resolve_sizes(sizes)
    info = {"status": result.status, "cells": fibre.num_cells,
            "dofs": problem.W.dofmap.index_map.size_global * problem.W.dofmap.index_map_bs,
            "mesh": f"n_wall={sizes_obj.n_wall} n_circ={sizes_obj.n_circ} "
                    f"axial={sizes_obj.axial_size} end={sizes_obj.end_size}"
                    + (f" order={sizes_obj.order}" if sizes_obj.order != 1 else ""),
            "ranks": comm.size, "setup_s": round(t_setup, 2),
            "run_s": round(result.timings.get("total_s", math.nan), 2),
            "newton_its": sum(int(r["newton_its"]) for r in result.rows),
            "levels": len(result.rows) - 1,
            "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]])}
    if comm.rank == 0:
        write_table(name, result.rows)
        log_run(name, info)
    return Run3D(result.rows, result.status, info)


def reduced_sweep(case, kinematics: str, pressures: Sequence[float],
                  imperfection: float | None = None) -> list[dict]:
    """Pressure-controlled sweep of a reduced model ('membrane' or 'thickwall') through
    ``[0, *pressures]`` (kPa): one row per level (observables, ``stable``), each level reached
    from the previous one (snaps are taken as in the experiment; a jump on the way is marked
    ``jumped_before`` = 1 on the first row after it). Stops at ballooning. ``imperfection``
    (rad): the bias of every helix angle *as the 3D solver applies it* (unsigned; the reduced
    models sign theirs by the hand), default the reduced models' own."""
    from clce_fem.membrane import MembraneModel
    from clce_fem.pathfollow import pressure_sweep
    from clce_fem.study import make_model
    from clce_fem.thickwall import ThickWallModel

    if imperfection is None:
        model = make_model(case, kinematics)
    else:
        sign = -1.0 if case.programme.hand == "left" else 1.0
        cls = {"membrane": MembraneModel, "thickwall": ThickWallModel}[kinematics]
        model = cls(case, imperfection=sign * imperfection)
    levels = [0.0, *[float(p) for p in pressures]]
    sweep = pressure_sweep(model, levels)
    jumped = {j.p_step for j in sweep.jumps}
    rows = []
    for r in sweep.rows:
        rows.append({**r, "jumped_before": int(r["pressure_kPa"] in jumped)})
    return rows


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
