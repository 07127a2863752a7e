"""The options of every ``clce-fem`` command, one parser per command: the same names, units
and defaults whichever entry point (``clce-fem``, ``demos/*.py``, a sweep) runs it.

Examples
--------
>>> from clce_fem.cli.parsers import inflate_parser
>>> args = inflate_parser().parse_args(["--kinematics", "axisymmetric", "--pmax", "40"])
>>> args.kinematics, args.pmax, args.mesh, args.snap
('axisymmetric', 40.0, None, 'path')
"""

from __future__ import annotations

import argparse

from clce_fem.cli.options import Parser, add_case_arguments, add_render_argument
from clce_fem.fem.numerics import BULK_RATIO
from clce_fem.model.kinds import KINDS
from clce_fem.model.presets import (
    CONTROLS,
    DEFAULT_LINE_SEARCH,
    DEFAULT_SNAP,
    LINE_SEARCHES,
    SNAP_METHODS,
)

COMMANDS: dict[str, str] = {
    "inflate": "finite-element inflation of a fibre: 3d (seeded) or axisymmetric (DOLFINx)",
    "membrane": "membrane or thick-wall reduced model of the same case (seconds)",
    "program": "simulate the programming (stretch, stretch-twist, inflate), then inflate",
    "render": "pictures and curves of a run folder, 3D or axisymmetric (pyvista)",
    "validate": "regenerate the validation page and run the slow checks",
    "sweep": "several cases over one option (any kinematics), one table (sweep.csv)",
    "mesh": "write a mesh level of a fibre: gmsh .msh, XDMF, .geo_unrolled, mesh.json",
}
UNITS = ("units: lengths mm, moduli and pressures kPa, forces mN, twist deg, wavelengths nm; "
         "twist density deg/mm")


def _mesh_levels(kinematics: tuple[str, ...] = ("3d",)) -> tuple[str, ...]:
    names: list[str] = []
    try:
        for k in kinematics:
            names += [n for n in KINDS[k].level_names() if n not in names]
    except ImportError:  # pragma: no cover - no mpi4py: the finite elements are not installed
        return ("coarse", "default", "fine")
    return tuple(names)


#: Every model kind, the same option in every command (:data:`clce_fem.model.kinds.KINDS`).
ALL_KINEMATICS: tuple[str, ...] = tuple(KINDS)
#: The inflations ``clce-fem program`` offers after programming (the thick-wall one always
#: runs; axisymmetric is refused with its reason: demos/program.py).
PROGRAM_KINEMATICS: tuple[str, ...] = ("thickwall", "axisymmetric", "3d")


def add_kinematics_argument(p: Parser, default: str) -> None:
    """Add ``--kinematics membrane|thickwall|axisymmetric|3d`` (one meaning in every command).

    Examples
    --------
    >>> from clce_fem.cli.options import Parser
    >>> from clce_fem.cli.parsers import add_kinematics_argument
    >>> parser = Parser(prog="demo")
    >>> add_kinematics_argument(parser, "thickwall")
    >>> parser.parse_args([]).kinematics
    'thickwall'
    """
    p.add_argument("--kinematics", default=default, choices=ALL_KINEMATICS,
                   help="model kind: membrane balloon, thick-wall tube (seconds), axisymmetric "
                        "finite elements with twist (seconds to minutes), 3d finite elements "
                        f"(minutes to hours); default {default}")


class InflateParser(Parser):
    """The parser of ``clce-fem inflate``: :class:`~clce_fem.cli.options.Parser` that also
    refuses ``--mesh`` with ``--mesh-file`` (from the command line or a ``--config`` file
    alike).

    Examples
    --------
    >>> from clce_fem.cli.parsers import inflate_parser
    >>> type(inflate_parser()).__name__
    'InflateParser'
    """

    def parse_args(self, args=None, namespace=None):
        """Parse, then refuse ``--mesh`` given with ``--mesh-file`` (exit code 2).

        Examples
        --------
        >>> from clce_fem.cli.parsers import inflate_parser
        >>> inflate_parser().parse_args(["--mesh", "coarse", "--mesh-file", "mesh.msh"])
        Traceback (most recent call last):
        ...
        SystemExit: 2
        """
        parsed = super().parse_args(args, namespace)
        if getattr(parsed, "mesh", None) is not None and getattr(parsed, "mesh_file", None):
            self.error(f"mesh = {parsed.mesh!r} and mesh_file = '{parsed.mesh_file}' are both "
                       "given: allowed one of --mesh LEVEL or --mesh-file PATH")
        return parsed


def inflate_parser() -> Parser:
    """Options of ``clce-fem inflate`` and ``demos/inflate.py``.

    Examples
    --------
    >>> from clce_fem.cli.parsers import inflate_parser
    >>> args = inflate_parser().parse_args([])
    >>> args.alignment, args.kinematics, args.seed, args.line_search
    ('twisted', '3d', None, 'basic')
    """
    p = InflateParser(prog="clce-fem inflate", epilog=UNITS,
                      description="Inflate a programmed CLCE hollow fibre (3D finite elements)")
    add_case_arguments(p)
    add_kinematics_argument(p, "3d")
    p.add_argument("--mesh", default=None, choices=_mesh_levels(("3d", "axisymmetric")),
                   help="mesh level (default: default for 3d, fine for axisymmetric); 3d: "
                        "<level>-p2 the same with curved (quadratic) geometry; axisymmetric "
                        "also finer, finest, ultra")
    p.add_argument("--mesh-file", default=None, metavar="PATH",
                   help="run on the mesh of this gmsh .msh instead of a --mesh level: one "
                        "written by 'clce-fem mesh' or made in gmsh with the same physical "
                        "group names (2D: --kinematics axisymmetric, 3D: 3d; its rin, rout, "
                        "length must be the case's)")
    p.add_argument("--seed", default=None, choices=("axisymmetric", "none"),
                   help="3d: start every pressure step from the axisymmetric run's state at "
                        "that pressure, revolved (axisymmetric, the default for 3d), or from "
                        "the 3D run's own predictor (none)")
    p.add_argument("--seed-mesh", default=None, choices=_mesh_levels(("axisymmetric",)),
                   help="--seed axisymmetric: the axisymmetric mesh level (default fine)")
    p.add_argument("--output", default=None,
                   help="output directory (default runs/<alignment>, axisymmetric "
                        "runs/<alignment>-axisymmetric, reduced runs/<alignment>-<kinematics>)")
    p.add_argument("--no-stability", action="store_true",
                   help="skip the stability (inertia) check of each converged state")
    p.add_argument("--snap", default=DEFAULT_SNAP, choices=SNAP_METHODS,
                   help="past the end of a pressure-controlled branch: path (follow the "
                        "equilibrium path in volume through the snap to the state the fibre "
                        "lands in, the damped flow where it cannot; default), relax (the damped "
                        "flow at once) or arc-length (the pressure arc length along the "
                        "connected path)")
    p.add_argument("--control", default="pressure", choices=CONTROLS,
                   help="the load of the whole run: pressure (the experiment's; default) or "
                        "volume (the enclosed volume prescribed, as by a syringe pump, the "
                        "pressure its multiplier: the path goes through every snap)")
    p.add_argument("--line-search", default=DEFAULT_LINE_SEARCH, choices=LINE_SEARCHES,
                   help="SNES line search: basic (full Newton steps, one residual per "
                        "iteration), cp (minimises the energy along each step), bt "
                        f"(backtracking); default {DEFAULT_LINE_SEARCH} (benchmarks/RESULTS.md)")
    p.add_argument("--bulk-ratio", type=float, default=BULK_RATIO,
                   help="volumetric penalty kappa/mu added to the incompressibility multiplier: "
                        "0 (default) enforces J = 1 only weakly; 100 makes max |J - 1| away "
                        "from the clamp and plug corners 5-20x smaller for more Newton "
                        "iterations and slightly stiffer strains; the twisted fibre's pressure "
                        "steps stall with it (validation/REPORT.md, section 4b)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--resume", metavar="RUN_DIR", default=None,
                   help="continue an interrupted run from its checkpoint (the case, mesh and "
                        "output folder are the run's own; other case options are ignored)")
    add_render_argument(p)
    return p


def mesh_parser() -> Parser:
    """Options of ``clce-fem mesh``.

    Examples
    --------
    >>> from clce_fem.cli.parsers import mesh_parser
    >>> mesh_parser().parse_args(["--kinematics", "axisymmetric"]).kinematics
    'axisymmetric'
    """
    p = Parser(prog="clce-fem mesh", epilog=UNITS,
               description="Write the mesh of a fibre at a mesh level: gmsh mesh.msh (with "
                           "the physical groups the solvers use), mesh.xdmf + mesh.h5 with "
                           "the cell and facet tags (ParaView), gmsh's geometry "
                           "mesh.geo_unrolled, and mesh.json (geometry, level, sizes, cells, "
                           "tag ids). Only the geometry options matter (--alignment gives the "
                           "paper's sample; --rin, --rout, --length override it); "
                           "'clce-fem inflate --mesh-file OUTPUT/mesh.msh' runs on it.")
    add_case_arguments(p)
    p.add_argument("--kinematics", default="3d", choices=("3d", "axisymmetric"),
                   help="3d tetrahedral mesh of the tube, clamp and cap, or the axisymmetric "
                        "solver's 2D meridian (R, Z) mesh; default 3d")
    p.add_argument("--mesh", default=None, choices=_mesh_levels(("3d", "axisymmetric")),
                   help="mesh level (default: default for 3d, fine for axisymmetric); 3d: "
                        "<level>-p2 the same with curved (quadratic) geometry; axisymmetric "
                        "also finer, finest, ultra")
    p.add_argument("--output", default=None,
                   help="output directory (default meshes/<alignment>-<kinematics>-<level>)")
    return p


def membrane_parser() -> Parser:
    """Options of ``clce-fem membrane`` and ``demos/membrane.py``.

    Examples
    --------
    >>> from clce_fem.cli.parsers import membrane_parser
    >>> args = membrane_parser().parse_args([])
    >>> args.alignment, args.kinematics, args.n_quad
    ('twisted', 'membrane', 8)
    """
    p = Parser(prog="clce-fem membrane", epilog=UNITS,
               description="Inflate a CLCE hollow fibre with the membrane or thick-wall model "
                           "(with --kinematics axisymmetric|3d: 'clce-fem inflate' of the same "
                           "case options; for its own options, --mesh, --seed ..., run "
                           "'clce-fem inflate')")
    add_case_arguments(p)
    add_kinematics_argument(p, "membrane")
    p.add_argument("--output", default=None,
                   help="output directory (default runs/membrane; axisymmetric, 3d: that of "
                        "'clce-fem inflate')")
    p.add_argument("--n-quad", type=int, default=8,
                   help="thick wall: Gauss points (>= 2); reduced models only")
    p.add_argument("--no-paths", action="store_true",
                   help="skip the continuation; reduced models only")
    return p


def program_parser() -> Parser:
    """Options of ``clce-fem program`` and ``demos/program.py``.

    Examples
    --------
    >>> from clce_fem.cli.parsers import program_parser
    >>> args = program_parser().parse_args(["--protocol", "inflate"])
    >>> args.protocol, args.relaxed, args.kinematics
    ('inflate', 1.0, 'thickwall')
    """
    from clce_fem.model import presets

    protocols = tuple(presets.PROTOCOLS)
    made = ", ".join(f"{k}: {s} -> {t}" for k, (s, t) in presets.PROTOCOLS.items())
    p = Parser(prog="clce-fem program", epilog=UNITS,
               description="Simulate the programming of a CLCE hollow fibre (stretch, "
                           "stretch-twist, inflate and hold while bond exchange re-references "
                           "the network), compare its director field with the paper's "
                           "assumptions, and inflate it beside the prescribed-profile fibre "
                           f"(thick-wall model; --kinematics 3d also in 3D). Protocols: "
                           f"{made}.")
    p.add_argument("--protocol", default="stretch", choices=protocols,
                   help="programming protocol (default stretch)")
    p.add_argument("--stretch", type=float, default=presets.PROGRAMMING_STRETCH,
                   help="axial programming stretch, stretch and stretch-twist (default "
                        f"{presets.PROGRAMMING_STRETCH:g}: twice the length)")
    p.add_argument("--twist-density", type=float, default=presets.TWIST_DENSITY_DEG_PER_MM,
                   help="stretch-twist: twist imposed after stretching, deg/mm of the "
                        f"stretched fibre (default {presets.TWIST_DENSITY_DEG_PER_MM:g})")
    p.add_argument("--hand", default="right", choices=presets.HANDS,
                   help="stretch-twist: handedness of the twist (default right)")
    p.add_argument("--pressure", type=float, default=None,
                   help="inflate: programming pressure, kPa (default: the pressure of the "
                        "length minimum of the longitudinal fibre)")
    p.add_argument("--relaxed", type=float, default=1.0,
                   help="fraction of the stress relaxed by bond exchange, 0 < relaxed <= 1 "
                        "(default 1; the paper measures "
                        f"{presets.STRESS_RELAXED_MEASURED:g} after 60 min)")
    p.add_argument("--pmax", type=float, default=None,
                   help="inflation after programming: maximum pressure, kPa (default: the "
                        "target alignment's)")
    p.add_argument("--dp", type=float, default=None,
                   help=f"inflation after programming: pressure step, kPa (default "
                        f"{presets.PRESSURE_STEP_KPA:g})")
    p.add_argument("--length", type=float, default=None,
                   help="length the programmed fibre is cut to, mm (default: the paper's "
                        "sample length of the target alignment)")
    p.add_argument("--3d", dest="kinematics", action="store_const", const="3d",
                   default="thickwall", help=argparse.SUPPRESS)  # old: --kinematics 3d
    p.add_argument("--kinematics", default="thickwall", choices=PROGRAM_KINEMATICS,
                   help="inflation of the programmed fibre: thickwall only (seconds; the "
                        "default), or also 3d finite elements (minutes; OUTPUT/3d); "
                        "axisymmetric is not available (no re-referenced networks in the "
                        "axisymmetric problem)")
    p.add_argument("--mesh", default="default", choices=_mesh_levels(),
                   help="--kinematics 3d: mesh level (default: default)")
    p.add_argument("--no-stability", action="store_true",
                   help="--kinematics 3d: skip the stability (inertia) check of each "
                        "converged state")
    p.add_argument("--output", default=None,
                   help="output directory (default runs/program-<protocol>)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p


def render_parser() -> Parser:
    """Options of ``clce-fem render``.

    Examples
    --------
    >>> from clce_fem.cli.parsers import render_parser
    >>> args = render_parser().parse_args(["runs/twisted", "--pressures", "0", "40"])
    >>> args.run_dir, args.pressures, args.height
    ('runs/twisted', [0.0, 40.0], 720)
    """
    p = Parser(prog="clce-fem render", epilog=UNITS,
               description="Render a run folder (3D, or axisymmetric revolved): a PNG per "
                           "pressure, a montage, a GIF (MP4 with ffmpeg), and the curves against "
                           "the reduced models")
    p.add_argument("run_dir", help="folder written by 'clce-fem inflate' / demos/inflate.py")
    p.add_argument("--pressures", type=float, nargs="+", metavar="P",
                   help="stored pressures to draw, kPa (default: up to seven spread over the run)")
    p.add_argument("--output", help="output folder (default RUN_DIR/render)")
    p.add_argument("--height", type=int, default=720, help="frame height, px (default 720)")
    p.add_argument("--glyphs", action="store_true", help="director glyphs on the outer surface")
    p.add_argument("--no-montage", action="store_true", help="no montage image")
    p.add_argument("--no-animation", action="store_true", help="no GIF/MP4")
    p.add_argument("--no-curves", action="store_true",
                   help="no curve figure (results.csv vs thick-wall and membrane models)")
    return p
