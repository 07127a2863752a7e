"""The ``clce-fem`` command: ``clce-fem inflate | membrane | program | render | validate | sweep
| mesh [options]``.

Units everywhere: lengths mm, moduli and pressures kPa, forces mN, twist deg (positive
clockwise seen from the cap end), wavelengths nm. Every subcommand takes ``--config FILE``
(TOML of its options, :mod:`clce_fem.cli.config`); ``inflate`` and ``membrane`` write the effective
options back as ``OUTPUT/run.toml``. Bad input: one line naming the parameter, exit code 2; a 3D
run that cannot go on: exit code 3 after writing every state computed so far.

Examples
--------
>>> from clce_fem.cli.main import main
>>> main(["--version"])
clce-fem 0.1.0
0
>>> main(["inflat"])  # stderr: unknown command 'inflat'; did you mean 'inflate'? ...
2
"""

from __future__ import annotations

import difflib
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from clce_fem.cli.parsers import COMMANDS, UNITS


def inflate(argv: list[str]) -> int:
    """``clce-fem inflate``: :func:`clce_fem.cli.inflate.main` (results.csv, fields, run.json,
    run.toml, checkpoint/).

    Examples
    --------
    >>> from clce_fem.cli.main import inflate
    >>> inflate(["--alpha", "-1"])  # one line on stderr names the parameter
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    from clce_fem.cli.inflate import main as inflate_main

    return inflate_main(argv)


def membrane(argv: list[str]) -> int:
    """``clce-fem membrane``: :func:`clce_fem.cli.membrane.main` (a reduced-model study).

    Examples
    --------
    >>> from clce_fem.cli.main import membrane
    >>> membrane(["--n-quad", "1"])  # one line on stderr names the parameter
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    from clce_fem.cli.membrane import main as membrane_main

    return membrane_main(argv)


def program(argv: list[str]) -> int:
    """``clce-fem program``: :func:`clce_fem.cli.program.main` (programmed.csv,
    prescribed.csv, programming.json, curves.png, run.toml; with --kinematics 3d OUTPUT/3d).

    Examples
    --------
    >>> from clce_fem.cli.main import program
    >>> program(["--relaxed", "2"])  # one line on stderr names the parameter
    2
    """
    from clce_fem.cli.program import main as program_main

    return program_main(argv)


def render(argv: list[str]) -> int:
    """``clce-fem render RUN_DIR``: :func:`clce_fem.cli.render.main`.

    Examples
    --------
    >>> from clce_fem.cli.main import render
    >>> render(["no-such-run"])  # one line on stderr names the parameter
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    from clce_fem.cli.render import main as render_main

    return render_main(argv)


def validate(argv: list[str]) -> int:
    """``clce-fem validate``: ``validation/run_all.py`` of the source checkout.

    Examples
    --------
    >>> from clce_fem.cli.main import validate
    >>> validate(["--help"])
    usage: clce-fem validate
    <BLANKLINE>
    Runs validation/run_all.py of the source checkout: the reduced-model page and figures, then
    pytest -m slow.
    0
    """
    script = Path(__file__).resolve().parents[2] / "validation" / "run_all.py"
    if any(a in ("-h", "--help") for a in argv):
        print("usage: clce-fem validate\n\nRuns validation/run_all.py of the source checkout: "
              "the reduced-model page and figures, then pytest -m slow.")
        return 0
    if not script.exists():
        print(f"error: {script} not found (validate needs a source checkout)", file=sys.stderr)
        return 2
    return subprocess.call([sys.executable, "-m", "validation.run_all", *argv],
                           cwd=script.parents[1])


def sweep(argv: list[str]) -> int:
    """``clce-fem sweep``: cases one after another over one option (:mod:`clce_fem.cli.sweep`).

    Examples
    --------
    >>> from clce_fem.cli.main import sweep
    >>> sweep(["--alignment", "twisted"])  # one line on stderr names the parameter
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    from clce_fem.cli.sweep import main as sweep_main

    return sweep_main(argv)


def mesh(argv: list[str]) -> int:
    """``clce-fem mesh``: :func:`clce_fem.cli.mesh.main` (mesh.msh, mesh.xdmf,
    mesh.geo_unrolled, mesh.json).

    Examples
    --------
    >>> from clce_fem.cli.main import mesh
    >>> mesh(["--rin", "2", "--rout", "1"])  # one line on stderr names the parameter
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    from clce_fem.cli.mesh import main as mesh_main

    return mesh_main(argv)


HANDLERS: dict[str, Callable[[list[str]], int]] = {
    "inflate": inflate, "membrane": membrane, "program": program, "render": render,
    "validate": validate, "sweep": sweep, "mesh": mesh}


def usage() -> str:
    """The top-level help text.

    Examples
    --------
    >>> from clce_fem.cli.main import usage
    >>> print(usage().splitlines()[0])
    usage: clce-fem COMMAND [options]   (clce-fem COMMAND --help for its options)
    """
    width = max(map(len, COMMANDS))
    lines = ["usage: clce-fem COMMAND [options]   (clce-fem COMMAND --help for its options)",
             "", "Pneumatic actuation of programmed cholesteric LCE hollow fibres.", "",
             "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, text in COMMANDS.items()]
    lines += ["", UNITS + ".", "Every command takes --config FILE (TOML of its options; "
              "command-line options override it)."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``clce-fem``; returns the exit code.

    Under MPI one rank's uncaught exception stops every rank
    (:func:`clce_fem.fem.parallel.run_collectively`).

    Parameters
    ----------
    argv : list of str, optional
        ``COMMAND [options]`` (default ``sys.argv[1:]``).

    Examples
    --------
    >>> from clce_fem.cli.main import main
    >>> main(["mesh", "--rin", "2", "--rout", "1"])  # bad input: exit code 2
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    if argv[0] == "--version":
        from clce_fem import __version__

        print(f"clce-fem {__version__}")
        return 0
    command, rest = argv[0], argv[1:]
    if command not in HANDLERS:
        close = difflib.get_close_matches(command, HANDLERS, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        print(f"error: unknown command '{command}'{hint} (choose "
              f"{' | '.join(HANDLERS)})", file=sys.stderr)
        return 2
    from clce_fem.fem.parallel import (
        run_collectively,  # under MPI, one rank's failure stops all ranks
    )

    return run_collectively(HANDLERS[command], rest)


if __name__ == "__main__":
    sys.exit(main())
