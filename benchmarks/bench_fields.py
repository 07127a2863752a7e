"""The two field files of a run against each other: bytes on disk and seconds per step.

    python -m benchmarks.bench_fields [--cases axisymmetric:fine,3d:coarse,3d:default,...]
                                      [--steps 20]

Per case (kinematics and mesh level) one process builds the problem (the twisted preset), sets
a smooth displacement (what is written does not change the cost: nothing is compressed),
brings the written fields up to date once per step (:meth:`FieldWriter.update`, shared by both
files) and times the two writers apart: ``fields.xdmf`` + ``fields.h5`` (dolfinx's XDMF,
:meth:`FieldWriter.write_xdmf`) and ``fields.vtkhdf`` (:meth:`FieldWriter.write_vtkhdf`). Sizes
are those of the closed files after all the steps (mesh included); the times leave out the
files' opening (the mesh). Runs under ``mpiexec`` too (rank 0 prints). Prints a table; nothing
is saved.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from mpi4py import MPI

import numpy as np
from dolfinx import fem

from clce_fem.solvers.runner import build_problem
from validation.vlib import pointwise_case

DEFAULT_CASES = "axisymmetric:fine,3d:coarse,3d:default,3d:default-p2"


def measure(kinematics: str, level: str, steps: int, folder: Path) -> dict:
    """Sizes (bytes) and times (s) of both files for ``steps`` steps of one case."""
    comm = MPI.COMM_WORLD
    problem = build_problem(pointwise_case("twisted"), kinematics, level, comm)
    V, dofs = problem.W.sub(0).collapse()
    u = fem.Function(V)
    u.interpolate(lambda x: np.stack([0.01 * x[0] * x[1], 0.02 * x[1], 0.001 * x[0] ** 2]))
    problem.w.x.array[dofs] = u.x.array
    writer = problem.field_writer(problem.probe(), folder / "fields.xdmf")
    xdmf = vtkhdf = 0.0
    for k in range(steps):
        writer.update(2.0 * k)
        comm.barrier()
        t0 = time.perf_counter()
        writer.write_xdmf(k)
        comm.barrier()
        t1 = time.perf_counter()
        writer.write_vtkhdf(k, 2.0 * k)
        comm.barrier()
        xdmf, vtkhdf = xdmf + t1 - t0, vtkhdf + time.perf_counter() - t1
    writer.close()
    comm.barrier()
    msh = problem.fibre.mesh
    sizes = {"xdmf": sum((folder / n).stat().st_size for n in ("fields.xdmf", "fields.h5")),
             "vtkhdf": (folder / "fields.vtkhdf").stat().st_size}
    return {"case": f"{kinematics}:{level}", "ranks": comm.size,
            "cells": msh.topology.index_map(msh.topology.dim).size_global,
            "nodes": msh.geometry.index_map().size_global, "steps": steps,
            "bytes": sizes, "s_per_step": {"xdmf": xdmf / steps, "vtkhdf": vtkhdf / steps}}


def table(results: list[dict]) -> str:
    """The printed table: per case, both formats and their ratio (VTKHDF / XDMF)."""
    head = (f"{'case':<20} {'ranks':>5} {'cells':>7} {'nodes':>7} {'steps':>5} "
            f"{'XDMF+h5 B':>11} {'VTKHDF B':>11} {'size':>6} "
            f"{'XDMF s/step':>11} {'VTKHDF s/step':>13} {'time':>6}")
    lines = [head, "-" * len(head)]
    for r in results:
        b, s = r["bytes"], r["s_per_step"]
        lines.append(f"{r['case']:<20} {r['ranks']:>5} {r['cells']:>7} {r['nodes']:>7} "
                     f"{r['steps']:>5} {b['xdmf']:>11} {b['vtkhdf']:>11} "
                     f"{b['vtkhdf'] / b['xdmf']:>6.2f} {s['xdmf']:>11.4f} "
                     f"{s['vtkhdf']:>13.4f} {s['vtkhdf'] / s['xdmf']:>6.2f}")
    lines.append("size, time: VTKHDF / XDMF, measured in one run on the same states (times "
                 "without the files' opening, which writes the mesh)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Measure the cases of the command line and print the table (rank 0)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=DEFAULT_CASES,
                    help="comma-separated kinematics:level (default %(default)s)")
    ap.add_argument("--steps", type=int, default=20, help="steps per file (default 20)")
    ap.add_argument("--save", metavar="JSON", help="also write the results there (e.g. "
                    "benchmarks/data/fields.json, which RESULTS.md is rendered from)")
    args = ap.parse_args(argv)
    comm = MPI.COMM_WORLD
    results = []
    for case in args.cases.split(","):
        kinematics, level = case.split(":")
        with tempfile.TemporaryDirectory(prefix="bench-fields-") as tmp:
            folder = Path(comm.bcast(tmp if comm.rank == 0 else None, root=0))
            results.append(measure(kinematics, level, args.steps, folder))
            comm.barrier()
    if comm.rank == 0:
        print(table(results))
        if args.save:
            import json
            import os
            from datetime import UTC, datetime

            record = {"command": "python -m benchmarks.bench_fields "
                                 + " ".join(argv if argv is not None else sys.argv[1:]),
                      "date": datetime.now(UTC).strftime("%Y-%m-%d"),
                      "load": os.getloadavg(), "ranks": comm.size, "rows": results}
            Path(args.save).write_text(json.dumps(record, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
