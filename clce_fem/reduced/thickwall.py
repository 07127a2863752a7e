"""Semi-inverse thick-wall model: exact incompressible inflation, extension and torsion of an
infinitely long tube (docs/model.md section 7, level 2).

A reference point at radius ``R`` (``Rin <= R <= Rout``), angle ``Theta`` and height ``Z`` goes
to ``r(R)^2 = a^2 + (R^2 - Rin^2)/lam``, ``theta = Theta + tau Z``, ``z = lam Z``. In the
``(z, theta, rho)`` basis

    F(R) = [[lam, 0, 0], [r tau, r/R, 0], [0, 0, R/(lam r)]],   det F = 1 exactly,

and the total energy (uJ) at gauge pressure ``P`` (kPa) with the tip dead load ``f`` (mN) is

    E(a, lam, tau) = L0 int_Rin^Rout Wbar(F(R)) 2 pi R dR - P pi a^2 lam L0 - f L0 (lam - 1),

integrated by Gauss-Legendre quadrature through the wall (``n_quad`` points). Unknowns
``q = (a, lam, tau)``: deformed inner radius (mm), axial stretch, twist density (rad/mm).

Observables: diameter strain of the *outer* surface ``r(Rout)/Rout - 1``; tip rotation
``tau L0``; ``thickness_ratio`` the mean ``(r(Rout) - a)/(Rout - Rin)``; the colour comes from
the outer layers (docs/model.md section 10), so ``wavelength_nm = lambda_0 * Rout/(lam r(Rout))``
(outer-surface radial stretch, column ``outer_radial_stretch``); ``wavelength_mean_nm`` uses the
mean thickness ratio instead.

Examples
--------
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.thickwall import equilibrium
>>> state = equilibrium(make_case("twisted"), 20.0)
>>> round(state["twist_deg"], 1), state["stable"]  # the right-handed fibre untwists
(-62.4, True)
"""

from __future__ import annotations

import math

import numpy as np

from clce_fem.model.params import Case
from clce_fem.reduced.core import IMPERFECTION_RAD, ReducedModel

#: Default number of Gauss-Legendre points through the wall (converged: tests/test_thickwall.py).
N_QUAD: int = 8


class ThickWallModel(ReducedModel):
    """Thick-wall semi-inverse model of a case: unknowns ``a, lam, tau``.

    Parameters
    ----------
    case : Case
        The fibre (mm), material (kPa), programme and tip load (mN).
    n_quad : int, default :data:`N_QUAD`
        Gauss-Legendre points through the wall.
    imperfection : float, default :data:`~clce_fem.reduced.core.IMPERFECTION_RAD`
        Bias (rad) of the programmed helix angles.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.thickwall import ThickWallModel
    >>> model = ThickWallModel(make_case("twisted"))
    >>> model.R.shape, round(float(model.weights.sum() / model.wall_volume), 10)
    ((8,), 1.0)
    """

    names = ("a", "lam", "tau")
    i_lam = 1
    i_twist = 2

    def __init__(self, case: Case, n_quad: int = N_QUAD, imperfection: float = IMPERFECTION_RAD):
        super().__init__(case, imperfection)
        g = case.geometry
        x, w = np.polynomial.legendre.leggauss(int(n_quad))
        h = g.rout - g.rin
        self.R = g.rin + 0.5 * h * (x + 1)
        self.weights = g.length * 2 * math.pi * self.R * 0.5 * h * w
        self.q_ref = np.array([g.rin, 1.0, 0.0])
        self.q_scale = np.array([g.rin, 1.0, 1.0 / g.rout])
        self.p_scale = case.material.mu * (g.rout**2 - g.rin**2) / g.rin**2
        self._vol_coef = math.pi * g.length

    def admissible(self, q: np.ndarray) -> bool:
        """Whether the inner radius and the axial stretch are positive (and ``q`` finite).

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(a, lam, tau)``.

        Returns
        -------
        bool
            True where the kinematics are defined.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.thickwall import ThickWallModel
        >>> ThickWallModel(make_case("twisted")).admissible(np.array([0.5, -1.0, 0.0]))
        False
        """
        return bool(np.all(np.isfinite(q)) and q[0] > 1e-3 * self.q_ref[0] and q[1] > 1e-3)

    def radius(self, q: np.ndarray, R: np.ndarray | float) -> np.ndarray:
        """Deformed radius ``r(R) = sqrt(a^2 + (R^2 - Rin^2)/lam)``.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(a, lam, tau)``.
        R : float or ndarray
            Reference radii (mm).

        Returns
        -------
        ndarray
            ``r`` (mm), the shape of ``R``.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.thickwall import ThickWallModel
        >>> model = ThickWallModel(make_case("twisted"))
        >>> np.round(model.radius(np.array([0.6, 1.0, 0.0]), np.array([0.5, 0.85])), 4)
        array([0.6   , 0.9124])
        """
        a, lam, _ = q
        rin = self.case.geometry.rin
        return np.sqrt(a**2 + (np.asarray(R) ** 2 - rin**2) / lam)

    def deformation(self, q: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Deformation gradients of state ``q`` at reference radii ``R``.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(a, lam, tau)`` (mm, -, rad/mm).
        R : ndarray, shape (N,)
            Reference radii (mm).

        Returns
        -------
        ndarray, shape (N, 3, 3)
            ``F`` in the ``(z, theta, rho)`` basis, ``det F = 1``.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.thickwall import ThickWallModel
        >>> model = ThickWallModel(make_case("twisted"))
        >>> F = model.deformation(np.array([0.6, 1.0, 0.1]), np.array([0.85]))
        >>> np.round(F[0], 4), round(float(np.linalg.det(F[0])), 12)
        (array([[1.    , 0.    , 0.    ],
               [0.0912, 1.0734, 0.    ],
               [0.    , 0.    , 0.9316]]), 1.0)
        """
        a, lam, tau = q
        R = np.asarray(R, dtype=float)
        r = self.radius(q, R)
        F = np.zeros((R.size, 3, 3))
        F[:, 0, 0], F[:, 1, 0], F[:, 1, 1], F[:, 2, 2] = lam, r * tau, r / R, R / (lam * r)
        return F

    def kinematics(self, q: np.ndarray):
        """Deformation gradients at the ``N = n_quad`` wall points, with their derivatives.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(a, lam, tau)``.

        Returns
        -------
        tuple
            ``F (N,3,3)``, ``dF/dq (N,3,3,3)``, ``d2F/dq2 (N,3,3,3,3)``.

        Examples
        --------
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.thickwall import ThickWallModel
        >>> model = ThickWallModel(make_case("twisted"))
        >>> [a.shape for a in model.kinematics(model.q_ref)]
        [(8, 3, 3), (8, 3, 3, 3), (8, 3, 3, 3, 3)]
        """
        a, lam, tau = q
        R = self.R
        N = R.size
        rin = self.case.geometry.rin
        D = R**2 - rin**2
        r = np.sqrt(a**2 + D / lam)
        F = self.deformation(q, R)
        # derivatives in the intermediate variables y = (r, lam, tau)
        dFy = np.zeros((N, 3, 3, 3))
        dFy[:, 0, 0, 1] = 1.0
        dFy[:, 1, 0, 0], dFy[:, 1, 0, 2] = tau, r
        dFy[:, 1, 1, 0] = 1 / R
        dFy[:, 2, 2, 0], dFy[:, 2, 2, 1] = -R / (lam * r**2), -R / (lam**2 * r)
        d2Fy = np.zeros((N, 3, 3, 3, 3))
        d2Fy[:, 1, 0, 0, 2] = d2Fy[:, 1, 0, 2, 0] = 1.0
        d2Fy[:, 2, 2, 0, 0] = 2 * R / (lam * r**3)
        d2Fy[:, 2, 2, 1, 1] = 2 * R / (lam**3 * r)
        d2Fy[:, 2, 2, 0, 1] = d2Fy[:, 2, 2, 1, 0] = R / (lam**2 * r**2)
        # y(q): r depends on (a, lam) through s = r^2
        ds = np.stack([np.full(N, 2 * a), -D / lam**2, np.zeros(N)], axis=1)
        d2s = np.zeros((N, 3, 3))
        d2s[:, 0, 0] = 2.0
        d2s[:, 1, 1] = 2 * D / lam**3
        J = np.zeros((N, 3, 3))
        J[:, 0, :] = ds / (2 * r[:, None])
        J[:, 1, 1] = J[:, 2, 2] = 1.0
        Y2 = np.zeros((N, 3, 3, 3))
        Y2[:, 0] = (d2s / (2 * r[:, None, None])
                    - np.einsum("na,nb->nab", ds, ds) / (4 * r[:, None, None] ** 3))
        dF = np.einsum("nijy,nya->nija", dFy, J)
        d2F = (np.einsum("nijyz,nya,nzb->nijab", d2Fy, J, J)
               + np.einsum("nijy,nyab->nijab", dFy, Y2))
        return F, dF, d2F

    def volume(self, q: np.ndarray):
        """The enclosed volume ``V = pi a^2 lam L0`` with gradient and Hessian.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(a, lam, tau)``.

        Returns
        -------
        tuple
            ``V`` (mm^3), ``dV/dq (3,)``, ``d2V/dq2 (3, 3)``.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.thickwall import ThickWallModel
        >>> model = ThickWallModel(make_case("twisted"))
        >>> round(float(model.volume([0.6, 1.0, 0.0])[0] / model.volume(model.q_ref)[0]), 4)
        1.44
        """
        a, lam, _ = q
        c = self._vol_coef
        V = c * a**2 * lam
        dV = c * np.array([2 * a * lam, a**2, 0.0])
        d2V = c * np.array([[2 * lam, 2 * a, 0.0], [2 * a, 0.0, 0.0], [0.0, 0.0, 0.0]])
        return V, dV, d2V

    def observables(self, q: np.ndarray) -> dict[str, float]:
        """The table columns at state ``q``.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(a, lam, tau)``.

        Returns
        -------
        dict of str to float
            Strains (outer diameter), twist (deg, clockwise seen from the cap end), mean
            thickness ratio, wavelength (nm, from the outer-surface radial stretch), extras.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.thickwall import ThickWallModel
        >>> row = ThickWallModel(make_case("twisted")).observables(np.array([0.6, 0.9, 0.1]))
        >>> round(row["diameter_strain"], 4), round(row["twist_deg"], 2)
        (0.1068, -85.94)
        """
        a, lam, tau = (float(v) for v in q)
        g = self.case.geometry
        r_out = float(self.radius(q, g.rout))
        self.evaluate(np.asarray(q, dtype=float), 0.0, 0)
        t_mean = (r_out - a) / (g.rout - g.rin)
        s_out = g.rout / (lam * r_out)
        return {
            "length_strain": lam - 1,
            "diameter_strain": r_out / g.rout - 1,
            # positive clockwise seen from the cap end toward the clamp (= -rotation about +z)
            "twist_deg": -math.degrees(tau * g.length),
            "thickness_ratio": t_mean,
            "wavelength_nm": self.case.wavelength0 * s_out,
            "outer_radial_stretch": s_out,
            "wavelength_mean_nm": self.case.wavelength0 * t_mean,
            "inner_diameter_strain": a / g.rin - 1,
            "a": a, "lam": lam, "tau": tau,
            "volume_ratio": a**2 * lam / g.rin**2,
            "director_angle_deg": self.mean_director_angle_deg(),
            **self.ellipticity(q),
        }


def equilibrium(case: Case, pressure: float, n_quad: int = N_QUAD) -> dict[str, float]:
    """Pressure-controlled thick-wall state at one pressure.

    The fibre is inflated from 0 in steps of at most ``case.loading.dp``, so any snap on the
    way is taken as in the experiment.

    Parameters
    ----------
    case : Case
        The fibre, material, programme and loading.
    pressure : float
        Gauge pressure (kPa).
    n_quad : int, default :data:`N_QUAD`
        Gauss-Legendre points through the wall.

    Returns
    -------
    dict
        The observables of the final state (:meth:`ThickWallModel.observables`) with
        ``pressure_kPa``, ``stable`` and ``min_eig``.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.thickwall import equilibrium
    >>> state = equilibrium(make_case("circumferential"), 30.0)
    >>> round(state["diameter_strain"], 4), round(state["wavelength_nm"], 1)
    (0.0754, 563.6)
    """
    from clce_fem.reduced.paths import pressure_sweep

    model = ThickWallModel(case, n_quad=n_quad)
    n = max(1, math.ceil(abs(pressure) / case.loading.dp - 1e-9))
    sweep = pressure_sweep(model, list(np.linspace(0.0, pressure, n + 1)))
    return dict(sweep.rows[-1])
