"""The linear solver of each Newton step of a fibre problem: a direct
MUMPS LU solve, or, on larger meshes, GMRES preconditioned by an LU refactorised only every few
Newton iterations (the Jacobian itself is assembled every iteration, so Newton's convergence
is unchanged). Measured in ``benchmarks/RESULTS.md``.

Examples
--------
>>> from mpi4py import MPI
>>> from petsc4py import PETSc
>>> from clce_fem.fem.linsolve import configure_linear_solver
>>> snes = PETSc.SNES().create(MPI.COMM_SELF)
>>> configure_linear_solver(snes, "mumps", None, n_dofs=50_000), snes.getKSP().getType()
(3, 'gmres')
"""

from __future__ import annotations

from petsc4py import PETSc

from clce_fem.model.params import ParameterError

#: Global dof count from which :class:`SolverOptions` ``lag_factorisation=None`` (automatic)
#: picks GMRES preconditioned by a lagged LU (:data:`LAGGED_LU_LAG`) instead of a direct LU
#: solve every Newton iteration: where its gain exceeds the timing noise, above the coarse
#: mesh (whole load steps per mesh: benchmarks/RESULTS.md, *Whole load steps*).
LAGGED_LU_MIN_DOFS: int = 40_000

#: Newton iterations between LU factorisations of the automatic lagged-LU solver.
LAGGED_LU_LAG: int = 3


def configure_linear_solver(snes: PETSc.SNES, package: str, lag: int | None,
                            n_dofs: int) -> int:
    """Set the linear solver of a Newton solver.

    Parameters
    ----------
    snes : PETSc.SNES
        Its KSP is set: LU from ``package``, applied directly (``lag`` 1) or as GMRES's
        preconditioner refactorised every ``lag``-th Jacobian across load steps.
    package : str
        The LU factorisation package (``"mumps"``).
    lag : int or None
        ``None`` picks :data:`LAGGED_LU_LAG` from :data:`LAGGED_LU_MIN_DOFS` global dofs on,
        else 1.
    n_dofs : int
        The problem's global dof count.

    Returns
    -------
    int
        The lag in use.

    Raises
    ------
    ParameterError
        For ``lag < 1``.

    Examples
    --------
    >>> from mpi4py import MPI
    >>> from petsc4py import PETSc
    >>> from clce_fem.fem.linsolve import configure_linear_solver
    >>> snes = PETSc.SNES().create(MPI.COMM_SELF)
    >>> configure_linear_solver(snes, "mumps", None, n_dofs=1000), snes.getKSP().getType()
    (1, 'preonly')
    """
    ksp = snes.getKSP()
    pc = ksp.getPC()
    pc.setType("lu")
    pc.setFactorSolverType(package)
    if lag is None:
        lag = LAGGED_LU_LAG if n_dofs >= LAGGED_LU_MIN_DOFS else 1
    if lag < 1:
        raise ParameterError(f"lag_factorisation = {lag} is out of range: allowed None or >= 1")
    if lag == 1:
        ksp.setType("preonly")
        return lag
    ksp.setType("gmres")
    ksp.setGMRESRestart(100)
    ksp.setTolerances(rtol=1e-10, atol=1e-14, max_it=100)
    # a Krylov solve that misses rtol (an old factorisation far from the current Jacobian,
    # e.g. after a failed step) gives an inexact Newton step, judged by the line search and
    # Newton's own test, instead of ending the load step
    max_it = snes.getTolerances()[3]
    snes.setMaxLinearSolveFailures(max_it)
    # petsc4py has no setter for the lag: options under a prefix of this SNES alone
    prefix = f"clce_lag{id(snes):x}_"
    snes.setOptionsPrefix(prefix)
    opts = PETSc.Options()
    keys = {"snes_lag_preconditioner": lag, "snes_lag_preconditioner_persists": True}
    for key, val in keys.items():
        opts[prefix + key] = val
    snes.setFromOptions()
    for key in keys:
        opts.delValue(prefix + key)
    return lag


def inertia_negative(A: PETSc.Mat, comm) -> int:
    """The number of negative eigenvalues of a symmetric matrix (MUMPS LDL^T inertia).

    Parameters
    ----------
    A : PETSc.Mat
        The assembled symmetric matrix (marked symmetric here).
    comm : MPI.Comm
        Its communicator.

    Returns
    -------
    int

    Examples
    --------
    >>> from mpi4py import MPI
    >>> from petsc4py import PETSc
    >>> from clce_fem.fem.linsolve import inertia_negative
    >>> A = PETSc.Mat().createAIJ((3, 3), nnz=1, comm=MPI.COMM_SELF)
    >>> for i, a in enumerate((-1.0, 2.0, -3.0)):
    ...     A.setValue(i, i, a)
    >>> A.assemble()
    >>> inertia_negative(A, MPI.COMM_SELF)
    2
    """
    A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
    ksp = PETSc.KSP().create(comm)
    ksp.setOperators(A)
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType("cholesky")
    pc.setFactorSolverType("mumps")
    pc.setFactorSetUpSolverType()
    Fm = pc.getFactorMatrix()
    Fm.setMumpsIcntl(13, 1)  # no ScaLAPACK root: inertia available in parallel
    Fm.setMumpsIcntl(24, 1)  # null-pivot detection (required by MatGetInertia)
    pc.setUp()
    neg, _zero, _pos = Fm.getInertia()
    ksp.destroy()
    return int(neg)
