"""The drivers: load stepping, arc length, damped flow, the solvers past a branch's end, the
axisymmetric seed of a 3D run, the recorder of a run."""
