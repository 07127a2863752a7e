"""An optional safeguard of Newton's update: no inverted element in the trial state.

With the full Newton step (the ``basic`` line search) an update that makes ``J = det F <= 0`` at
some quadrature point poisons the residual
(:meth:`clce_fem.fem.fibre.FibreProblem.update_material`), the SNES solve fails and the load step
is cut. :class:`InversionGuard`, a PETSc line-search pre-check
(``SolverOptions(guard_steps=True)``), halves such an update instead until the trial state is
admissible. It does not pay on the twisted fibre, so it is off by default (``python -m
benchmarks.bench_linesearch --alignments twisted --kinds basic,basic+guard``).

Examples
--------
>>> from clce_fem.fem.numerics import SolverOptions
>>> problem = FibreProblem(case, fibre, SolverOptions(guard_steps=True))  # doctest: +SKIP
>>> problem.solve(10.0)[0], len(problem.guard.halvings) > 0         # doctest: +SKIP
(True, True)
"""

from __future__ import annotations

import numpy as np
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem.fem.numerics import MAX_STEP_HALVINGS
from clce_fem.fem.snes import land


class InversionGuard:
    """The line-search pre-check ``guard(x, y)`` that keeps Newton's trial states admissible.

    It halves the Newton update ``y`` in place (the step is ``x - y``) until ``J > 0`` at
    every quadrature point of the problem, at most
    :data:`~clce_fem.fem.numerics.MAX_STEP_HALVINGS` times, on every rank alike.

    Parameters
    ----------
    problem : MixedProblem
        The problem whose SNES it guards (``snes.setLineSearchPreCheck(guard)``).

    Attributes
    ----------
    halvings : list of int
        The number of halvings of each guarded update.

    Examples
    --------
    >>> from clce_fem.fem.stepguard import InversionGuard
    >>> guard = InversionGuard(problem)                                # doctest: +SKIP
    >>> problem.snes.setLineSearchPreCheck(guard)                      # doctest: +SKIP
    """

    def __init__(self, problem) -> None:
        self.problem = problem
        self.halvings: list[int] = []
        self._trial: PETSc.Vec | None = None

    def admissible(self, x: PETSc.Vec, y: PETSc.Vec) -> bool:
        """Whether the trial state ``x - y`` is free of inverted elements (on every rank).

        The problem's state is ``x`` again afterwards.

        Parameters
        ----------
        x, y : PETSc.Vec
            The current state and the Newton update.

        Returns
        -------
        bool

        Examples
        --------
        >>> guard.admissible(problem.x, update)                           # doctest: +SKIP
        True
        """
        pb = self.problem
        if self._trial is None:
            self._trial = x.duplicate()
        x.copy(self._trial)
        self._trial.axpy(-1.0, y)
        self._trial.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(self._trial, pb.w)
        J = np.linalg.det(pb.rule.evaluate(pb.F))
        fem_petsc.assign(x, pb.w)  # the current state again
        return pb.comm.allreduce(bool(np.all(J > 0)), op=land())

    def __call__(self, x: PETSc.Vec, y: PETSc.Vec) -> None:
        halvings = 0
        while halvings < MAX_STEP_HALVINGS and not self.admissible(x, y):
            y.scale(0.5)
            halvings += 1
        self.halvings.append(halvings)
