"""Arc-length continuation of a fibre problem: PETSc's SNESNEWTONAL (:class:`ArcLength`).

Past a limit point (the end of a pressure-controlled branch: a snap) the pressure cannot be
prescribed. SNESNEWTONAL makes it a free load parameter ``lambda`` and adds the constraint

    |Delta x|^2 + psi^2 Delta lambda^2 = Delta s^2

on each increment (``x`` all unknowns, displacement in mm and multiplier in kPa; ``psi = 1``,
``lambda`` in kPa), so the path can turn back in pressure. Here ``P = P0 + d lambda`` with
``d = +-1`` chosen by the caller (PETSc starts every solve with ``lambda`` increasing), and the
tangent load is ``-df/dlambda = d dV/dw``, the derivative of the enclosed volume (which depends
on the configuration: a follower load). One increment per solve, so that the caller adapts the
arc length, records every point and checks where the path goes.

Examples
--------
>>> from clce_fem.solvers.arclength import ArcLength
>>> arc = ArcLength(problem)  # a converged state near a limit point  # doctest: +SKIP
>>> arc.step(0.05, direction=+1, p_max=60.0)[0]                     # doctest: +SKIP
True
"""

from __future__ import annotations

from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem.fem.snes import RESIDUAL_CONVERGED, assemble_clamped


class ArcLength:
    """Arc-length continuation of a problem: :meth:`step`.

    It solves the problem's own residual and Jacobian with SNESNEWTONAL (made on first use);
    while an increment is solved, the problem's pressure follows SNES's load parameter (a hook
    the problem calls before every evaluation).

    Parameters
    ----------
    problem : MixedProblem
        The 3D or axisymmetric problem.

    Examples
    --------
    >>> from clce_fem.solvers.arclength import ArcLength
    >>> arc = ArcLength(problem)                                      # doctest: +SKIP
    >>> ok, its, reason = arc.step(0.05, direction=-1, p_max=60.0)  # toward lower pressure
    ...                                                               # doctest: +SKIP
    """

    def __init__(self, problem) -> None:
        self.problem = problem
        self.snes: PETSc.SNES | None = None  # made on first use
        self._state: dict | None = None  # the increment being solved
        problem.before_evaluation.append(self._pressure)

    def _pressure(self, snes) -> None:
        """While an increment is solved, the pressure is SNES's load parameter."""
        if self._state is not None:
            self.problem.pressure.value = (self._state["p0"] + self._state["dp"]
                                           * snes.getNewtonALLoadParameter())

    def _setup(self) -> None:
        """PETSc's arc-length solver SNESNEWTONAL on the same residual and Jacobian, with the
        pressure ``P = P0 + dP lambda`` as load parameter and ``-df/dlambda = dP dV/dw`` as the
        (configuration-dependent) tangent load."""
        pb = self.problem
        snes = PETSc.SNES().create(pb.comm)
        snes.setType(PETSc.SNES.Type.NEWTONAL)  # before setNewtonALFunction (type-specific)
        snes.setFunction(pb._residual, pb.b.duplicate())
        snes.setJacobian(pb._jacobian, pb.A, pb.A)
        snes.setNewtonALFunction(self._tangent_load)
        snes.setOptionsPrefix("clce_al_")
        snes.setTolerances(rtol=pb.opts.rtol, atol=pb.opts.atol, stol=0.0,
                           max_it=pb.opts.max_it)
        ksp = snes.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType(pb.opts.linear_solver)
        snes.setMonitor(self._monitor)
        self.snes = snes

    def _monitor(self, snes, it: int, norm: float) -> None:
        self.problem.iterations[-1].append(norm)
        if snes.getConvergedReason() in RESIDUAL_CONVERGED:  # the increment converged (then
            self._state["done"] = True  # PETSc says DIVERGED_MAX_IT: one increment per solve)
            self._state["lam"] = snes.getNewtonALLoadParameter()

    def _tangent_load(self, snes, x, Q) -> None:
        pb = self.problem
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, pb.w)
        # zero on the clamped rows: the clamp does not move with the load
        assemble_clamped(Q, pb.dvolume_form, pb.bcs, alpha=0.0, scale=self._state["dp"])

    def step(self, length: float, direction: int, p_max: float) -> tuple[bool, int, str]:
        """One arc-length increment from the current state, the pressure free.

        Parameters
        ----------
        length : float
            The increment's size in the Euclidean norm of the unknowns (mm and kPa).
        direction : {1, -1}
            +1 starts the predictor toward higher pressure, -1 toward lower.
        p_max : float
            The increment stops there (kPa); it never goes below 0.

        Returns
        -------
        tuple of (bool, int, str)
            ``(converged, Newton iterations, reason)``; on success the problem's state and
            pressure are the new point of the path, on failure the old ones.

        Examples
        --------
        >>> ok, its, reason = arc.step(0.05, +1, p_max=60.0)              # doctest: +SKIP
        >>> ok, float(problem.pressure.value) <= 60.0                      # doctest: +SKIP
        (True, True)
        """
        pb = self.problem
        if self.snes is None:
            self._setup()
        p0 = float(pb.pressure.value)
        dp = float(direction)  # kPa per unit of PETSc's load parameter
        lam_max = (p_max - p0) if direction > 0 else p0  # never below P = 0
        opts = PETSc.Options()
        for key, val in (("snes_newtonal_step_size", length),
                         ("snes_newtonal_max_continuation_steps", 1),
                         ("snes_newtonal_lambda_min", -1e6), ("snes_newtonal_lambda_max", lam_max),
                         ("snes_newtonal_psisq", 1.0), ("snes_newtonal_correction_type", "exact")):
            opts[f"clce_al_{key}"] = val
        self.snes.setFromOptions()
        self._state = {"p0": p0, "dp": dp, "done": False, "lam": 0.0}
        try:
            ok, its, reason = pb._run(self.snes, lambda reason: self._state["done"])
            lam = self._state["lam"]
        finally:
            self._state = None
        pb.pressure.value = p0 + dp * lam if ok else p0
        if ok:
            pb.update_material(tangent=False)
        return ok, its, "converged" if ok else reason
