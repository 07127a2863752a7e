"""PETSc's SNES of the problems and the solvers: the Newton solver of a mixed problem
(:func:`setup`) and a solve that restores the state on failure (:func:`run`), which converged
reasons count, the clamped residual assembly, MPI's logical and, reason names.

Examples
--------
>>> from petsc4py import PETSc
>>> from clce_fem.fem.snes import RESIDUAL_CONVERGED, reason_text
>>> [reason_text(r) for r in RESIDUAL_CONVERGED]
['CONVERGED_FNORM_ABS', 'CONVERGED_FNORM_RELATIVE']
"""

from __future__ import annotations

import traceback
from collections.abc import Callable

import numpy as np
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem.fem import materialpoints
from clce_fem.fem.linsolve import configure_linear_solver

#: The only convergence reasons accepted: the residual norm test. A tiny update (SNORM) or an
#: iteration count is not convergence: an arc-length corrector with partial updates can stall
#: far from equilibrium and would pass a step-norm test.
RESIDUAL_CONVERGED = (PETSc.SNES.ConvergedReason.CONVERGED_FNORM_ABS,
                      PETSc.SNES.ConvergedReason.CONVERGED_FNORM_RELATIVE)

#: A residual (mN) that Newton no longer halves is at the round-off floor of its assembly once it
#: is below this, or below :data:`ROUNDOFF_RTOL` times the pressure load ``|P dV/dw|``: the floor
#: grows with the stresses and the size of the state (a large Gent tube's, a damped flow's step)
#: and can lie far above ``SolverOptions.atol``. Converged: 1e-7 of the load it balances.
ROUNDOFF_ATOL: float = 1e-6
ROUNDOFF_RTOL: float = 1e-7


def roundoff_limit(problem) -> float:
    """The residual (mN) below which a stalled Newton solve of ``problem`` is converged:
    :data:`ROUNDOFF_ATOL`, or :data:`ROUNDOFF_RTOL` times its current pressure load.

    Parameters
    ----------
    problem : MixedProblem
        Its pressure and enclosed volume's derivative (``dvolume_form``).

    Returns
    -------
    float

    Examples
    --------
    >>> from clce_fem.fem.snes import roundoff_limit
    >>> roundoff_limit(problem) >= 1e-6                                  # doctest: +SKIP
    True
    """
    P = abs(float(problem.pressure.value))
    if P == 0.0:
        return ROUNDOFF_ATOL
    if problem._load_vec is None:
        problem._load_vec = problem.b.duplicate()
    assemble_clamped(problem._load_vec, problem.dvolume_form, problem.bcs, alpha=0.0)
    return max(ROUNDOFF_ATOL, ROUNDOFF_RTOL * P * problem._load_vec.norm())


def at_roundoff(norms: list[float], limit: float = ROUNDOFF_ATOL) -> bool:
    """Whether a Newton residual history (mN) has stalled at the round-off floor.

    Parameters
    ----------
    norms : list of float
        The residual norms of the iterations so far, the current one last.
    limit : float
        The floor's bound (mN; :func:`roundoff_limit`).

    Returns
    -------
    bool
        The last norm is at most ``limit`` and more than half the one before.

    Examples
    --------
    >>> from clce_fem.fem.snes import at_roundoff
    >>> at_roundoff([4e-1, 2e-4, 6e-8, 3.9e-8]), at_roundoff([4e-1, 2e-4, 6e-8, 1e-11])
    (True, False)
    >>> at_roundoff([1e-2, 9e-3])  # slow, but far from round-off
    False
    >>> at_roundoff([6e1, 9e-1, 1.4e-5, 1.1e-5], limit=2e-4)  # a large state's floor
    True
    """
    return len(norms) > 1 and norms[-1] <= limit and norms[-1] > 0.5 * norms[-2]


def _converged(snes: PETSc.SNES, it: int, norms: tuple[float, float, float], problem):
    """SNES's residual tests (absolute, relative to the first), and the round-off floor."""
    fnorm = norms[2]
    rtol, atol, _stol, max_it = snes.getTolerances()
    reason = PETSc.SNES.ConvergedReason
    if it == 0:
        problem._fnorm0 = fnorm
        problem._roundoff = roundoff_limit(problem)
    if not np.isfinite(fnorm):
        return reason.DIVERGED_FNORM_NAN
    if fnorm <= atol:
        return reason.CONVERGED_FNORM_ABS
    if it > 0 and fnorm <= rtol * problem._fnorm0:
        return reason.CONVERGED_FNORM_RELATIVE
    if it > 0 and problem.iterations and at_roundoff(problem.iterations[-1], problem._roundoff):
        return reason.CONVERGED_FNORM_ABS
    if it >= max_it:
        return reason.DIVERGED_MAX_IT
    return reason.ITERATING


def assemble_clamped(b, form, bcs, x0=None, alpha: float = -1.0, scale: float = 1.0) -> None:
    """Assemble a vector form with the homogeneous clamp's rows set.

    No lifting: the clamp's prescribed displacement is zero and every iterate satisfies it, so
    the lifting term ``J (g - x)`` vanishes (it would cost a Jacobian assembly over the clamp's
    cells).

    Parameters
    ----------
    b : PETSc.Vec
        The vector, zeroed first; its ghosts are updated.
    form : dolfinx.fem.Form
        The linear form (the residual, or ``dV/dw``).
    bcs : list of dolfinx.fem.DirichletBC
        The clamp (zero displacement).
    x0 : PETSc.Vec, optional
        The current state: the clamped rows become ``alpha (0 - x0)``.
    alpha : float
        Scale of the clamped rows (0: zero rows).
    scale : float
        The assembled vector is multiplied by it (e.g. the arc length's load direction).

    Examples
    --------
    >>> from clce_fem.fem.snes import assemble_clamped
    >>> assemble_clamped(problem.b, problem.residual, problem.bcs, x0=problem.x)  # doctest: +SKIP
    >>> problem.b.norm()  # the residual norm (mN) of the current state   # doctest: +SKIP
    0.0
    """
    with b.localForm() as b_local:
        b_local.set(0.0)
    fem_petsc.assemble_vector(b, form)
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    if scale != 1.0:
        b.scale(scale)
    fem_petsc.set_bc(b, bcs, x0=x0, alpha=alpha)
    b.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)


def land():
    """``MPI.LAND`` (imported late: mpi4py first, always).

    Examples
    --------
    >>> from mpi4py import MPI
    >>> from clce_fem.fem.snes import land
    >>> MPI.COMM_SELF.allreduce(True, op=land())
    True
    """
    from mpi4py import MPI

    return MPI.LAND


def reason_text(reason) -> str:
    """The name of a SNES converged reason (or the text of an error).

    Parameters
    ----------
    reason : int or str
        A ``PETSc.SNES.ConvergedReason`` value, or a text passed through.

    Returns
    -------
    str

    Examples
    --------
    >>> from clce_fem.fem.snes import reason_text
    >>> reason_text(-5), reason_text("PETSc error 73")
    ('DIVERGED_MAX_IT', 'PETSc error 73')
    """
    if isinstance(reason, str):
        return reason
    names = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int)}
    return names.get(reason, str(reason))


def setup(problem) -> None:
    """Make the Newton solver of ``problem`` (a :class:`~clce_fem.fem.problem.MixedProblem`).

    Sets ``A``, ``b``, ``x`` (the Jacobian matrix, residual and state vectors), ``snes`` (a
    ``newtonls`` SNES on the problem's ``_residual`` and ``_jacobian``, its line search,
    tolerances and linear solver from the problem's options) and ``lag`` (the LU's lag,
    :func:`clce_fem.fem.linsolve.configure_linear_solver`).

    Parameters
    ----------
    problem : MixedProblem
        Its forms must exist (:func:`clce_fem.fem.forms.setup_forms`).

    Examples
    --------
    >>> from clce_fem.fem import snes
    >>> snes.setup(problem)  # done by MixedProblem.__init__           # doctest: +SKIP
    >>> problem.snes.getType(), problem.lag                            # doctest: +SKIP
    ('newtonls', 1)
    """
    pb = problem
    pb.A = fem_petsc.create_matrix(pb.jacobian)
    pb.b = fem_petsc.create_vector(pb.W)
    pb.x = fem_petsc.create_vector(pb.W)
    snes = PETSc.SNES().create(pb.comm)
    snes.setFunction(pb._residual, pb.b)
    snes.setJacobian(pb._jacobian, pb.A, pb.A)
    snes.setType("newtonls")
    snes.getLineSearch().setType(pb.opts.line_search)
    snes.setTolerances(rtol=pb.opts.rtol, atol=pb.opts.atol, stol=0.0, max_it=pb.opts.max_it)
    snes.setConvergenceHistory()
    n = pb.W.dofmap.index_map.size_global * pb.W.dofmap.index_map_bs
    pb.lag = configure_linear_solver(snes, pb.opts.linear_solver, pb.opts.lag_factorisation, n)
    snes.setMonitor(pb._monitor)
    snes.setConvergenceTest(_converged, args=(pb,))
    pb.snes = snes
    pb._jacobian_current = False  # is A the Jacobian at (next to) the current state?
    pb._dvdw = None  # work vectors of pressure_tangent, made on first use
    pb._load_vec = None  # and of roundoff_limit
    pb._fnorm0, pb._roundoff = 0.0, ROUNDOFF_ATOL  # the convergence test's, per solve


def run(problem, snes: PETSc.SNES, converged: Callable[[int], bool]) -> tuple[bool, int, str]:
    """Solve ``problem`` with ``snes`` from its current state, on every rank alike.

    A PETSc error, a NaN or a non-converged reason restores the state and the material at it,
    without an error even where the material cannot be evaluated there (a predicted state
    beyond the Gent limit: NaN stresses, the reason in ``problem.failure``). A PETSc error
    raised while ``problem.interrupted`` is set (Ctrl-C, SIGTERM inside a callback) becomes a
    :class:`KeyboardInterrupt`.

    Parameters
    ----------
    problem : MixedProblem
        The problem.
    snes : PETSc.SNES
        Its Newton solver, or another on the same residual (arc length, damped flow).
    converged : callable
        ``converged(reason)``: whether the solve converged.

    Returns
    -------
    tuple of (bool, int, str)
        ``(converged, iterations, reason)``.

    Examples
    --------
    >>> from clce_fem.fem import snes
    >>> snes.run(problem, problem.snes, lambda r: r in snes.RESIDUAL_CONVERGED)  # doctest: +SKIP
    (True, 9, 'CONVERGED_FNORM_ABS')
    """
    return materialpoints.settled_solve(problem, lambda restart: _run_once(problem, snes,
                                                                           converged, restart))


def _run_once(problem, snes: PETSc.SNES, converged: Callable[[int], bool],
              restart: bool) -> tuple[bool, int, str]:
    pb = problem
    pb.iterations.append([])
    pb.failure = ""
    pb._jacobian_current = False  # A changes now (solve() sets it again on success)
    if restart:
        pb.restart_internal()
    backup = pb.w.x.array.copy()
    fem_petsc.assign(pb.w, pb.x)
    try:
        snes.solve(None, pb.x)
        reason = snes.getConvergedReason()
        ok = converged(reason)
    except PETSc.Error as err:
        if pb.interrupted is not None:  # Ctrl-C/SIGTERM inside a callback
            raise KeyboardInterrupt(f"signal {pb.interrupted}") from err
        reason, ok = f"PETSc error {err.ierr}", False
        pb.failure = pb.failure or traceback.format_exc(limit=3)  # the material's reason first
    ok = pb.comm.allreduce(bool(ok), op=land())
    if ok:
        fem_petsc.assign(pb.x, pb.w)
        pb.w.x.scatter_forward()
        if not np.all(np.isfinite(pb.w.x.array)):
            ok, reason = False, "NaN in solution"
    if not ok:
        pb.w.x.array[:] = backup
        pb.w.x.scatter_forward()
        # a predicted start may lie outside the material's domain: the material then stays NaN
        # (every evaluation redoes it) and the solve's own reason is kept
        failure = pb.failure
        pb._update_guarded(tangent=True)
        pb.failure = failure or pb.failure
    return ok, snes.getIterationNumber(), reason_text(reason)
