"""Pressure control and snap detection for the reduced models: the experiment.

One implementation for every :class:`~clce_fem.reduced.core.ReducedModel` (membrane, thick wall),
in the scaled variables of :class:`~clce_fem.reduced.equilibria.ScaledModel`.

* :func:`pressure_sweep` - the pressure raised (or lowered) level by level. Between levels the
  current branch is tracked by pure Newton (:func:`~clce_fem.reduced.equilibria.newton`) from an
  Euler predictor with adaptive sub-steps, and every converged state must have a
  positive-definite Hessian. When the sub-step falls below ``dp_min`` the branch has ended
  (limit point or bifurcation, at ``p_critical``): the state it jumps to is found by energy
  descent (:func:`~clce_fem.reduced.equilibria.minimise`, the pseudo-dynamics of a snap) at the
  next level from the last stable state, and the :class:`Jump` (from-pressure, from-state,
  to-state) is recorded.
* The whole equilibrium path, stable and unstable branches with the pressure limit points on
  it, is traced by pseudo-arc-length continuation in :mod:`clce_fem.reduced.continuation`.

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
from clce_fem.reduced.equilibria import EIG_TOL, ScaledModel, min_eig, minimise, newton, state_row

#: Scaled state distance above which a pressure step that left the branch counts as a jump.
JUMP_TOL: float = 0.1
#: Largest predicted scaled state change of one pressure sub-step while tracking a branch.
MAX_PREDICTOR: float = 0.1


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



def _track(model: ReducedModel, q: np.ndarray, p0: float, p1: float, dp_min: float):
    """Follow the stable branch from ``(q, p0)`` towards ``p1`` (kPa). Returns ``(q, p)``:
    ``p == p1`` if it got there, else the last stable pressure before the branch ended."""
    f = ScaledModel(model)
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
    f = ScaledModel(model)
    q, _ = minimise(model, model.q_ref if q0 is None else np.asarray(q0, float), pressures[0])
    sweep = Sweep()
    sweep.rows.append(state_row(model, q, pressures[0], min_eig(f(q / f.s, pressures[0])[2])))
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
        sweep.rows.append(state_row(model, q, p1, min_eig(f(q / f.s, p1)[2])))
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
