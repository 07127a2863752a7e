"""The computations the validation scripts cache: one 3D inflation with the far-field
observables (:func:`run_3d`, :class:`far_field.FarField`) into ``data/v_<name>.csv`` and the
run log, and a pressure-controlled sweep of a reduced model (:func:`reduced_sweep`).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from validation import vlib
from validation.far_field import FarField


@dataclass
class Run3D:
    """Rows (one per converged pressure level), status, mesh and timing of one 3D run."""

    rows: list[dict]
    status: str
    info: dict


def step_control(**kw):
    """:class:`clce_fem.solvers.inflation.StepControl` with those of ``kw`` it has (the driver's
    options evolve; unknown ones are dropped)."""
    from dataclasses import fields

    from clce_fem.solvers.inflation import StepControl

    names = {f.name for f in fields(StepControl)}
    return StepControl(**{k: v for k, v in kw.items() if k in names})


def run_3d(name: str, case, sizes, options=None, reuse: bool = False,
           progress: Callable[[str], None] | None = print, stability: bool = False,
           extra: dict | None = None, profile: bool = False, snap: str | None = None) -> Run3D:
    """Inflate ``case`` (its loading programme: levels ``dp`` apart up to ``pmax``, kPa) on
    the mesh ``sizes`` (a level name or :class:`clce_fem.fem.mesh.MeshSizes`) with
    :class:`clce_fem.solvers.inflation.Inflation`, recording the Probe columns plus
    :class:`FarField`'s at every level, into ``v_<name>.csv``; the run is logged in ``v_runs.csv``.
    With ``reuse`` and a cached table, nothing is computed. ``extra``: constant columns added to
    every row (e.g. the mesh size). ``profile``: also the axial profiles of every level
    (:meth:`FarField.profile`) into ``v_<name>_profile.csv``. ``snap``: how the driver passes
    the end of the pressure-controlled branch ("relax" or "arc-length"; None: the run stops
    there, for the validations that compare stable branches only). The table is rewritten after
    every level, so a failed run keeps what it computed."""
    if reuse:
        rows = vlib.read_table(name)
        if rows is not None:
            info = vlib.run_log().get(name, {})
            return Run3D(rows, info.get("status", "cached"), info)
    from mpi4py import MPI

    from clce_fem.fem import mesh as geo
    from clce_fem.fem.fibre import FibreProblem
    from clce_fem.fem.gmshmesh import build_mesh
    from clce_fem.solvers.inflation import Inflation

    comm = MPI.COMM_WORLD
    t0 = time.perf_counter()
    fibre = build_mesh(case.geometry, sizes, comm=comm)
    problem = FibreProblem(case, fibre, options)
    t_setup = time.perf_counter() - t0
    far = FarField(problem)
    say = progress if comm.rank == 0 and progress else (lambda msg: None)
    extra = dict(extra or {})
    profiles: list[dict] = []

    rows_so_far: list[dict] = []

    def observe(row: dict) -> None:  # the far-field columns, and the table after every state
        row.update(far.observables())
        row.update(extra)
        rows_so_far.append(row)
        if comm.rank == 0:
            vlib.write_table(name, rows_so_far)
        if profile:
            prof = far.profile()
            if prof is not None:
                profiles.extend({"pressure_kPa": row["pressure_kPa"], **r} for r in prof)
                vlib.write_table(f"{name}_profile", profiles)

    say(f"[{name}] {fibre.num_cells} cells, "
        f"{problem.W.dofmap.index_map.size_global * problem.W.dofmap.index_map_bs} dofs, "
        f"set-up {t_setup:.1f} s")
    stop = {"snap": "arc-length", "arc_max_steps": 0}  # no steps: the run stops there
    control = step_control(stability=stability, **(stop if snap is None else {"snap": snap}))
    driver = Inflation(problem, None, control, progress=lambda m: say(f"[{name}] {m}"),
                       observers=(observe,))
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
        vlib.write_table(name, result.rows)
        vlib.log_run(name, info)
    return Run3D(result.rows, result.status, info)


def reduced_sweep(case, kinematics: str, pressures: Sequence[float],
                  imperfection: float | None = None) -> list[dict]:
    """Pressure-controlled sweep of a reduced model ('membrane' or 'thickwall') through
    ``[0, *pressures]`` (kPa): one row per level (observables, ``stable``), each level reached
    from the previous one (snaps are taken as in the experiment; a jump on the way is marked
    ``jumped_before`` = 1 on the first row after it). Stops at ballooning. ``imperfection``
    (rad): the bias of every helix angle *as the 3D solver applies it* (unsigned; the reduced
    models sign theirs by the hand), default the reduced models' own."""
    from clce_fem.reduced.membrane import MembraneModel
    from clce_fem.reduced.paths import pressure_sweep
    from clce_fem.reduced.study import make_model
    from clce_fem.reduced.thickwall import ThickWallModel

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
