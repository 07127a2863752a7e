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

The forms are :mod:`clce_fem.fem.forms`, the material at the quadrature points
:mod:`clce_fem.fem.materialpoints`, the Newton solver's set-up and runs :mod:`clce_fem.fem.snes`.
Units: mm, kPa, mN.

Examples
--------
>>> problem = FibreProblem(case, build_mesh(case.geometry, "coarse"))  # doctest: +SKIP
>>> problem.solve(10.0), problem.stability()                        # doctest: +SKIP
((True, 9, 'CONVERGED_FNORM_ABS'), {'stable': True, 'negative_modes': 0})
"""

from __future__ import annotations

from collections.abc import Callable

import basix.ufl
import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem.fem import forms, materialpoints
from clce_fem.fem.linsolve import inertia_negative
from clce_fem.fem.numerics import SolverOptions
from clce_fem.fem.quadrature import QuadratureRule, read
from clce_fem.fem.snes import RESIDUAL_CONVERGED, assemble_clamped, land
from clce_fem.fem.snes import run as snes_run
from clce_fem.fem.snes import setup as snes_setup
from clce_fem.fem.stepguard import InversionGuard
from clce_fem.model.laminate import Laminate
from clce_fem.model.params import Case


class MixedProblem:
    """The nonlinear problem of one fibre; :meth:`solve` finds equilibrium at a pressure (kPa).

    Subclasses set :attr:`kinematics` and ``CAP_TAG`` and implement
    :meth:`_programmed_directors` (the programmed directors at the quadrature points, in the
    frame of ``F``), :meth:`_kinematics` and the observers (:meth:`probe`,
    :meth:`field_writer`).

    Parameters
    ----------
    case : Case
        The fibre, material, programme and loading.
    fibre : FibreMesh
        The mesh of the kinematics.
    options : SolverOptions, optional
        Numerical options.

    Attributes
    ----------
    w : dolfinx.fem.Function
        The state ``(u, p)``: displacement (mm; axisymmetric ``(u_R, phi, u_Z)``) and
        multiplier (kPa).
    pressure, tip_traction : dolfinx.fem.Constant
        The applied gauge pressure (kPa) and tip traction (kPa: the tip load over the tip
        face's area).
    iterations : list of list of float
        The residual norms (mN) of each solve.
    failure : str
        What went wrong in the last failed solve.
    before_evaluation, residual_terms, jacobian_terms : list of callable
        Hooks of the solvers that drive this problem (arc length, damped flow): before every
        evaluation, after the residual's and after the Jacobian's assembly.

    Examples
    --------
    >>> from clce_fem.fem.fibre import FibreProblem  # the 3D MixedProblem
    >>> problem = FibreProblem(case, fibre)                           # doctest: +SKIP
    >>> problem.solve(10.0)[0], problem.iterations[-1][-1] < problem.opts.atol  # doctest: +SKIP
    (True, True)
    """

    kinematics: str = ""

    def __init__(self, case: Case, fibre, options: SolverOptions | None = None) -> None:
        self.case, self.fibre = case, fibre
        # the hooks of the solvers that drive this problem (class docstring)
        self.before_evaluation: list[Callable] = []
        self.residual_terms: list[Callable] = []
        self.jacobian_terms: list[Callable] = []
        # set by a run's signal handler: a PETSc error then is an interruption, not a failure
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
        """The observer of the experiment's observables (``observables() -> dict``).

        Examples
        --------
        >>> sorted(problem.probe().observables())[:2]                     # doctest: +SKIP
        ['diameter_strain', 'inner_diameter_strain']
        """
        raise NotImplementedError

    def field_writer(self, probe, path, append: bool = False):
        """The writer of the fields (``write(step)``, ``close()``) into ``path``.

        Examples
        --------
        >>> writer = problem.field_writer(problem.probe(), "run/fields.xdmf")  # doctest: +SKIP
        >>> writer.write(0)                                               # doctest: +SKIP
        """
        raise NotImplementedError

    def metric(self, u, v) -> ufl.Form:
        """The damped flow's metric ``int grad(u) : grad(v) dX`` (UFL form, exact quadrature).

        A kinematics whose unknowns are not Cartesian displacements gives its own.

        Parameters
        ----------
        u, v : UFL vector
            The trial and test displacements.

        Returns
        -------
        ufl.Form

        Examples
        --------
        >>> u = ufl.split(ufl.TrialFunction(problem.W))[0]                # doctest: +SKIP
        >>> v = ufl.split(ufl.TestFunction(problem.W))[0]                 # doctest: +SKIP
        >>> D = fem.form(problem.metric(u, v))                            # doctest: +SKIP
        """
        deg = 2 * (self.W.sub(0).ufl_element().embedded_superdegree - 1)
        dx = ufl.Measure("dx", domain=self.W.mesh, metadata={"quadrature_degree": deg})
        return ufl.inner(ufl.grad(u), ufl.grad(v)) * dx

    # --- internal variables at the quadrature points ------------------------------------
    def _setup_internal_variables(self) -> None:
        materialpoints.setup(self)

    def update_material(self, tangent: bool = True) -> None:
        """Bring the quadrature coefficients to the current state: the directors re-minimised,
        the stress ``S``, the cofactor, ``J - 1`` and the tangent ``C`` (kPa) filled
        (:func:`clce_fem.fem.materialpoints.update`; NaN stresses at an inverted element).

        Parameters
        ----------
        tangent : bool
            Also the consistent tangent ``C`` (the Jacobian's; the residual needs none).

        Examples
        --------
        >>> problem.update_material(tangent=False)                        # doctest: +SKIP
        >>> bool(np.isfinite(read(problem.S, (3, 3))).all())              # doctest: +SKIP
        True
        """
        materialpoints.update(self, tangent)

    # --- forms ----------------------------------------------------------------------
    def _setup_forms(self) -> None:
        forms.setup_forms(self)

    # --- SNES -----------------------------------------------------------------------
    def _setup_snes(self) -> None:
        snes_setup(self)
        self.guard = InversionGuard(self) if self.opts.guard_steps else None
        if self.guard is not None:
            self.snes.setLineSearchPreCheck(self.guard)

    def _monitor(self, snes, it: int, norm: float) -> None:
        self.iterations[-1].append(norm)

    def _update_guarded(self, tangent: bool) -> bool:
        """:meth:`update_material` as a failed evaluation: a kernel failure (NaN input, a state
        beyond the material's domain such as :class:`~clce_fem.model.gent.GentDomainError`)
        leaves NaN stresses (and tangents), so that SNES stops on every rank instead of
        raising, and its one-line reason in :attr:`failure`; returns whether it succeeded."""
        try:
            self.update_material(tangent=tangent)
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as err:
            self.failure = f"{type(err).__name__}: {' '.join(str(err).split())}"
            self.S.x.array[:] = np.nan
            if tangent:  # no Jacobian from the tangent of another state
                self.C.x.array[:] = np.nan
            return False
        return True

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
        """Equilibrium at a pressure, by Newton from the current state.

        Parameters
        ----------
        pressure : float
            The gauge pressure (kPa).

        Returns
        -------
        tuple of (bool, int, str)
            ``(converged, Newton iterations, PETSc reason)``; the state and the pressure are
            restored on failure (on every rank alike).

        Examples
        --------
        >>> problem.solve(10.0)  # the coarse twisted fibre from rest      # doctest: +SKIP
        (True, 9, 'CONVERGED_FNORM_ABS')
        """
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
        """The tangent ``dw/dP`` of the pressure-controlled path at the current state.

        The solution of ``K dw/dP = dV/dw`` (the derivative of the residual
        ``R = f_int - P dV/dw`` at fixed tip load; ``K`` the consistent Jacobian with the
        follower pressure's stiffness), zero on the clamp. After a converged :meth:`solve` this
        costs one linear solve with Newton's last Jacobian and its factorisation (one Newton
        iterate off the state, well inside the predictor's own error); otherwise the Jacobian
        is assembled here first.

        Returns
        -------
        ndarray or None
            The local array of :attr:`w` (owned and ghosts): displacements mm/kPa, multiplier
            kPa/kPa; ``None`` if the material cannot be evaluated or the linear solve fails.

        Examples
        --------
        >>> problem.solve(10.0)[0]                                        # doctest: +SKIP
        True
        >>> problem.pressure_tangent().shape == problem.w.x.array.shape   # doctest: +SKIP
        True
        """
        fem_petsc.assign(self.w, self.x)
        if not self._jacobian_current:
            if not self._update_guarded(tangent=True):
                return None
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
        """Solve with ``snes`` from the current state (:func:`clce_fem.fem.snes.run`)."""
        return snes_run(self, snes, converged)

    def commit(self) -> None:
        """Accept the current state as converged: its directors start the next local
        minimisations.

        Examples
        --------
        >>> if problem.solve(10.0)[0]:                                    # doctest: +SKIP
        ...     problem.commit()
        """
        self.directors_converged = read(self.directors, (self.case.programme.ns, 3)).copy()
        if self.laminate is not None:  # the laminates start the next local solves too
            self.laminate_converged = self.laminate.copy()
        self._last_F = None  # the next minimisations start from the new directors

    def restart_internal(self) -> None:
        """Start the next solve's local problems from the converged internal variables (the
        laminates of the relaxed energy; the directors always start from theirs).

        Examples
        --------
        >>> problem.restart_internal()  # done at the start of every solve  # doctest: +SKIP
        """
        if self.laminate_converged is not None:
            self.laminate = self.laminate_converged.copy()

    def restore_directors(self, n: np.ndarray, laminate: Laminate | None = None) -> None:
        """Set the converged directors (a checkpoint's), which start the next local
        minimisations.

        Parameters
        ----------
        n : array_like, shape (N, Ns, 3)
            One director per quadrature point and helix sample, in the frame of ``F``.
        laminate : Laminate, optional
            The converged laminates of the relaxed energy (ignored with the pointwise one).

        Examples
        --------
        >>> saved = problem.directors_converged.copy()                    # doctest: +SKIP
        >>> problem.restore_directors(saved)                              # doctest: +SKIP
        """
        self.directors_converged = np.asarray(n, dtype=float)
        if laminate is not None and self.laminate_converged is not None:
            self.laminate_converged = laminate.copy()
            self.laminate = laminate.copy()
        self._last_F = None

    # --- diagnostics ------------------------------------------------------------------
    def num_negative_modes(self) -> int:
        """The number of unstable modes of the converged state.

        The negative eigenvalues of the symmetric mixed tangent (a MUMPS LDL^T factorisation's
        inertia) minus the ``dim(p)`` negative eigenvalues every saddle-point system has.

        Examples
        --------
        >>> problem.solve(10.0)[0], problem.num_negative_modes()          # doctest: +SKIP
        (True, 0)
        """
        self.update_material(tangent=True)
        A = fem_petsc.assemble_matrix(self.jacobian, self.bcs)
        A.assemble()
        neg = inertia_negative(A, self.comm)
        A.destroy()
        n_p = self.W.sub(1).collapse()[0].dofmap.index_map.size_global
        return neg - int(n_p)

    def stability(self) -> dict[str, int | bool]:
        """The stability columns of a converged state: ``negative_modes``
        (:meth:`num_negative_modes`) and ``stable``.

        Examples
        --------
        >>> problem.stability()                                           # doctest: +SKIP
        {'stable': True, 'negative_modes': 0}
        """
        neg = self.num_negative_modes()
        return {"stable": neg == 0, "negative_modes": neg}

    def volume(self) -> float:
        """The enclosed volume of the (deformable part of the) bore (mm^3), collective.

        Examples
        --------
        >>> round(problem.volume(), 2)  # at rest, the coarse twisted fibre  # doctest: +SKIP
        10.59
        """
        return self.comm.allreduce(fem.assemble_scalar(self.volume_form))

    def max_volume_error(self) -> float:
        """``max |J - 1|`` over the quadrature points of the fibre (not the plug), collective.

        From the last material update.

        Examples
        --------
        >>> problem.solve(10.0)[0], round(problem.max_volume_error(), 3)  # doctest: +SKIP
        (True, 0.031)
        """
        dJ = read(self.volume_change, ())  # J - 1, filled by the last material update
        local = float(np.abs(dJ[self.in_fibre]).max()) if np.any(self.in_fibre) else 0.0
        from mpi4py import MPI

        return self.comm.allreduce(local, op=MPI.MAX)
