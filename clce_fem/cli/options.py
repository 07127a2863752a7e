"""Command-line options shared by every command (``demos/*.py``): the same names everywhere.

Bad input gives one line naming the parameter and its allowed range, and exit code 2.

Examples
--------
>>> from clce_fem.cli.options import Parser, add_case_arguments, case_from_args
>>> parser = Parser(prog="demo")
>>> add_case_arguments(parser)
>>> args = parser.parse_args(["--alignment", "circumferential", "--pmax", "30"])
>>> case_from_args(args).loading.pmax
30.0
"""

from __future__ import annotations

import argparse
import difflib
import sys

from clce_fem.model import presets
from clce_fem.model.params import Case, ParameterError, make_case


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line and exit code 2 (no traceback), with
    ``--config FILE``: a TOML file of the same options, overridden by the command line
    (:mod:`clce_fem.cli.config`).

    Examples
    --------
    >>> from clce_fem.cli.options import Parser
    >>> parser = Parser(prog="demo")
    >>> _ = parser.add_argument("--pmax", type=float)
    >>> parser.parse_args(["--pmax", "30"]).pmax
    30.0
    """

    def error(self, message: str):
        """Print ``error: message`` in one line (a mistyped option: with the nearest one) and
        exit with code 2.

        Examples
        --------
        >>> from clce_fem.cli.options import Parser
        >>> parser = Parser(prog="demo")
        >>> _ = parser.add_argument("--pmax", type=float)
        >>> parser.parse_args(["--pmx", "30"])  # stderr: ...; did you mean --pmax?
        Traceback (most recent call last):
        ...
        SystemExit: 2
        """
        if message.startswith("unrecognized arguments:"):  # a mistyped option: the nearest
            typed = next((w for w in message.split()[2:] if w.startswith("--")), None)
            close = difflib.get_close_matches(typed.split("=")[0], self._option_string_actions,
                                              n=1) if typed else []
            message += f"; did you mean {close[0]}?" if close else ""
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)

    def parse_args(self, args=None, namespace=None):
        """:func:`clce_fem.cli.config.parse_args_with_config`: ``--config FILE`` supplies the
        defaults.

        Examples
        --------
        >>> from clce_fem.cli.options import Parser
        >>> Parser(prog="demo").parse_args([]).config is None
        True
        """
        from clce_fem.cli.config import parse_args_with_config

        return parse_args_with_config(self, args, namespace)


def add_render_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--render``: pictures of the run when it ends
    (:func:`clce_fem.pictures.render.render_run`).

    Examples
    --------
    >>> import argparse
    >>> from clce_fem.cli.options import add_render_argument
    >>> parser = argparse.ArgumentParser()
    >>> add_render_argument(parser)
    >>> parser.parse_args(["--render"]).render
    True
    """
    p.add_argument("--render", action="store_true",
                   help="when the run ends, render a PNG per pressure, a montage and a GIF "
                        "into OUTPUT/render (needs pyvista)")


def add_case_arguments(p: argparse.ArgumentParser) -> None:
    """Add the case options: alignment, hand, twist density, model, geometry and material
    overrides, loading (units in the help texts; defaults are the paper's; the alignment is the
    twisted fibre's in every command).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.

    Examples
    --------
    >>> import argparse
    >>> from clce_fem.cli.options import add_case_arguments
    >>> parser = argparse.ArgumentParser()
    >>> add_case_arguments(parser)
    >>> args = parser.parse_args(["--rout", "0.9"])
    >>> args.alignment, args.rout, args.dp, args.ns
    ('twisted', 0.9, 10.0, 8)
    """
    p.add_argument("--alignment", default="twisted", choices=tuple(presets.SAMPLES),
                   help="director programme (default twisted), or one of the paper's "
                        "samples: twisted18, twisted9 also set the sample's twist density, "
                        "fitted mu and measured bias angle (any option given overrides only "
                        "itself)")
    p.add_argument("--model", type=int, default=1, choices=(1, 2),
                   help="1: non-ideal neo-classical; 2: Theory-2 with mu2 (default 1)")
    p.add_argument("--energy", default="neoclassical", choices=presets.ENERGIES,
                   help="neoclassical (default); gent: finite extensibility per helix sample; "
                        "gent-averaged: applied to the helix average (both need --jm)")
    p.add_argument("--jm", type=float,
                   help="Gent extensibility limit Jm of 2w/mu - 3 (dimensionless, > 0)")
    p.add_argument("--relaxation", default=None,
                   choices=presets.RELAXATIONS,
                   help="the energy at a material point: none, the pointwise one (the paper's); "
                        "laminate, relaxed by laminates where it loses ellipticity (the "
                        f"microstructure; default {presets.DEFAULT_RELAXATION})")
    p.add_argument("--hand", default=None, choices=presets.HANDS,
                   help="handedness of a twisted fibre (default right)")
    p.add_argument("--twist-density", type=float, default=None,
                   help="programmed twist density of a twisted fibre, deg/mm (default: the "
                        f"sample's, else {presets.TWIST_DENSITY_DEG_PER_MM:g}); the bias angle "
                        "follows it, atan(Rout tau0), unless --theta0 or a sample gives it")
    p.add_argument("--theta0", type=float,
                   help="mean director angle from the fibre axis, rad (default: the "
                        "alignment's; twisted: atan(Rout tau0), the sample's measured one)")
    p.add_argument("--no-tip-load", action="store_true",
                   help=f"no {presets.TIP_MASS_G:g} g clamp hanging from the tip")
    p.add_argument("--pmax", type=float, help="maximum pressure, kPa (default: the sample's)")
    p.add_argument("--dp", type=float, default=presets.PRESSURE_STEP_KPA,
                   help=f"pressure step, kPa (default {presets.PRESSURE_STEP_KPA:g})")
    for name, unit in (("rin", "mm"), ("rout", "mm"), ("length", "mm"), ("mu", "kPa"),
                       ("r", "anisotropy, > 1"), ("alpha", "non-ideality, >= 0"),
                       ("mu2", "kPa, model 2"), ("delta", "helix wobble amplitude, rad")):
        p.add_argument(f"--{name}", type=float, help=f"override ({unit}; default: the paper's)")
    p.add_argument("--ns", type=int, default=8, help="helix samples per point (default 8)")


def case_from_args(args: argparse.Namespace) -> Case:
    """The :class:`~clce_fem.model.params.Case` of parsed options; a bad value prints one line
    and exits with code 2.

    Examples
    --------
    >>> from clce_fem.cli.options import case_from_args
    >>> from clce_fem.cli.parsers import inflate_parser
    >>> case = case_from_args(inflate_parser().parse_args(["--alignment", "twisted9"]))
    >>> case.programme.twist_density
    9.0
    >>> case_from_args(inflate_parser().parse_args(["--alpha", "-1"]))  # stderr: one line
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    try:
        return make_case(args.alignment, hand=args.hand, twist_density=args.twist_density,
                         model=args.model, rin=args.rin, rout=args.rout, length=args.length,
                         mu=args.mu, r=args.r, alpha=args.alpha, mu2=args.mu2,
                         delta=args.delta, theta0=args.theta0, ns=args.ns, pmax=args.pmax,
                         dp=args.dp,
                         tip_load=not args.no_tip_load, energy=args.energy, jm=args.jm,
                         relaxation=args.relaxation)
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
