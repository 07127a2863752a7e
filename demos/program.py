# # Simulating the programming of a CLCE hollow fibre, then inflating it
#
# In the paper the director programme of a fibre is *made*, not drawn: the polydomain fibre
# is stretched to twice its length (**stretch** -> longitudinal), stretched and then twisted
# (**stretch-twist** -> twisted), or a longitudinal fibre is inflated at 65 C to its length
# minimum (**inflate** -> circumferential), and held while boronic-ester bond exchange lets the
# network relax around the imposed state. The paper then *assumes* the resulting helix profile,
# `theta(s) = theta0 + delta sin(2 pi s)` with `delta` = 0.15 (longitudinal), 0.05
# (circumferential), 0.2 (twisted) and, for twisted fibres, `theta0 = atan(Rout tau0)`.
#
# This demo simulates the programming instead (`clce_fem.programming`), measures the director
# field it produces against those assumptions and the paper's measurements, and inflates the
# programmed fibre beside the prescribed-profile fibre (thick-wall model; with
# `--kinematics 3d` also the 3D finite-element model).
#
# Usage:
#
#     python demos/program.py --protocol stretch|stretch-twist|inflate [--stretch 2]
#         [--twist-density 18] [--hand right|left] [--pressure P] [--relaxed 1]
#         [--pmax P] [--dp DP] [--length L]
#         [--kinematics thickwall|3d [--mesh coarse|default|fine]] [--output DIR] [--quiet]
#     clce-fem program ...                                   # the same command
#
# Files in DIR (default `runs/program-<protocol>`): `programmed.csv` and `prescribed.csv`
# (thick-wall inflation, columns `pressure_kPa, length_strain, diameter_strain, twist_deg,
# thickness_ratio, wavelength_nm, stable` + extras), `programming.json` (protocol, statistics
# against the paper, geometries of the source, programmed and released fibre, history),
# `curves.png`, `run.toml`; with `--kinematics 3d` the 3D run in `DIR/3d` (as
# `demos/inflate.py`). `--kinematics axisymmetric` is refused (exit code 2): the programmed
# fibre's networks (directors varying with the radius, the old network's map for `relaxed < 1`)
# exist only in the 3D problem, not in the axisymmetric one. `--3d` is the old name of
# `--kinematics 3d`.
# Units: mm, kPa, deg (twist density deg/mm), nm.
#
# ## The model of the programming
#
# *Impose.* The source fibre (its paper's helix profile, e.g. the polydomain `theta = 2 pi s`)
# is deformed far from the rig's clamps, so the thick-wall semi-inverse kinematics are exact:
#
#     r(R)^2 = a^2 + (R^2 - Rin^2)/lam,   theta = Theta + tau Z,   z = lam Z,
#
# with `lam` ramped to `--stretch` and then (stretch-twist) `tau` to `--twist-density` times
# `lam` (deg per mm of the stretched fibre), the inner radius `a` free; or (inflate) the
# pressure raised until the length is smallest, everything free. At every step each helix
# sample's director `n_k` minimises the non-ideal neo-classical energy at the current `F_p`:
# the polydomain's directors turn toward the stretch.
#
# *Re-reference.* Bond exchange makes a fraction `f` (`--relaxed`) of the network stress free
# in the held state, with the directors it has there as its new `n0`; the rest keeps its old
# reference. The energy per volume of the programmed state is then
#
#     W(F) = f Wbar(F; n0 = n_k(F_p)) + (1 - f) Wbar(F F_p; n0_old)
#
# (`clce_fem.network`). *Release.* With `f < 1` the free tube springs partly back to the
# zero-pressure equilibrium of `W`; that released tube is cut to `--length`, mounted on the
# needle, capped (0.6 g tip clamp) and inflated.
#
# *Statistics.* At each radius the samples' order tensor `Q = <n n>` gives the bias angle
# (its principal direction in the tangent plane), the order parameter `S = (3 q_max - 1)/2`,
# and the rms wobble of the samples about the bias; `delta = sqrt(2) rms` is the amplitude of
# the paper's `theta0 + delta sin 2 pi s` with that rms. The helix pitch scales with the radial
# stretch of the outer layers (physics.md section 6), which predicts the programmed fibre's
# initial wavelength from the source's.
#
# Stated simplifications (`clce_fem.programming`): the 65 C programming uses room-temperature
# parameters; the rig's clamps are not modelled; the two networks of `f < 1` minimise their
# directors separately. The order parameter the paper measures (0.58-0.63) is the *molecular*
# order of the mesogens, which the model does not contain: its `S` is only that of the network
# director over one helix pitch.

# ## Imports
#
# The DOLFINx wheel needs `mpi4py.MPI` imported before dolfinx or petsc4py (the 3D part).

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from mpi4py import MPI

from clce_fem import programming_study as study
from clce_fem.cli import program_parser
from clce_fem.config import write_config
from clce_fem.io import atomic_write, read_csv, write_csv
from clce_fem.params import ParameterError
from clce_fem.programming import Protocol, program
from clce_fem.progress import progress_for

# ## Command line
#
# Bad input (a value out of range, a programming pressure past the longitudinal fibre's
# ballooning, a mesh too large for the memory, a kinematics without programmed networks) gives
# one line naming the parameter and exit code 2, before any file is written.


def main(argv: list[str] | None = None) -> int:
    parser = program_parser()  # the options of `clce-fem program`, which runs this file
    args = parser.parse_args(argv)
    if args.kinematics == "axisymmetric":
        parser.error("kinematics = 'axisymmetric' is not available for a programmed fibre: the "
                     "axisymmetric problem has no re-referenced networks (radius-dependent "
                     "directors, the old network for relaxed < 1); allowed thickwall | 3d")
    three_d = args.kinematics == "3d"
    comm = MPI.COMM_WORLD
    root = comm.rank == 0
    say = progress_for(args.quiet, comm)

    # ## 1. Programming (seconds)
    #
    # `program` imposes the protocol in small steps (each sample's director follows
    # continuously), re-references the network and releases it.
    t0 = time.perf_counter()
    try:
        protocol = Protocol(args.protocol, stretch=args.stretch,
                            twist_density=args.twist_density, hand=args.hand,
                            pressure=args.pressure, relaxed=args.relaxed)
        prog = program(protocol)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    t_prog = time.perf_counter() - t0

    # ## 2. Inflation of the programmed and of the prescribed fibre (thick-wall model)
    #
    # Both are cut to the same length and inflated from 0 to `pmax` in steps `dp` by
    # `pathfollow.pressure_sweep` (pressure control: a snap is taken as in the experiment and
    # recorded; a pressure maximum ends the sweep as ballooning). The programmed fibre's energy
    # is the re-referenced one above, on its released geometry; the prescribed fibre is the
    # paper's (Table 1 geometry, profile and shear modulus).
    try:
        inf = study.inflate_both(prog, args.pmax, args.dp, args.length)
        if three_d:  # the mesh-size guard (estimated cells vs memory), before any file
            from clce_fem import geometry

            geometry.check_mesh_size(inf.case.geometry, args.mesh)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    t_inf = time.perf_counter() - t0 - t_prog
    out = Path(args.output or f"runs/program-{protocol.name}")

    # ## The programmed fibre against the paper
    #
    # The director statistics of the programmed fibre, of the paper's prescribed profile
    # (evaluated the same way) and the value the paper assumes or measures.
    rows = study.comparison(prog, inf.case, inf.prescribed)
    gs, gp, gr = prog.source.geometry, prog.programmed_geometry(), prog.released_geometry()
    how = (f"inflated to {prog.programming_pressure:g} kPa" if protocol.name == "inflate"
           else f"stretch {protocol.stretch:g}")
    if protocol.name == "stretch-twist":
        how += f", twist {protocol.twist_density:g} deg/mm ({protocol.hand})"
    say(f"{protocol.name}: {protocol.source} -> {protocol.target}; {how}, relaxed "
        f"{protocol.relaxed:g} ({t_prog:.2f} s)")
    say(f"  source Rin/Rout/L {gs.rin:.3f}/{gs.rout:.3f}/{gs.length:.2f} mm -> programmed "
        f"{gp.rin:.3f}/{gp.rout:.3f}/{gp.length:.2f} -> released "
        f"{gr.rin:.3f}/{gr.rout:.3f}/{gr.length:.2f} mm (cut to {inf.case.geometry.length:g})")
    if inf.case.geometry.length > gr.length:
        say(f"  note: the cut length {inf.case.geometry.length:g} mm is longer than the "
            f"programmed tube ({gr.length:.2f} mm); the thick-wall strains do not depend on "
            "it (the tip rotation scales with it); set --length to change it")
    say(study.comparison_table(rows))
    say(study.summary_lines(inf))

    # ## Files
    #
    # `programmed.csv` has both wavelengths: `wavelength_nm` from the target's measured
    # initial wavelength (comparable with the prescribed fibre and the experiments) and
    # `wavelength_predicted_nm` from the one the programming predicts. `curves.png` draws
    # both fibres (and both wavelengths) with the paper's observations of the target fibre
    # as gold stars, at the pressures where the paper reports them.
    prog_rows = study.programmed_rows(inf)
    if root:
        out.mkdir(parents=True, exist_ok=True)
        write_csv(out / "programmed.csv", prog_rows)
        write_csv(out / "prescribed.csv", inf.sweep_prescribed.rows)
        rec = study.record(prog, inf, rows)
        rec["timings"] = {"programming_s": t_prog, "inflation_s": t_inf}
        rec["command"] = " ".join(["demos/program.py", *(argv if argv is not None
                                                          else sys.argv[1:])])
        atomic_write(out / "programming.json", json.dumps(rec, indent=1, default=float))
        write_config(args, out, parser)
        study.plot_inflations(out / "curves.png", inf, protocol)

    # ## 3. The 3D inflation of the programmed fibre (`--kinematics 3d`, minutes)
    #
    # The released fibre's geometry is meshed (clamp and cap included) and every quadrature
    # point gets the networks of its radius (`Programmed.networks_3d`: the re-referenced
    # directors and, for `relaxed < 1`, the old network's map, in Cartesian components). The
    # load stepping is that of `demos/inflate.py` (adaptive steps, arc length through snaps,
    # checkpoints); the results go to `DIR/3d` and onto the curves.
    status = 0
    if three_d:
        from clce_fem import geometry
        from clce_fem.loading import Inflation, StepControl
        from clce_fem.solver import FibreProblem

        t1 = time.perf_counter()
        fibre = geometry.build_mesh(inf.case.geometry, args.mesh, comm=comm)
        problem = FibreProblem(inf.case, fibre, networks=prog.networks_3d)
        say(f"3D: mesh '{args.mesh}' with {fibre.num_cells} cells on {comm.size} rank(s), "
            f"set-up {time.perf_counter() - t1:.1f} s")
        inflation = Inflation(problem, out / "3d",
                              StepControl(stability=not args.no_stability), progress=say)
        extra = {"mesh_level": args.mesh, "protocol": protocol.name,
                 "programming": str(out / "programming.json")}
        inflation.write_record(extra)
        result = inflation.run()
        inflation.write_record(extra)
        say.close()
        say(f"3D: {len(result.rows)} states up to {result.rows[-1]['pressure_kPa']:g} kPa, "
            f"status {result.status} ({result.timings.get('total_s', 0):.0f} s)")
        if root and (out / "3d" / "results.csv").exists():
            fem = read_csv(out / "3d" / "results.csv")
            study.plot_inflations(out / "curves.png", inf, protocol, fem,
                                  f"programmed, 3D ({args.mesh} mesh)")
        status = 0 if result.status in ("completed", "ballooned") else 3  # ballooned: a result
    say(f"files in {out}: programmed.csv, prescribed.csv, programming.json, curves.png, "
        f"run.toml{', 3d/' if three_d else ''} ({time.perf_counter() - t0:.1f} s)")
    return status


if __name__ == "__main__":
    from clce_fem.parallel import run_collectively  # one rank fails: all ranks stop

    sys.exit(run_collectively(main))
