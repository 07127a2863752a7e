"""The ``clce-fem render`` command (and ``python demos/render.py``): the pictures of a run
folder (a PNG per pressure, a montage, an animation) and its curves beside the reduced
models.

Examples
--------
>>> from clce_fem.cli.render import main
>>> main(["runs/twisted", "--pressures", "0", "40", "--no-animation"])  # doctest: +SKIP
files: runs/twisted/render/fibre_00_0kPa.png, ...
0
"""

from __future__ import annotations

from pathlib import Path

from clce_fem.cli.parsers import render_parser


def main(argv: list[str] | None = None) -> int:
    """``clce-fem render RUN_DIR``: images of the fields and the curve figure; returns the
    exit code.

    Examples
    --------
    >>> import tempfile
    >>> from clce_fem.cli.render import main
    >>> with tempfile.TemporaryDirectory() as empty:  # stderr: no fields.xdmf there
    ...     main([empty])
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    p = render_parser()
    args = p.parse_args(argv)
    run_dir = Path(args.run_dir)
    if not (run_dir / "fields.xdmf").exists():
        p.error(f"run_dir = {run_dir}: no fields.xdmf there (a folder written by inflate)")
    if args.height < 64:
        p.error(f"height = {args.height} is out of range: allowed >= 64 px")
    from clce_fem.pictures.render import curve_figure, render_run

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
