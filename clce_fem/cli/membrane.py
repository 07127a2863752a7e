"""The ``clce-fem membrane`` command (and ``python demos/membrane.py``): the reduced-model
study of a case; with ``--kinematics axisymmetric|3d`` the finite-element run of
``clce-fem inflate``.

Examples
--------
>>> from clce_fem.cli.membrane import main
>>> main(["--alignment", "twisted", "--pmax", "40", "--output", "runs/m"])  # doctest: +SKIP
twisted (right), membrane, model 1
...
0
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from clce_fem.cli import inflate as inflate_command
from clce_fem.cli.config import write_config
from clce_fem.cli.options import add_case_arguments, case_from_args
from clce_fem.cli.parsers import inflate_parser, membrane_parser
from clce_fem.reduced.study import summary_text
from clce_fem.run import inflate, write_study

# ## Command line
#
# Bad input must give one line naming the parameter and its allowed range, and exit code 2 (no
# traceback), whether argparse or the parameter checks of `clce_fem.model.params` catch it.


def inflate_options(args: argparse.Namespace) -> argparse.Namespace:
    """The ``clce-fem inflate`` options of a ``clce-fem membrane`` command line.

    The case options of ``args`` (this command's defaults hold) and its ``--kinematics`` and
    ``--output``; inflate's defaults for the rest.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of :func:`~clce_fem.cli.parsers.membrane_parser`.

    Returns
    -------
    argparse.Namespace

    Examples
    --------
    >>> from clce_fem.cli.membrane import inflate_options
    >>> from clce_fem.cli.parsers import membrane_parser
    >>> args = membrane_parser().parse_args(["--kinematics", "3d", "--pmax", "40"])
    >>> options = inflate_options(args)
    >>> options.kinematics, options.alignment, options.pmax, options.seed
    ('3d', 'twisted', 40.0, None)
    """
    ns = inflate_parser().parse_args([])
    case_options = argparse.ArgumentParser(add_help=False)
    add_case_arguments(case_options)
    for action in case_options._actions:
        if action.dest != "help":
            setattr(ns, action.dest, getattr(args, action.dest))
    ns.kinematics, ns.output = args.kinematics, args.output
    return ns


def main(argv: list[str] | None = None) -> int:
    """``clce-fem membrane [options]``: the reduced study, or with ``--kinematics
    axisymmetric|3d`` the finite-element run of ``clce-fem inflate``; returns the exit code.

    Examples
    --------
    >>> from clce_fem.cli.membrane import main
    >>> main(["--kinematics", "3d", "--n-quad", "4"])  # a reduced model's option
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    parser = membrane_parser()  # the options of `clce-fem membrane`, which runs this file
    args = parser.parse_args(argv)
    if args.kinematics in ("axisymmetric", "3d"):  # the finite-element run: clce-fem inflate
        given = [f"--{dest.replace('_', '-')}" for dest in ("n_quad", "no_paths")
                 if getattr(args, dest) != parser.get_default(dest)]
        if given:
            parser.error(f"{given[0]} is an option of the reduced models (membrane, "
                         f"thickwall), not of kinematics {args.kinematics}")
        return inflate_command.execute(case_from_args(args), inflate_options(args))
    args.output = args.output or "runs/membrane"
    if args.n_quad < 2:
        parser.error(f"n_quad = {args.n_quad} is out of range: allowed integer >= 2")
    return execute(case_from_args(args), args)


def execute(case, args: argparse.Namespace) -> int:
    """The reduced study of a case with the other options of ``args``; returns the exit code.

    Writes the study's files, run.json and run.toml into ``args.output`` (default
    ``runs/membrane``) and prints the summary. The sweep calls this for each of its cases.

    Parameters
    ----------
    case : Case
        The case.
    args : argparse.Namespace
        The parsed options of :func:`~clce_fem.cli.parsers.membrane_parser`.

    Examples
    --------
    >>> import tempfile
    >>> from clce_fem.cli.membrane import execute
    >>> from clce_fem.cli.options import case_from_args
    >>> from clce_fem.cli.parsers import membrane_parser
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     args = membrane_parser().parse_args(["--pmax", "20", "--no-paths", "--output", tmp])
    ...     execute(case_from_args(args), args)
    twisted (right), membrane, model 1
    ...
    0
    """
    parser = membrane_parser()
    args.output = args.output or "runs/membrane"

    # ## Pressure control, jumps and the equilibrium paths
    #
    # `run` raises the pressure level by level from the previous state (Newton with a
    # positive-definite-Hessian check), detects where the branch ends, finds the state the
    # fibre snaps to by energy descent, deflates back, and traces the equilibrium paths by
    # arc-length continuation.
    t0 = time.perf_counter()
    run = inflate(case, args.kinematics, n_quad=args.n_quad, paths=not args.no_paths)
    study = run.study
    files = write_study(study, args.output)
    run.write(args.output)  # run.json: clce_fem.Run.open reads it back
    files.append(Path(args.output) / "run.json")
    files.append(write_config(args, args.output, parser))  # run.toml: repeat it exactly

    # ## Summary
    print(summary_text(study))
    print(f"  time {time.perf_counter() - t0:.2f} s (inflation sweep "
          f"{study.timings['inflation_s']:.2f} s); files in {args.output}: "
          + ", ".join(f.name for f in files))
    return 0
