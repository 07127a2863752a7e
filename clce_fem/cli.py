"""The ``clce-fem`` command: ``clce-fem inflate | membrane | program | render | validate | sweep
[options]``.

Units everywhere: lengths mm, moduli and pressures kPa, forces mN, twist deg (positive
clockwise seen from the cap end), wavelengths nm. Every subcommand takes ``--config FILE``
(TOML of its options, :mod:`clce_fem.config`); ``inflate`` and ``membrane`` write the effective
options back as ``OUTPUT/run.toml``. Bad input: one line naming the parameter, exit code 2; a 3D
run that cannot go on: exit code 3 after writing every state computed so far.
"""

from __future__ import annotations

import argparse
import difflib
import runpy
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from .numerics import BULK_RATIO
from .options import Parser, add_case_arguments, add_render_argument
from .presets import DEFAULT_LINE_SEARCH, LINE_SEARCHES, SNAP_METHODS

COMMANDS: dict[str, str] = {
    "inflate": "finite-element inflation of a fibre: 3d (seeded) or axisymmetric (DOLFINx)",
    "membrane": "membrane or thick-wall reduced model of the same case (seconds)",
    "program": "simulate the programming (stretch, stretch-twist, inflate), then inflate",
    "render": "pictures and curves of a finished 3D run folder (pyvista)",
    "validate": "regenerate the validation page and run the slow checks",
    "sweep": "several cases over one option (any kinematics), one table (sweep.csv)",
}
UNITS = ("units: lengths mm, moduli and pressures kPa, forces mN, twist deg, wavelengths nm; "
         "twist density deg/mm")


def _mesh_levels(kinematics: tuple[str, ...] = ("3d",)) -> tuple[str, ...]:
    try:
        from .aximesh import level_names as axi_levels
        from .geometry import level_names
    except ImportError:  # pragma: no cover - no mpi4py: the 3D solver is not installed
        return ("coarse", "default", "fine")
    names = list(level_names()) if "3d" in kinematics else []
    if "axisymmetric" in kinematics:
        names += [n for n in axi_levels() if n not in names]
    return tuple(names)


#: Every model kind, the same option in every command: the two reduced models and the two
#: finite-element kinematics.
ALL_KINEMATICS: tuple[str, ...] = ("membrane", "thickwall", "axisymmetric", "3d")
#: The inflations ``clce-fem program`` offers after programming (the thick-wall one always
#: runs; axisymmetric is refused with its reason: demos/program.py).
PROGRAM_KINEMATICS: tuple[str, ...] = ("thickwall", "axisymmetric", "3d")


def add_kinematics_argument(p: Parser, default: str) -> None:
    """``--kinematics membrane|thickwall|axisymmetric|3d`` (one meaning in every command)."""
    p.add_argument("--kinematics", default=default, choices=ALL_KINEMATICS,
                   help="model kind: membrane balloon, thick-wall tube (seconds), axisymmetric "
                        "finite elements with twist (seconds to minutes), 3d finite elements "
                        f"(minutes to hours); default {default}")


def inflate_parser() -> Parser:
    """Options of ``clce-fem inflate`` and ``demos/inflate.py``."""
    p = Parser(prog="clce-fem inflate", epilog=UNITS,
               description="Inflate a programmed CLCE hollow fibre (3D finite elements)")
    add_case_arguments(p, alignment="twisted")
    add_kinematics_argument(p, "3d")
    p.add_argument("--mesh", default=None, choices=_mesh_levels(("3d", "axisymmetric")),
                   help="mesh level (default: default for 3d, fine for axisymmetric); 3d: "
                        "<level>-p2 the same with curved (quadratic) geometry; axisymmetric "
                        "also finer, finest, ultra")
    p.add_argument("--seed", default=None, choices=("axisymmetric", "none"),
                   help="3d: start every pressure step from the axisymmetric run's state at "
                        "that pressure, revolved (axisymmetric, the default for 3d), or from "
                        "the 3D run's own predictor (none)")
    p.add_argument("--seed-mesh", default=None, choices=_mesh_levels(("axisymmetric",)),
                   help="--seed axisymmetric: the axisymmetric mesh level (default fine)")
    p.add_argument("--output", default=None, help="output directory (default runs/<alignment>)")
    p.add_argument("--no-stability", action="store_true",
                   help="skip the stability (inertia) check of each converged state")
    p.add_argument("--snap", default="relax", choices=SNAP_METHODS,
                   help="past the end of a pressure-controlled branch: relax (damped flow to "
                        "the state the fibre jumps to; default) or arc-length (follow the "
                        "connected path through its unstable part)")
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


def _demo(name: str, argv: list[str]) -> int:
    """Run ``demos/<name>.py``'s ``main(argv)`` of the source checkout: the literate demo is
    the one implementation of the command (the options are this module's parsers)."""
    script = Path(__file__).resolve().parents[1] / "demos" / f"{name}.py"
    if not script.exists():
        print(f"error: {script} not found (clce-fem {name} runs the demo of a source "
              f"checkout)", file=sys.stderr)
        return 2
    return int(runpy.run_path(str(script), run_name="clce_fem_cli")["main"](argv))


def inflate(argv: list[str]) -> int:
    """``clce-fem inflate``: ``demos/inflate.py`` (results.csv, fields.xdmf, run.json,
    run.toml, checkpoint/)."""
    return _demo("inflate", argv)


def membrane_parser() -> Parser:
    """Options of ``clce-fem membrane`` and ``demos/membrane.py``."""
    p = Parser(prog="clce-fem membrane", epilog=UNITS,
               description="Inflate a CLCE hollow fibre with the membrane or thick-wall model "
                           "(with --kinematics axisymmetric|3d: 'clce-fem inflate' of the same "
                           "case options; for its own options, --mesh, --seed ..., run "
                           "'clce-fem inflate')")
    add_case_arguments(p, alignment="longitudinal")
    add_kinematics_argument(p, "membrane")
    p.add_argument("--output", default=None,
                   help="output directory (default runs/membrane; axisymmetric, 3d: that of "
                        "'clce-fem inflate')")
    p.add_argument("--n-quad", type=int, default=8,
                   help="thick wall: Gauss points (>= 2); reduced models only")
    p.add_argument("--no-paths", action="store_true",
                   help="skip the continuation; reduced models only")
    return p


def membrane(argv: list[str]) -> int:
    """``clce-fem membrane``: ``demos/membrane.py`` (a reduced-model study; with
    ``--kinematics axisymmetric|3d`` the finite-element run of ``clce-fem inflate``)."""
    return _demo("membrane", argv)


def program_parser() -> Parser:
    """Options of ``clce-fem program`` and ``demos/program.py``."""
    from . import presets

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


def program(argv: list[str]) -> int:
    """``clce-fem program``: ``demos/program.py`` (programmed.csv, prescribed.csv,
    programming.json, curves.png, run.toml; with --kinematics 3d also OUTPUT/3d)."""
    return _demo("program", argv)


def render_parser() -> Parser:
    """Options of ``clce-fem render``."""
    p = Parser(prog="clce-fem render", epilog=UNITS,
               description="Render a 3D run folder: a PNG per pressure, a montage, a GIF "
                           "(MP4 with ffmpeg), and the curves against the reduced models")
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


def render(argv: list[str]) -> int:
    """``clce-fem render RUN_DIR``: images of the fields and the curve figure."""
    p = render_parser()
    args = p.parse_args(argv)
    run_dir = Path(args.run_dir)
    if not (run_dir / "fields.xdmf").exists():
        p.error(f"run_dir = {run_dir}: no fields.xdmf there (a folder written by inflate)")
    if args.height < 64:
        p.error(f"height = {args.height} is out of range: allowed >= 64 px")
    from .render import curve_figure, render_run

    try:
        files = render_run(run_dir, args.pressures, montage_image=not args.no_montage,
                           animation=not args.no_animation, glyphs=args.glyphs,
                           output=args.output, height=args.height)
    except ValueError as err:
        p.error(str(err))
    if not args.no_curves and (run_dir / "run.json").exists():
        out = Path(args.output) if args.output else run_dir / "render"
        files.append(curve_figure(run_dir, out / "curves.png"))
    print("files: " + ", ".join(str(f) for f in files))
    return 0


def validate(argv: list[str]) -> int:
    """``clce-fem validate``: ``validation/run_all.py`` of the source checkout."""
    script = Path(__file__).resolve().parents[1] / "validation" / "run_all.py"
    if any(a in ("-h", "--help") for a in argv):
        print("usage: clce-fem validate\n\nRuns validation/run_all.py of the source checkout: "
              "the reduced-model page and figures, then pytest -m slow.")
        return 0
    if not script.exists():
        print(f"error: {script} not found (validate needs a source checkout)", file=sys.stderr)
        return 2
    return subprocess.call([sys.executable, str(script), *argv], cwd=script.parents[1])


def sweep(argv: list[str]) -> int:
    """``clce-fem sweep``: cases one after another over one option (:mod:`clce_fem.sweep`)."""
    from .sweep import main as sweep_main

    return sweep_main(argv)


HANDLERS: dict[str, Callable[[list[str]], int]] = {
    "inflate": inflate, "membrane": membrane, "program": program, "render": render,
    "validate": validate, "sweep": sweep}


def usage() -> str:
    """The top-level help text."""
    width = max(map(len, COMMANDS))
    lines = ["usage: clce-fem COMMAND [options]   (clce-fem COMMAND --help for its options)",
             "", "Pneumatic actuation of programmed cholesteric LCE hollow fibres.", "",
             "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, text in COMMANDS.items()]
    lines += ["", UNITS + ".", "Every command takes --config FILE (TOML of its options; "
              "command-line options override it)."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``clce-fem``; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    if argv[0] == "--version":
        from . import __version__

        print(f"clce-fem {__version__}")
        return 0
    command, rest = argv[0], argv[1:]
    if command not in HANDLERS:
        close = difflib.get_close_matches(command, HANDLERS, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        print(f"error: unknown command '{command}'{hint} (choose "
              f"{' | '.join(HANDLERS)})", file=sys.stderr)
        return 2
    from .parallel import run_collectively  # under MPI, one rank's failure stops all ranks

    return run_collectively(HANDLERS[command], rest)


if __name__ == "__main__":
    sys.exit(main())
