# # Inflating a programmed CLCE hollow fibre: the reduced (membrane and thick-wall) models
#
# This demo inflates one of the paper's cholesteric liquid-crystal-elastomer hollow fibres with
# a semi-analytic model and writes the results a user (or the 3D solver's validation) needs:
#
# * the **membrane balloon** of the paper (`--kinematics membrane`): one homogeneous
#   deformation `F = [[lam, 0, 0], [gamma, eta, 0], [0, 0, 1/(lam eta)]]` of the whole wall;
# * the **thick-wall semi-inverse model** (`--kinematics thickwall`): the exact inflation,
#   extension and torsion of a long incompressible tube, `r(R)^2 = a^2 + (R^2 - Rin^2)/lam`,
#   integrated through the wall by Gauss quadrature.
#
# Both minimise the helix-averaged non-ideal neo-classical energy (model 1, or Theory-2 with
# `--model 2`) minus the pressure work and the work of the 0.6 g clamp hanging from the tip.
# Units: mm, kPa, mN; twist in degrees; wavelengths in nm.
#
# Usage (defaults are the paper's sample and parameters for the alignment):
#
#     python demos/membrane.py --alignment longitudinal [--kinematics membrane|thickwall]
#         [--model 1|2] [--hand left|right] [--twist-density 18] [--no-tip-load]
#         [--pmax 140] [--dp 10] [--output DIR] [--rin --rout --length --mu --r --alpha
#         --mu2 --delta --ns]
#
# Files in DIR (default `runs/membrane`): `inflation.csv` and `deflation.csv` (pressure
# control, columns `pressure_kPa, length_strain, diameter_strain, twist_deg, thickness_ratio,
# wavelength_nm, stable` + extras), `path_<k>.csv` (equilibrium paths by arc-length
# continuation, with the unstable states), `summary.json` and `curves.png`.
#
# With `--kinematics axisymmetric|3d` this command is `clce-fem inflate` with the same case
# options (this command's defaults, e.g. the longitudinal alignment): the finite-element run,
# its files and output folder. `--n-quad` and `--no-paths` belong to the reduced models and
# are then an error; for the finite-element options (`--mesh`, `--seed`, ...) run
# `clce-fem inflate` itself.

# ## Imports

from __future__ import annotations

import argparse
import sys
import time

from clce_fem import cli
from clce_fem.cli import membrane_parser
from clce_fem.config import write_config
from clce_fem.options import add_case_arguments, case_from_args
from clce_fem.study import run, summary_text, write_outputs

# ## Command line
#
# Bad input must give one line naming the parameter and its allowed range, and exit code 2 (no
# traceback), whether argparse or the parameter checks of `clce_fem.params` catch it.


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
        return cli.inflate(inflate_argv(args))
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
    study = run(case, args.kinematics, n_quad=args.n_quad, paths=not args.no_paths)
    files = write_outputs(study, args.output)
    files.append(write_config(args, args.output, parser))  # run.toml: repeat it exactly

    # ## Summary
    print(summary_text(study))
    print(f"  time {time.perf_counter() - t0:.2f} s (inflation sweep "
          f"{study.timings['inflation_s']:.2f} s); files in {args.output}: "
          + ", ".join(f.name for f in files))
    return 0


if __name__ == "__main__":
    from clce_fem.parallel import run_collectively  # one rank fails: all ranks stop

    sys.exit(run_collectively(main))
