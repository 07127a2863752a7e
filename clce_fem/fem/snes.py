"""Small helpers around PETSc's SNES shared by the problems and the solvers: which converged
reasons count, the clamped residual assembly, MPI's logical and, reason names."""

from __future__ import annotations

from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

#: The only convergence reasons accepted: the residual norm test. A tiny update (SNORM) or an
#: iteration count is not convergence: an arc-length corrector with partial updates can stall
#: far from equilibrium and would pass a step-norm test (measured: residual stuck at 37 mN).
RESIDUAL_CONVERGED = (PETSc.SNES.ConvergedReason.CONVERGED_FNORM_ABS,
                      PETSc.SNES.ConvergedReason.CONVERGED_FNORM_RELATIVE)


def assemble_clamped(b, form, bcs, x0=None, alpha: float = -1.0, scale: float = 1.0) -> None:
    """Assemble the vector ``form`` into ``b`` (zeroed first), times ``scale``, with the rows of
    the homogeneous clamp ``bcs`` set to ``alpha (0 - x0)`` and the ghosts updated. No lifting:
    the clamp's prescribed displacement is zero and every iterate satisfies it, so the lifting
    term ``J (g - x)`` vanishes (it would cost a Jacobian assembly over the clamp's cells)."""
    with b.localForm() as b_local:
        b_local.set(0.0)
    fem_petsc.assemble_vector(b, form)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    if scale != 1.0:
        b.scale(scale)
    fem_petsc.set_bc(b, bcs, x0=x0, alpha=alpha)
    b.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)


def land():
    """``MPI.LAND`` (imported late: mpi4py first, always)."""
    from mpi4py import MPI

    return MPI.LAND


def reason_text(reason) -> str:
    """The name of a SNES converged reason (or the text of an error)."""
    if isinstance(reason, str):
        return reason
    names = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int)}
    return names.get(reason, str(reason))
