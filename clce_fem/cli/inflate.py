"""The ``clce-fem inflate`` command (and ``python demos/inflate.py``, its literate page): the
options, the case, and the run of :func:`clce_fem.solvers.runner.inflate` (3D or axisymmetric)
or of the reduced study (membrane, thickwall). Exit codes: 0 done (or ballooned), 2 bad input,
3 a run that could not go on (everything computed so far is written).

Examples
--------
>>> from clce_fem.cli.inflate import main
>>> main(["--alpha", "-1"])  # one line on stderr names the parameter
Traceback (most recent call last):
...
SystemExit: 2
>>> main(["--alignment", "twisted", "--kinematics", "axisymmetric", "--mesh", "coarse",
...       "--pmax", "20", "--output", "runs/tw-axi"])                # doctest: +SKIP
0
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

from clce_fem.cli.config import write_config
from clce_fem.cli.options import case_from_args
from clce_fem.cli.parsers import inflate_parser
from clce_fem.cli.progress import progress_for
from clce_fem.model.kinds import KINDS
from clce_fem.model.params import ParameterError
from clce_fem.output import checkpoint
from clce_fem.output.tables import read_csv
from clce_fem.run import inflate

# The finite-element modules are imported in main(), after the reduced kinematics have
# returned: `clce-fem inflate --kinematics thickwall` runs on a NumPy-only install.

#: The options a resumed run honours; every other one given with --resume is an error.
RESUME_OPTIONS: frozenset[str] = frozenset({"resume", "pmax", "quiet", "render", "config",
                                            "output"})


def reduced(args, case, parser) -> int:
    """``--kinematics membrane|thickwall``: the reduced model's study (seconds).

    Writes the study's files, run.json and run.toml into ``args.output`` (default
    ``runs/<alignment>-<kinematics>``) and prints the summary.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of :func:`~clce_fem.cli.parsers.inflate_parser`.
    case : Case
        Their case.
    parser : argparse.ArgumentParser
        Their parser (run.toml's keys).

    Returns
    -------
    int
        The exit code, 0.

    Examples
    --------
    >>> import tempfile
    >>> from clce_fem.cli.inflate import reduced
    >>> from clce_fem.cli.options import case_from_args
    >>> from clce_fem.cli.parsers import inflate_parser
    >>> parser = inflate_parser()
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     args = parser.parse_args(["--kinematics", "membrane", "--pmax", "20", "--output", tmp])
    ...     reduced(args, case_from_args(args), parser)
    twisted (right), membrane, model 1
      no snap under pressure control
      maximum contraction 0.5%, maximum diameter strain 2.2%
    0
    """
    from clce_fem.reduced.study import summary_text
    from clce_fem.run import inflate, write_study

    run = inflate(case, args.kinematics)
    out = args.output or f"runs/{case.programme.alignment}-{args.kinematics}"
    write_study(run.study, out)
    run.write(out)
    write_config(args, out, parser)  # run.toml: repeat it exactly
    print(summary_text(run.study))
    return 0


def reject_resume_options(args, parser) -> None:
    """Refuse the options a resumed run cannot honour (its case, kinematics, mesh and solver
    are the run's own; :data:`RESUME_OPTIONS` are allowed).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    parser : argparse.ArgumentParser
        Their parser (the defaults).

    Raises
    ------
    ParameterError
        One line naming the first such option.

    Examples
    --------
    >>> from clce_fem.cli.inflate import reject_resume_options
    >>> from clce_fem.cli.parsers import inflate_parser
    >>> parser = inflate_parser()
    >>> reject_resume_options(parser.parse_args(["--resume", "run", "--pmax", "80"]), parser)
    >>> reject_resume_options(parser.parse_args(["--resume", "run", "--alpha", "0.1"]), parser)
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: --alpha cannot change a resumed run ...
    """
    given = sorted(a.dest for a in parser._actions
                   if a.dest not in RESUME_OPTIONS and a.dest != "help"
                   and getattr(args, a.dest, None) != parser.get_default(a.dest))
    if given:
        raise ParameterError(f"--{given[0].replace('_', '-')} cannot change a resumed run (its "
                             "case, kinematics, mesh and solver are the run's own): allowed "
                             "with --resume: --pmax (extends the programme), --quiet, --render")


def resumed_case(args):
    """The case of the run to resume, from its run.json.

    Sets the run's kinematics, mesh and penalty in ``args`` (and ``seed`` "none").

    Parameters
    ----------
    args : argparse.Namespace
        ``args.resume``: the run folder; ``args.pmax`` (kPa), if given, extends the programme.

    Returns
    -------
    tuple of (Case, Path)
        The case and the run folder.

    Raises
    ------
    ParameterError
        Not a run folder, or ``pmax`` below the pressure reached.

    Examples
    --------
    >>> from clce_fem.cli.inflate import resumed_case
    >>> from clce_fem.cli.parsers import inflate_parser
    >>> args = inflate_parser().parse_args(["--resume", "runs/twisted", "--pmax", "80"])
    >>> case, out = resumed_case(args)  # a run folder with its run.json  # doctest: +SKIP
    >>> case.loading.pmax, args.seed                                  # doctest: +SKIP
    (80.0, 'none')
    """
    out = Path(args.resume)
    try:
        record = json.loads((out / "run.json").read_text())
        case = checkpoint.case_from_record(record["case"], legacy="derived" not in record)
        args.mesh = record["mesh_level"]
    except (OSError, KeyError, ValueError) as err:
        raise ParameterError(f"resume = {out}: not a run folder with a run.json ({err})"
                             ) from None
    args.kinematics = record.get("kinematics", "3d")
    args.seed = "none"  # the seeded part already ran; the rest steps on its own
    # the run's own physics (runs from before the option had no penalty)
    args.bulk_ratio = record.get("solver", {}).get("bulk_ratio", 0.0)
    if args.pmax is not None:
        table = out / "results.csv"
        rows = read_csv(table) if table.exists() else []
        reached = max((r["pressure_kPa"] for r in rows), default=0.0)
        if args.pmax < reached:
            raise ParameterError(f"pmax = {args.pmax:g} is out of range for the resumed run: "
                                 f"allowed >= {reached:g} kPa")
        case = replace(case, loading=replace(case.loading, pmax=args.pmax))
    return case, out


def main(argv: list[str] | None = None) -> int:
    """``clce-fem inflate [options]``; returns the exit code (0 done or ballooned, 2 bad
    input, 3 a run that could not go on).

    Examples
    --------
    >>> from clce_fem.cli.inflate import main
    >>> main(["--resume", "run", "--alpha", "0.1"])  # one line on stderr
    2
    >>> main(["--pmax", "-5"])  # a bad case value: one line on stderr too
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    parser = inflate_parser()
    args = parser.parse_args(argv)
    try:
        if args.resume:
            reject_resume_options(args, parser)
        case = None if args.resume else case_from_args(args)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return execute(case, args)


def execute(case, args) -> int:
    """Run a case with the other options of ``args``; returns the exit code.

    The sweep calls this for each of its cases.

    Parameters
    ----------
    case : Case or None
        The case (None with ``args.resume``: the resumed run's own).
    args : argparse.Namespace
        The parsed options of :func:`~clce_fem.cli.parsers.inflate_parser`.

    Returns
    -------
    int
        0 done or ballooned, 2 bad input, 3 a run that could not go on.

    Examples
    --------
    >>> from clce_fem.cli.inflate import execute
    >>> from clce_fem.cli.options import case_from_args
    >>> from clce_fem.cli.parsers import inflate_parser
    >>> args = inflate_parser().parse_args(["--kinematics", "axisymmetric", "--mesh", "coarse",
    ...                                     "--pmax", "20", "--quiet", "--output", "runs/a"])
    >>> execute(case_from_args(args), args)                           # doctest: +SKIP
    0
    """
    parser = inflate_parser()
    if args.render:
        from clce_fem.pictures.render import missing_pyvista

        if missing_pyvista() is not None:  # said before the run, not after it
            print(f"error: --render: {missing_pyvista()}", file=sys.stderr)
            return 2
    try:
        if args.resume:
            case, out = resumed_case(args)
        elif KINDS[args.kinematics].reduced:
            for name in ("mesh", "mesh_file", "seed", "seed_mesh"):
                if getattr(args, name, None) is not None:
                    raise ParameterError(
                        f"{name} = {getattr(args, name)!r} has no effect on --kinematics "
                        f"{args.kinematics}: it is an option of the finite elements "
                        "(--kinematics axisymmetric | 3d)")
            if args.control != "pressure":
                raise ParameterError(f"control = {args.control!r} is out of range for "
                                     f"--kinematics {args.kinematics}: allowed 'pressure' (the "
                                     "reduced models trace their whole equilibrium path, "
                                     "unstable branches included, in every run)")
            return reduced(args, case, parser)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    from mpi4py import MPI

    from clce_fem.fem import mesh as geometry
    from clce_fem.fem.numerics import SolverOptions
    from clce_fem.solvers import runner
    from clce_fem.solvers.control import StepControl

    comm = MPI.COMM_WORLD
    say = progress_for(args.quiet, comm)  # plain lines, or one live line on a terminal
    try:
        mesh, seed = runner.check_options(args.kinematics, args.mesh, args.seed)
        if args.kinematics == "3d" and not args.resume:  # estimated cells vs memory
            geometry.check_mesh_size(case.geometry, mesh)
        options = SolverOptions(line_search=args.line_search, bulk_ratio=args.bulk_ratio)
        control = StepControl(stability=not args.no_stability, snap=args.snap,
                              control=args.control)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if not args.resume:
        suffix = "-axisymmetric" if args.kinematics == "axisymmetric" else ""
        out = Path(args.output or f"runs/{case.programme.alignment}{suffix}")
        if comm.rank == 0:  # the effective options, to repeat the run exactly
            write_config(args, out, parser)
    say(header(case))

    # gmsh builds the tube (3D: `n_wall` tetrahedra through the wall, `n_circ` around, graded
    # axial layers; axisymmetric: the meridian section with the same wall and axial layers);
    # `clce_fem.inflate` builds the problem, runs the seed and drives the stepping.
    try:
        run = inflate(case, args.kinematics, mesh, out, seed=seed, seed_mesh=args.seed_mesh,
                      control=control, options=options, resume=bool(args.resume),
                      progress=say, comm=comm, mesh_file=args.mesh_file)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    say.close()
    if run.rows:
        say(summary_line(run))
    if run.status == "ballooned":
        say(f"ballooned: no equilibrium above {run.limit_kPa:g} kPa ({run.stop_reason})")
    say(f"files: {out}/results.csv, {out}/fields.vtkhdf (pyvista, ParaView), {out}/fields.xdmf, "
        f"{out}/run.json, {out}/run.toml "
        f"({run.timings['total_s']:.0f} s)")
    if args.render and comm.rank == 0:  # pictures must never fail a finished run
        from clce_fem.pictures.render import render_after_run

        render_after_run(out, say)
    return 0 if run.status in ("completed", "ballooned") else 3


def summary_line(run) -> str:
    """The line that ends a finite-element run: how far it went, the extremes, the jumps and
    the stability of its states (:func:`clce_fem.output.findings.describe`).

    Parameters
    ----------
    run : Run
        The finished run (at least one row).

    Returns
    -------
    str

    Examples
    --------
    >>> import clce_fem
    >>> from clce_fem.cli.inflate import summary_line
    >>> row = {"length_strain": -0.01, "diameter_strain": 0.05, "twist_deg": -20.0,
    ...        "wavelength_nm": 650.0, "path": "pressure"}
    >>> rows = [{**row, "pressure_kPa": 0.0, "stable": True, "negative_modes_m1": 0},
    ...         {**row, "pressure_kPa": 30.0, "stable": False, "negative_modes_m1": 2}]
    >>> print(summary_line(clce_fem.Run(clce_fem.make_case("twisted"), "axisymmetric", rows)))
    summary: 2 states up to 30 kPa; shortest: length strain -1.0% at 0 kPa; max diameter strain
    5.0%; final twist -20.0 deg; wavelength 650 -> 650 nm; 0 jump(s); 1 of 2 states unstable,
    first at 30 kPa, wavenumbers m = 1
    """
    from clce_fem.output.findings import describe, stability_findings

    rows = run.rows
    shortest = min(rows, key=lambda r: r["length_strain"])
    widest = max(rows, key=lambda r: r["diameter_strain"])
    return (f"summary: {len(rows)} states up to {rows[-1]['pressure_kPa']:g} kPa; "
            f"shortest: length strain {shortest['length_strain']:+.1%} at "
            f"{shortest['pressure_kPa']:g} kPa; max diameter strain "
            f"{widest['diameter_strain']:.1%}; final twist {rows[-1]['twist_deg']:+.1f} deg; "
            f"wavelength {rows[0]['wavelength_nm']:.0f} -> {rows[-1]['wavelength_nm']:.0f} nm;"
            f" {len(run.jumps)} jump(s); {describe(stability_findings(rows))}")


def header(case) -> str:
    """The run's first line: the geometry and every material and programme value it uses,
    the derived ones included (also in run.json's ``derived``), so that none is silent.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.cli.inflate import header
    >>> print(header(make_case("twisted")))
    twisted fibre (right, 18 deg/mm, theta0 14.95 deg, delta 0.2 rad, 8 helix samples): Rin 0.5
    mm, Rout 0.85 mm, L0 15.0 mm; mu 370 kPa, r 5.5, alpha 0.05, model 1, pointwise energy; tip
    load 5.886 mN, to 140 kPa in 10 kPa levels
    """
    g, m, pr, d = case.geometry, case.material, case.programme, case.derived()
    return (f"{pr.alignment} fibre ({pr.hand}, {pr.twist_density:g} deg/mm, theta0 "
            f"{d['theta0_deg']:.2f} deg, delta {d['delta_rad']:g} rad, {pr.ns} helix samples): "
            f"Rin {g.rin} mm, Rout {g.rout} mm, L0 {g.length} mm; mu {m.mu:g} kPa, r {m.r:g}, "
            f"alpha {m.alpha:g}, model {m.model}, "
            + ("relaxed by laminates" if m.relaxation == "laminate" else "pointwise energy")
            + f"; tip load {case.loading.tip_load:g} mN, "
            f"to {case.loading.pmax:g} kPa in {case.loading.dp:g} kPa levels")
