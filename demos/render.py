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
# (docs/model.md section 10). `clce_fem.pictures.colour` turns a wavelength into the sRGB colour of
# that band (CIE 1931 colour matching functions, a 50 nm wide band, one brightness scale for all
# wavelengths, so near-infrared is black). The outer surface, where the light comes from, is
# painted with it and lit.
#
# *View.* The fibre hangs from the clamp (top) in parallel projection, so the scale bar in mm is
# exact everywhere in the picture; all frames share one view, framed to the most deformed state.

# ## Running it
#
# The options are those of `clce-fem render` (`clce_fem/cli/render.py`): `--pressures`,
# `--output`, `--height`, `--glyphs`, `--no-montage`, `--no-animation`, `--no-curves`.

import sys

from clce_fem.cli import render

if __name__ == "__main__":
    sys.exit(render.main())
