"""The mixed finite-element problem of a pressurised fibre, whatever its kinematics.

:class:`MixedProblem` holds what the 3D problem (:class:`clce_fem.fem.fibre.FibreProblem`) and the
axisymmetric one (:class:`clce_fem.fem.axisymmetric.AxisymmetricProblem`) share: the Taylor-Hood
unknowns ``w = (u, p)``, the quadrature coefficients the NumPy material kernel fills (stress
``S``, consistent tangent ``C``, cofactor, ``J - 1``, directors), the residual and Jacobian
built from the kinematics' first and second variations of ``F``, PETSc's SNES, the
pressure-path tangent, the inertia (stability) and the state bookkeeping. A kinematics supplies
``F`` and its variations, the volume weight, the enclosed volume, the tip load's potential and
the clamp (:meth:`MixedProblem._kinematics`), and its observers (:meth:`MixedProblem.probe`,
:meth:`MixedProblem.field_writer`).

The total potential energy is

    Pi(u, p) = int Wbar(Fb) dV + int p (J - 1) dV - P V(u) - f_tip . u_tip,

``Fb = J^(-1/3) F``, ``V`` the enclosed volume. Its first variation at frozen directors is the
residual ``int S : dF[v] + q (J - 1) dV + ...`` and the Jacobian is
``int dF[v] : C : dF[du] + S : d2F[v, du] + dp cof : dF[v] + q cof : dF[du] dV + ...``
(``d2F`` vanishes for the 3D displacement gradient, not for the axisymmetric ``F`` with twist).

Units: mm, kPa, mN.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable

import basix.ufl
import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem.fem.linsolve import configure_linear_solver, inertia_negative
from clce_fem.fem.numerics import SolverOptions
from clce_fem.fem.quadrature import QuadratureRule, assign, read
from clce_fem.fem.snes import RESIDUAL_CONVERGED, assemble_clamped, land, reason_text
from clce_fem.fem.stepguard import InversionGuard
from clce_fem.fem.volumetric import volumetric
from clce_fem.model.material import isochoric_response
from clce_fem.model.network import networks_response
from clce_fem.model.params import Case, Material


class MixedProblem:
    """Nonlinear problem for one fibre; :meth:`solve` finds equilibrium at a pressure (kPa).

    Subclasses set :attr:`kinematics` and implement :meth:`_programmed_directors` (the
    programmed directors at the quadrature points, in the frame of ``F``), :meth:`_kinematics`
    and the observers."""

    kinematics: str = ""

    def __init__(self, case: Case, fibre, options: SolverOptions | None = None) -> None:
        self.case, self.fibre = case, fibre
        # hooks of the solvers that drive this problem (clce_fem.solvers.arclength.ArcLength,
        # clce_fem.solvers.relaxation.DampedFlow): before every evaluation, after the residual's and
        # after the Jacobian's assembly
        self.before_evaluation: list[Callable] = []
        self.residual_terms: list[Callable] = []
        self.jacobian_terms: list[Callable] = []
        #: Set by a run's signal handler: a PETSc error raised while it is set is an
        #: interruption (Ctrl-C, SIGTERM), not a failed step.
        self.interrupted: int | None = None
        self.opts = options or SolverOptions()
        msh = fibre.mesh
        self.comm = msh.comm
        cell = msh.basix_cell()
        k = self.opts.degree
        Ve = basix.ufl.element("Lagrange", cell, k, shape=(3,))
        Qe = basix.ufl.element("Lagrange", cell, k - 1)
        self.W = fem.functionspace(msh, basix.ufl.mixed_element([Ve, Qe]))
        self.V = self.W.sub(0).collapse()[0]
        self.w = fem.Function(self.W, name="state")
        self.rule = QuadratureRule(msh, self.opts.quad_degree)
        self._setup_internal_variables()
        self._setup_forms()
        self._setup_snes()
        self.iterations: list[list[float]] = []  # residual history of each solve
        self.failure = ""  # what went wrong in the last failed solve

    # --- what a kinematics provides ---------------------------------------------------
    def _programmed_directors(self) -> tuple[np.ndarray, list | None]:
        """``(n0 (N, Ns, 3), networks or None)`` at the quadrature points."""
        raise NotImplementedError

    def _kinematics(self, u, v, du) -> dict:
        """The UFL pieces of the forms for displacement ``u``, test ``v``, trial ``du``:
        ``F``, ``dF`` (= dF[v]), ``dF_trial`` (= dF[du]), ``d2F`` (= d2F[v, du] or None),
        ``weight`` (volume element over ``dx``, or None for 1), ``volume`` (the enclosed-volume
        integrand with its measure), ``tip_work`` (the tip load's work per unit traction, with
        its measure), ``tip_area`` (form of the tip face's area) and ``bcs``."""
        raise NotImplementedError

    def probe(self):
        """The observer of the experiment's observables (``observables() -> dict``)."""
        raise NotImplementedError

    def field_writer(self, probe, path, append: bool = False):
        """The writer of the fields (``write(step)``, ``close()``)."""
        raise NotImplementedError

    def metric(self, u, v) -> ufl.Form:
        """The damped flow's metric ``int grad(u) : grad(v) dX`` (exact quadrature); a
        kinematics whose unknowns are not Cartesian displacements gives its own."""
        deg = 2 * (self.W.sub(0).ufl_element().embedded_superdegree - 1)
        dx = ufl.Measure("dx", domain=self.W.mesh, metadata={"quadrature_degree": deg})
        return ufl.inner(ufl.grad(u), ufl.grad(v)) * dx

    # --- internal variables at the quadrature points ------------------------------------
    def _setup_internal_variables(self) -> None:
        case = self.case
        ns = case.programme.ns
        self.n0, self.networks = self._programmed_directors()
        cells = self.rule.cell_of_point()
        cap_cells = self.fibre.cell_tags.find(self.CAP_TAG)
        self.in_cap = np.isin(cells, cap_cells)
        self.in_fibre = ~self.in_cap
        self.cap_material = Material(mu=self.opts.cap_ratio * case.material.mu, r=1.0, alpha=0.0)
        self.kappa = self.opts.bulk_ratio * np.where(self.in_cap, self.cap_material.mu,
                                                     case.material.mu)  # kPa
        self._penalty = bool(np.any(self.kappa))
        self.S = fem.Function(self.rule.space((3, 3)), name="stress")
        self.C = fem.Function(self.rule.space((3, 3, 3, 3)), name="tangent")
        self.cofactor = fem.Function(self.rule.space((3, 3)), name="cofactor")
        self.volume_change = fem.Function(self.rule.space(()), name="J_minus_1")
        self.directors = fem.Function(self.rule.space((ns, 3)), name="directors")
        assign(self.directors, self.n0)
        self.directors_converged = self.n0.copy()
        # F and directors of the last residual evaluation, reused by the Jacobian at that state
        self._last_F: np.ndarray | None = None
        self._last_directors: np.ndarray | None = None
        self._last_start: np.ndarray | None = None

    def update_material(self, tangent: bool = True) -> None:
        """Evaluate ``F`` and ``p`` at the quadrature points, re-minimise the directors (started
        from the last converged ones) and fill the quadrature coefficients: the stress
        ``S = dWbar/dF + p J F^-T``, the cofactor ``J F^-T``, ``J - 1`` and, with ``tangent``,
        ``C = d2Wbar/dF2 + p d2J/dF2`` (kPa)."""
        F = self.rule.evaluate(self.F)
        J = np.linalg.det(F)
        if not np.all(J > 0):  # inverted element or NaN: poison the residual so that
            assign(self.S, np.full((len(F), 3, 3), np.nan))  # SNES fails on every rank
            return
        # volumetric part: the multiplier p plus the penalty kappa/2 (J-1)^2 (an augmented
        # constraint: p enforces J = 1 weakly, kappa pointwise), p_eff = p + kappa (J - 1)
        p_eff = self.rule.evaluate(self.p) + self.kappa * (J - 1)
        J, cof, S, C = volumetric(F, p_eff, self.kappa if self._penalty else None, tangent)
        n = self.n0.copy()
        n_prev = self.directors_converged
        for mask, mat in ((self.in_fibre, self.case.material), (self.in_cap, self.cap_material)):
            if not np.any(mask):
                continue
            lce = mat is self.case.material
            if lce and self.networks is not None:
                res = networks_response(F[mask], [net.restrict(mask) for net in self.networks],
                                        mat, n_prev[mask], tangent, isochoric=True)
            else:
                # the Jacobian at the state of the last residual: its directors are known
                # (the same F and the same starting directors: the same minimisers)
                known = (self._last_directors if lce and tangent and self._last_F is not None
                         and self._last_start is n_prev and np.array_equal(self._last_F, F)
                         else None)
                res = isochoric_response(F[mask], self.n0[mask] if lce else self.n0[mask][:, :1],
                                         mat, n_prev=n_prev[mask] if lce else None,
                                         tangent=tangent, directors=known,
                                         into=(S, C, np.flatnonzero(mask)))
                if lce and not tangent:
                    self._last_F, self._last_directors = F.copy(), res.n
                    self._last_start = n_prev
            if res.P is not None:  # (the networks' response; the kernel added its own above)
                S[mask] += res.P
                if tangent:
                    C[mask] += res.C
            if lce:
                n[mask] = res.n
        assign(self.S, S)
        assign(self.cofactor, cof)
        assign(self.volume_change, J - 1)
        if tangent:
            assign(self.C, C)
        assign(self.directors, n)

    # --- forms ----------------------------------------------------------------------
    def _setup_forms(self) -> None:
        msh = self.fibre.mesh
        u, p = ufl.split(self.w)
        wt, dw = ufl.TestFunction(self.W), ufl.TrialFunction(self.W)
        v, q = ufl.split(wt)
        du, dp = ufl.split(dw)
        kin = self._kinematics(u, v, du)
        self.F, self.p = kin["F"], p
        measure = ufl.Measure("dx", domain=msh, metadata=self.rule.measure_metadata)
        weight = kin["weight"]

        def dx(integrand):  # the volume integral, with the kinematics' volume element
            return (integrand if weight is None else integrand * weight) * measure

        self.dx = dx
        self.pressure = fem.Constant(msh, 0.0)
        area_tip = self.comm.allreduce(fem.assemble_scalar(fem.form(kin["tip_area"])))
        self.tip_traction = fem.Constant(msh, self.case.loading.tip_load / area_tip)
        volume = kin["volume"]
        self.volume_form = fem.form(volume)
        self.dvolume_form = fem.form(ufl.derivative(volume, self.w, wt))  # dV/dw: the load
        # external potential: -P V(u) - f_tip . u_tip (follower pressure + dead tip load)
        pi_ext = -self.pressure * volume - self.tip_traction * kin["tip_work"]
        i, j, k, m = ufl.indices(4)
        Cdu = ufl.as_tensor(self.C[i, j, k, m] * kin["dF_trial"][k, m], (i, j))
        dF = kin["dF"]
        residual = (dx(ufl.inner(self.S, dF)) + dx(q * self.volume_change)
                    + ufl.derivative(pi_ext, self.w, wt))
        jacobian = (dx(ufl.inner(Cdu, dF)) + dx(dp * ufl.inner(self.cofactor, dF))
                    + dx(q * ufl.inner(self.cofactor, kin["dF_trial"]))
                    + ufl.derivative(ufl.derivative(pi_ext, self.w, wt), self.w, dw))
        if kin["d2F"] is not None:  # F is nonlinear in the unknowns: the geometric term
            jacobian += dx(ufl.inner(self.S, kin["d2F"]))
        self.residual, self.jacobian = fem.form(residual), fem.form(jacobian)
        self.bcs = kin["bcs"]

    # --- SNES -----------------------------------------------------------------------
    def _setup_snes(self) -> None:
        self.A = fem_petsc.create_matrix(self.jacobian)
        self.b = fem_petsc.create_vector(self.W)
        self.x = fem_petsc.create_vector(self.W)
        snes = PETSc.SNES().create(self.comm)
        snes.setFunction(self._residual, self.b)
        snes.setJacobian(self._jacobian, self.A, self.A)
        snes.setType("newtonls")
        snes.getLineSearch().setType(self.opts.line_search)
        snes.setTolerances(rtol=self.opts.rtol, atol=self.opts.atol, stol=0.0,
                           max_it=self.opts.max_it)
        snes.setConvergenceHistory()
        n = self.W.dofmap.index_map.size_global * self.W.dofmap.index_map_bs
        self.lag = configure_linear_solver(snes, self.opts.linear_solver,
                                           self.opts.lag_factorisation, n)
        snes.setMonitor(self._monitor)
        self.guard = InversionGuard(self) if self.opts.guard_steps else None
        if self.guard is not None:
            snes.setLineSearchPreCheck(self.guard)
        self.snes = snes
        self._jacobian_current = False  # is A the Jacobian at (next to) the current state?
        self._dvdw = None  # work vectors of pressure_tangent, made on first use

    def _monitor(self, snes, it: int, norm: float) -> None:
        self.iterations[-1].append(norm)

    def _update_guarded(self, tangent: bool) -> None:
        """:meth:`update_material`, turning a kernel failure (NaN input, inverted element) into
        a NaN residual so that SNES stops on every rank with a reason instead of an error."""
        try:
            self.update_material(tangent=tangent)
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as err:
            self.failure = f"{type(err).__name__}: {err}"
            assign(self.S, np.full((self.rule.num_points, 3, 3), np.nan))

    def _residual(self, snes, x, b) -> None:
        for hook in self.before_evaluation:
            hook(snes)
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        self._update_guarded(tangent=False)
        assemble_clamped(b, self.residual, self.bcs, x0=x)  # b = x - g on the clamped rows
        for term in self.residual_terms:
            term(x, b)

    def _jacobian(self, snes, x, A, P) -> None:
        for hook in self.before_evaluation:
            hook(snes)
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        self._update_guarded(tangent=True)
        fem_petsc.assemble_jacobian(snes, x, A, P, self.w, self.jacobian, None, self.bcs)
        for term in self.jacobian_terms:
            term(A)

    def solve(self, pressure: float) -> tuple[bool, int, str]:
        """Equilibrium at ``pressure`` (kPa) from the current state. Returns
        ``(converged, newton iterations, PETSc reason)``; the state and the pressure are
        restored on failure."""
        before = float(self.pressure.value)
        self.pressure.value = pressure
        out = self._run(self.snes, lambda reason: reason in RESIDUAL_CONVERGED)
        if not out[0]:
            self.pressure.value = before
        # A is then the (undamped: the flow solves by _run, not here) Jacobian of the last
        # Newton iterate
        self._jacobian_current = out[0]
        return out

    def pressure_tangent(self) -> np.ndarray | None:
        """``dw/dP`` along the pressure-controlled path at the current (converged) state: the
        solution of ``K dw/dP = dV/dw`` (the derivative of the residual ``R = f_int - P dV/dw``
        at fixed tip load; ``K`` the consistent Jacobian with the follower pressure's
        stiffness), zero on the clamp; displacements mm/kPa, multiplier kPa/kPa, as the local
        array of :attr:`w` (owned and ghosts). After a converged :meth:`solve` this costs one
        linear solve with Newton's last Jacobian and its factorisation (one Newton iterate off
        the state, well inside the predictor's own error); otherwise the Jacobian is assembled
        here first. ``None`` if the linear solve fails."""
        fem_petsc.assign(self.w, self.x)
        if not self._jacobian_current:
            self._update_guarded(tangent=True)
            self.A.zeroEntries()
            fem_petsc.assemble_matrix(self.A, self.jacobian, self.bcs)
            self.A.assemble()
            self._jacobian_current = True
        if self._dvdw is None:
            self._dvdw, self._dwdp = self.b.duplicate(), self.b.duplicate()
            self._tangent_fn = fem.Function(self.W)
        assemble_clamped(self._dvdw, self.dvolume_form, self.bcs, alpha=0.0)
        ksp = self.snes.getKSP()
        try:
            ksp.solve(self._dvdw, self._dwdp)
        except PETSc.Error:
            return None
        ok = ksp.getConvergedReason() > 0 and np.all(np.isfinite(self._dwdp.array_r))
        if not self.comm.allreduce(bool(ok), op=land()):
            return None
        fem_petsc.assign(self._dwdp, self._tangent_fn)
        self._tangent_fn.x.scatter_forward()
        return self._tangent_fn.x.array

    def _run(self, snes: PETSc.SNES, converged: Callable[[int], bool]) -> tuple[bool, int, str]:
        """Solve with ``snes`` from the current state; ``converged(reason)`` says whether it
        did. On every rank alike: a PETSc error, a NaN or a non-converged reason restores the
        state; returns ``(converged, iterations, reason)``."""
        self.iterations.append([])
        self.failure = ""
        self._jacobian_current = False  # A changes now (solve() sets it again on success)
        backup = self.w.x.array.copy()
        fem_petsc.assign(self.w, self.x)
        try:
            snes.solve(None, self.x)
            reason = snes.getConvergedReason()
            ok = converged(reason)
        except PETSc.Error as err:
            if self.interrupted is not None:  # Ctrl-C/SIGTERM inside a callback
                raise KeyboardInterrupt(f"signal {self.interrupted}") from err
            reason, ok = f"PETSc error {err.ierr}", False
            self.failure = traceback.format_exc(limit=3)
        ok = self.comm.allreduce(bool(ok), op=land())
        if ok:
            fem_petsc.assign(self.x, self.w)
            self.w.x.scatter_forward()
            if not np.all(np.isfinite(self.w.x.array)):
                ok, reason = False, "NaN in solution"
        if not ok:
            self.w.x.array[:] = backup
            self.w.x.scatter_forward()
            self.update_material(tangent=True)
        return ok, snes.getIterationNumber(), reason_text(reason)

    def commit(self) -> None:
        """Accept the current state as converged: its directors start the next local
        minimisations."""
        self.directors_converged = read(self.directors, (self.case.programme.ns, 3)).copy()
        self._last_F = None  # the next minimisations start from the new directors

    def restore_directors(self, n: np.ndarray) -> None:
        """Set the converged directors ``(N, Ns, 3)`` (a checkpoint's), which start the next
        local minimisations."""
        self.directors_converged = np.asarray(n, dtype=float)
        self._last_F = None

    # --- diagnostics ------------------------------------------------------------------
    def num_negative_modes(self) -> int:
        """Number of unstable modes of the converged state: negative eigenvalues of the
        symmetric mixed tangent (from a MUMPS LDL^T factorisation's inertia) minus the
        ``dim(p)`` negative eigenvalues every saddle-point system has."""
        self.update_material(tangent=True)
        A = fem_petsc.assemble_matrix(self.jacobian, self.bcs)
        A.assemble()
        neg = inertia_negative(A, self.comm)
        A.destroy()
        n_p = self.W.sub(1).collapse()[0].dofmap.index_map.size_global
        return neg - int(n_p)

    def stability(self) -> dict[str, int | bool]:
        """The stability columns of a converged state: ``negative_modes``
        (:meth:`num_negative_modes`) and ``stable``."""
        neg = self.num_negative_modes()
        return {"stable": neg == 0, "negative_modes": neg}

    def volume(self) -> float:
        """Enclosed (deformable part of the) bore volume (mm^3)."""
        return self.comm.allreduce(fem.assemble_scalar(self.volume_form))

    def max_volume_error(self) -> float:
        """``max |J - 1|`` over the quadrature points of the fibre."""
        dJ = read(self.volume_change, ())  # J - 1, filled by the last material update
        local = float(np.abs(dJ[self.in_fibre]).max()) if np.any(self.in_fibre) else 0.0
        from mpi4py import MPI

        return self.comm.allreduce(local, op=MPI.MAX)
