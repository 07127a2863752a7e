"""Semi-inverse thick-wall model: exact incompressible inflation, extension and torsion of an
infinitely long tube (physics.md section 5, level 2).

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
the outer layers (physics.md section 6), so ``wavelength_nm = lambda_0 * Rout/(lam r(Rout))``
(outer-surface radial stretch, column ``outer_radial_stretch``); ``wavelength_mean_nm`` uses the
mean thickness ratio instead.
"""

from __future__ import annotations

import math

import numpy as np

from clce_fem.model.params import Case
from clce_fem.reduced.core import IMPERFECTION_RAD, ReducedModel

#: Default number of Gauss-Legendre points through the wall (convergence: tests/validation).
N_QUAD: int = 8


class ThickWallModel(ReducedModel):
    """Thick-wall semi-inverse model of a :class:`~clce_fem.model.params.Case` (unknowns a, lam,
    tau).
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
        """Positive inner radius and axial stretch."""
        return bool(np.all(np.isfinite(q)) and q[0] > 1e-3 * self.q_ref[0] and q[1] > 1e-3)

    def radius(self, q: np.ndarray, R: np.ndarray | float) -> np.ndarray:
        """Deformed radius ``r(R)`` (mm) of the reference radius ``R`` (mm)."""
        a, lam, _ = q
        rin = self.case.geometry.rin
        return np.sqrt(a**2 + (np.asarray(R) ** 2 - rin**2) / lam)

    def deformation(self, q: np.ndarray, R: np.ndarray) -> np.ndarray:
        """``F (N,3,3)`` of state ``q`` at reference radii ``R (N,)`` (mm), (z, theta, rho)."""
        a, lam, tau = q
        R = np.asarray(R, dtype=float)
        r = self.radius(q, R)
        F = np.zeros((R.size, 3, 3))
        F[:, 0, 0], F[:, 1, 0], F[:, 1, 1], F[:, 2, 2] = lam, r * tau, r / R, R / (lam * r)
        return F

    def kinematics(self, q: np.ndarray):
        """``F (N,3,3)``, ``dF/dq``, ``d2F/dq2`` at the ``N = n_quad`` wall points."""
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
        """``V = pi a^2 lam L0`` (mm^3) with gradient and Hessian."""
        a, lam, _ = q
        c = self._vol_coef
        V = c * a**2 * lam
        dV = c * np.array([2 * a * lam, a**2, 0.0])
        d2V = c * np.array([[2 * lam, 2 * a, 0.0], [2 * a, 0.0, 0.0], [0.0, 0.0, 0.0]])
        return V, dV, d2V

    def observables(self, q: np.ndarray) -> dict[str, float]:
        """Table columns at ``q`` (strains, twist deg, mean thickness ratio, wavelength nm from
        the outer-surface radial stretch) plus extras."""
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
        }


def equilibrium(case: Case, pressure: float, n_quad: int = N_QUAD) -> dict[str, float]:
    """Pressure-controlled thick-wall state at ``pressure`` (kPa): the fibre is inflated from 0
    in steps of at most ``case.loading.dp`` (so any snap on the way is taken as in the
    experiment) and the observables of the final state are returned (plus ``stable``)."""
    from clce_fem.reduced.paths import pressure_sweep

    model = ThickWallModel(case, n_quad=n_quad)
    n = max(1, math.ceil(abs(pressure) / case.loading.dp - 1e-9))
    sweep = pressure_sweep(model, list(np.linspace(0.0, pressure, n + 1)))
    return dict(sweep.rows[-1])
