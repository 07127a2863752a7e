"""Pressure control, snap detection and arc-length continuation for the reduced models.

One implementation for every :class:`~clce_fem.reduced.core.ReducedModel` (membrane, thick wall).
All numerics run in scaled variables ``x = q / q_scale``, ``f = E / e_scale``,
``p = P / p_scale`` so that the tolerances mean the same for every model.

* :func:`minimise` - trust-region Newton on the exact Hessian (eigen-decomposition, hard case
  and negative curvature handled): an energy *descent* that can only end at a local minimum.
  It stands for the pseudo-dynamics of a snap.
* :func:`pressure_sweep` - the experiment: pressure raised (or lowered) level by level. Between
  levels the current branch is tracked by pure Newton from an Euler predictor with adaptive
  sub-steps, and every converged state must have a positive-definite Hessian. When the sub-step
  falls below ``dp_min`` the branch has ended (limit point or bifurcation, at ``p_critical``):
  the state it jumps to is found by :func:`minimise` at the next level from the last stable
  state, and the :class:`Jump` (from-pressure, from-state, to-state) is recorded.
* :func:`continuation` - the whole equilibrium path by pseudo-arc-length in ``(x, p)``:
  stable (Hessian positive definite under pressure control) and unstable branches, with the
  pressure limit points located on it.

Examples
--------
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.membrane import MembraneModel
>>> from clce_fem.reduced.paths import pressure_sweep
>>> sweep = pressure_sweep(MembraneModel(make_case("longitudinal")), [0.0, 40.0, 80.0])
>>> [round(r["length_strain"], 3) for r in sweep.rows]  # the snap: 50% contraction
[0.004, 0.004, -0.536]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from clce_fem.reduced.core import ReducedModel

#: Scaled gradient tolerance of an equilibrium, and eigenvalue threshold of stability.
GTOL: float = 1e-9
EIG_TOL: float = 1e-8
#: Scaled state distance above which a pressure step that left the branch counts as a jump.
JUMP_TOL: float = 0.1
#: Growth of the enclosed volume (fold) taken as ballooning (no equilibrium).
VOLUME_STOP: float = 30.0
#: Largest predicted scaled state change of one pressure sub-step while tracking a branch.
MAX_PREDICTOR: float = 0.1


class _Scaled:
    """Scaled view of a model at one pressure (kPa)."""

    def __init__(self, model: ReducedModel):
        self.m, self.s, self.e = model, model.q_scale, model.e_scale

    def __call__(self, x: np.ndarray, P: float, order: int = 2):
        q = x * self.s
        if not self.m.admissible(q):
            return np.inf, None, None
        E, g, H = self.m.evaluate(q, P, order)
        g = None if g is None else g * self.s / self.e
        H = None if H is None else H * np.outer(self.s, self.s) / self.e
        return E / self.e, g, H

    def dgdp(self, x: np.ndarray) -> np.ndarray:
        """Derivative of the scaled gradient with respect to the scaled pressure."""
        return self.m.pressure_derivative(x * self.s) * self.s * self.m.p_scale / self.e


def min_eig(H: np.ndarray) -> float:
    """Smallest eigenvalue of a (scaled) symmetric Hessian.

    Parameters
    ----------
    H : ndarray, shape (m, m)
        Symmetric matrix.

    Returns
    -------
    float
        Its smallest eigenvalue (stable where above :data:`EIG_TOL`).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.reduced.paths import min_eig
    >>> min_eig(np.diag([2.0, -1.0]))
    -1.0
    """
    return float(np.linalg.eigvalsh(H)[0])


def _tr_step(g: np.ndarray, H: np.ndarray, delta: float, seed: np.ndarray) -> np.ndarray:
    """Trust-region subproblem ``min g.p + p.H.p/2, |p| <= delta`` by eigen-decomposition."""
    w, V = np.linalg.eigh(H)
    gv = V.T @ g
    if w[0] > 0:
        p = -V @ (gv / w)
        if np.linalg.norm(p) <= delta:
            return p
    lo = max(0.0, -w[0]) + 1e-14 * max(1.0, abs(w).max())

    def norm(lmb: float) -> float:
        return float(np.linalg.norm(gv / (w + lmb)))

    if norm(lo) < delta:  # hard case: go to the boundary along the lowest mode
        p = -V @ (gv / (w + lo))
        v = V[:, 0] if V[:, 0] @ seed >= 0 else -V[:, 0]
        extra = np.sqrt(max(delta**2 - p @ p, 0.0))
        return p + extra * v
    hi = lo + np.linalg.norm(g) / delta + abs(w).max()
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if norm(mid) > delta else (lo, mid)
    return -V @ (gv / (w + hi))


def minimise(model: ReducedModel, q0: np.ndarray, P: float, maxit: int = 300,
             delta0: float = 0.05, delta_max: float = 0.5,
             volume_stop: float = VOLUME_STOP) -> tuple[np.ndarray, str]:
    """Local energy minimum at pressure ``P`` reached by trust-region descent from ``q0``.

    Parameters
    ----------
    model : ReducedModel
        The model.
    q0 : ndarray, shape (m,)
        Start of the descent.
    P : float
        Gauge pressure (kPa).
    maxit : int, default 300
        Most trust-region steps.
    delta0, delta_max : float
        Initial and largest trust radius (scaled unknowns).
    volume_stop : float, default :data:`VOLUME_STOP`
        Volume growth (fold) taken as ballooning.

    Returns
    -------
    q : ndarray, shape (m,)
        The last state.
    status : str
        ``'converged'`` (gradient below tolerance, Hessian positive definite),
        ``'ballooned'`` (no minimum at this pressure) or ``'stalled'``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.reduced.paths import minimise
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> q, status = minimise(model, model.q_ref, 30.0)
    >>> np.round(q, 4) + 0.0, status
    (array([1.0038, 1.0224, 0.    ]), 'converged')
    """
    f = _Scaled(model)
    v_start = model.volume(np.asarray(q0, dtype=float))[0]
    seed = np.zeros(len(q0))
    seed[model.i_twist] = model.hand_sign
    x = np.asarray(q0, dtype=float) / f.s
    E, g, H = f(x, P)
    delta = delta0
    for _ in range(maxit):
        lowest = min_eig(H)
        if np.linalg.norm(g) < GTOL and lowest > EIG_TOL:
            return x * f.s, "converged"
        if model.volume(x * f.s)[0] > volume_stop * v_start:
            return x * f.s, "ballooned"
        p = _tr_step(g, H, delta, seed)
        pred = -(g @ p + 0.5 * p @ H @ p)
        E1, g1, H1 = f(x + p, P)
        ared = E - E1
        newton_zone = lowest > 0 and np.linalg.norm(g) < 1e-5 and np.linalg.norm(p) < delta
        rho = ared / pred if pred > 0 else (1.0 if newton_zone else -1.0)
        if newton_zone and np.isfinite(E1) and ared > -1e-12 * max(1.0, abs(E)):
            rho = max(rho, 0.5)
        if rho < 0.25:
            delta = 0.25 * np.linalg.norm(p)
        elif rho > 0.75 and np.linalg.norm(p) > 0.99 * delta:
            delta = min(2 * delta, delta_max)
        if rho > 0.01 and np.isfinite(E1):
            x, E, g, H = x + p, E1, g1, H1
        if delta < 1e-14:
            break
    ok = np.linalg.norm(g) < 10 * GTOL and min_eig(H) > EIG_TOL
    return x * f.s, "converged" if ok else "stalled"


def newton(model: ReducedModel, q0: np.ndarray, P: float, maxit: int = 12,
           max_step: float = 0.1) -> tuple[np.ndarray, bool]:
    """Pure Newton on ``grad E = 0`` from ``q0``; fails rather than wander.

    Parameters
    ----------
    model : ReducedModel
        The model.
    q0 : ndarray, shape (m,)
        Start.
    P : float
        Gauge pressure (kPa).
    maxit : int, default 12
        Most iterations.
    max_step : float, default 0.1
        A longer scaled step (or a singular Hessian, or a growing gradient) is a failure.

    Returns
    -------
    q : ndarray, shape (m,)
        The last iterate.
    converged : bool
        Whether the scaled gradient fell below :data:`GTOL`.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.reduced.paths import minimise, newton
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> q, ok = newton(model, minimise(model, model.q_ref, 30.0)[0], 31.0)
    >>> np.round(q, 4) + 0.0, ok
    (array([1.0038, 1.0233, 0.    ]), True)
    """
    f = _Scaled(model)
    x = np.asarray(q0, dtype=float) / f.s
    g_old = np.inf
    for _ in range(maxit):
        E, g, H = f(x, P)
        if not np.isfinite(E):
            return x * f.s, False
        gn = np.linalg.norm(g)
        if gn < GTOL:
            return x * f.s, True
        if gn > g_old:  # diverging: give up early
            return x * f.s, False
        g_old = gn
        try:
            dx = -np.linalg.solve(H, g)
        except np.linalg.LinAlgError:
            return x * f.s, False
        if np.linalg.norm(dx) > max_step:
            return x * f.s, False
        x = x + dx
    return x * f.s, False


@dataclass
class Jump:
    """A snap under pressure control.

    Parameters
    ----------
    p_critical : float
        Where the branch ended (kPa): the last stable pressure found by sub-stepping, to
        ``dp_min``.
    p_step : float
        The programme level (kPa) at which the snap is seen (its row holds that level's state).
    from_state, to_state : dict
        Observables of the last state of the branch, and of the state that energy descent at
        ``p_critical + dp_min`` reaches.
    q_from, q_to : ndarray, shape (m,)
        The same two states' unknowns.

    Examples
    --------
    >>> from clce_fem.reduced.paths import pressure_sweep
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> jump = pressure_sweep(model, [0.0, 40.0, 80.0]).jumps[0]
    >>> round(float(jump.p_critical), 1), jump.p_step, round(jump.to_state["diameter_strain"], 2)
    (77.2, 80.0, 1.43)
    """

    p_critical: float
    p_step: float
    from_state: dict
    to_state: dict
    q_from: np.ndarray
    q_to: np.ndarray


@dataclass
class Sweep:
    """Pressure-controlled path (what :func:`pressure_sweep` returns).

    Parameters
    ----------
    rows : list of dict
        One row per pressure level: observables, ``pressure_kPa``, ``stable``, ``min_eig``.
    states : list of ndarray
        The unknowns ``q`` of each row.
    jumps : list of Jump
        The snaps.
    ballooning : dict or None
        If the fibre ballooned (no equilibrium at some level: the sweep stops there):
        ``p_critical``, ``p_step``, ``from_state`` (the last stable state) and ``status``.

    Examples
    --------
    >>> from clce_fem.reduced.paths import Sweep
    >>> Sweep()
    Sweep(rows=[], states=[], jumps=[], ballooning=None)
    """

    rows: list[dict] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    jumps: list[Jump] = field(default_factory=list)
    ballooning: dict | None = None


def _row(model: ReducedModel, q: np.ndarray, P: float, lowest: float) -> dict:
    row = {"pressure_kPa": float(P)}
    row.update(model.observables(q))
    row["stable"] = bool(lowest > EIG_TOL)
    row["min_eig"] = float(lowest)
    return row


def _track(model: ReducedModel, q: np.ndarray, p0: float, p1: float, dp_min: float):
    """Follow the stable branch from ``(q, p0)`` towards ``p1`` (kPa). Returns ``(q, p)``:
    ``p == p1`` if it got there, else the last stable pressure before the branch ended."""
    f = _Scaled(model)
    p, h = p0, p1 - p0
    while p != p1:
        _, _, H = f(q / f.s, p)
        try:
            dxdp = np.linalg.solve(H, -f.dgdp(q / f.s) / model.p_scale)
        except np.linalg.LinAlgError:
            dxdp = np.zeros(len(q))
        # limit the predicted state change to MAX_PREDICTOR (scaled) per sub-step
        h_pred = MAX_PREDICTOR / max(np.linalg.norm(dxdp), 1e-300)
        if abs(h) > h_pred:
            h = np.sign(h) * max(h_pred, dp_min)
        pt = p1 if abs(p1 - p) <= abs(h) * (1 + 1e-12) else p + h
        q_new, ok = newton(model, q + (pt - p) * dxdp * f.s, pt)
        if ok:
            ok = min_eig(f(q_new / f.s, pt)[2]) > EIG_TOL
        if ok:
            q, p = q_new, pt
            h *= 1.5
        else:
            h *= 0.5
            if abs(h) < dp_min:
                return q, p
    return q, p


def pressure_sweep(model: ReducedModel, pressures: list[float], q0: np.ndarray | None = None,
                   dp_min: float = 1e-2) -> Sweep:
    """Quasi-static pressure programme: the experiment.

    Parameters
    ----------
    model : ReducedModel
        The model.
    pressures : list of float
        Monotone levels (kPa); the first is solved by descent from ``q0``.
    q0 : ndarray, shape (m,), optional
        Start; default the reference state.
    dp_min : float, default 1e-2
        Resolution (kPa) of the critical pressure of a snap.

    Returns
    -------
    Sweep
        One row per level, the jumps, and ``ballooning`` if the fibre found no equilibrium at
        some level (the sweep stops there).

    Examples
    --------
    >>> from clce_fem.reduced.paths import pressure_sweep
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> sweep = pressure_sweep(model, [0.0, 40.0, 80.0])
    >>> [round(r["diameter_strain"], 3) for r in sweep.rows], len(sweep.jumps)
    ([-0.002, 0.031, 1.445], 1)
    """
    f = _Scaled(model)
    q, _ = minimise(model, model.q_ref if q0 is None else np.asarray(q0, float), pressures[0])
    sweep = Sweep()
    sweep.rows.append(_row(model, q, pressures[0], min_eig(f(q / f.s, pressures[0])[2])))
    sweep.states.append(q)
    for p0, p1 in zip(pressures[:-1], pressures[1:], strict=True):
        p = p0
        while p != p1:
            q_end, p_end = _track(model, q, p, p1, dp_min)
            if p_end == p1:
                q, p = q_end, p1
                break
            # the branch ended between p_end and p_end + dp_min: snap there
            p_snap = p_end + np.sign(p1 - p0) * dp_min
            p_snap = p1 if (p1 - p_snap) * (p1 - p0) <= 0 else p_snap
            q_snap, status = minimise(model, q_end, p_snap)
            if status != "converged":
                sweep.ballooning = {"p_critical": p_end, "p_step": p1,
                                    "from_state": model.observables(q_end), "status": status}
                return sweep
            if _is_jump(model, q_end, p_end, q_snap):
                sweep.jumps.append(Jump(p_end, p1, model.observables(q_end),
                                        model.observables(q_snap), q_end, q_snap))
            q, p = q_snap, p_snap
        sweep.rows.append(_row(model, q, p1, min_eig(f(q / f.s, p1)[2])))
        sweep.states.append(q)
    return sweep


def _is_jump(model: ReducedModel, q_end: np.ndarray, p_end: float, q_snap: np.ndarray) -> bool:
    """Whether the descent left the branch: the new state is more than ``JUMP_TOL`` (scaled)
    away and Newton from it at the old pressure does not lead back to the old state (near a
    fold the branch itself can move that far within ``dp_min``)."""
    s = model.q_scale
    if np.linalg.norm((q_snap - q_end) / s) <= JUMP_TOL:
        return False
    q_back, ok = newton(model, q_snap, p_end)
    return not (ok and np.linalg.norm((q_back - q_end) / s) <= JUMP_TOL)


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
    >>> from clce_fem.reduced.paths import Branch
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


def _tangent_and_inertia(f: _Scaled, model: ReducedModel, y: np.ndarray,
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
    >>> from clce_fem.reduced.paths import continuation
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> path = continuation(model, 100.0)
    >>> [(lp["kind"], round(lp["pressure_kPa"], 1)) for lp in path.limit_points][:2]
    [('max', 77.2), ('min', 27.2)]
    """
    f = _Scaled(model)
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
        row = _row(model, x * f.s, p * model.p_scale, eig[0])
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


def _corrector(f: _Scaled, model: ReducedModel, y: np.ndarray, y0: np.ndarray, t: np.ndarray,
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
    >>> from clce_fem.reduced.paths import equilibrium_paths, pressure_sweep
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
