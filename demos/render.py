# # Pictures of an inflated fibre: reflection colour, montage, animation and curves
#
# The paper shows its fibres as photo sequences: the fibre hangs from the needle (the clamp) with
# a small clamp on its tip, and changes shape and colour as the pressure rises. This demo makes
# the same pictures from a 3D run of `demos/inflate.py`, e.g.
#
#     python demos/inflate.py --alignment circumferential --mesh coarse --pmax 10 --dp 5 \
#         --no-stability --output runs/circ
#     python demos/render.py runs/circ [--pressures 0 10] [--glyphs]
#
# Units: mm, kPa, nm.
#
# ## What is drawn
#
# *Colour.* A cholesteric layer reflects a band around its Bragg wavelength
# `lambda = lambda_0 * (layer stretch)`; the run stores it per cell as `wavelength_nm`
# (physics.md section 6). `clce_fem.pictures.colour` turns a wavelength into the sRGB colour of
# that band (CIE 1931 colour matching functions, a 50 nm wide band, one brightness scale for all
# wavelengths, so near-infrared is black). The outer surface, where the light comes from, is
# painted with it and lit.
#
# *View.* The fibre hangs from the clamp (top) in parallel projection, so the scale bar in mm is
# exact everywhere in the picture; all frames share one view, framed to the most deformed state.

# ## Imports

from __future__ import annotations

import sys

from clce_fem.cli.options import Parser
from clce_fem.pictures.render import curve_figure, render_run

# ## Command line


def main(argv: list[str] | None = None) -> int:
    p = Parser(description="Render a 3D run folder (PNG per pressure, montage, GIF, curves)")
    p.add_argument("run_dir", help="folder written by demos/inflate.py")
    p.add_argument("--pressures", type=float, nargs="+", help="pressures to draw, kPa")
    p.add_argument("--glyphs", action="store_true", help="director glyphs on the surface")
    args = p.parse_args(argv)

    # ## Frames, montage and animation
    #
    # `render_run` reads `fields.xdmf` (one time step per stored state), warps the mesh by the
    # displacement, colours the outer surface and writes `render/fibre_<k>_<P>kPa.png`,
    # `render/montage.png` and `render/inflation.gif` (and `.mp4` when ffmpeg is installed).
    try:
        files = render_run(args.run_dir, args.pressures, glyphs=args.glyphs)
    except ValueError as err:  # a pressure that is not a stored state
        p.error(str(err))

    # ## Curves
    #
    # `curve_figure` draws `results.csv` (black: filled dots stable, open dots unchecked, red
    # squares unstable, arrows for jumps) over the thick-wall model's equilibrium paths and the
    # membrane and thick-wall pressure sweeps of the same case, with the paper's observations.
    files.append(curve_figure(args.run_dir, f"{args.run_dir}/render/curves.png"))
    for f in files:
        print(f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
