"""Cost of the 3D solver against problem size, linear solver, MPI ranks; end-to-end runs; JIT.

Parts (``--part``, comma separated):

* ``sizes``: for each mesh of ``--sizes`` (level names or ``n_wall:n_circ:axial:end``), the LCE
  circumferential fibre is taken two Newton iterations into the 10 kPa step with the package's
  solver (MUMPS LU), timed per iteration as in ``bench_newton.py`` (assembly, material update,
  linear solve). At that state the **same** Jacobian and residual are then solved by each linear
  solver, interleaved and ``--repeat`` times (median):

  - ``mumps_lu``: the package default (preonly + LU, MUMPS), factorisation + solve;
  - ``mumps_ldlt``: preonly + Cholesky, MUMPS symmetric-indefinite LDL^T (the Jacobian is
    symmetric);
  - ``gmres_lagged_lu``: GMRES(100) to ``rtol 1e-10`` preconditioned by the MUMPS LU of the
    *previous* Newton iterate's Jacobian (``-snes_lag_preconditioner``); per Newton iteration
    it costs the Krylov solve plus the factorisation divided by the lag (``--lag``);
  - ``fieldsplit_gamg``: FGMRES to ``rtol 1e-8`` (<= 300 iterations) with a full Schur-complement
    fieldsplit: GAMG (one V-cycle, rigid-body near-nullspace, threshold 0.02, SOR smoothing) on
    the displacement block and the pressure mass matrix scaled by ``-1/mu`` for the Schur
    complement.

  - ``fieldsplit_exact_u``: the same with an exact (MUMPS LU) displacement-block solve: the
    iterations left are those of the Schur-complement approximation alone.

  Each line: time (s), Krylov iterations, relative difference to the LU solution, and the ratio
  to ``mumps_lu`` measured in the same process (``--kinds``: which of the first three; the
  fieldsplit ones up to ``--fieldsplit-max-dofs``). ``--newton-iterative N`` also solves whole
  load steps (``--step-pressures``, default 10 then 20 kPa, from the reference state) on meshes
  up to N dofs with the package's own SNES, ``SolverOptions(lag_factorisation=1)`` (MUMPS LU)
  and ``lag_factorisation=--lag`` (GMRES + lagged LU), interleaved, a fresh SNES per run on the
  same problem (one factorisation in memory at a time): Newton and Krylov iterations, numeric
  factorisations, time, and the final states' difference.
* ``e2e``: ``demos/inflate.py`` (``--e2e-args``) on the levels of ``--e2e-levels``, each in its
  own process: wall time and peak memory (``os.wait4`` rusage), as ratios to the first level.
* ``jit``: the first-run form compilation: a fresh process builds the problem (and the
  neo-Hookean baseline of ``bench_newton.py``) and does one residual + Jacobian with an **empty**
  FFCx/DOLFINx cache (``XDG_CACHE_HOME`` pointed at a new temporary directory), then again with
  that cache warm; reported as cold/warm ratios.
* ``profile``: ``py-spy record --native`` of a process that does ``--profile-its`` Newton
  iterations on ``--profile-mesh`` after its setup; the samples inside those iterations only are
  summarised: the top functions by own time and the package-level frames by inclusive time.

    PYTHONPATH=. python -m benchmarks.bench_scaling --part sizes,e2e,jit,profile [--json out]
    mpiexec -n 2 python -m benchmarks.bench_scaling --part sizes --sizes default

The parts live in modules named after what they hold: :mod:`scaling_sizes` (the meshes and the
sizes part), :mod:`scaling_solvers` (the linear solvers on one assembled system),
:mod:`scaling_steps` (whole load steps, LU against lagged LU), :mod:`scaling_e2e`,
:mod:`scaling_jit` and :mod:`scaling_profile`; this script parses the command line and writes
the JSON.
"""

from __future__ import annotations

import argparse
import sys

from mpi4py import MPI

from benchmarks.bench_common import PY, machine_info, say, write_results
from benchmarks.scaling_e2e import run_e2e
from benchmarks.scaling_jit import run_jit
from benchmarks.scaling_profile import run_profile
from benchmarks.scaling_sizes import run_size
from benchmarks.scaling_solvers import ALL_KINDS


def main(argv: list[str] | None = None) -> int:
    """Parse the command line, run the parts asked for, write the JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="sizes")
    ap.add_argument("--sizes", default="xcoarse,coarse,medium,default")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--lag", type=int, default=3)
    ap.add_argument("--newton-iterative", type=int, default=0,
                    help="compare whole Newton steps with GMRES + lagged LU up to this many dofs")
    ap.add_argument("--kinds", default=",".join(ALL_KINDS),
                    help="linear solvers timed on the assembled system (mumps_lu always)")
    ap.add_argument("--step-pressures", default="10,20",
                    help="load levels (kPa) of the whole-step comparison (--newton-iterative)")
    ap.add_argument("--fieldsplit-max-dofs", type=int, default=60000,
                    help="time the fieldsplit/GAMG solver on meshes up to this many dofs")
    ap.add_argument("--e2e-levels", default="coarse,default")
    ap.add_argument("--e2e-args", default="--alignment circumferential --pmax 20 --dp 10 "
                                          "--no-stability --quiet")
    ap.add_argument("--jit-repeat", type=int, default=1)
    ap.add_argument("--profile-mesh", default="coarse")
    ap.add_argument("--profile-its", type=int, default=3)
    ap.add_argument("--profile-rate", type=int, default=50)
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    parts = args.part.split(",")
    out = {"machine": machine_info(), "command": " ".join([PY] + sys.argv)}
    say(f"machine: {out['machine']}")
    if "sizes" in parts:
        kinds = tuple(args.kinds.split(","))
        steps = tuple(float(p) for p in args.step_pressures.split(","))
        out["sizes"] = [run_size(s, args.repeat, args.lag, args.newton_iterative,
                                 args.fieldsplit_max_dofs, kinds, steps)
                        for s in args.sizes.split(",")]
    if MPI.COMM_WORLD.size == 1:
        if "e2e" in parts:
            out["e2e"] = run_e2e(args.e2e_levels.split(","), args.e2e_args.split())
        if "jit" in parts:
            out["jit"] = run_jit(args.jit_repeat)
        if "profile" in parts:
            out["profile"] = run_profile(args.profile_mesh, args.profile_its, args.profile_rate)
    write_results(out, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
