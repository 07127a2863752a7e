"""Long 3D runs made with ``demos/inflate.py`` adopted as validation tables.

The snaps take hours on the coarse mesh (arc length to the pressure maximum, then the damped
flow), so they are run, interrupted and resumed with the command line; :func:`import_run` turns
such a run folder into ``data/v_<name>.csv`` once it has checked that the run is the case
the table stands for, and adds the far field (:class:`vlib.FarField`) of its checkpointed last
state.
"""

from __future__ import annotations

import json
import math
import os
import sys
from datetime import UTC, datetime
from pathlib import Path

from validation import vlib, vrun

#: SolverOptions fields that change a run's physics (an imported run must match them)
_PHYSICAL_OPTIONS = ("degree", "quad_degree", "imperfection", "bulk_ratio", "cap_ratio")


def _mismatch(a, b, where: str) -> str | None:
    """The first field where the nested dicts ``a`` (run) and ``b`` (wanted) differ."""
    if isinstance(b, dict):
        for k, v in b.items():
            found = _mismatch(a.get(k) if isinstance(a, dict) else None, v, f"{where}.{k}")
            if found:
                return found
        return None
    if isinstance(b, float) and isinstance(a, int | float):
        return None if math.isclose(a, b, rel_tol=1e-12) or a == b else f"{where}: {a} != {b}"
    return None if a == b else f"{where}: {a} != {b}"


def _far_field_at_checkpoint(run_dir: Path, case, level: str, options, last: dict) -> list[dict]:
    """:class:`FarField` at a run's checkpointed state, if it is the state of its last row:
    adds ``lam_ff, tau_ff, twist_ff_deg, J_err_mid_*`` to ``last`` and returns the axial
    profile rows (``pressure_kPa`` first); ``[]`` (nothing added) for another state."""
    from mpi4py import MPI

    from clce_fem.fem import gmshmesh as geo
    from clce_fem.fem.fibre import FibreProblem
    from clce_fem.output import checkpoint

    fibre = geo.build_mesh(case.geometry, level, comm=MPI.COMM_WORLD)
    problem = FibreProblem(case, fibre, options)
    far = vlib.FarField(problem)  # its sections and energy offset from the reference state
    _, meta = checkpoint.restore(problem, run_dir / "checkpoint")
    problem.snes.destroy()
    if not math.isclose(meta["pressure"], last["pressure_kPa"], rel_tol=1e-9):
        return []
    obs = far.observables()
    last.update({k: v for k, v in obs.items() if k != "stored_energy_uJ"})
    return [{"pressure_kPa": last["pressure_kPa"], **r} for r in far.profile() or []]


def import_run(name: str, run_dir: str | os.PathLike, case, level: str,
               options=None) -> vrun.Run3D:
    """Adopt a finished (or interrupted) ``demos/inflate.py`` run as the 3D table ``name``.

    Long runs (arc length to a pressure maximum, the snap's flow: hours on the coarse mesh)
    are made with the command line and resumed there; this copies their ``results.csv`` into
    ``v_<name>.csv`` after checking that ``run.json`` describes the same ``case`` (geometry,
    material, programme, tip load; its ``pmax`` and ``dp`` may differ), the mesh ``level`` and
    the physical solver options. Each snap of ``run.json`` is marked ``jumped_before = 1`` on
    the row it lands on, and the states between the last one before it and that row (arc-length
    states past the pressure maximum: not on the pressure-controlled path) are dropped. Its
    ``run.toml`` is kept as ``v_<name>.toml`` (the command that repeats it: ``demos/inflate.py
    --config validation/data/v_<name>.toml``) and the run is logged. If the run's
    checkpoint holds its last state, the far-field columns and the axial profile
    (``v_<name>_profile.csv``) of that state are added (:class:`vlib.FarField`).
    Raises ``ValueError`` naming the first field that differs."""
    from clce_fem.fem.fibre import SolverOptions
    from clce_fem.output.tables import read_csv

    run_dir = Path(run_dir)
    from clce_fem.output.checkpoint import case_from_record

    meta = json.loads((run_dir / "run.json").read_text())
    want = case.to_dict()
    # the run's case as it ran (a record from before the samples: its derived bias angle)
    meta["case"] = case_from_record(meta["case"], legacy="derived" not in meta).to_dict()
    for part in (want, meta["case"]):
        part["loading"] = {k: v for k, v in part["loading"].items() if k not in ("pmax", "dp")}
    opts = vars(options or SolverOptions())
    bad = (_mismatch(meta["case"], want, "case")
           or _mismatch({"degree": 2, **meta["solver"]},  # (runs before the option: P2)
                        {k: opts[k] for k in _PHYSICAL_OPTIONS}, "solver")
           or _mismatch(meta, {"mesh_level": level}, "run"))
    if bad:
        raise ValueError(f"{run_dir} is not the run of {name}: {bad}")
    rows = read_csv(run_dir / "results.csv")
    newton_its = sum(int(r["newton_its"]) for r in rows)  # of the whole run

    def find(state: dict, start: int = 0) -> int | None:
        for i in range(start, len(rows)):
            if all(math.isclose(rows[i][k], state[k], rel_tol=1e-9, abs_tol=1e-12)
                   for k in ("pressure_kPa", "length_strain", "twist_deg")):
                return i
        return None

    for jump in meta.get("jumps", []):
        start, land = find(jump["from"]), None
        if jump.get("snap") and start is not None:
            land = find(jump["to"], start + 1)
        if land is None:
            continue
        # the states the arc length visited past the maximum before the flow took over are not
        # on the pressure-controlled path (the run's own results.csv keeps them)
        rows[land]["jumped_before"] = 1
        del rows[start + 1:land]
    stale = vlib.table_path(f"{name}_profile")  # profiles of an earlier native run of `name`
    if stale.exists():
        stale.unlink()
    if (run_dir / "checkpoint").exists():
        profile = _far_field_at_checkpoint(run_dir, case, level, options, rows[-1])
        if profile:
            vlib.write_table(f"{name}_profile", profile)
    toml = run_dir / "run.toml"
    vlib.FIG.mkdir(parents=True, exist_ok=True)
    if toml.exists():
        vlib.data_path(f"v_{name}.toml").write_text(toml.read_text())
    mtime = (run_dir / "results.csv").stat().st_mtime
    info = {"status": meta.get("status", "-"), "cells": meta["mesh"]["cells"],
            "dofs": meta["mesh"]["dofs"], "mesh": level, "ranks": meta.get("mpi_ranks", 1),
            "setup_s": meta.get("setup_s", ""),
            "run_s": round(meta.get("timings", {}).get("total_s", math.nan), 2),
            "newton_its": newton_its,
            "levels": len(rows) - 1,
            "date": datetime.fromtimestamp(mtime, UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "command": f"demos/inflate.py --config validation/data/v_{name}.toml "
                       f"(imported by {Path(sys.argv[0]).name} --import)"}
    vlib.write_table(name, rows)
    vlib.log_run(name, info)
    return vrun.Run3D(rows, info["status"], info)
