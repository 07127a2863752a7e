"""Arc-length continuation of a :class:`clce_fem.solver.FibreProblem`: PETSc's SNESNEWTONAL.

Past a limit point (the end of a pressure-controlled branch: a snap) the pressure cannot be
prescribed. SNESNEWTONAL makes it a free load parameter ``lambda`` and adds the constraint

    |Delta x|^2 + psi^2 Delta lambda^2 = Delta s^2

on each increment (``x`` all unknowns, displacement in mm and multiplier in kPa; ``psi = 1``,
``lambda`` in kPa), so the path can turn back in pressure. Here ``P = P0 + d lambda`` with
``d = +-1`` chosen by the caller (PETSc starts every solve with ``lambda`` increasing), and the
tangent load is ``-df/dlambda = d dV/dw``, the derivative of the enclosed volume (which depends
on the configuration: a follower load). One increment per solve, so that the caller adapts the
arc length, records every point and checks where the path goes.
"""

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


class ArcLength:
    """Mixin of :class:`~clce_fem.solver.FibreProblem`: :meth:`arc_step`. Uses the problem's
    ``_residual``/``_jacobian`` callbacks (which read the pressure from ``_al`` while an
    increment is being solved), ``dvolume_form``, ``bcs``, ``A``, ``b``, ``x`` and ``w``."""

    al_snes: PETSc.SNES | None = None
    _al: dict | None = None

    def _al_pressure(self, snes) -> None:
        """While an increment is solved, the pressure is SNES's load parameter."""
        if self._al is not None:
            self.pressure.value = self._al["p0"] + self._al["dp"] * snes.getNewtonALLoadParameter()

    def _setup_arclength(self) -> None:
        """PETSc's arc-length solver SNESNEWTONAL on the same residual and Jacobian, with the
        pressure ``P = P0 + dP lambda`` as load parameter and ``-df/dlambda = dP dV/dw`` as the
        (configuration-dependent) tangent load."""
        snes = PETSc.SNES().create(self.comm)
        snes.setType(PETSc.SNES.Type.NEWTONAL)  # before setNewtonALFunction (type-specific)
        snes.setFunction(self._residual, self.b.duplicate())
        snes.setJacobian(self._jacobian, self.A, self.A)
        snes.setNewtonALFunction(self._tangent_load)
        snes.setOptionsPrefix("clce_al_")
        snes.setTolerances(rtol=self.opts.rtol, atol=self.opts.atol, stol=0.0,
                           max_it=self.opts.max_it)
        ksp = snes.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType(self.opts.linear_solver)
        snes.setMonitor(self._al_monitor)
        self.al_snes = snes

    def _al_monitor(self, snes, it: int, norm: float) -> None:
        self.iterations[-1].append(norm)
        if snes.getConvergedReason() in RESIDUAL_CONVERGED:  # the increment converged (then
            self._al["done"] = True  # PETSc says DIVERGED_MAX_IT: one increment per solve)
            self._al["lam"] = snes.getNewtonALLoadParameter()

    def _tangent_load(self, snes, x, Q) -> None:
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        # zero on the clamped rows: the clamp does not move with the load
        assemble_clamped(Q, self.dvolume_form, self.bcs, alpha=0.0, scale=self._al["dp"])

    def arc_step(self, length: float, direction: int, p_max: float) -> tuple[bool, int, str]:
        """One arc-length increment of size ``length`` (in the Euclidean norm of the unknowns,
        mm and kPa) from the current state, the pressure free: ``direction`` +1 starts the
        predictor toward higher pressure, -1 toward lower; the increment stops at ``p_max``
        (kPa). Returns ``(converged, newton iterations, reason)``; on success the state and
        :attr:`pressure` are the new point of the path, on failure the old ones are restored.
        """
        if self.al_snes is None:
            self._setup_arclength()
        p0 = float(self.pressure.value)
        dp = float(direction)  # kPa per unit of PETSc's load parameter
        lam_max = (p_max - p0) if direction > 0 else p0  # never below P = 0
        opts = PETSc.Options()
        for key, val in (("snes_newtonal_step_size", length),
                         ("snes_newtonal_max_continuation_steps", 1),
                         ("snes_newtonal_lambda_min", -1e6), ("snes_newtonal_lambda_max", lam_max),
                         ("snes_newtonal_psisq", 1.0), ("snes_newtonal_correction_type", "exact")):
            opts[f"clce_al_{key}"] = val
        self.al_snes.setFromOptions()
        self._al = {"p0": p0, "dp": dp, "done": False, "lam": 0.0}
        ok, its, reason = self._run(self.al_snes, lambda reason: self._al["done"])
        lam, self._al = self._al["lam"], None
        self.pressure.value = p0 + dp * lam if ok else p0
        if ok:
            self.update_material(tangent=False)
        return ok, its, "converged" if ok else reason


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
