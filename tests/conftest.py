"""Shared test set-up. The DOLFINx wheel needs ``mpi4py.MPI`` imported before dolfinx.

Test tiers: every test that needs DOLFINx (or gmsh, petsc4py) is marked ``dolfinx``, every one
that starts ``mpiexec`` is marked ``mpi``; ``make test-fast`` runs the rest (NumPy only). Where
DOLFINx is not installed, the marked tests are skipped here, with the reason.
"""

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

try:
    from mpi4py import MPI  # noqa: F401
except ImportError:  # NumPy-only environment: DOLFINx tests are skipped below
    pass


def _installed(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def pytest_collection_modifyitems(config, items):
    """Skip the ``dolfinx`` tests without DOLFINx and the ``mpi`` ones without mpiexec."""
    missing = {"dolfinx": not (_installed("dolfinx") and _installed("gmsh")),
               "mpi": not (Path(sys.executable).parent / "mpiexec").exists()
               and shutil.which("mpiexec") is None}  # the wheel's MPICH sits beside python
    for item in items:
        for mark, absent in missing.items():
            if absent and item.get_closest_marker(mark):
                item.add_marker(pytest.mark.skip(reason=f"needs {mark} (not installed here)"))


@pytest.fixture
def jacobian_fd():
    """:func:`jacobian_fd_errors`, for the tests that check a problem's Jacobian."""
    return jacobian_fd_errors


def jacobian_fd_errors(prob, x, d, steps) -> tuple[object, list[float]]:
    """``J(x) d`` (a PETSc vector) and, per step ``h`` of ``steps``, the relative error of the
    central difference ``(R(x + h d) - R(x - h d)) / 2h`` of the residual against it, for a
    problem's residual and Jacobian callbacks."""
    import numpy as np

    prob._jacobian(None, x, prob.A, prob.A)
    Jd = prob.A.createVecLeft()
    prob.A.mult(d, Jd)
    b = prob.b.copy()
    errors = []
    for h in steps:
        xp, xm, bp, bm = x.copy(), x.copy(), b.copy(), b.copy()
        xp.axpy(h, d)
        xm.axpy(-h, d)
        prob._residual(None, xp, bp)
        prob._residual(None, xm, bm)
        fd = (bp.array - bm.array) / (2 * h)
        errors.append(np.linalg.norm(fd - Jd.array) / np.linalg.norm(Jd.array))
    return Jd, errors


# The energy the package ships as its default (the relaxed one) and the one these tests use:
# the solvers' and the paper's checks measure the pointwise energy, as they were written to;
# the relaxed energy has its own tests (test_laminate, test_relaxed_runs), and
# test_relaxed_energy_is_the_default checks what users get. Subprocesses get the default.
from clce_fem.model import presets  # noqa: E402

SHIPPED_RELAXATION = presets.DEFAULT_RELAXATION
presets.DEFAULT_RELAXATION = "none"
