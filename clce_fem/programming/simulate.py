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
   inflated: :meth:`Programmed.case` and :meth:`Programmed.networks_3d` feed it to the 3D
   solver, :meth:`Programmed.model` to the thick-wall model.

Stated simplifications: programming at 65 C (inflate protocol) uses the room-temperature
parameters; the clamps of the programming rig are not modelled (the middle of a long tube
is); the directors of the two networks are minimised separately (see :mod:`clce_fem.model.network`).
Units: mm, kPa, deg where named.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from clce_fem.model import presets
from clce_fem.model.director import cylindrical_basis
from clce_fem.model.material import response
from clce_fem.model.network import Network
from clce_fem.model.params import Case, Geometry, ParameterError, make_case
from clce_fem.reduced.equilibria import minimise
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.thickwall import ThickWallModel

#: Pressure step (kPa) of the inflate protocol's search for the length minimum.
INFLATE_DP: float = 1.0


@dataclass
class Protocol:
    """A programming protocol. ``name``: one of :data:`presets.PROTOCOLS`; ``stretch``: axial
    programming stretch (stretch, stretch-twist); ``twist_density`` (deg/mm of the stretched
    fibre) and ``hand`` (stretch-twist); ``pressure`` (kPa, inflate; ``None``: the pressure of
    the length minimum); ``relaxed``: fraction of the stress relaxed by bond exchange (1: all,
    the paper measures ~0.8 after 60 min); ``steps``: load steps of the imposed deformation."""

    name: str = "stretch"
    stretch: float = presets.PROGRAMMING_STRETCH
    twist_density: float = presets.TWIST_DENSITY_DEG_PER_MM
    hand: str = "right"
    pressure: float | None = None
    relaxed: float = 1.0
    steps: int = 20

    def __post_init__(self) -> None:
        def check(ok: bool, name: str, value: object, allowed: str) -> None:
            if not ok:
                raise ParameterError(f"{name} = {value!r}: allowed {allowed}")

        check(self.name in presets.PROTOCOLS, "protocol", self.name,
              " | ".join(presets.PROTOCOLS))
        check(math.isfinite(self.stretch) and 0.5 <= self.stretch <= 4.0, "stretch",
              self.stretch, "0.5 <= stretch <= 4")
        tmax = 2 * presets.TWIST_DENSITY_MAX_DEG_PER_MM
        check(math.isfinite(self.twist_density) and 0 <= self.twist_density <= tmax,
              "twist_density", self.twist_density, f"0 <= twist_density <= {tmax:g} deg/mm")
        check(self.hand in presets.HANDS, "hand", self.hand, " | ".join(presets.HANDS))
        if self.pressure is not None:
            check(math.isfinite(self.pressure) and self.pressure >= 0, "pressure",
                  self.pressure, "pressure >= 0 kPa")
        check(math.isfinite(self.relaxed) and 0 < self.relaxed <= 1, "relaxed", self.relaxed,
              "0 < relaxed <= 1")
        check(isinstance(self.steps, int) and self.steps >= 1, "steps", self.steps,
              "integer steps >= 1")

    @property
    def source(self) -> str:
        """The alignment of the fibre the protocol starts from."""
        return presets.PROTOCOLS[self.name][0]

    @property
    def target(self) -> str:
        """The alignment of the fibre the protocol makes."""
        return presets.PROTOCOLS[self.name][1]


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


#: Upper end (rad) of the interval ``(top - pi, top]`` the mean director angle is folded to:
#: a little above pi/2 so that a hoop director is +90 deg whatever the sign of a tiny bias.
_FOLD_TOP: float = math.pi / 2 + 0.01


def _fold(x: np.ndarray, top: float = math.pi / 2) -> np.ndarray:
    """Angles (rad) to ``(top - pi, top]``: ``n`` and ``-n`` are one director."""
    return top - (top - x) % np.pi


def director_statistics(n: np.ndarray, weights: np.ndarray | None = None) -> dict[str, float]:
    """Statistics of helix-sample directors ``n (N, Ns, 3)`` (or ``(Ns, 3)``) in (z, theta,
    rho) components at ``N`` radii with area ``weights`` (default equal), as in
    :meth:`Programmed.statistics`: bias angle (deg, from the fibre axis
    toward the hoop direction; mean, innermost and outermost radius), rms wobble about it and
    the equivalent amplitude ``delta = sqrt(2) rms`` (rad), the order parameter ``S`` of the
    samples' order tensor, and the largest radial component."""
    n = np.asarray(n, dtype=float)
    n = n[None] if n.ndim == 2 else n
    w = np.ones(len(n)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    Q = np.einsum("nsi,nsj->nij", n, n) / n.shape[1]
    vals, vecs = np.linalg.eigh(Q)

    def angle(d: np.ndarray) -> np.ndarray:
        return np.arctan2(d[..., 1], d[..., 0])

    mean = float(_fold(angle(np.linalg.eigh(np.einsum("n,nij->ij", w, Q))[1][:, -1]),
                       _FOLD_TOP))
    bias = mean + _fold(angle(vecs[:, :, -1]) - mean)
    rms = np.sqrt((_fold(angle(n) - bias[:, None]) ** 2).mean(axis=1))
    S = (3 * vals[:, -1] - 1) / 2
    return {"bias_deg": math.degrees(mean), "bias_inner_deg": float(np.degrees(bias[0])),
            "bias_outer_deg": float(np.degrees(bias[-1])), "wobble_rms_rad": float(w @ rms),
            "delta_equivalent_rad": float(math.sqrt(2) * (w @ rms)),
            "order_parameter": float(w @ S),
            "max_radial_component": float(np.abs(n[..., 2]).max())}



@dataclass
class Programmed:
    """A programmed fibre: the protocol, the fibre it started from (``source``, its case), the
    programmed state ``q_prog = (a, lam, tau)`` of the source's thick-wall model, and the
    released state ``q_rel`` relative to the programmed one (the reference if ``relaxed = 1``).
    """

    protocol: Protocol
    source: Case
    q_prog: np.ndarray
    q_rel: np.ndarray
    programming_pressure: float = 0.0
    history: list[dict] = field(default_factory=list)

    # --- geometry of the stages -------------------------------------------------------------
    def _source_model(self) -> ThickWallModel:
        return ThickWallModel(self.source)

    def programmed_geometry(self) -> Geometry:
        """The tube in its programmed state (mm), clamp and cap lengths of the source."""
        m, g = self._source_model(), self.source.geometry
        a, lam, _ = self.q_prog
        return replace(g, rin=float(a), rout=float(m.radius(self.q_prog, g.rout)),
                       length=float(lam * g.length))

    def _programmed_model(self) -> ThickWallModel:
        case = replace(self.source, geometry=self.programmed_geometry())
        model = ThickWallModel(case)
        model.networks = self._networks_programmed(model.R)
        return model

    def released_geometry(self) -> Geometry:
        """The free tube after release (mm)."""
        m, g = self._programmed_model(), self.programmed_geometry()
        a, lam, _ = self.q_rel
        return replace(g, rin=float(a), rout=float(m.radius(self.q_rel, g.rout)),
                       length=float(lam * g.length))

    # --- the networks ------------------------------------------------------------------------
    def _source_radius(self, r_prog: np.ndarray) -> np.ndarray:
        """Source radius ``R`` (mm) of the programmed radius ``r_prog``."""
        a, lam, _ = self.q_prog
        return np.sqrt(self.source.geometry.rin**2 + lam * (r_prog**2 - a**2))

    def programmed_directors(self, R: np.ndarray) -> np.ndarray:
        """Directors ``(N, Ns, 3)`` (z, theta, rho components) at the source radii ``R`` (mm)
        in the programmed state: the new ``n0`` of the re-formed network."""
        m = self._source_model()
        F = m.deformation(self.q_prog, R)
        return response(F, m.n0, self.source.material, tangent=False).n

    def _networks_programmed(self, r_prog: np.ndarray) -> list[Network]:
        """The networks at programmed radii ``r_prog`` with the programmed state as reference."""
        m, f = self._source_model(), self.protocol.relaxed
        R = self._source_radius(np.asarray(r_prog, dtype=float))
        nets = [Network(f, self.programmed_directors(R))]
        if f < 1:
            n0 = np.broadcast_to(m.n0, (R.size,) + m.n0.shape).copy()
            nets.append(Network(1 - f, n0, m.deformation(self.q_prog, R)))
        return nets

    def networks(self, rho: np.ndarray) -> list[Network]:
        """The networks at radii ``rho`` (mm) of the released tube (the reference of the
        inflation), in cylindrical (z, theta, rho) components."""
        rho = np.asarray(rho, dtype=float)
        if self.protocol.relaxed == 1:
            return self._networks_programmed(rho)
        gp, a, lam = self.programmed_geometry(), self.q_rel[0], self.q_rel[1]
        r_prog = np.sqrt(gp.rin**2 + lam * (rho**2 - a**2))
        Fr = self._programmed_model().deformation(self.q_rel, r_prog)
        nets = self._networks_programmed(r_prog)
        return [Network(n.weight, n.n0, Fr if n.A is None else Fr @ n.A) for n in nets]

    def networks_3d(self, X: np.ndarray) -> list[Network]:
        """:meth:`networks` at Cartesian points ``X (N, 3)`` of the released tube's mesh, in
        Cartesian components (for :class:`clce_fem.fem.fibre.FibreProblem`); points off the wall
        (the cap) take the nearest wall radius."""
        g = self.released_geometry()
        rho = np.clip(np.hypot(X[:, 0], X[:, 1]), g.rin, g.rout)
        e_z, e_t, e_r = cylindrical_basis(X)
        Q = np.stack([e_z, e_t, e_r], axis=2)  # columns: the local basis
        out = []
        for n in self.networks(rho):
            A = None if n.A is None else Q @ n.A @ Q.transpose(0, 2, 1)
            out.append(Network(n.weight, np.einsum("nij,nsj->nsi", Q, n.n0), A))
        return out

    # --- what the inflation uses ---------------------------------------------------------------
    def case(self, length: float | None = None, **overrides) -> Case:
        """The case of the programmed fibre's inflation: the released radii, ``length`` (mm;
        default the paper's sample length of the target alignment: the fibre is cut), the
        source's material, the target's pressure programme, tip load and measured initial
        wavelength; ``overrides`` go to :func:`clce_fem.model.params.make_case`."""
        g, p = self.released_geometry(), self.protocol
        if length is None:
            length = presets.GEOMETRY[p.target]["length"]
        kw = dict(rin=g.rin, rout=g.rout, length=length,
                  mu=self.source.material.mu, r=self.source.material.r,
                  alpha=self.source.material.alpha, model=self.source.material.model,
                  mu2=self.source.material.mu2, ns=self.source.programme.ns, hand=p.hand)
        if p.target == "twisted" and p.twist_density > 0:
            kw["twist_density"] = p.twist_density
        kw.update(overrides)
        return make_case(p.target, **kw)

    def model(self, case: Case | None = None) -> ThickWallModel:
        """Thick-wall model of the released, programmed fibre (``case``: default
        :meth:`case`)."""
        model = ThickWallModel(case or self.case())
        model.networks = self.networks(model.R)
        return model

    def outer_radial_stretch(self) -> float:
        """Radial stretch of the outer surface from the source fibre to the released one (the
        helix pitch, hence the colour, scales with it: physics.md section 6)."""
        gs, gp = self.source.geometry, self.programmed_geometry()
        s_prog = gs.rout / (self.q_prog[1] * gp.rout)
        return float(s_prog * gp.rout / (self.q_rel[1] * self.released_geometry().rout))

    def statistics(self) -> dict[str, float]:
        """The programmed director field against what the paper assumes: bias angle (deg, the
        principal direction of the samples' order tensor in the tangent plane, mean and range
        through the wall), wobble (rms deviation of the samples from it, and the equivalent
        amplitude ``delta = sqrt(2) rms`` of ``theta0 + delta sin 2 pi s``), the samples'
        order parameter ``S``, the largest radial component, and the reflection wavelength
        (nm) the source's colour would shift to by the programming's wall thinning."""
        m = self._source_model()
        stats = director_statistics(self.programmed_directors(m.R), m.weights)
        stats["wavelength_nm"] = self.source.wavelength0 * self.outer_radial_stretch()
        return stats


def source_case(protocol: Protocol, **overrides) -> Case:
    """The paper's fibre the protocol starts from, free (no tip load), as a :class:`Case`, of the
    protocol's hand (a mirror image: it only signs the small imperfection of its programme)."""
    kw = {"hand": protocol.hand, "tip_load": False}
    kw.update(overrides)
    return make_case(protocol.source, **kw)


def program(protocol: Protocol, source: Case | None = None) -> Programmed:
    """Run ``protocol`` on ``source`` (default :func:`source_case`): impose, re-reference and
    release (module docstring). Returns the :class:`Programmed` fibre."""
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


def prescribed_case(protocol: Protocol, **overrides) -> Case:
    """The paper's prescribed-profile fibre that ``protocol`` makes (for comparison)."""
    kw = {"hand": protocol.hand}
    if protocol.target == "twisted" and protocol.twist_density > 0:
        kw["twist_density"] = protocol.twist_density
    kw.update(overrides)
    return make_case(protocol.target, **kw)


__all__ = ["Programmed", "Protocol", "director_statistics", "prescribed_case", "program",
           "source_case"]
