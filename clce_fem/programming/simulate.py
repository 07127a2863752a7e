"""Simulating the programming: from the polydomain fibre to the programmed fibres.

In the experiment the director programme is made, not drawn: the polydomain fibre is stretched
to twice its length (**stretch**: longitudinal), stretched and then twisted (**stretch-twist**:
twisted), or a longitudinal fibre is inflated to its length minimum (**inflate**:
circumferential), and held while boronic-ester bond exchange lets the network relax around the
imposed state. This module does the same in three steps:

1. **Impose** the protocol's deformation on a free tube, far from its ends: the thick-wall
   semi-inverse model (:mod:`clce_fem.reduced.thickwall`), exact for a long tube, with the
   prescribed stretch ``lam`` and twist ``tau`` (the inner radius free) or the prescribed pressure
   (all free), ramped in small steps so that every helix sample's director follows continuously.
2. **Re-reference**: the programmed state becomes stress free for a fraction ``relaxed`` of the
   network, and each helix sample's current director becomes its new ``n0``
   (:mod:`clce_fem.model.network`); the rest of the network keeps its old reference and directors.
3. **Release**: with ``relaxed < 1`` the free tube springs partly back (the thick-wall
   equilibrium at zero pressure). The released fibre is the one that is cut, mounted on the
   needle and capped (clamp and cap come after the programming, as in the experiment), and
   inflated: the :class:`~clce_fem.programming.programmed.Programmed` fibre's ``case`` and
   ``networks_3d`` feed it to the 3D solver, its ``model`` to the thick-wall model.

Stated simplifications: programming at 65 C (inflate protocol) uses the room-temperature
parameters; the clamps of the programming rig are not modelled (the middle of a long tube
is); the directors of the two networks are minimised separately (see
:mod:`clce_fem.model.network`). The protocols are :mod:`clce_fem.programming.protocol`, the
director statistics :mod:`clce_fem.programming.statistics`, the programmed fibre
:mod:`clce_fem.programming.programmed`. Units: mm, kPa, deg where named.

Examples
--------
>>> from clce_fem.programming.protocol import Protocol
>>> from clce_fem.programming.simulate import program
>>> prog = program(Protocol("stretch-twist", twist_density=18.0))
>>> round(prog.statistics()["bias_deg"], 1), prog.programmed_geometry().length
(9.7, 32.0)
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from clce_fem.model import presets
from clce_fem.model.params import Case, ParameterError
from clce_fem.programming.programmed import Programmed
from clce_fem.programming.protocol import Protocol, source_case
from clce_fem.reduced.equilibria import minimise
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.thickwall import ThickWallModel

#: Pressure step (kPa) of the inflate protocol's search for the length minimum.
INFLATE_DP: float = 1.0


def _newton_fixed(model: ThickWallModel, q: np.ndarray, free: list[int], P: float = 0.0,
                  maxit: int = 40) -> np.ndarray:
    """Equilibrium of the thick-wall ``model`` in the unknowns ``free`` only (the others held),
    at pressure ``P`` (kPa), by damped Newton from ``q`` in scaled unknowns."""
    q = np.asarray(q, dtype=float).copy()
    s = model.q_scale[free]
    for _ in range(maxit):
        g = model.gradient(q, P)[free] * s
        if np.linalg.norm(g) < 1e-10 * model.e_scale:
            return q
        H = model.hessian(q, P)[np.ix_(free, free)] * np.outer(s, s)
        dx = -np.linalg.solve(H, g)
        dx *= min(1.0, 0.05 / max(np.abs(dx).max(), 1e-300))  # at most 5% of a scale per step
        q[free] += dx * s
    raise RuntimeError(f"programming step did not converge (state {q}, pressure {P} kPa)")


def program(protocol: Protocol, source: Case | None = None) -> Programmed:
    """Run a programming protocol: impose, re-reference and release (module docstring).

    Parameters
    ----------
    protocol : Protocol
        The protocol.
    source : Case, optional
        The fibre it starts from (default :func:`clce_fem.programming.protocol.source_case`);
        its tip load is dropped.

    Returns
    -------
    Programmed

    Raises
    ------
    ParameterError
        An inflate pressure past the source fibre's ballooning.
    RuntimeError
        A programming or release step that does not converge.

    Examples
    --------
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> prog = program(Protocol("inflate"))  # to the length minimum
    >>> prog.programming_pressure, prog.protocol.target
    (50.0, 'circumferential')
    """
    if source is None:
        source = source_case(protocol)
    if source.loading.tip_load:
        source = replace(source, loading=replace(source.loading, tip_load=0.0))
    model = ThickWallModel(source)
    q, history, P = model.q_ref.copy(), [], 0.0
    sign = -1.0 if protocol.hand == "left" else 1.0
    if protocol.name in ("stretch", "stretch-twist"):
        for lam in np.linspace(1.0, protocol.stretch, protocol.steps + 1)[1:]:
            q[1] = lam
            q = _newton_fixed(model, q, [0])
            history.append({"lam": float(lam), "tau": 0.0, "a": float(q[0])})
        if protocol.name == "stretch-twist":
            # twist density per length of the stretched fibre: theta = tau Z, z = lam Z
            tau_end = sign * math.radians(protocol.twist_density) * protocol.stretch
            for tau in np.linspace(0.0, tau_end, protocol.steps + 1)[1:]:
                q[2] = tau
                q = _newton_fixed(model, q, [0])
                history.append({"lam": float(q[1]), "tau": float(tau), "a": float(q[0])})
    else:  # inflate: pressure control (snaps are taken as in the experiment)
        p_top = presets.PRESSURE_MAX_KPA[protocol.source] if protocol.pressure is None \
            else protocol.pressure
        n = max(1, math.ceil(p_top / INFLATE_DP))
        sweep = pressure_sweep(model, list(np.linspace(0.0, p_top, n + 1)))
        if protocol.pressure is not None and len(sweep.rows) < n + 1:
            raise ParameterError(f"pressure = {protocol.pressure}: the {protocol.source} "
                                 f"fibre balloons at {sweep.rows[-1]['pressure_kPa']:g} kPa; "
                                 "allowed a lower pressure")
        k = int(np.argmin([r["length_strain"] for r in sweep.rows])) \
            if protocol.pressure is None else len(sweep.rows) - 1
        q, P = sweep.states[k], sweep.rows[k]["pressure_kPa"]
        history = [{"pressure_kPa": r["pressure_kPa"], "lam": r["lam"], "a": r["a"],
                    "tau": r["tau"]} for r in sweep.rows[: k + 1]]
    prog = Programmed(protocol, source, np.asarray(q, dtype=float), np.zeros(3), float(P),
                      history)
    prog.q_rel = prog._programmed_model().q_ref.copy()
    if protocol.relaxed < 1:  # release: the old network pulls the free tube partly back
        pm = prog._programmed_model()
        q_rel, status = minimise(pm, pm.q_ref, 0.0)
        if status != "converged":
            raise RuntimeError(f"release after programming: {status}")
        prog.q_rel = q_rel
    return prog


__all__ = ["program"]
