#!/bin/sh
# Regenerate meshes/ with `clce-fem mesh` (about 10 s): for each of the paper's four samples
# at its standard geometry, the 3D level and the axisymmetric level the runs use by default,
# and the twisted fibre's coarse axisymmetric mesh. Usage, from anywhere:
#   sh meshes/make.sh                                     # clce-fem on the PATH
#   CLCE_FEM=".venv/bin/python -m clce_fem.cli.main" sh meshes/make.sh
set -e
cd "$(dirname "$0")/.."
CLCE=${CLCE_FEM:-clce-fem}
for sample in polydomain longitudinal circumferential twisted; do
    $CLCE mesh --alignment "$sample" --kinematics 3d --mesh default
    $CLCE mesh --alignment "$sample" --kinematics axisymmetric --mesh fine
done
$CLCE mesh --alignment twisted --kinematics axisymmetric --mesh coarse
