"""The ``clce-fem program`` command (and ``python demos/program.py``): simulate the
programming, compare its directors with the paper's profile, inflate the programmed fibre.

Examples
--------
>>> from clce_fem.cli.program import main
>>> main(["--protocol", "stretch", "--pmax", "20", "--quiet", "--output", "runs/p"])
...                                                               # doctest: +SKIP
0
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from mpi4py import MPI

from clce_fem.cli.config import write_config
from clce_fem.cli.parsers import program_parser
from clce_fem.cli.progress import progress_for
from clce_fem.model.params import ParameterError
from clce_fem.output.tables import atomic_write, read_csv, write_csv
from clce_fem.programming import compare
from clce_fem.programming import inflations as study
from clce_fem.programming.protocol import Protocol
from clce_fem.programming.simulate import program

# ## Command line
#
# Bad input (a value out of range, a programming pressure past the longitudinal fibre's
# ballooning, a mesh too large for the memory, a kinematics without programmed networks) gives
# one line naming the parameter and exit code 2, before any file is written.


def main(argv: list[str] | None = None) -> int:
    """``clce-fem program [options]``; returns the exit code (0 done, 2 bad input, 3 a 3D run
    that could not go on).

    Examples
    --------
    >>> from clce_fem.cli.program import main
    >>> main(["--relaxed", "0"])  # stderr: relaxed = 0.0: allowed 0 < relaxed <= 1
    2
    """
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
    # `clce_fem.reduced.paths.pressure_sweep` (pressure control: a snap is taken as in the
    # experiment and recorded; a pressure maximum ends the sweep as ballooning). The programmed
    # fibre's energy is the re-referenced one above, on its released geometry; the prescribed
    # fibre is the paper's (Table 1 geometry, profile and shear modulus).
    try:
        inf = study.inflate_both(prog, args.pmax, args.dp, args.length)
        if three_d:  # the mesh-size guard (estimated cells vs memory), before any file
            from clce_fem.fem import mesh as geometry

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
    rows = compare.comparison(prog, inf.case, inf.prescribed)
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
    say(compare.comparison_table(rows))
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
        rec = compare.record(prog, inf, rows)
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
        from clce_fem.fem.fibre import FibreProblem
        from clce_fem.fem.gmshmesh import build_mesh
        from clce_fem.solvers.inflation import Inflation, StepControl

        t1 = time.perf_counter()
        fibre = build_mesh(inf.case.geometry, args.mesh, comm=comm)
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
