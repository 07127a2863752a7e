"""Pseudo-dynamic relaxation: how a fibre problem (:class:`DampedFlow`) gets from the end of
a pressure-controlled branch (a snap) to the branch it jumps to.

Past a pressure maximum the fibre has no equilibrium nearby; in the experiment it moves (fast,
but damped: the elastomer is viscous) to another equilibrium at the same pressure. Here that
motion is the **overdamped flow** of the total potential energy ``Pi`` at fixed pressure with a
viscous (Kelvin-Voigt-like) dissipation,

    int eta grad(du/dt) : grad(v) dX = - dPi/du [v],

integrated by implicit Euler. One step from ``u_n`` with ``k = eta / dt`` (kPa) is the proximal
problem

    minimise  Pi(u) + k/2 int |grad(u - u_n)|^2 dX,

i.e. the equilibrium equations plus ``k D (u - u_n)``, ``D`` the vector Laplacian (zero on the
clamped rows; the multiplier is not damped). Each step is convex once ``k`` exceeds the most
negative eigenvalue of the tangent relative to ``D``, so Newton converges from an unstable
state, and every accepted step lowers ``Pi``.

Why the gradient (H1) metric and not the mass (L2) one: the soft, slightly non-ideal
neo-classical energy loses convexity locally, so the unstable state past a snap has several
short-wavelength negative modes besides the global one. ``K + k M`` needs a damping so large
to be positive that the flow barely moves, while ``K + k D`` is positive at a small fraction
of ``mu``, and the fibre snaps in tens of steps (the numbers: docs/model.md, section 9.3).

The directors stay internal variables: committed after every step, so each helix sample's
director follows the motion continuously. Units: mm, kPa, mN.

Examples
--------
>>> from clce_fem.solvers.relaxation import DampedFlow, relax
>>> flow = DampedFlow(problem)  # a problem just past its pressure maximum  # doctest: +SKIP
>>> res = relax(flow, problem.probe().observables, lambda: problem.num_negative_modes() == 0)
...                                                               # doctest: +SKIP
>>> res.arrived, len(res.steps) > 0                                 # doctest: +SKIP
(True, True)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from clce_fem.fem.snes import RESIDUAL_CONVERGED, assemble_clamped
from clce_fem.model.params import ParameterError


class DampedFlow:
    """The damped flow of a problem: :meth:`step`.

    During a step it adds ``k D (u - u_n)`` to the problem's residual and ``k D`` to its
    Jacobian (hooks the problem calls after assembling them); ``D`` is the problem's
    :meth:`~clce_fem.fem.problem.MixedProblem.metric`, assembled on first use.

    Parameters
    ----------
    problem : MixedProblem
        The 3D or axisymmetric problem.

    Examples
    --------
    >>> from clce_fem.solvers.relaxation import DampedFlow
    >>> flow = DampedFlow(problem)                                    # doctest: +SKIP
    >>> ok, its, reason, force = flow.step(damping=10.0)  # k in kPa     # doctest: +SKIP
    """

    def __init__(self, problem) -> None:
        self.problem = problem
        self.damping = 0.0  # k (kPa) of the step being solved; 0 outside step()
        self._metric: PETSc.Mat | None = None
        problem.residual_terms.append(self._add_damping)
        problem.jacobian_terms.append(self._add_damping_matrix)

    def _setup(self) -> None:
        pb = self.problem
        u = ufl.split(ufl.TrialFunction(pb.W))[0]
        v = ufl.split(ufl.TestFunction(pb.W))[0]
        metric = fem_petsc.assemble_matrix(fem.form(pb.metric(u, v)), pb.bcs, diag=0.0)
        metric.assemble()
        self._metric = metric
        self._anchor = pb.x.duplicate()  # u_n, the state the step starts from
        self._work, self._tmp = pb.x.duplicate(), pb.x.duplicate()
        self._load = pb.x.duplicate()

    def _damping_force(self, x: PETSc.Vec) -> PETSc.Vec:
        """``D (x - u_n)`` (mm) in a work vector."""
        x.copy(self._work)
        self._work.axpy(-1.0, self._anchor)
        self._metric.mult(self._work, self._tmp)
        return self._tmp

    def _add_damping(self, x: PETSc.Vec, b: PETSc.Vec) -> None:
        """``b += k D (x - u_n)`` during a step (nothing otherwise)."""
        if self.damping > 0.0:
            b.axpy(self.damping, self._damping_force(x))

    def _add_damping_matrix(self, A: PETSc.Mat) -> None:
        """``A += k D`` during a step (``D``'s pattern is a subset of ``A``'s)."""
        if self.damping > 0.0:
            A.axpy(self.damping, self._metric,
                   structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)

    def load_norm(self) -> float:
        """``|P dV/du|`` (mN): the size of the pressure load in the current state, the scale
        of the flow's rest criterion.

        Examples
        --------
        >>> flow.load_norm() > 0  # at a pressure above zero              # doctest: +SKIP
        True
        """
        pb = self.problem
        if self._metric is None:
            self._setup()
        assemble_clamped(self._load, pb.dvolume_form, pb.bcs, alpha=0.0,
                         scale=float(pb.pressure.value))
        return self._load.norm()

    def step(self, damping: float) -> tuple[bool, int, str, float]:
        """One implicit-Euler step of the damped flow at the current pressure and state.

        Parameters
        ----------
        damping : float
            ``k = eta/dt`` (kPa, > 0).

        Returns
        -------
        tuple of (bool, int, str, float)
            ``(converged, Newton iterations, reason, force)``, ``force`` the out-of-balance
            force ``|k D (u - u_n)|`` left in the plain equilibrium equations (mN); on
            failure the state is restored.

        Raises
        ------
        ParameterError
            For ``damping <= 0``.

        Examples
        --------
        >>> ok, its, reason, force = flow.step(10.0)                      # doctest: +SKIP
        >>> ok, force >= 0.0                                              # doctest: +SKIP
        (True, True)
        """
        if not damping > 0.0:
            raise ParameterError(f"damping = {damping} kPa is out of range: allowed > 0")
        pb = self.problem
        if self._metric is None:
            self._setup()
        fem_petsc.assign(pb.w, self._anchor)
        self.damping = float(damping)
        try:
            ok, its, reason = pb._run(pb.snes, lambda r: r in RESIDUAL_CONVERGED)
        finally:
            self.damping = 0.0
        force = 0.0
        if ok:
            force = damping * self._damping_force(pb.x).norm()
        return ok, its, reason, force


@dataclass
class RelaxControl:
    """The damped flow's step control.

    Newton iterations at or below ``easy_its`` halve ``k`` (a longer pseudo-time step), at or
    above ``hard_its`` double it, a failed step multiplies it by 4. When the force has fallen
    below ``settle`` times its peak (and, after a failed try, by ``retry`` since), plain
    equilibrium is tried from the current state and, if it converges to a stable state, the
    flow has arrived. Where Newton cannot close the residual (after the longitudinal fibre's
    snap the plain tangent of the flow states keeps small negative eigenvalues and the tip's
    twist creeps), the flow is **at rest** once its out-of-balance force is below ``rest``
    times the pressure load ``|P dV/du|``: that state is recorded with its residual.

    Parameters
    ----------
    damping : float
        ``k`` of the first step, over the fibre's ``mu``.
    min_damping, max_damping : float
        The range of ``k``, over ``mu``.
    easy_its, hard_its : int
        Newton iterations at or below / at or above which ``k`` is halved / doubled.
    settle : float
        The fraction of the peak force below which plain equilibrium is tried.
    retry : float
        After a failed try, the fraction of that try's force below which it is tried again.
    settle_its : int
        Newton iterations at most of a try.
    rest : float
        The out-of-balance force, over ``|P dV/du|``, below which the flow is at rest.
    max_steps : int
        The flow's steps at most (failed ones included).

    Examples
    --------
    >>> from clce_fem.solvers.relaxation import RelaxControl
    >>> RelaxControl(max_steps=100)
    RelaxControl(damping=0.1, min_damping=0.001, max_damping=1000.0, easy_its=5, hard_its=9,
                 settle=0.25, retry=0.5, settle_its=12, rest=0.001, max_steps=100)
    """

    damping: float = 0.1
    min_damping: float = 1e-3
    max_damping: float = 1e3
    easy_its: int = 5
    hard_its: int = 9
    settle: float = 0.25
    retry: float = 0.5
    settle_its: int = 12
    rest: float = 1e-3
    max_steps: int = 400


@dataclass
class RelaxResult:
    """How a relaxation ended.

    Parameters
    ----------
    arrived : bool
        At a stable equilibrium, or at rest.
    at_rest : bool
        At rest: the out-of-balance force ``residual`` is left.
    residual : float
        The residual (mN) of the state arrived at.
    message : str
        What happened, in one line.
    steps : list of dict
        One per flow step: ``step, pressure_kPa, pseudo_time, damping_kPa, newton_its,
        force_mN, load_mN`` and the observables.

    Examples
    --------
    >>> from clce_fem.solvers.relaxation import RelaxResult
    >>> RelaxResult(message="the relaxation did not settle in 400 steps").arrived
    False
    """

    arrived: bool = False
    at_rest: bool = False
    residual: float = 0.0
    message: str = ""
    steps: list[dict] = field(default_factory=list)


def relax(flow: DampedFlow, observe: Callable[[], dict], stable: Callable[[], bool],
          control: RelaxControl | None = None,
          progress: Callable[[str], None] = lambda msg: None,
          give_up: Callable[[dict], str] = lambda row: "",
          record: Callable[[dict], None] = lambda row: None,
          damping: float | None = None) -> RelaxResult:
    """Follow the damped flow of a problem at the current pressure until it settles.

    On arrival the problem holds the equilibrium (committed), else the last flow state. A
    step's ``pseudo_time`` is ``sum 1/k`` (1/kPa): the physical time over the viscosity
    ``eta`` (kPa s), which the model does not know.

    Parameters
    ----------
    flow : DampedFlow
        The flow of the problem.
    observe : callable
        ``observe()``: the observables of the current state (a dict).
    stable : callable
        ``stable()``: whether a converged equilibrium is stable.
    control : RelaxControl, optional
        The step control.
    progress : callable
        Receives one line per step.
    give_up : callable
        ``give_up(row)``: a non-empty reason to stop the flow (e.g. ballooning).
    record : callable
        Called with every flow step's row.
    damping : float, optional
        The first step's ``k`` (kPa; default ``control.damping`` times ``mu``).

    Returns
    -------
    RelaxResult

    Examples
    --------
    >>> from clce_fem.solvers.relaxation import DampedFlow, relax
    >>> res = relax(DampedFlow(problem), problem.probe().observables, lambda: True)
    ...                                                               # doctest: +SKIP
    >>> res.message                                                   # doctest: +SKIP
    'settled after ... flow steps'
    """
    c = control or RelaxControl()
    problem = flow.problem
    mu = problem.case.material.mu
    k = c.damping * mu if damping is None else damping
    t, peak, tried = 0.0, 0.0, math.inf
    res = RelaxResult()
    t0 = time.perf_counter()
    for _attempt in range(c.max_steps):
        step = len(res.steps)
        ok, its, reason, force = flow.step(k)
        if not ok:
            k *= 4
            progress(f"    relaxation step failed ({reason} after {its} its): damping {k:.3g} kPa")
            if k > c.max_damping * mu:
                res.message = f"the relaxation stalled ({reason} at damping {k / 4:.3g} kPa)"
                return res
            continue
        problem.commit()
        t += 1.0 / k
        peak = max(peak, force)
        load = flow.load_norm()
        row = {"step": step, "pressure_kPa": float(problem.pressure.value), "pseudo_time": t,
               "damping_kPa": k, "newton_its": its, "force_mN": force, "load_mN": load,
               **observe()}
        res.steps.append(row)
        record(row)
        progress(f"    relax {step:3d}: k {k:8.3g} kPa, Newton {its:2d}, force {force:8.3g} mN | "
                 f"length {row['length_strain']:+.3f} diameter {row['diameter_strain']:+.3f} "
                 f"twist {row['twist_deg']:+7.1f} deg | {time.perf_counter() - t0:6.1f} s")
        why = give_up(row)
        if why:
            res.message = why
            return res
        if force < min(c.settle * peak, c.retry * tried):
            tried = force
            flow_state = problem.w.x.array.copy()
            if _settle(problem, c.settle_its):
                if stable():
                    problem.commit()
                    res.arrived, res.message = True, f"settled after {step + 1} flow steps"
                    res.residual = problem.iterations[-1][-1]
                    return res
                progress("    an equilibrium nearby is unstable: the flow goes on")
                problem.w.x.array[:] = flow_state
                problem.w.x.scatter_forward()
                problem.update_material(tangent=False)
            else:
                hist = problem.iterations[-1]
                progress(f"    no equilibrium within {c.settle_its} Newton iterations from here"
                         f" (residual {hist[0] if hist else math.nan:.3g} -> "
                         f"{min(hist) if hist else math.nan:.3g} mN): the flow goes on")
        if force < c.rest * load:
            res.arrived = res.at_rest = True
            res.residual = force
            last = res.steps[-min(len(res.steps), 5):]  # what still creeps
            rates = ", ".join(f"{k.split('_')[0]} {(last[-1][k] - last[0][k]) / len(last):+.2g}"
                              for k in ("length_strain", "diameter_strain", "twist_deg"))
            res.message = (f"at rest after {step + 1} flow steps: out-of-balance force "
                           f"{force:.3g} mN, {force / load:.1e} of the pressure load; change "
                           f"per step over the last {len(last)}: {rates}")
            return res
        if its <= c.easy_its:
            k = max(k / 2, c.min_damping * mu)
        elif its >= c.hard_its:
            k = min(k * 2, c.max_damping * mu)
    res.message = f"the relaxation did not settle in {c.max_steps} steps"
    return res


def _settle(problem, max_it: int) -> bool:
    """Plain Newton (no damping) from the current state, at most ``max_it`` iterations; the
    state is kept on success and restored on failure."""
    snes = problem.snes
    old = snes.getTolerances()
    snes.setTolerances(max_it=max_it)
    try:
        ok, _its, _reason = problem._run(snes, lambda r: r in RESIDUAL_CONVERGED)
    finally:
        snes.setTolerances(*old)
    return ok and math.isfinite(problem.w.x.array.sum())
