"""Common core of the reduced (few-unknown) models: energy, exact gradient and Hessian.

A reduced model describes the fibre by a handful of unknowns ``q`` (membrane: ``lam, eta,
gamma``; thick wall: ``a, lam, tau``). Each model supplies
(:class:`~clce_fem.reduced.kinematics.ReducedKinematics`)

* ``kinematics(q)``: the deformation gradients ``F (N,3,3)`` at its ``N`` integration points in
  the ``(z, theta, rho)`` basis with ``dF/dq (N,3,3,m)`` and ``d2F/dq2 (N,3,3,m,m)``;
* ``weights``: the reference volume (mm^3) each point stands for (sum = wall volume);
* ``volume(q)``: the enclosed volume ``V`` (mm^3) with its gradient and Hessian.

The total energy (uJ = kPa mm^3 = mN mm) at gauge pressure ``P`` (kPa) with the tip dead load
``f`` (mN) hanging from the cap is

    E(q, P) = sum_g w_g Wbar(F_g) - P V(q) - f L0 (lam - 1),

and its derivatives follow by the chain rule from the first Piola stress and the *consistent*
tangent of :func:`clce_fem.model.material.response` (director relaxation included), so the Hessian
is exact: Newton converges quadratically and its eigenvalues decide stability.

Imperfection: the programmed angles of every helix sample are biased by ``imperfection`` rad
(default 1e-4, signed by the hand), which breaks the mirror symmetry ``gamma -> -gamma`` of the
untwisted programmes just enough to select one branch at their symmetric saddle.

Examples
--------
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.membrane import MembraneModel
>>> model = MembraneModel(make_case("longitudinal", tip_load=False))
>>> round(float(model.energy(model.q_ref, 0.0) / model.e_scale), 6)  # 3 mu/2 per volume
1.5
"""

from __future__ import annotations

import numpy as np

from clce_fem.model.director import helix_angles, programmed_directors
from clce_fem.model.ellipticity import acoustic_minimum
from clce_fem.model.gent import GentDomainError
from clce_fem.model.material import response
from clce_fem.model.network import networks_response
from clce_fem.model.params import Case
from clce_fem.reduced.kinematics import ReducedKinematics

#: Default bias (rad) added to every programmed helix angle (sign follows the hand).
IMPERFECTION_RAD: float = 1e-4

E_Z = np.array([1.0, 0.0, 0.0])
E_THETA = np.array([0.0, 1.0, 0.0])


class ReducedModel(ReducedKinematics):
    """Base class of the reduced models: the energy and its exact derivatives.

    Subclasses set ``names``, ``q_ref``, ``q_scale``, ``i_lam``, ``i_twist``, ``weights``,
    ``p_scale`` and implement ``kinematics``, ``volume`` and ``observables`` (the interface
    :class:`~clce_fem.reduced.kinematics.ReducedKinematics`).

    Parameters
    ----------
    case : Case
        The fibre, material, programme and tip load.
    imperfection : float, default :data:`IMPERFECTION_RAD`
        Bias (rad) of every programmed helix angle, signed by the hand.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.thickwall import ThickWallModel
    >>> model = ThickWallModel(make_case("twisted"))
    >>> model.names, model.n0.shape, model.tip_load
    (('a', 'lam', 'tau'), (8, 3), 5.886)
    """

    def __init__(self, case: Case, imperfection: float = IMPERFECTION_RAD):
        self.case = case
        g = case.geometry
        self.hand_sign = -1.0 if case.programme.hand == "left" else 1.0
        self.imperfection = float(imperfection)
        theta = helix_angles(case.programme, g.rout) + self.hand_sign * self.imperfection
        self.n0 = programmed_directors(theta, E_Z, E_THETA)[0]  # (Ns, 3)
        self.tip_load = case.loading.tip_load
        self.wall_volume = np.pi * (g.rout**2 - g.rin**2) * g.length
        #: energy scale (uJ): shear modulus times wall volume
        self.e_scale = case.material.mu * self.wall_volume
        #: re-referenced networks at the integration points (:mod:`clce_fem.model.network`), set
        #: by :meth:`clce_fem.programming.programmed.Programmed._programmed_model`; ``None``:
        #: the plain ``n0``
        self.networks: list | None = None
        self._n_prev: np.ndarray | None = None
        self._laminate = None  # the relaxed energy's last laminates at the points
        self._cache: tuple | None = None
        self.directors: np.ndarray | None = None
        self.n_evaluations = 0

    # --- energy and its exact derivatives -------------------------------------------------
    def evaluate(self, q: np.ndarray, P: float, order: int = 2):
        """Total energy and its exact derivatives in the physical unknowns.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.
        P : float
            Gauge pressure (kPa).
        order : {0, 1, 2}
            Derivatives wanted.

        Returns
        -------
        tuple
            ``(E, gradient (m,) or None, Hessian (m, m) or None)``, ``E`` in uJ;
            ``(inf, None, None)`` beyond a Gent energy's extensibility limit.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal", tip_load=False))
        >>> E, g, H = model.evaluate(model.q_ref, 0.0)
        >>> round(float(E), 2), np.round(g, 6) + 0.0, H.shape  # the rest state is an equilibrium
        (14027.6, array([0., 0., 0.]), (3, 3))
        """
        q = np.asarray(q, dtype=float)
        key = (q.tobytes(), float(P))
        if self._cache is not None and self._cache[0] == key and self._cache[1] >= order:
            self.directors = self._cache[3]
            return self._cache[2]
        F, dF, d2F = self.kinematics(q)
        try:
            res = self._response(F, self._n_prev, tangent=order >= 2)
        except GentDomainError:  # beyond the finite extensibility: an inadmissible state
            return (np.inf, None, None)
        self.n_evaluations += 1
        self._n_prev = res.n
        self._laminate = res.laminate
        self.directors = res.n
        V, dV, d2V = self.volume(q)
        w = self.weights
        lam = q[self.i_lam]
        L0 = self.case.geometry.length
        E = float(w @ res.W) - P * V - self.tip_load * L0 * (lam - 1.0)
        out: tuple = (E, None, None)
        if order >= 1:
            g = np.einsum("n,nij,nija->a", w, res.P, dF) - P * dV
            g[self.i_lam] -= self.tip_load * L0
            out = (E, g, None)
        if order >= 2:
            H = (np.einsum("n,nija,nijkl,nklb->ab", w, dF, res.C, dF)
                 + np.einsum("n,nij,nijab->ab", w, res.P, d2F) - P * d2V)
            out = (E, g, 0.5 * (H + H.T))
        self._cache = (key, order, out, res.n)
        return out

    def energy(self, q: np.ndarray, P: float) -> float:
        """Total energy at unknowns ``q`` and pressure ``P``.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.
        P : float
            Gauge pressure (kPa).

        Returns
        -------
        float
            ``E`` (uJ): strain energy less the pressure and tip-load work.

        Examples
        --------
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal", tip_load=False))
        >>> round(float(model.energy(model.q_ref, 10.0) - model.energy(model.q_ref, 0.0)), 4)
        -141.3717
        """
        return self.evaluate(q, P, 0)[0]

    def gradient(self, q: np.ndarray, P: float) -> np.ndarray:
        """Gradient of the total energy in ``q``.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.
        P : float
            Gauge pressure (kPa).

        Returns
        -------
        ndarray, shape (m,)
            ``dE/dq`` (uJ per unit of each unknown).

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal", tip_load=False))
        >>> np.round(model.gradient(model.q_ref, 10.0), 4) + 0.0  # -P dV/dq
        array([-141.3717, -282.7433,    0.    ])
        """
        return self.evaluate(q, P, 1)[1]

    def hessian(self, q: np.ndarray, P: float) -> np.ndarray:
        """Exact Hessian of the total energy in ``q`` (consistent tangent).

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.
        P : float
            Gauge pressure (kPa).

        Returns
        -------
        ndarray, shape (m, m)
            ``d2E/dq2`` (uJ per unit of the unknowns squared), symmetric.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal", tip_load=False))
        >>> bool(np.linalg.eigvalsh(model.hessian(model.q_ref, 0.0)).min() > 0)  # stable
        True
        """
        return self.evaluate(q, P, 2)[2]

    def strain_energy(self, q: np.ndarray) -> float:
        """Elastic energy only: no pressure or tip-load work.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.

        Returns
        -------
        float
            ``sum_g w_g Wbar(F_g)`` (uJ).

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal"))
        >>> round(model.strain_energy(model.q_ref) / model.e_scale, 6)
        1.5
        """
        F = self.kinematics(np.asarray(q, dtype=float))[0]
        return float(self.weights @ self._response(F, None, tangent=False).W)

    def _response(self, F: np.ndarray, n_prev: np.ndarray | None, tangent: bool):
        """The material response at the integration points: one network with the programme's
        ``n0``, or the re-referenced networks of a programmed fibre."""
        if self.networks is None:
            return response(F, self.n0, self.case.material, n_prev=n_prev, tangent=tangent,
                            laminate=self._laminate)
        return networks_response(F, self.networks, self.case.material, n_prev, tangent)

    def ellipticity(self, q: np.ndarray) -> dict[str, float]:
        """The ellipticity columns of state ``q``: the smallest ``q / mu`` of the pointwise
        energy over the wall (``ellipticity_min``), at its inner and outer integration points
        (``ellipticity_inner``, ``ellipticity_outer``) and the fraction of the wall's volume
        where it is negative (``nonelliptic_fraction``); with the relaxed energy also
        ``laminate_fraction`` (:mod:`clce_fem.model.ellipticity`).

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.thickwall import ThickWallModel
        >>> model = ThickWallModel(make_case("longitudinal"))
        >>> model.ellipticity(model.q_ref)["nonelliptic_fraction"]
        0.0
        """
        F = self.kinematics(np.asarray(q, dtype=float))[0]
        res = self._response(F, self._n_prev, tangent=True)
        mu = self.case.material.mu
        curv = res.q if res.q is not None else acoustic_minimum(F, res.C)[0]
        curv = curv / mu
        w = self.weights / self.weights.sum()
        row = {"ellipticity_min": float(curv.min()), "ellipticity_inner": float(curv[0]),
               "ellipticity_outer": float(curv[-1]),
               "nonelliptic_fraction": float(w @ (curv < 0))}
        if res.laminate is not None:
            row["laminate_fraction"] = float(w @ res.laminate.active)
        return row

    def pressure_derivative(self, q: np.ndarray) -> np.ndarray:
        """Derivative of the energy gradient with respect to the pressure.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.

        Returns
        -------
        ndarray, shape (m,)
            ``d(grad E)/dP = -dV/dq`` (mm^3 per unit of each unknown).

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal"))
        >>> np.round(model.pressure_derivative(model.q_ref), 4) + 0.0
        array([-14.1372, -28.2743,   0.    ])
        """
        return -self.volume(np.asarray(q, dtype=float))[1]

    def mean_director_angle_deg(self) -> float:
        """Mean angle of the current directors from the fibre axis (last evaluation).

        Returns
        -------
        float
            Mean over the points and helix samples (deg; 0 axial, 90 hoop); NaN before any
            evaluation.

        Examples
        --------
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("circumferential"))
        >>> _ = model.energy(model.q_ref, 0.0)
        >>> round(model.mean_director_angle_deg(), 1)
        88.1
        """
        n = getattr(self, "directors", None)
        if n is None:
            return float("nan")
        return float(np.degrees(np.arccos(np.clip(np.abs(n[..., 0]), 0, 1))).mean())
