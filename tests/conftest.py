"""Shared test set-up. The DOLFINx wheel needs ``mpi4py.MPI`` imported before dolfinx."""

try:
    from mpi4py import MPI  # noqa: F401
except ImportError:  # NumPy-only environment: DOLFINx tests skip themselves
    pass
