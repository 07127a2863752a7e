"""The Maxwell (equal-area) pressure of a reduced model's uniform tube: where a bulge propagates.

A long tube inflated under volume control forms a bulge where the pressure-volume curve
``P(v)`` of its uniform states falls (past the pressure maximum), and the bulge then
propagates at the Maxwell pressure ``P_M``: the pressure at which the bulged and the unbulged
phases coexist, the two outer intersections ``v1 < v3`` of the curve with ``P = P_M`` cutting
off equal areas,

    int_v1^v3 (P(v) - P_M) dv = 0.

Along the volume-controlled equilibria of the uniform tube the stored energy less the tip
load's work, ``G(V) = E(q(V), 0)`` (uJ), has ``dG/dV = P``, so the area is exact as
``G(V3) - G(V1) - P_M (V3 - V1)`` (the common tangent): no quadrature of a sampled curve.

* :func:`equal_area` is the construction on any ``P(v)`` with one loop (a maximum, then a
  minimum): the extrema located, ``v1`` and ``v3`` found on the rising branches and the
  equal-area condition solved for ``P_M`` between the minimum and the maximum, where it is
  monotonic (its derivative in ``P_M`` is ``v1 - v3 < 0``).
* :func:`maxwell_pressure` traces a case's uniform path with the pseudo-arc-length
  :func:`~clce_fem.reduced.continuation.continuation` (thick wall by default, at the case's
  tip load), evaluates ``P(v)`` and ``G`` exactly by Newton under volume control from the
  nearest traced state and applies :func:`equal_area`.

Volumes ``v`` are the enclosed bore volume ``pi a^2 lam L0`` over the undeformed one
``pi Rin^2 L0`` (the thick wall's column ``volume_ratio``); pressures in kPa.

Examples
--------
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.maxwell import maxwell_pressure
>>> case = make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, energy="gent", jm=30.0,
...                  tip_load=False)
>>> m = maxwell_pressure(case)
>>> m["p_min_kPa"] < m["pressure_kPa"] < m["p_max_kPa"], m["v1"] < m["v3"]
(True, True)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq, minimize_scalar

from clce_fem.model.params import Case
from clce_fem.reduced.continuation import continuation
from clce_fem.reduced.core import ReducedModel
from clce_fem.reduced.equilibria import GTOL, ScaledModel
from clce_fem.reduced.study import make_model

#: Relative tolerance (in ``v``) of the extrema, the intersections and ``P_M`` itself.
VTOL: float = 1e-12


def _local_extremum(pressure: Callable[[float], float], v: np.ndarray, i: int,
                    sign: float) -> tuple[float, float]:
    """``(v, P)`` of the maximum (``sign`` 1) or minimum (-1) of ``pressure`` next to sample
    ``i`` of the grid ``v``, refined between its neighbours."""
    lo, hi = v[max(i - 1, 0)], v[min(i + 1, len(v) - 1)]
    res = minimize_scalar(lambda x: -sign * pressure(x), bounds=(lo, hi), method="bounded",
                          options={"xatol": VTOL * hi})
    vx = float(res.x) if -res.fun >= sign * pressure(v[i]) else float(v[i])
    return vx, float(pressure(vx))


def equal_area(pressure: Callable[[float], float], v: np.ndarray,
               work: Callable[[float, float], float] | None = None) -> dict:
    """The equal-area (Maxwell) pressure of the first loop of a pressure-volume curve.

    Parameters
    ----------
    pressure : callable
        ``pressure(v)``: the curve (kPa) at a volume ``v`` (any unit).
    v : array_like
        Increasing volumes that resolve the loop: the curve rises from ``v[0]`` to its first
        maximum, falls to a minimum and rises again (to the end, or to a next maximum).
    work : callable, optional
        ``work(v1, v3)``: ``int_v1^v3 P dv`` (kPa times the unit of ``v``); default the
        quadrature of ``pressure``.

    Returns
    -------
    dict
        ``pressure_kPa`` (``P_M``), ``v1`` and ``v3`` (the coexisting volumes, ``P = P_M``
        on the rising branches), ``p_max_kPa`` / ``v_max`` and ``p_min_kPa`` / ``v_min``
        (the loop's extrema).

    Raises
    ------
    ValueError
        If the sampled curve has no maximum followed by a minimum (monotonic: no bulge; or
        falling to the end: ballooning without a stiffening branch), or if it does not rise
        again far enough after the minimum for the areas to balance.

    Examples
    --------
    >>> from clce_fem.reduced.maxwell import equal_area
    >>> cubic = lambda v: 100.0 - 30.0 * (v - 3.0) + 10.0 * (v - 3.0) ** 3  # odd about v = 3
    >>> m = equal_area(cubic, np.linspace(1.0, 5.0, 41))
    >>> round(m["pressure_kPa"], 9), round(m["v1"], 9), round(m["v3"], 9)  # 3 -+ sqrt(3)
    (100.0, 1.267949192, 4.732050808)
    """
    v = np.asarray(v, dtype=float)
    P = np.array([pressure(x) for x in v])
    dP = np.diff(P)
    falls = np.flatnonzero(dP < 0)
    if falls.size == 0 or falls[0] == 0:
        raise ValueError("the pressure-volume curve does not rise to a maximum and fall after "
                         "it: no bulge, no Maxwell pressure")
    i_max = int(falls[0])  # the first sample after which the curve falls
    rises = np.flatnonzero(dP[i_max:] > 0)
    if rises.size == 0:
        raise ValueError("the pressure-volume curve falls after its maximum to the end of "
                         "the range without a minimum (ballooning): no Maxwell pressure")
    i_min = i_max + int(rises[0])
    again = np.flatnonzero(dP[i_min:] < 0)
    i_hi = i_min + int(again[0]) if again.size else len(v) - 1  # the upper branch's end
    v_max, p_max = _local_extremum(pressure, v, i_max, 1.0)
    v_min, p_min = _local_extremum(pressure, v, i_min, -1.0)
    v_hi = float(v[i_hi])
    if work is None:
        def work(a, b):
            return quad(pressure, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[0]

    def volumes(pm):
        v1 = brentq(lambda x: pressure(x) - pm, v[0], v_max, xtol=VTOL * v_max)
        v3 = brentq(lambda x: pressure(x) - pm, v_min, v_hi, xtol=VTOL * v_hi)
        return v1, v3

    def excess(pm):  # int_v1^v3 (P - pm) dv: positive at p_min, negative at p_max
        v1, v3 = volumes(pm)
        return work(v1, v3) - pm * (v3 - v1)

    if pressure(v[0]) > p_min:
        raise ValueError(f"the curve starts at {pressure(v[0]):.6g} kPa, above its minimum "
                         f"{p_min:.6g} kPa: start the volumes lower")
    p_top = min(p_max, float(pressure(v_hi)))
    if excess(p_top) > 0:
        raise ValueError(f"after its minimum the curve rises only to {p_top:.6g} kPa by "
                         f"v = {v_hi:.6g}, short of the Maxwell pressure: trace it further")
    pm = brentq(excess, p_min, p_top, xtol=1e-14 * p_max, rtol=4 * np.finfo(float).eps)
    v1, v3 = volumes(pm)
    return {"pressure_kPa": float(pm), "v1": float(v1), "v3": float(v3),
            "p_max_kPa": p_max, "v_max": v_max, "p_min_kPa": p_min, "v_min": v_min}


class VolumeControl:
    """A reduced model's uniform equilibria under volume control, from a traced path.

    ``state(v)`` solves ``grad E(q, P) = 0`` with ``V(q) = v V_ref`` for ``(q, P)`` by
    Newton on the bordered system (regular through the pressure extrema), started from the
    traced state nearest in volume.

    Parameters
    ----------
    model : ReducedModel
        The model.
    states : sequence of ndarray
        A traced equilibrium path (e.g. a :class:`~clce_fem.reduced.continuation.Branch`'s
        ``states``) along which the volume increases.
    pressures : sequence of float
        Their pressures (kPa).

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.continuation import continuation
    >>> from clce_fem.reduced.maxwell import VolumeControl
    >>> from clce_fem.reduced.thickwall import ThickWallModel
    >>> model = ThickWallModel(make_case("longitudinal", r=1.0, alpha=0.0, tip_load=False))
    >>> path = continuation(model, 60.0)
    >>> vc = VolumeControl(model, path.states, [r["pressure_kPa"] for r in path.rows])
    >>> round(vc.pressure(1.0), 9), vc.pressure(1.2) > 0
    (0.0, True)
    """

    def __init__(self, model: ReducedModel, states, pressures):
        self.model, self.f = model, ScaledModel(model)
        self.v_ref = model.volume(model.q_ref)[0]  # the undeformed bore (mm^3)
        self.states = [np.asarray(q, dtype=float) for q in states]
        self.pressures = np.asarray(pressures, dtype=float)
        self.volumes = np.array([model.volume(q)[0] / self.v_ref for q in self.states])
        if np.any(np.diff(self.volumes) <= 0):
            raise ValueError("the volume does not increase along the traced path: the "
                             "uniform tube's P(v) is not a function of v")
        self._cache: dict[float, tuple[np.ndarray, float]] = {}

    def state(self, v: float, maxit: int = 30) -> tuple[np.ndarray, float]:
        """The uniform equilibrium of volume ratio ``v``.

        Parameters
        ----------
        v : float
            Enclosed volume over the undeformed bore's.
        maxit : int, default 30
            Most Newton iterations.

        Returns
        -------
        tuple
            ``(q, P)``: the unknowns and the pressure (kPa).

        Raises
        ------
        RuntimeError
            If Newton does not converge.

        Examples
        --------
        >>> q, P = vc.state(1.2)  # see the class                          # doctest: +SKIP
        """
        v = float(v)
        if v in self._cache:
            return self._cache[v]
        m, f = self.model, self.f
        k = int(np.argmin(np.abs(self.volumes - v)))
        x, p = self.states[k] / f.s, self.pressures[k] / m.p_scale
        for _ in range(maxit):
            _, g, H = f(x, p * m.p_scale)
            V, dV, _ = m.volume(x * f.s)
            if g is None:
                break
            c = V / self.v_ref - v
            if np.linalg.norm(g) < GTOL and abs(c) < VTOL * v:
                self._cache[v] = (x * f.s, p * m.p_scale)
                return self._cache[v]
            dc = dV * f.s / self.v_ref
            K = np.block([[H, (-dV * f.s * m.p_scale / f.e)[:, None]],
                          [dc[None, :], np.zeros((1, 1))]])
            step = np.linalg.solve(K, -np.append(g, c))
            x, p = x + step[:-1], p + step[-1]
        raise RuntimeError(f"no uniform equilibrium found at volume ratio {v:.6g} by Newton "
                           "under volume control")

    def pressure(self, v: float) -> float:
        """The pressure (kPa) of the uniform equilibrium of volume ratio ``v``.

        Examples
        --------
        >>> round(vc.pressure(1.0), 9)  # see the class                    # doctest: +SKIP
        0.0
        """
        return float(self.state(v)[1])

    def work(self, v1: float, v3: float) -> float:
        """``int_v1^v3 P dv`` (kPa): the change of the stored energy less the tip load's work
        between the two uniform equilibria, over the undeformed bore's volume.

        Examples
        --------
        >>> vc.work(1.0, 1.2) > 0  # see the class                         # doctest: +SKIP
        True
        """
        g = [self.model.energy(self.state(v)[0], 0.0) for v in (v1, v3)]
        return float((g[1] - g[0]) / self.v_ref)


def maxwell_pressure(case: Case, kinematics: str = "thickwall", p_stop: float | None = None,
                     volume_stop: float = 1e3, ds_max: float = 0.05) -> dict:
    """The Maxwell pressure of a case's uniform tube (at its tip load, or none).

    Parameters
    ----------
    case : Case
        The fibre, material (e.g. a Gent energy, whose stiffening makes the loop) and loading.
    kinematics : {"thickwall", "membrane"}
        The reduced model.
    p_stop : float, optional
        Pressure (kPa) where the traced path stops; it must exceed the pressure maximum.
        Default the model's pressure scale ``mu (Rout^2 - Rin^2)/Rin^2``.
    volume_stop : float, default 1e3
        Volume growth at which the trace stops (ballooning).
    ds_max : float, default 0.05
        Largest continuation step (scaled): the sampling must resolve the loop (the extrema,
        the coexisting states and ``P_M`` are then solved for, not read off the samples).

    Returns
    -------
    dict
        :func:`equal_area`'s entries (``pressure_kPa``, ``v1``, ``v3``, ``p_max_kPa``,
        ``v_max``, ``p_min_kPa``, ``v_min``; volumes over the undeformed bore's) and
        ``phases``, the observables of the two coexisting uniform states.

    Raises
    ------
    ValueError
        If the uniform ``P(v)`` has no loop below ``p_stop`` (no bulge) or no stiffening
        branch after it (ballooning).

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.maxwell import maxwell_pressure
    >>> neo = make_case("longitudinal", r=1.0, alpha=0.0, mu=350.0, tip_load=False)
    >>> maxwell_pressure(neo, volume_stop=50.0)
    Traceback (most recent call last):
        ...
    ValueError: the pressure-volume curve falls after its maximum to the end of the range ...
    """
    model = make_model(case, kinematics)
    path = continuation(model, model.p_scale if p_stop is None else p_stop,
                        volume_stop=volume_stop, ds_max=ds_max, max_points=20000)
    vc = VolumeControl(model, path.states, [r["pressure_kPa"] for r in path.rows])
    out = equal_area(vc.pressure, vc.volumes, vc.work)
    out["phases"] = [model.observables(vc.state(out[k])[0]) for k in ("v1", "v3")]
    return out
