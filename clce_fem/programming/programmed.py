"""A programmed fibre: the tube's programmed and released states, the re-formed networks, and
what its inflation takes (the case, the thick-wall model, the 3D networks).

:func:`clce_fem.programming.simulate.program` makes a :class:`Programmed` from a protocol: the
programmed state ``q_prog`` of the source's thick-wall model becomes stress free for the
fraction ``relaxed`` of the network (its directors the new ``n0``), the rest keeps its old
reference, and the free tube springs back to ``q_rel``. Units: mm, kPa, deg where named.

Examples
--------
>>> from clce_fem.programming.protocol import Protocol
>>> from clce_fem.programming.simulate import program
>>> prog = program(Protocol("stretch"))
>>> prog.case().programme.alignment, round(prog.released_geometry().rout, 4)
('longitudinal', 0.7108)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from clce_fem.model import presets
from clce_fem.model.director import cylindrical_basis
from clce_fem.model.material import response
from clce_fem.model.network import Network
from clce_fem.model.params import ONLY_FOR, Case, Geometry, make_case
from clce_fem.programming.protocol import Protocol
from clce_fem.programming.statistics import director_statistics
from clce_fem.reduced.thickwall import ThickWallModel


@dataclass
class Programmed:
    """A programmed fibre, as :func:`program` makes it.

    Parameters
    ----------
    protocol : Protocol
        How it was programmed.
    source : Case
        The fibre it started from.
    q_prog : ndarray
        The programmed state ``(a, lam, tau)`` of the source's thick-wall model (inner radius
        mm, stretch, twist rad/mm).
    q_rel : ndarray
        The released state relative to the programmed one (its reference if ``relaxed = 1``).
    programming_pressure : float
        The inflate protocol's pressure (kPa; 0 otherwise).
    history : list of dict
        The imposed states, step by step.

    Examples
    --------
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> prog = program(Protocol("stretch", relaxed=0.8))
    >>> prog.q_prog.round(4).tolist(), round(float(prog.q_rel[1]), 4)  # the tube springs back
    ([0.3339, 2.0, 0.0], 0.8726)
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
        """The tube in its programmed state (mm), with the clamp and cap lengths of the source.

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> g = program(Protocol("stretch")).programmed_geometry()
        >>> round(g.rin, 4), round(g.rout, 4), g.length
        (0.3339, 0.7108, 32.0)
        """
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
        """The free tube after release (mm).

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> round(program(Protocol("stretch", relaxed=0.8)).released_geometry().length, 2)
        27.92
        """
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
        """The directors in the programmed state: the new ``n0`` of the re-formed network.

        Parameters
        ----------
        R : ndarray, shape (N,)
            Radii of the source fibre (mm).

        Returns
        -------
        ndarray, shape (N, Ns, 3)
            (z, theta, rho) components.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> program(Protocol("stretch")).programmed_directors(np.array([0.5, 0.85])).shape
        (2, 8, 3)
        """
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
        """The networks at radii of the released tube (the reference of the inflation).

        Parameters
        ----------
        rho : array_like, shape (N,)
            Radii of the released tube (mm).

        Returns
        -------
        list of Network
            The re-formed network (weight ``relaxed``) and, for ``relaxed < 1``, the old one
            with its map; (z, theta, rho) components.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> nets = program(Protocol("stretch", relaxed=0.8)).networks(np.array([0.4, 0.7]))
        >>> [round(n.weight, 2) for n in nets], nets[1].A.shape
        ([0.8, 0.2], (2, 3, 3))
        """
        rho = np.asarray(rho, dtype=float)
        if self.protocol.relaxed == 1:
            return self._networks_programmed(rho)
        gp, a, lam = self.programmed_geometry(), self.q_rel[0], self.q_rel[1]
        r_prog = np.sqrt(gp.rin**2 + lam * (rho**2 - a**2))
        Fr = self._programmed_model().deformation(self.q_rel, r_prog)
        nets = self._networks_programmed(r_prog)
        return [Network(n.weight, n.n0, Fr if n.A is None else Fr @ n.A) for n in nets]

    def networks_3d(self, X: np.ndarray) -> list[Network]:
        """:meth:`networks` at Cartesian points of the released tube's mesh, in Cartesian
        components (for :class:`clce_fem.fem.fibre.FibreProblem`'s ``networks``).

        Parameters
        ----------
        X : ndarray, shape (N, 3)
            Points (mm); points off the wall (the cap) take the nearest wall radius.

        Returns
        -------
        list of Network

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> X = np.array([[0.4, 0.0, 1.0], [0.0, 0.7, 2.0]])
        >>> [n.n0.shape for n in program(Protocol("stretch")).networks_3d(X)]
        [(2, 8, 3)]
        """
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
        """The case of the programmed fibre's inflation.

        The released radii, the source's material, the target's pressure programme, tip load
        and measured initial wavelength.

        Parameters
        ----------
        length : float, optional
            The length the fibre is cut to (mm; default the paper's sample length of the
            target alignment).
        **overrides
            Passed to :func:`clce_fem.model.params.make_case`.

        Returns
        -------
        Case

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> case = program(Protocol("stretch")).case(length=20.0)
        >>> case.programme.alignment, case.geometry.length, round(case.geometry.rout, 4)
        ('longitudinal', 20.0, 0.7108)
        """
        g, p = self.released_geometry(), self.protocol
        if length is None:
            length = presets.GEOMETRY[p.target]["length"]
        kw = dict(rin=g.rin, rout=g.rout, length=length,
                  mu=self.source.material.mu, r=self.source.material.r,
                  alpha=self.source.material.alpha, model=self.source.material.model,
                  mu2=self.source.material.mu2, ns=self.source.programme.ns)
        if p.target in ONLY_FOR["hand"]:  # another fibre has no hand
            kw["hand"] = p.hand
        kw["relaxation"] = "none"  # the networks' energy is the pointwise one
        if p.target == "twisted" and p.twist_density > 0:
            kw["twist_density"] = p.twist_density
        kw.update(overrides)
        return make_case(p.target, **kw)

    def model(self, case: Case | None = None) -> ThickWallModel:
        """The thick-wall model of the released, programmed fibre (its re-referenced networks).

        Parameters
        ----------
        case : Case, optional
            The case of the inflation (default :meth:`case`).

        Returns
        -------
        ThickWallModel

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> model = program(Protocol("stretch")).model()
        >>> len(model.networks)
        1
        """
        model = ThickWallModel(case or self.case())
        model.networks = self.networks(model.R)
        return model

    def outer_radial_stretch(self) -> float:
        """The radial stretch of the outer surface from the source fibre to the released one.

        The helix pitch, hence the colour, scales with it (docs/model.md section 10).

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> round(program(Protocol("stretch")).outer_radial_stretch(), 4)
        0.7738
        """
        gs, gp = self.source.geometry, self.programmed_geometry()
        s_prog = gs.rout / (self.q_prog[1] * gp.rout)
        return float(s_prog * gp.rout / (self.q_rel[1] * self.released_geometry().rout))

    def statistics(self) -> dict[str, float]:
        """The programmed director field as the paper describes one.

        Returns
        -------
        dict of str to float
            :func:`clce_fem.programming.statistics.director_statistics` of the programmed
            directors through the wall, and ``wavelength_nm``: the reflection wavelength the
            source's colour would shift to by the programming's wall thinning.

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> from clce_fem.programming.simulate import program
        >>> stats = program(Protocol("inflate")).statistics()
        >>> round(stats["bias_deg"], 1), round(stats["wavelength_nm"])
        (90.0, 646)
        """
        m = self._source_model()
        stats = director_statistics(self.programmed_directors(m.R), m.weights)
        stats["wavelength_nm"] = self.source.wavelength0 * self.outer_radial_stretch()
        return stats
