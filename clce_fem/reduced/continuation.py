"""Pseudo-arc-length continuation of the reduced models' equilibrium paths.

:func:`continuation` traces the whole equilibrium path in the scaled ``(x, p)`` of
:class:`~clce_fem.reduced.equilibria.ScaledModel`: stable (Hessian positive definite under
pressure control) and unstable branches, with the pressure limit points located on it.
:func:`equilibrium_paths` adds the paths through the states that the snaps of the
pressure-controlled sweeps (:func:`clce_fem.reduced.paths.pressure_sweep`) land on.

Examples
--------
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.continuation import continuation
>>> from clce_fem.reduced.membrane import MembraneModel
>>> path = continuation(MembraneModel(make_case("longitudinal")), 100.0)
>>> path.limit_points[0]["kind"], round(path.limit_points[0]["pressure_kPa"], 1)
('max', 77.2)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from clce_fem.reduced.core import ReducedModel
from clce_fem.reduced.equilibria import EIG_TOL, GTOL, ScaledModel, minimise, newton, state_row
from clce_fem.reduced.paths import Sweep


@dataclass
class Branch:
    """Equilibrium path by continuation (what :func:`continuation` returns).

    Parameters
    ----------
    rows : list of dict
        One row per point: observables, ``pressure_kPa``, ``stable`` under pressure control,
        ``n_unstable`` (negative Hessian eigenvalues).
    states : list of ndarray
        The unknowns of each row.
    limit_points : list of dict
        Rows of the pressure limit points, with ``kind`` 'max' or 'min'.
    message : str
        Why the path ended.

    Examples
    --------
    >>> from clce_fem.reduced.continuation import Branch
    >>> Branch(message="reached p_stop").rows
    []
    """

    rows: list[dict] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    limit_points: list[dict] = field(default_factory=list)
    message: str = ""


def _null_tangent(H: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit null vector ``t`` of ``[H | b]`` (tangent of the path in scaled ``(x, p)``)."""
    _, _, Vt = np.linalg.svd(np.hstack([H, b[:, None]]))
    return Vt[-1]


def _tangent_and_inertia(f: ScaledModel, model: ReducedModel, y: np.ndarray,
                         t_ref: np.ndarray | None):
    """Unit path tangent at ``y`` (oriented along ``t_ref``, else increasing pressure), the
    Hessian eigenvalues and the number of negative ones."""
    x, p = y[:-1], y[-1]
    _, _, H = f(x, p * model.p_scale)
    t = _null_tangent(H, f.dgdp(x))
    if (t_ref is None and t[-1] < 0) or (t_ref is not None and t @ t_ref < 0):
        t = -t
    eig = np.linalg.eigvalsh(H)
    return t, eig, int(np.sum(eig < -EIG_TOL))


def continuation(model: ReducedModel, p_stop: float, q0: np.ndarray | None = None,
                 p0: float = 0.0, direction: int = 1, p_min: float = 0.0,
                 ds: float = 0.005, ds_max: float = 0.05, ds_min: float = 1e-6,
                 ds_bifurcation: float = 1e-4, max_points: int = 3000,
                 volume_stop: float = 10.0) -> Branch:
    """Equilibrium path by pseudo-arc-length continuation in the scaled ``(x, p)``.

    A step that changes the number of unstable modes without a pressure fold has hopped over a
    (nearly perfect, imperfection-split) bifurcation onto another branch: it is refused and the
    step shortened, down to ``ds_bifurcation``, so the path stays on the connected branch.

    Parameters
    ----------
    model : ReducedModel
        The model.
    p_stop : float
        Upper pressure (kPa) where the path stops.
    q0 : ndarray, shape (m,), optional
        An equilibrium at ``p0`` to start from; default the rest state.
    p0 : float, default 0.0
        Its pressure (kPa).
    direction : {1, -1}
        Leave towards increasing or decreasing pressure.
    p_min : float, default 0.0
        Lower pressure (kPa) where the path stops.
    ds, ds_max, ds_min, ds_bifurcation : float
        Initial, largest and smallest arc-length steps, and the shortest step a bifurcation
        hop is refused down to (scaled).
    max_points : int, default 3000
        Most points.
    volume_stop : float, default 10.0
        Volume growth (fold) taken as ballooning.

    Returns
    -------
    Branch
        The path, its limit points and why it ended.

    Examples
    --------
    >>> from clce_fem.reduced.continuation import continuation
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> path = continuation(model, 100.0)
    >>> [(lp["kind"], round(lp["pressure_kPa"], 1)) for lp in path.limit_points][:2]
    [('max', 77.2), ('min', 27.2)]
    """
    f = ScaledModel(model)
    if q0 is None:
        q, _ = minimise(model, model.q_ref, p0)
    else:
        q, ok = newton(model, np.asarray(q0, float), p0)
        if not ok:
            q, _ = minimise(model, np.asarray(q0, float), p0)
    V0 = model.volume(q)[0]
    y = np.append(q / f.s, p0 / model.p_scale)
    branch = Branch()
    t, eig, nu = _tangent_and_inertia(f, model, y, None)
    t = t * direction
    while len(branch.rows) < max_points:
        x, p = y[:-1], y[-1]
        row = state_row(model, x * f.s, p * model.p_scale, eig[0])
        row["n_unstable"] = nu
        branch.rows.append(row)
        branch.states.append(x * f.s)
        if p * model.p_scale > p_stop and len(branch.rows) > 1:
            branch.message = "reached p_stop"
            break
        if p * model.p_scale < p_min:
            branch.message = "pressure fell below p_min"
            break
        if model.volume(x * f.s)[0] > volume_stop * V0:
            branch.message = f"volume grew {volume_stop:g} fold (ballooning)"
            break
        while True:
            y1, ok, its = _corrector(f, model, y + ds * t, y, t, ds)
            if ok:
                t1, eig1, nu1 = _tangent_and_inertia(f, model, y1, t)
                fold = np.sign(t1[-1]) != np.sign(t[-1])
                if nu1 == nu or fold or ds <= ds_bifurcation:
                    break
            ds *= 0.5
            if ds < ds_min:
                branch.message = "continuation step fell below ds_min"
                return branch
        if fold:
            branch.limit_points.append(dict(row, kind="max" if t[-1] > 0 else "min"))
        y, t, eig, nu = y1, t1, eig1, nu1
        ds = min(ds * 1.5, ds_max) if its <= 4 else ds
    return branch


def _corrector(f: ScaledModel, model: ReducedModel, y: np.ndarray, y0: np.ndarray, t: np.ndarray,
               ds: float, maxit: int = 10):
    """Newton on ``grad f(x, p) = 0`` and ``t.(y - y0) = ds``."""
    for it in range(maxit):
        x, p = y[:-1], y[-1]
        E, g, H = f(x, p * model.p_scale)
        if not np.isfinite(E):
            return y, False, it
        res = np.append(g, t @ (y - y0) - ds)
        if np.linalg.norm(res) < GTOL:
            return y, True, it
        J = np.vstack([np.hstack([H, f.dgdp(x)[:, None]]), t[None, :]])
        try:
            dy = -np.linalg.solve(J, res)
        except np.linalg.LinAlgError:
            return y, False, it
        if np.linalg.norm(dy) > 0.5 * max(ds, 1e-3) + 0.05:
            return y, False, it
        y = y + dy
    return y, False, maxit


def equilibrium_paths(model: ReducedModel, p_stop: float, sweeps: list[Sweep] = (),
                      **kwargs) -> list[Branch]:
    """The equilibrium paths that explain the pressure-controlled sweeps.

    Parameters
    ----------
    model : ReducedModel
        The model.
    p_stop : float
        Upper pressure (kPa) of the paths.
    sweeps : list of Sweep
        Sweeps whose jumps' targets need a path.
    **kwargs
        Passed to :func:`continuation`.

    Returns
    -------
    list of Branch
        The path from the rest state, then, for every jump whose target is on none of the
        paths found so far, the path through that target traced both ways (one branch,
        ordered by arc length).

    Examples
    --------
    >>> from clce_fem.reduced.continuation import equilibrium_paths
    >>> from clce_fem.reduced.paths import pressure_sweep
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> len(equilibrium_paths(model, 100.0, [pressure_sweep(model, [0.0, 40.0, 80.0])]))
    2
    """
    branches = [continuation(model, p_stop, **kwargs)]
    for sweep in sweeps:
        for jump in sweep.jumps:
            if any(_on_branch(model, b, jump.q_to, jump.p_step) for b in branches):
                continue
            up = continuation(model, p_stop, q0=jump.q_to, p0=jump.p_step, **kwargs)
            down = continuation(model, p_stop, q0=jump.q_to, p0=jump.p_step, direction=-1,
                                **kwargs)
            both = Branch(rows=down.rows[::-1] + up.rows[1:],
                          states=down.states[::-1] + up.states[1:],
                          limit_points=down.limit_points + up.limit_points,
                          message=f"down: {down.message}; up: {up.message}")
            branches.append(both)
    return branches


def _on_branch(model: ReducedModel, branch: Branch, q: np.ndarray, P: float,
               tol: float = 2e-2) -> bool:
    """Whether the state ``q`` at ``P`` (kPa) lies (within ``tol`` scaled) on ``branch``."""
    y = np.append(q / model.q_scale, P / model.p_scale)
    for row, qb in zip(branch.rows, branch.states, strict=True):
        yb = np.append(qb / model.q_scale, row["pressure_kPa"] / model.p_scale)
        if np.linalg.norm(y - yb) < tol:
            return True
    return False
