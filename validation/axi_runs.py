"""The axisymmetric section's runs (``v_axisymmetric.py``): a case on a meridian mesh level
through its pressure programme with :class:`clce_fem.solvers.inflation.Inflation`, every recorded
state with its far-field observables (:func:`far_field`), cached as ``data/v_axi_<name>.csv``."""

from __future__ import annotations

import math
import time

import numpy as np

from clce_fem.fem import meridian as aximesh
from clce_fem.fem.axisymmetric import AxisymmetricProblem
from clce_fem.solvers.inflation import Inflation, StepControl
from validation import vlib

#: Far-field sections at ``L0/2 -+ L0/6`` (as the 3D validation's), sampled at these fractions
#: of the wall.
SECTION_OFFSET = 1.0 / 6.0
#: The ``--only`` part of ``v_axisymmetric.py`` that makes a table, by its name's prefix.
PART = {"rivlin": "rivlin", "thickwall": "thickwall", "twisted": "convergence",
        "sample": "samples", "disc": "curved"}
WALL_SAMPLES = np.linspace(0.0, 1.0, 5)


class FieldPoints:
    """Evaluate the unknowns ``(u_R, phi, u_Z)`` of an axisymmetric problem at fixed reference
    points ``(R, Z)`` (mm)."""

    def __init__(self, problem, points: np.ndarray) -> None:
        from dolfinx import fem, geometry

        msh = problem.fibre.mesh
        self.problem = problem
        self.points = np.zeros((len(points), 3))
        self.points[:, :2] = points
        tree = geometry.bb_tree(msh, msh.topology.dim)
        coll = geometry.compute_colliding_cells(
            msh, geometry.compute_collisions_points(tree, self.points), self.points)
        self.cells = np.array([coll.links(k)[0] for k in range(len(points))], dtype=np.int32)
        self.u = fem.Function(problem.V)

    def values(self) -> np.ndarray:
        """``(N, 3)``: ``u_R, phi, u_Z`` at the points in the current state."""
        self.u.interpolate(self.problem.w.sub(0))
        return self.u.eval(self.points, self.cells)


def far_field(problem) -> FieldPoints:
    """The far-field sampler of ``problem``: two sections of :data:`WALL_SAMPLES` points, then
    the mid-length bore and outer surface."""
    g = problem.case.geometry
    R = g.rin + WALL_SAMPLES * g.wall
    zs = [0.5 * g.length * (1 - 2 * SECTION_OFFSET), 0.5 * g.length * (1 + 2 * SECTION_OFFSET)]
    pts = [(r, z) for z in zs for r in R] + [(g.rin, 0.5 * g.length), (g.rout, 0.5 * g.length)]
    return FieldPoints(problem, np.array(pts))


def far_field_row(sampler: FieldPoints) -> dict:
    """Far-field axial stretch ``lam_ff``, twist density ``tau_ff`` (rad/mm about +Z) and the
    mid-length radii ``a, b`` (mm) and thickness ``t`` of the current state."""
    g = sampler.problem.case.geometry
    v = sampler.values()
    n = len(WALL_SAMPLES)
    z1, z2 = sampler.points[0, 1], sampler.points[n, 1]
    lam = 1 + np.mean(v[n:2 * n, 2] - v[:n, 2]) / (z2 - z1)
    tau = np.mean(v[n:2 * n, 1] - v[:n, 1]) / (z2 - z1)
    a, b = g.rin + v[-2, 0], g.rout + v[-1, 0]
    return {"lam_ff": float(lam), "tau_ff": float(tau), "a_mm": float(a), "b_mm": float(b),
            "t_mm": float(b - a), "tau_spread": float(np.ptp(v[n:2 * n, 1] - v[:n, 1])
                                                      / (z2 - z1))}


def run(name: str, case, level: str, reuse: bool = False, stability: bool = False,
        snap: str = "relax", command: str | None = None) -> list[dict]:
    """The rows of ``case`` on mesh ``level`` (cached as ``v_axi_<name>``), each with
    :func:`far_field_row`; logs the run (``vlib.log_run``) with ``command`` (default: the
    ``v_axisymmetric.py`` part of ``name``)."""
    table = f"axi_{name}"
    if reuse:  # cached tables only: a missing one is said, not recomputed
        rows = vlib.read_table(table)
        if rows is None:
            raise KeyError(f"no cached table v_{table}.csv")
        return rows
    t0 = time.perf_counter()
    problem = AxisymmetricProblem(case, aximesh.build_mesh(case.geometry, level))
    sampler = far_field(problem)
    extra: list[dict] = []
    inflation = Inflation(problem, None, StepControl(stability=stability, snap=snap,
                                                     stable_steps=True),
                          progress=None, observers=(lambda row: extra.append(
                              {**row, **far_field_row(sampler)}),))
    result = inflation.run()
    rows = [{k: v for k, v in r.items()} for r in extra]
    vlib.write_table(table, rows)
    dofs = problem.W.dofmap.index_map.size_global * problem.W.dofmap.index_map_bs
    vlib.log_run(table, {"status": result.status, "mesh": f"axisymmetric {level}",
                         "cells": problem.fibre.num_cells, "dofs": dofs, "ranks": 1,
                         "newton_its": sum(int(r["newton_its"]) for r in rows),
                         "run_s": round(time.perf_counter() - t0, 1),
                         "command": command or "python -m validation.v_axisymmetric --only "
                                    + PART.get(name.split("_")[0], name)})
    return rows


def at(rows: list[dict], pressure: float, key: str) -> float:
    """``key`` of the row at ``pressure`` (kPa; NaN if none)."""
    for r in rows:
        if abs(r["pressure_kPa"] - pressure) < 1e-9 and r.get("path") != "arc-length":
            return float(r[key])
    return math.nan
