"""The ``clce-fem membrane`` command (and ``python demos/membrane.py``): the reduced-model
study of a case; with ``--kinematics axisymmetric|3d`` the finite-element run of
``clce-fem inflate``.
"""

from __future__ import annotations

import argparse
import time

from clce_fem.cli import inflate as inflate_command
from clce_fem.cli.config import write_config
from clce_fem.cli.options import add_case_arguments, case_from_args
from clce_fem.cli.parsers import membrane_parser
from clce_fem.reduced.study import summary_text
from clce_fem.run import inflate, write_study

# ## Command line
#
# Bad input must give one line naming the parameter and its allowed range, and exit code 2 (no
# traceback), whether argparse or the parameter checks of `clce_fem.model.params` catch it.


def inflate_argv(args: argparse.Namespace) -> list[str]:
    """The `clce-fem inflate` options of the parsed case options `args` (and `--kinematics`,
    `--output` if given): every case option explicit, so this command's defaults hold."""
    case_options = argparse.ArgumentParser(add_help=False)
    add_case_arguments(case_options)
    argv = ["--kinematics", args.kinematics]
    for action in case_options._actions:
        value = getattr(args, action.dest)
        if action.nargs == 0:  # a flag
            argv += [action.option_strings[0]] if value else []
        elif value is not None:
            argv += [action.option_strings[0], repr(value) if isinstance(value, float)
                     else str(value)]
    return argv + (["--output", args.output] if args.output else [])


def main(argv: list[str] | None = None) -> int:
    parser = membrane_parser()  # the options of `clce-fem membrane`, which runs this file
    args = parser.parse_args(argv)
    if args.kinematics in ("axisymmetric", "3d"):  # the finite-element run: clce-fem inflate
        given = [f"--{dest.replace('_', '-')}" for dest in ("n_quad", "no_paths")
                 if getattr(args, dest) != parser.get_default(dest)]
        if given:
            parser.error(f"{given[0]} is an option of the reduced models (membrane, "
                         f"thickwall), not of kinematics {args.kinematics}")
        return inflate_command.main(inflate_argv(args))
    args.output = args.output or "runs/membrane"
    if args.n_quad < 2:
        parser.error(f"n_quad = {args.n_quad} is out of range: allowed integer >= 2")
    case = case_from_args(args)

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
    files.append(run.write(args.output)[-1])  # run.json: clce_fem.Run.open reads it back
    files.append(write_config(args, args.output, parser))  # run.toml: repeat it exactly

    # ## Summary
    print(summary_text(study))
    print(f"  time {time.perf_counter() - t0:.2f} s (inflation sweep "
          f"{study.timings['inflation_s']:.2f} s); files in {args.output}: "
          + ", ".join(f.name for f in files))
    return 0
