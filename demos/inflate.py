# # Inflating a programmed CLCE hollow fibre in 3D
#
# This demo is the 3D finite-element version of the paper's experiment: a hollow cholesteric
# liquid-crystal-elastomer fibre, glued onto a needle at one end (the **clamp**) and sealed with
# a UV-adhesive plug at the other (the **end cap**), with a 0.6 g clamp hanging from the tip, is
# inflated quasi-statically in pressure steps. We report what the experiment measures: the
# length and outer-diameter strains, the rotation of the tip and the reflection colour.
#
# Usage (the paper's sample and parameters are the defaults for each alignment):
#
#     python demos/inflate.py --alignment twisted [--hand left] [--twist-density 18]
#         [--kinematics 3d|axisymmetric|thickwall|membrane] [--seed axisymmetric|none]
#         [--model 1|2] [--pmax 140] [--dp 10] [--mesh coarse|default|fine]
#         [--rin --rout --length --mu --r --alpha --mu2 --delta --ns] [--no-tip-load]
#         [--snap relax|arc-length] [--output DIR] [--no-stability] [--quiet]
#     python demos/inflate.py --resume runs/twisted                 # continue an interrupted run
#     mpiexec -n 2 python demos/inflate.py --alignment twisted      # in parallel
#
# Units: mm, kPa, mN; twist in degrees (positive clockwise seen from the cap end, looking
# toward the clamp); wavelengths in nm.
#
# ## The model
#
# *Material.* At every material point the cholesteric helix (pitch ~0.35 um, a thousand times
# finer than the wall) is a sub-grid micro-structure: `Ns` helix samples with programmed
# directors `n0_k = cos(theta_k) e_z + sin(theta_k) e_theta` all share the local deformation
# gradient, and the energy is the average of the non-ideal neo-classical energy over them,
#
#     Wbar(F) = mean_k min_{|n_k|=1} mu/2 [Tr(F^T l(n_k)^-1 F l(n0_k))
#                                          + alpha n_k.F(I - n0_k n0_k)F^T n_k].
#
# Each current director `n_k` is an internal variable at each quadrature point, re-minimised
# locally (closed form: the smallest eigenvector of a 3x3 matrix) every time Newton's method
# asks for a residual; the tangent includes the director-relaxation term, so Newton converges
# quadratically. The wall is incompressible: a Taylor-Hood P2-P1 mixed formulation with the
# energy written on the isochoric part of `F`.
#
# *Loading.* The gauge pressure `P` is a follower load `-P J F^-T N` on the bore and the plug's
# inner face, derived from the enclosed volume `V(u)` so that its linearisation is exact and
# symmetric. The clamp holds the bore over the needle length and the end face fixed; the plug is
# a stiff bonded neo-Hookean solid. PETSc's SNES (Newton, full steps by default: `--line-search`,
# MUMPS LU) solves each step; steps adapt. Where the pressure-controlled branch ends (a limit
# point: the fibre snaps) the fibre moves as in the experiment, by the damped (viscous) flow of
# its energy at that pressure,
#
#     k int grad(u - u_n) : grad(v) dX + dPi/du[v] = 0,      k = eta / dt,
#
# one implicit-Euler step per solve, until it settles in a stable equilibrium, which is recorded
# with the jump (`--snap relax`, the default). `--snap arc-length` follows the connected path
# instead, with PETSc's arc-length solver SNESNEWTONAL (the pressure free), through its unstable
# part. Every state is checkpointed, so an interrupted run continues with `--resume`.
#
# *Seeded by the axisymmetric solver.* The fibre and its loads are invariant under rotations
# about its axis, and so are the states the experiment shows: the axisymmetric solver with
# twist (`--kinematics axisymmetric`, `clce_fem.fem.axisymmetric`) computes them exactly with 2D
# unknowns, a sample's whole programme in seconds to minutes. A 3D run (`--seed axisymmetric`,
# the default) runs it first, then starts each 3D pressure step from its state at that pressure
# revolved onto the 3D mesh, past a snap too; where the 3D Newton does not converge from it, or
# the 3D state is unstable, the 3D run falls back to its own stepping, arc length and flow. A
# fibre that balloons (no equilibrium past its last pressure maximum) ends with the status
# `ballooned` and that pressure: a result of the model, exit code 0.

# ## Running it
#
# The options, their checks and the run are the command `clce-fem inflate`
# (`clce_fem/cli/inflate.py`, which calls the package's API): this page runs it, so both take the
# same options (`--help`).

import sys

from clce_fem.cli import inflate
from clce_fem.fem.parallel import run_collectively  # one rank fails: all ranks stop

if __name__ == "__main__":
    sys.exit(run_collectively(inflate.main))
