# # Inflating a programmed CLCE hollow fibre in 3D
#
# This demo is the 3D finite-element version of the paper's experiment: a hollow cholesteric
# liquid-crystal-elastomer fibre, glued onto a needle at one end (the **clamp**) and sealed with
# a UV-adhesive plug at the other (the **end cap**), with a 0.6 g clamp hanging from the tip, is
# inflated quasi-statically in pressure steps. We report what the experiment measures: the
# length and outer-diameter strains, the rotation of the tip and the reflection colour.
#
# Usage (the paper's sample and parameters are the defaults for each alignment):
#
#     python demos/inflate.py --alignment twisted [--hand left] [--twist-density 18]
#         [--kinematics 3d|axisymmetric|thickwall|membrane] [--seed axisymmetric|none]
#         [--model 1|2] [--pmax 140] [--dp 10] [--mesh coarse|default|fine]
#         [--rin --rout --length --mu --r --alpha --mu2 --delta --ns] [--no-tip-load]
#         [--snap relax|arc-length] [--output DIR] [--no-stability] [--quiet]
#     python demos/inflate.py --resume runs/twisted                 # continue an interrupted run
#     mpiexec -n 2 python demos/inflate.py --alignment twisted      # in parallel
#
# Units: mm, kPa, mN; twist in degrees (positive clockwise seen from the cap end, looking
# toward the clamp); wavelengths in nm.
#
# ## The model
#
# *Material.* At every material point the cholesteric helix (pitch ~0.35 um, a thousand times
# finer than the wall) is a sub-grid micro-structure: `Ns` helix samples with programmed
# directors `n0_k = cos(theta_k) e_z + sin(theta_k) e_theta` all share the local deformation
# gradient, and the energy is the average of the non-ideal neo-classical energy over them,
#
#     Wbar(F) = mean_k min_{|n_k|=1} mu/2 [Tr(F^T l(n_k)^-1 F l(n0_k))
#                                          + alpha n_k.F(I - n0_k n0_k)F^T n_k].
#
# Each current director `n_k` is an internal variable at each quadrature point, re-minimised
# locally (closed form: the smallest eigenvector of a 3x3 matrix) every time Newton's method
# asks for a residual; the tangent includes the director-relaxation term, so Newton converges
# quadratically. The wall is incompressible: a Taylor-Hood P2-P1 mixed formulation with the
# energy written on the isochoric part of `F`.
#
# *Loading.* The gauge pressure `P` is a follower load `-P J F^-T N` on the bore and the plug's
# inner face, derived from the enclosed volume `V(u)` so that its linearisation is exact and
# symmetric. The clamp holds the bore over the needle length and the end face fixed; the plug is
# a stiff bonded neo-Hookean solid. PETSc's SNES (Newton with a critical-point line search,
# MUMPS LU) solves each step; steps adapt. Where the pressure-controlled branch ends (a limit
# point: the fibre snaps) the fibre moves as in the experiment, by the damped (viscous) flow of
# its energy at that pressure,
#
#     k int grad(u - u_n) : grad(v) dX + dPi/du[v] = 0,      k = eta / dt,
#
# one implicit-Euler step per solve, until it settles in a stable equilibrium, which is recorded
# with the jump (`--snap relax`, the default). `--snap arc-length` follows the connected path
# instead, with PETSc's arc-length solver SNESNEWTONAL (the pressure free), through its unstable
# part. Every state is checkpointed, so an interrupted run continues with `--resume`.
#
# *Seeded by the axisymmetric solver.* The fibre and its loads are invariant under rotations
# about its axis, and so are the states the experiment shows: the axisymmetric solver with
# twist (`--kinematics axisymmetric`, `clce_fem.axisymmetric`) computes them exactly with 2D
# unknowns, a sample's whole programme in seconds to minutes. A 3D run (`--seed axisymmetric`,
# the default) runs it first, then starts each 3D pressure step from its state at that pressure
# revolved onto the 3D mesh, past a snap too; where the 3D Newton does not converge from it, or
# the 3D state is unstable, the 3D run falls back to its own stepping, arc length and flow. A
# fibre that balloons (no equilibrium past its last pressure maximum) ends with the status
# `ballooned` and that pressure: a result of the model, exit code 0.

# ## Imports
#
# `clce_fem` imports `mpi4py.MPI` before DOLFINx and PETSc, as the wheel needs.

from __future__ import annotations

import json
import sys
from pathlib import Path

from mpi4py import MPI

from clce_fem import checkpoint, geometry, runner
from clce_fem.cli import inflate_parser
from clce_fem.config import write_config
from clce_fem.loading import StepControl
from clce_fem.options import case_from_args
from clce_fem.params import ParameterError
from clce_fem.progress import progress_for
from clce_fem.solver import SolverOptions

# ## Command line
#
# The options (with units and defaults in `--help`) are those of `clce-fem inflate`, which runs
# this file; `--config run.toml` reads them from a TOML file.


def reduced(args, case, parser) -> int:
    """`--kinematics membrane|thickwall`: the reduced model's study (seconds)."""
    from clce_fem.study import run, summary_text, write_outputs

    study = run(case, args.kinematics)
    out = args.output or f"runs/{case.programme.alignment}-{args.kinematics}"
    write_outputs(study, out)
    write_config(args, out, parser)  # run.toml: repeat it exactly
    print(summary_text(study))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = inflate_parser()
    args = parser.parse_args(argv)
    comm = MPI.COMM_WORLD
    say = progress_for(args.quiet, comm)  # plain lines, or one live line on a terminal
    if args.resume:  # the interrupted run's own case, kinematics and mesh, from its run.json
        out = Path(args.resume)
        try:
            record = json.loads((out / "run.json").read_text())
            case = checkpoint.case_from_record(record["case"])
            args.mesh = record["mesh_level"]
            args.kinematics = record.get("kinematics", "3d")
            args.seed = "none"  # the seeded part already ran; the rest steps on its own
            # the run's own physics (runs from before the option had no penalty)
            args.bulk_ratio = record.get("solver", {}).get("bulk_ratio", 0.0)
        except (OSError, KeyError, ValueError) as err:
            print(f"error: --resume {out}: not a run folder with a run.json ({err})",
                  file=sys.stderr)
            return 2
    else:
        case = case_from_args(args)
        if args.kinematics in ("membrane", "thickwall"):
            return reduced(args, case, parser)
    try:
        mesh, seed = runner.check_options(args.kinematics, args.mesh, args.seed)
        if args.kinematics == "3d" and not args.resume:  # estimated cells vs memory
            geometry.check_mesh_size(case.geometry, mesh)
        options = SolverOptions(line_search=args.line_search, bulk_ratio=args.bulk_ratio)
        control = StepControl(stability=not args.no_stability, snap=args.snap)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if not args.resume:
        suffix = "-axisymmetric" if args.kinematics == "axisymmetric" else ""
        out = Path(args.output or f"runs/{case.programme.alignment}{suffix}")
        if comm.rank == 0:  # the effective options, to repeat the run exactly
            write_config(args, out, parser)
    g = case.geometry
    say(f"{case.programme.alignment} fibre: Rin {g.rin} mm, Rout {g.rout} mm, L0 {g.length} mm;"
        f" mu {case.material.mu:g} kPa, r {case.material.r:g}, alpha {case.material.alpha:g},"
        f" model {case.material.model}")

    # ## Mesh, problem and load stepping
    #
    # gmsh builds the tube (3D: `n_wall` tetrahedra through the wall, `n_circ` around, graded
    # axial layers; axisymmetric: the meridian section with the same wall and axial layers);
    # `clce_fem.runner.inflate` builds the problem, runs the seed and drives the stepping.
    try:
        result = runner.inflate(case, args.kinematics, mesh, out, seed=seed,
                                seed_mesh=args.seed_mesh, control=control, options=options,
                                resume=bool(args.resume), progress=say, comm=comm)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    say.close()

    # ## Summary
    rows = result.rows
    if rows:
        shortest = min(rows, key=lambda r: r["length_strain"])
        widest = max(rows, key=lambda r: r["diameter_strain"])
        say(f"summary: {len(rows)} states up to {rows[-1]['pressure_kPa']:g} kPa; "
            f"shortest: length strain {shortest['length_strain']:+.1%} at "
            f"{shortest['pressure_kPa']:g} kPa; max diameter strain "
            f"{widest['diameter_strain']:.1%}; final twist {rows[-1]['twist_deg']:+.1f} deg; "
            f"wavelength {rows[0]['wavelength_nm']:.0f} -> {rows[-1]['wavelength_nm']:.0f} nm;"
            f" {len(result.jumps)} jump(s)")
    if result.status == "ballooned":
        say(f"ballooned: no equilibrium above {result.limit_kPa:g} kPa ({result.stop_reason})")
    say(f"files: {out}/results.csv, {out}/fields.xdmf, {out}/run.json, {out}/run.toml "
        f"({result.timings['total_s']:.0f} s)")

    # ## Pictures
    #
    # With `--render`, the fibre in its predicted reflection colour at several pressures, a
    # montage, an animation and the curves against the reduced models (`clce_fem.render`; the
    # same as `python demos/render.py RUN_DIR` afterwards).
    if args.render and comm.rank == 0:
        from clce_fem.render import render_after_run

        render_after_run(out, say)
    return 0 if result.status in ("completed", "ballooned") else 3


if __name__ == "__main__":
    from clce_fem.parallel import run_collectively  # one rank fails: all ranks stop

    sys.exit(run_collectively(main))
