# # Simulating the programming of a CLCE hollow fibre, then inflating it
#
# In the paper the director programme of a fibre is *made*, not drawn: the polydomain fibre
# is stretched to twice its length (**stretch** -> longitudinal), stretched and then twisted
# (**stretch-twist** -> twisted), or a longitudinal fibre is inflated at 65 C to its length
# minimum (**inflate** -> circumferential), and held while boronic-ester bond exchange lets the
# network relax around the imposed state. The paper then *assumes* the resulting helix profile,
# `theta(s) = theta0 + delta sin(2 pi s)` with `delta` = 0.15 (longitudinal), 0.05
# (circumferential), 0.2 (twisted) and, for twisted fibres, `theta0 = atan(Rout tau0)`.
#
# This demo simulates the programming instead (`clce_fem.programming.simulate`), measures the
# director field it produces against those assumptions and the paper's measurements, and inflates
# the programmed fibre beside the prescribed-profile fibre (thick-wall model; with
# `--kinematics 3d` also the 3D finite-element model).
#
# Usage:
#
#     python demos/program.py --protocol stretch|stretch-twist|inflate [--stretch 2]
#         [--twist-density 18] [--hand right|left] [--pressure P] [--relaxed 1]
#         [--pmax P] [--dp DP] [--length L]
#         [--kinematics thickwall|3d [--mesh coarse|default|fine]] [--output DIR] [--quiet]
#     clce-fem program ...                                   # the same command
#
# Files in DIR (default `runs/program-<protocol>`): `programmed.csv` and `prescribed.csv`
# (thick-wall inflation, columns `pressure_kPa, length_strain, diameter_strain, twist_deg,
# thickness_ratio, wavelength_nm, stable` + extras), `programming.json` (protocol, statistics
# against the paper, geometries of the source, programmed and released fibre, history),
# `curves.png`, `run.toml`; with `--kinematics 3d` the 3D run in `DIR/3d` (as
# `demos/inflate.py`). `--kinematics axisymmetric` is refused (exit code 2): the programmed
# fibre's networks (directors varying with the radius, the old network's map for `relaxed < 1`)
# exist only in the 3D problem, not in the axisymmetric one. `--3d` is the old name of
# `--kinematics 3d`.
# Units: mm, kPa, deg (twist density deg/mm), nm.
#
# ## The model of the programming
#
# *Impose.* The source fibre (its paper's helix profile, e.g. the polydomain `theta = 2 pi s`)
# is deformed far from the rig's clamps, so the thick-wall semi-inverse kinematics are exact:
#
#     r(R)^2 = a^2 + (R^2 - Rin^2)/lam,   theta = Theta + tau Z,   z = lam Z,
#
# with `lam` ramped to `--stretch` and then (stretch-twist) `tau` to `--twist-density` times
# `lam` (deg per mm of the stretched fibre), the inner radius `a` free; or (inflate) the
# pressure raised until the length is smallest, everything free. At every step each helix
# sample's director `n_k` minimises the non-ideal neo-classical energy at the current `F_p`:
# the polydomain's directors turn toward the stretch.
#
# *Re-reference.* Bond exchange makes a fraction `f` (`--relaxed`) of the network stress free
# in the held state, with the directors it has there as its new `n0`; the rest keeps its old
# reference. The energy per volume of the programmed state is then
#
#     W(F) = f Wbar(F; n0 = n_k(F_p)) + (1 - f) Wbar(F F_p; n0_old)
#
# (`clce_fem.model.network`). *Release.* With `f < 1` the free tube springs partly back to the
# zero-pressure equilibrium of `W`; that released tube is cut to `--length`, mounted on the
# needle, capped (0.6 g tip clamp) and inflated.
#
# *Statistics.* At each radius the samples' order tensor `Q = <n n>` gives the bias angle
# (its principal direction in the tangent plane), the order parameter `S = (3 q_max - 1)/2`,
# and the rms wobble of the samples about the bias; `delta = sqrt(2) rms` is the amplitude of
# the paper's `theta0 + delta sin 2 pi s` with that rms. The helix pitch scales with the radial
# stretch of the outer layers (docs/model.md section 10), which predicts the programmed fibre's
# initial wavelength from the source's.
#
# Stated simplifications (`clce_fem.programming.simulate`): the 65 C programming uses
# room-temperature parameters; the rig's clamps are not modelled; the two networks of `f < 1`
# minimise their directors separately. The order parameter the paper measures (0.58-0.63) is the
# *molecular* order of the mesogens, which the model does not contain: its `S` is only that of the
# network director over one helix pitch.

# ## Running it
#
# The options, their checks and the run are the command `clce-fem program`
# (`clce_fem/cli/program.py`, which calls the package's API): this page runs it, so both take the
# same options (`--help`).

import sys

from clce_fem.cli import program
from clce_fem.fem.parallel import run_collectively  # one rank fails: all ranks stop

if __name__ == "__main__":
    sys.exit(run_collectively(program.main))
