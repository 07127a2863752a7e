"""Equilibria of a reduced model and their stability, in scaled variables.

All numerics of the reduced models' paths run in scaled variables ``x = q / q_scale``,
``f = E / e_scale``, ``p = P / p_scale`` (:class:`ScaledModel`) so that the tolerances mean the
same for every :class:`~clce_fem.reduced.core.ReducedModel` (membrane, thick wall).

* :func:`minimise` - trust-region Newton on the exact Hessian (eigen-decomposition, hard case
  and negative curvature handled): an energy *descent* that can only end at a local minimum.
  It stands for the pseudo-dynamics of a snap.
* :func:`newton` - pure Newton on ``grad E = 0``, which fails rather than wander: the corrector
  of a branch that is being tracked.
* :func:`min_eig` - the stability test: the smallest eigenvalue of the Hessian under pressure
  control; :func:`state_row` - a state's table row with it.

The pressure-controlled sweeps that use them are in :mod:`clce_fem.reduced.paths`, the
arc-length continuation in :mod:`clce_fem.reduced.continuation`.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.equilibria import min_eig, minimise
>>> from clce_fem.reduced.membrane import MembraneModel
>>> model = MembraneModel(make_case("longitudinal"))
>>> q, status = minimise(model, model.q_ref, 30.0)
>>> status, bool(min_eig(model.hessian(q, 30.0)) > 0)
('converged', True)
"""

from __future__ import annotations

import numpy as np

from clce_fem.reduced.core import ReducedModel

#: Scaled gradient tolerance of an equilibrium, and eigenvalue threshold of stability.
GTOL: float = 1e-9
EIG_TOL: float = 1e-8
#: Growth of the enclosed volume (fold) taken as ballooning (no equilibrium).
VOLUME_STOP: float = 30.0


class ScaledModel:
    """Scaled view of a model: energy and derivatives in ``x = q / q_scale``, ``E / e_scale``.

    Parameters
    ----------
    model : ReducedModel
        The model.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.equilibria import ScaledModel
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal", tip_load=False))
    >>> f = ScaledModel(model)
    >>> E, g, H = f(model.q_ref / f.s, 0.0)  # pressure in kPa
    >>> round(float(E), 6), np.round(g, 6) + 0.0  # 3 mu/2 per volume, an equilibrium
    (1.5, array([0., 0., 0.]))
    """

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
        """Derivative of the scaled gradient with respect to the scaled pressure.

        Parameters
        ----------
        x : ndarray, shape (m,)
            Scaled unknowns.

        Returns
        -------
        ndarray, shape (m,)
            ``d(grad f)/dp``.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.equilibria import ScaledModel
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal"))
        >>> f = ScaledModel(model)
        >>> bool(np.all(f.dgdp(model.q_ref / f.s)[:2] < 0))  # pressure pushes lam, eta up
        True
        """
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
    >>> from clce_fem.reduced.equilibria import min_eig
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
    >>> from clce_fem.reduced.equilibria import minimise
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> q, status = minimise(model, model.q_ref, 30.0)
    >>> np.round(q, 4) + 0.0, status
    (array([1.0038, 1.0224, 0.    ]), 'converged')
    """
    f = ScaledModel(model)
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
    >>> from clce_fem.reduced.equilibria import minimise, newton
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> q, ok = newton(model, minimise(model, model.q_ref, 30.0)[0], 31.0)
    >>> np.round(q, 4) + 0.0, ok
    (array([1.0038, 1.0233, 0.    ]), True)
    """
    f = ScaledModel(model)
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


def state_row(model: ReducedModel, q: np.ndarray, P: float, lowest: float) -> dict:
    """The table row of a state: its observables, pressure and stability.

    Parameters
    ----------
    model : ReducedModel
        The model.
    q : ndarray, shape (m,)
        The unknowns.
    P : float
        Gauge pressure (kPa).
    lowest : float
        Smallest eigenvalue of the scaled Hessian (:func:`min_eig`).

    Returns
    -------
    dict
        ``pressure_kPa``, the observables, ``stable`` (``lowest`` above :data:`EIG_TOL`) and
        ``min_eig``.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.equilibria import state_row
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> row = state_row(model, model.q_ref, 0.0, 0.5)
    >>> row["pressure_kPa"], row["stable"], row["min_eig"]
    (0.0, True, 0.5)
    """
    row = {"pressure_kPa": float(P)}
    row.update(model.observables(q))
    row["stable"] = bool(lowest > EIG_TOL)
    row["min_eig"] = float(lowest)
    return row
