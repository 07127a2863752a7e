"""The finite-element problems: meshes (3D and meridian), quadrature-point data, the mixed problem
and its 3D and axisymmetric kinematics, Fourier-mode stability, linear solver (DOLFINx)."""
