"""The material at the quadrature points of a mixed problem: the bridge to the NumPy kernel.

:func:`setup` makes the quadrature-space coefficients of a
:class:`~clce_fem.fem.problem.MixedProblem` (stress ``S``, consistent tangent ``C``, cofactor,
``J - 1``, directors: one per helix sample, internal variables) and the fibre/plug split;
:func:`update` fills them from ``F`` and ``p`` at the points, re-minimising the directors from
the last converged ones (:func:`clce_fem.model.material.isochoric_response`, the networks of a
programmed fibre, :func:`clce_fem.fem.volumetric.volumetric`). The Jacobian evaluated at the
state of the last residual reuses that residual's directors: the same ``F`` and the same
starting directors have the same minimisers. Units: kPa.

Examples
--------
>>> from clce_fem.fem import materialpoints
>>> materialpoints.update(problem, tangent=True)  # a MixedProblem    # doctest: +SKIP
>>> problem.C.x.array.size > 0                                      # doctest: +SKIP
True
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from dolfinx import fem

from clce_fem.fem.quadrature import assign
from clce_fem.fem.volumetric import volumetric
from clce_fem.model.laminate import Laminate
from clce_fem.model.material import isochoric_response
from clce_fem.model.network import networks_response
from clce_fem.model.params import Material, ParameterError

#: Newton iterations of a solve in which points without a laminate may get one (the relaxed
#: energy): after them the laminated set is held, so that Newton converges instead of chasing
#: the points that join it at every iteration; :func:`laminates_settled` checks the converged
#: state for more.
ONSET_ITERATIONS = 3
#: Solves again, at most, of a state where :func:`laminates_settled` finds more laminates.
RESOLVES = 3


def setup(problem) -> None:
    """Make the quadrature coefficients and internal variables of ``problem``.

    Sets ``n0`` and ``networks`` (the kinematics' programmed directors), ``in_cap`` /
    ``in_fibre`` (per point), ``cap_material``, ``kappa`` (the penalty per point, kPa), the
    quadrature functions ``S``, ``C``, ``cofactor``, ``volume_change``, ``directors`` (set to
    ``n0``) and ``directors_converged``; with the relaxed energy the laminates
    ``laminate_converged`` and ``laminate`` (of the last update), else ``None``.

    Parameters
    ----------
    problem : MixedProblem
        Its ``rule``, ``case``, ``opts``, ``fibre`` and ``CAP_TAG`` are used.

    Examples
    --------
    >>> from clce_fem.fem import materialpoints
    >>> materialpoints.setup(problem)  # done by MixedProblem.__init__  # doctest: +SKIP
    >>> problem.in_fibre.sum() + problem.in_cap.sum() == problem.rule.num_points  # doctest: +SKIP
    True
    """
    pb = problem
    case = pb.case
    ns = case.programme.ns
    pb.n0, pb.networks = pb._programmed_directors()
    cells = pb.rule.cell_of_point()
    cap_cells = pb.fibre.cell_tags.find(pb.CAP_TAG)
    pb.in_cap = np.isin(cells, cap_cells)
    pb.in_fibre = ~pb.in_cap
    pb.cap_material = Material(mu=pb.opts.cap_ratio * case.material.mu, r=1.0, alpha=0.0)
    pb.kappa = pb.opts.bulk_ratio * np.where(pb.in_cap, pb.cap_material.mu,
                                             case.material.mu)  # kPa
    pb._penalty = bool(np.any(pb.kappa))
    pb.S = fem.Function(pb.rule.space((3, 3)), name="stress")
    pb.C = fem.Function(pb.rule.space((3, 3, 3, 3)), name="tangent")
    pb.cofactor = fem.Function(pb.rule.space((3, 3)), name="cofactor")
    pb.volume_change = fem.Function(pb.rule.space(()), name="J_minus_1")
    pb.directors = fem.Function(pb.rule.space((ns, 3)), name="directors")
    assign(pb.directors, pb.n0)
    pb.directors_converged = pb.n0.copy()
    # the relaxed energy's internal variable: the laminate per point (fibre points only)
    relaxed = case.material.relaxation == "laminate"
    if relaxed and pb.networks is not None:
        raise ParameterError("relaxation = 'laminate' is not available for a programmed "
                             "fibre's networks: allowed relaxation = 'none'")
    pb.laminate_converged = Laminate.none(len(pb.n0)) if relaxed else None
    pb.laminate = None if pb.laminate_converged is None else pb.laminate_converged.copy()
    # F and directors of the last residual evaluation, reused by the Jacobian at that state
    pb._last_F = pb._last_directors = pb._last_start = None



def update(problem, tangent: bool = True, onset: bool | None = None) -> None:
    """Fill the quadrature coefficients of ``problem`` at its current state.

    ``F`` and ``p`` are evaluated at the points, the directors re-minimised (started from the
    last converged ones) and the stress ``S = dWbar/dF + p J F^-T``, the cofactor
    ``J F^-T``, ``J - 1`` and, with ``tangent``, ``C = d2Wbar/dF2 + p d2J/dF2`` (kPa) filled.
    An inverted element (or NaN) fills ``S`` (and ``C``) with NaN instead, so that SNES fails
    on every rank, and says so in ``problem.failure``; a kernel error (a state beyond the Gent
    limit) is raised, for :meth:`~clce_fem.fem.problem.MixedProblem._update_guarded`.

    Parameters
    ----------
    problem : MixedProblem
        The problem (:meth:`~clce_fem.fem.problem.MixedProblem.update_material` calls this).
    tangent : bool
        Also the consistent tangent ``C``.
    onset : bool, optional
        The relaxed energy: look for new laminates where there is none; default: in the first
        :data:`ONSET_ITERATIONS` Newton iterations of a solve.

    Examples
    --------
    >>> from clce_fem.fem import materialpoints
    >>> materialpoints.update(problem, tangent=False)                  # doctest: +SKIP
    """
    pb = problem
    F = pb.rule.evaluate(pb.F)
    J = np.linalg.det(F)
    if not np.all(J > 0):  # inverted element or NaN: poison the residual so that
        pb.S.x.array[:] = np.nan  # SNES fails on every rank
        if tangent:
            pb.C.x.array[:] = np.nan
        pb.failure = (f"inverted element: J = det F <= 0 (or NaN) at {int((~(J > 0)).sum())} "
                      f"of {len(J)} quadrature points")
        return
    # volumetric part: the multiplier p plus the penalty kappa/2 (J-1)^2 (an augmented
    # constraint: p enforces J = 1 weakly, kappa pointwise), p_eff = p + kappa (J - 1)
    p_eff = pb.rule.evaluate(pb.p) + pb.kappa * (J - 1)
    J, cof, S, C = volumetric(F, p_eff, pb.kappa if pb._penalty else None, tangent)
    n = pb.n0.copy()
    n_prev = pb.directors_converged
    if onset is None:
        onset = not pb.iterations or len(pb.iterations[-1]) <= ONSET_ITERATIONS
    for mask, mat in ((pb.in_fibre, pb.case.material), (pb.in_cap, pb.cap_material)):
        if not np.any(mask):
            continue
        lce = mat is pb.case.material
        if lce and pb.networks is not None:
            res = networks_response(F[mask], [net.restrict(mask) for net in pb.networks],
                                    mat, n_prev[mask], tangent, isochoric=True)
        else:
            # the Jacobian at the state of the last residual: its directors are known
            # (the same F and the same starting directors: the same minimisers)
            same = (lce and tangent and pb._last_F is not None and pb._last_start is n_prev
                    and np.array_equal(pb._last_F, F))
            known = pb._last_directors if same else None
            # the relaxed energy's local solver starts from the last evaluation's laminates
            # (a solve starts from the converged ones: MixedProblem.restart_internal)
            start = pb.laminate.take(mask) if lce and pb.laminate is not None else None
            res = isochoric_response(F[mask], pb.n0[mask] if lce else pb.n0[mask][:, :1],
                                     mat, n_prev=n_prev[mask] if lce else None,
                                     tangent=tangent, directors=known,
                                     into=(S, C, np.flatnonzero(mask)), laminate=start,
                                     onset=onset)
            if lce and not tangent:
                pb._last_F, pb._last_directors = F.copy(), res.n
                pb._last_start = n_prev
            if res.laminate is not None:
                pb.laminate.put(mask, res.laminate)
        if res.P is not None:  # (the networks' response; the kernel added its own above)
            S[mask] += res.P
            if tangent:
                C[mask] += res.C
        if lce:
            n[mask] = res.n
    assign(pb.S, S)
    assign(pb.cofactor, cof)
    assign(pb.volume_change, J - 1)
    if tangent:
        assign(pb.C, C)
    assign(pb.directors, n)


def laminates_settled(problem) -> bool:
    """Whether a converged state of the relaxed energy needs no further laminate (collective).

    The solve held the laminated set after :data:`ONSET_ITERATIONS` iterations; here every point
    without a laminate is tested again at the converged state (the material is updated there,
    new laminates included). False: some point got one, and the state is to be solved again.
    True without the relaxed energy.

    Examples
    --------
    >>> from clce_fem.fem import materialpoints
    >>> materialpoints.laminates_settled(problem)                      # doctest: +SKIP
    True
    """
    pb = problem
    if pb.laminate is None:
        return True
    before = pb.laminate.active.copy()
    update(pb, tangent=False, onset=True)
    grown = int(np.count_nonzero(pb.laminate.active & ~before))
    return pb.comm.allreduce(grown) == 0


def settled_solve(problem, solve_once: Callable[[bool], tuple[bool, int, str]]
                  ) -> tuple[bool, int, str]:
    """A solve of the relaxed energy that ends where no further point needs a laminate.

    ``solve_once(restart)`` is one solve (``restart``: from the converged laminates, else from
    the current ones). Its converged state is tested (:func:`laminates_settled`) and solved
    again, from the laminates found, up to :data:`RESOLVES` times; a re-solve that fails leaves
    the last converged state, with its laminates. Without the relaxed energy: one solve.

    Returns
    -------
    tuple of (bool, int, str)
        ``(converged, Newton iterations of every solve, reason of the last)``.

    Examples
    --------
    >>> from clce_fem.fem import materialpoints
    >>> materialpoints.settled_solve(problem, lambda restart: (True, 3, "converged"))
    ... # doctest: +SKIP
    (True, 3, 'converged')
    """
    pb = problem
    ok, its, reason = solve_once(True)
    for _ in range(RESOLVES if pb.laminate is not None else 0):
        if not ok:
            break
        held = pb.laminate.copy()
        if laminates_settled(pb):
            break
        ok_again, more, why = solve_once(False)
        its += more
        if not ok_again:  # the state is the converged one again (the solve restored it)
            pb.laminate = held
            update(pb, tangent=True, onset=False)
            break
        reason = why
    return ok, its, reason

