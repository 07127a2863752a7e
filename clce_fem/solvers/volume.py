"""Volume control: equilibrium at a prescribed enclosed volume, the pressure its multiplier.

A fibre inflated by a syringe pump, or an Abaqus fluid cavity, prescribes the volume of the bore
rather than its pressure. The pressure ``P`` then becomes one more unknown and the volume one
more equation:

    R(w, P) = f_int(w) - P dV/dw - f_tip = 0,        c(V(w), P) = 0,

with ``c = V - V*`` for volume control, or the pseudo-arc-length constraint in the scaled
pressure-volume plane

    c = t_V (V - V0) / V_s + t_P (P - P0) / P_s - ds,

which follows a path where the volume turns back as well (a bulge that forms, then travels).
Both are solved by Newton's method on the bordered system

    [ K      -g ] [dw]     [R]
    [ c_V g  c_P] [dP] = - [c],     g = dV/dw,  K = dR/dw (with the follower load's stiffness),

by block elimination: ``K a = R`` and ``K b = g`` with one LU factorisation, then
``dP = (c_V g.a - c) / (c_V g.b + c_P)`` and ``dw = -a + dP b``. The bordered matrix is regular
where ``K`` is singular at a pressure maximum, so the path goes through the snap's unstable
branch. ``g.b = dV/dP`` of the pressure-controlled path also gives the stability under volume
control (Haynsworth's inertia additivity): the negative modes of ``K`` less one where
``dV/dP < 0``. Units: mm, mm^3, kPa, mN.

Examples
--------
>>> from clce_fem.solvers.volume import VolumeControl
>>> vc = VolumeControl(problem)  # a converged state                  # doctest: +SKIP
>>> vc.solve_volume(1.05 * problem.volume())[0]                       # doctest: +SKIP
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem.fem import materialpoints
from clce_fem.fem.numerics import MAX_STEP_HALVINGS
from clce_fem.fem.snes import assemble_clamped, at_roundoff, land, roundoff_limit
from clce_fem.fem.stepguard import InversionGuard

#: Newton iterations at least of a bordered solve: near a bulge's onset the path turns sharply
#: and the solve needs more than a pressure step.
MAX_ITERATIONS = 25


@dataclass(frozen=True)
class Constraint:
    """The scalar equation ``c = c_V (V - V0) + c_P (P - P0) - ds = 0`` of the bordered system.

    Parameters
    ----------
    c_V : float
        Its volume coefficient (1/mm^3).
    c_P : float
        Its pressure coefficient (1/kPa).
    V0 : float
        Reference volume (mm^3).
    P0 : float
        Reference pressure (kPa).
    ds : float
        The arc (dimensionless; 0 for volume control).
    c_w : ndarray, optional
        A coefficient vector on the unknowns (the local owned entries of ``w``), for an arc in
        the whole state: ``c`` gains ``c_w . (w - w0)`` with ``w0`` in :attr:`w0`.
    w0 : ndarray, optional
        The reference state of ``c_w`` (owned entries).

    Examples
    --------
    >>> from clce_fem.solvers.volume import Constraint
    >>> c = Constraint.volume(12.0)
    >>> c.value(12.5, 40.0)
    0.5
    >>> arc = Constraint.arc((10.0, 40.0), (0.6, 0.8), scales=(10.0, 40.0), ds=0.1)
    >>> round(arc.value(10.6, 40.0), 12)
    -0.064
    """

    c_V: float
    c_P: float
    V0: float
    P0: float
    ds: float = 0.0
    c_w: np.ndarray | None = None
    w0: np.ndarray | None = None

    @classmethod
    def volume(cls, target: float) -> Constraint:
        """Volume control: ``V = target`` (mm^3).

        Examples
        --------
        >>> Constraint.volume(5.0).value(4.0, 100.0)
        -1.0
        """
        return cls(1.0, 0.0, target, 0.0)

    @classmethod
    def arc(cls, start: tuple[float, float], direction: tuple[float, float],
            scales: tuple[float, float], ds: float) -> Constraint:
        """The pseudo-arc of length ``ds`` from ``start = (V0, P0)`` along the unit
        ``direction`` of the plane scaled by ``scales = (V_s, P_s)`` (mm^3, kPa).

        Examples
        --------
        >>> c = Constraint.arc((10.0, 40.0), (1.0, 0.0), scales=(10.0, 40.0), ds=0.1)
        >>> c.value(11.0, 45.0)  # one tenth of the volume scale along the volume: on the arc
        0.0
        """
        (V0, P0), (tV, tP), (Vs, Ps) = start, direction, scales
        return cls(tV / Vs, tP / Ps, V0, P0, ds)

    def value(self, V: float, P: float, w_dot: float = 0.0) -> float:
        """``c(V, P)``, plus ``w_dot = c_w . (w - w0)`` (already reduced over the ranks).

        Examples
        --------
        >>> Constraint.volume(5.0).value(5.0, 20.0, w_dot=0.25)
        0.25
        """
        return self.c_V * (V - self.V0) + self.c_P * (P - self.P0) + w_dot - self.ds


class VolumeControl:
    """The bordered Newton solver of a problem under a volume (or pressure-volume arc)
    constraint: :meth:`solve`.

    Parameters
    ----------
    problem : MixedProblem
        The 3D or axisymmetric problem; its residual, Jacobian and ``dvolume_form`` are used
        as they are, so any kinematics works.

    Attributes
    ----------
    dV_dP : float
        ``g.b`` at the last iterate of the last solve: ``dV/dP`` of the pressure-controlled
        path there (mm^3/kPa; negative on a descending branch).

    Examples
    --------
    >>> vc = VolumeControl(problem)                                   # doctest: +SKIP
    >>> ok, its, reason = vc.solve(Constraint.volume(1.1 * problem.volume()))  # doctest: +SKIP
    >>> ok, float(problem.pressure.value) > 0                           # doctest: +SKIP
    (True, True)
    """

    def __init__(self, problem) -> None:
        self.problem = problem
        pb = problem
        self.ksp = PETSc.KSP().create(pb.comm)
        self.ksp.setType("preonly")
        self.ksp.getPC().setType("lu")
        self.ksp.getPC().setFactorSolverType(pb.opts.linear_solver)
        self.ksp.setOptionsPrefix("clce_vc_")
        self.ksp.setFromOptions()
        self._g, self._a, self._b = pb.b.duplicate(), pb.b.duplicate(), pb.b.duplicate()
        self._dw = pb.b.duplicate()
        self.guard = InversionGuard(pb)
        self.dV_dP = float("nan")

    def _dot(self, u: PETSc.Vec, v: PETSc.Vec) -> float:
        return u.dot(v)  # collective: owned entries only

    def _reduce(self, local: float) -> float:
        return self.problem.comm.allreduce(float(local))

    def _w_dot(self, constraint: Constraint, x: PETSc.Vec) -> float:
        """``c_w . (w - w0)`` over the ranks (0 without ``c_w``)."""
        if constraint.c_w is None:
            return 0.0
        return self._reduce(constraint.c_w @ (x.array_r - constraint.w0))

    def _evaluate(self, x: PETSc.Vec, pressure: float) -> tuple[float, float] | None:
        """Residual, Jacobian and ``g`` at ``(x, P)``; returns ``(|R|, V)`` or None where the
        material fails (NaN input, a kernel domain error)."""
        pb = self.problem
        pb.pressure.value = pressure
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, pb.w)
        pb._update_guarded(tangent=True)
        assemble_clamped(pb.b, pb.residual, pb.bcs, x0=x)
        norm = pb.b.norm()
        if not np.isfinite(norm):
            return None
        pb.A.zeroEntries()
        fem_petsc.assemble_matrix(pb.A, pb.jacobian, pb.bcs)
        pb.A.assemble()
        assemble_clamped(self._g, pb.dvolume_form, pb.bcs, alpha=0.0)
        return norm, pb.volume()

    def solve(self, constraint: Constraint, pressure: float | None = None
              ) -> tuple[bool, int, str]:
        """Newton's method on the bordered system from the current state.

        Parameters
        ----------
        constraint : Constraint
            The scalar equation closing the system.
        pressure : float, optional
            The pressure to start from (kPa; default the problem's).

        Returns
        -------
        tuple of (bool, int, str)
            ``(converged, Newton iterations, reason)``. On success the problem's state and
            pressure are the solution and the material is updated there; on failure both are
            restored.

        Examples
        --------
        >>> ok, its, reason = vc.solve(Constraint.volume(20.0))           # doctest: +SKIP
        >>> reason                                                         # doctest: +SKIP
        'converged'
        """
        return materialpoints.settled_solve(
            self.problem, lambda restart: self._solve_once(constraint, pressure, restart))

    def _solve_once(self, constraint: Constraint, pressure: float | None,
                    restart: bool) -> tuple[bool, int, str]:
        pb = self.problem
        opts = pb.opts
        P_before = float(pb.pressure.value)
        P = P_before if pressure is None else float(pressure)
        backup = pb.w.x.array.copy()
        x = pb.x
        fem_petsc.assign(pb.w, x)
        pb.iterations.append([])
        pb.failure = ""
        pb._jacobian_current = False  # A is overwritten here
        if restart:
            pb.restart_internal()
        reason, ok, norm0, its = "DIVERGED_MAX_IT", False, None, 0
        # the constraint to 1e-10 of the size of its terms (dimensionless, like c)
        c_tol = 1e-10 * max(abs(constraint.c_V) * abs(constraint.V0),
                            abs(constraint.c_P) * max(abs(P), 1.0), abs(constraint.ds), 1e-12)
        max_it = max(opts.max_it, MAX_ITERATIONS)
        dP, halvings = 0.0, 0
        roundoff = roundoff_limit(pb)
        for its in range(max_it + 1):
            out = self._evaluate(x, P)
            while out is None and its > 0 and halvings < MAX_STEP_HALVINGS:
                # the update left the material's domain (an inverted element, the Gent
                # limit): back along it, halfway each time
                halvings += 1
                self._dw.scale(0.5)
                dP *= 0.5
                x.axpy(1.0, self._dw)
                P -= dP
                out = self._evaluate(x, P)
            if out is None:
                reason = "material failure" + (f" ({pb.failure.strip().splitlines()[-1]})"
                                               if pb.failure else "")
                break
            norm, V = out
            c = constraint.value(V, P, self._w_dot(constraint, x))
            pb.iterations[-1].append(norm)
            norm0 = norm if norm0 is None else norm0
            floor = halvings == 0 and at_roundoff(pb.iterations[-1], roundoff)
            if ((norm <= max(opts.atol, opts.rtol * norm0) or floor)
                    and abs(c) <= c_tol):
                ok, reason = True, "converged" if not floor else "converged to round-off"
                break
            halvings = 0
            if its == max_it:
                break
            self.ksp.setOperators(pb.A)
            try:
                self.ksp.solve(pb.b, self._a)
                self.ksp.solve(self._g, self._b)
            except PETSc.Error as err:
                reason = f"PETSc error {err.ierr} in the linear solve"
                break
            ga, gb = self._dot(self._g, self._a), self._dot(self._g, self._b)
            self.dV_dP = gb
            ha, hb = constraint.c_V * ga, constraint.c_V * gb
            if constraint.c_w is not None:
                ha += self._reduce(constraint.c_w @ self._a.array_r)
                hb += self._reduce(constraint.c_w @ self._b.array_r)
            denom = hb + constraint.c_P
            if not (np.isfinite(ha) and np.isfinite(hb)) or denom == 0.0:
                reason = "singular bordered system"
                break
            dP = (ha - c) / denom
            self._a.copy(self._dw)  # Newton's update is x - dw, as SNES writes it
            self._dw.axpy(-dP, self._b)
            for _ in range(MAX_STEP_HALVINGS):  # no inverted element in the trial state
                if self.guard.admissible(x, self._dw):
                    break
                self._dw.scale(0.5)
                dP *= 0.5
                halvings += 1
            x.axpy(-1.0, self._dw)
            P += dP
        ok = pb.comm.allreduce(bool(ok), op=land())
        if ok:
            fem_petsc.assign(x, pb.w)
            pb.w.x.scatter_forward()
            pb.pressure.value = P
            pb._update_guarded(tangent=False)
            return True, its, reason
        pb.w.x.array[:] = backup
        pb.w.x.scatter_forward()
        pb.pressure.value = P_before
        pb._update_guarded(tangent=True)
        return False, its, reason

    def solve_volume(self, target: float) -> tuple[bool, int, str]:
        """:meth:`solve` with ``V = target`` (mm^3).

        Examples
        --------
        >>> vc.solve_volume(1.2 * problem.volume())                       # doctest: +SKIP
        (True, 4, 'converged')
        """
        return self.solve(Constraint.volume(target))

    def negative_modes(self, negative_modes_pressure: int) -> int:
        """The unstable modes under volume control, from those under pressure control.

        Parameters
        ----------
        negative_modes_pressure : int
            The negative modes of the tangent ``K`` at the converged state.

        Returns
        -------
        int
            One fewer where ``dV/dP < 0`` (:attr:`dV_dP` of the last solve).

        Examples
        --------
        >>> vc.dV_dP = -2.0  # the descending branch of a snap             # doctest: +SKIP
        >>> vc.negative_modes(1)                                          # doctest: +SKIP
        0
        """
        return max(0, negative_modes_pressure - (1 if self.dV_dP < 0 else 0))
