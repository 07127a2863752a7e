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
# options (the twisted fibre unless told, as in every command): the finite-element run,
# its files and output folder. `--n-quad` and `--no-paths` belong to the reduced models and
# are then an error; for the finite-element options (`--mesh`, `--seed`, ...) run
# `clce-fem inflate` itself.

# ## Running it
#
# The options, their checks and the run are the command `clce-fem membrane`
# (`clce_fem/cli/membrane.py`, which calls the package's API): this page runs it, so both take the
# same options (`--help`).

import sys

from clce_fem.cli import membrane
from clce_fem.fem.parallel import run_collectively  # one rank fails: all ranks stop

if __name__ == "__main__":
    sys.exit(run_collectively(membrane.main))
