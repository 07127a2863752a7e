"""The paper's membrane balloon: one homogeneous deformation of the whole wall.

Unknowns ``q = (lam, eta, gamma)``: axial stretch, hoop stretch and the shear ``F_theta_z``
(twist) of ``F = [[lam, 0, 0], [gamma, eta, 0], [0, 0, 1/(lam eta)]]`` in the ``(z, theta,
rho)`` basis (``det F = 1``). Total energy (uJ) at gauge pressure ``P`` (kPa)

    E = pi (Rout^2 - Rin^2) L0 Wbar(F) - P pi Rin^2 L0 lam eta^2 - f_tip L0 (lam - 1).

Observables (docs/model.md section 7, level 1): length strain ``lam - 1``, diameter strain
``eta - 1``, tip rotation ``phi = gamma L0 / (eta Rout)``, thickness ratio ``1/(lam eta)`` and
the Bragg wavelength ``lambda_0 t/t0``.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.membrane import MembraneModel
>>> model = MembraneModel(make_case("longitudinal"))
>>> round(model.observables(np.array([0.9, 1.3, 0.0]))["wavelength_nm"], 1)  # 655 nm thinned
559.8
"""

from __future__ import annotations

import math

import numpy as np

from clce_fem.model.params import Case
from clce_fem.reduced.core import IMPERFECTION_RAD, ReducedModel


class MembraneModel(ReducedModel):
    """Membrane balloon model of a case: unknowns ``lam, eta, gamma``.

    Parameters
    ----------
    case : Case
        The fibre (mm), material (kPa), programme and tip load (mN).
    imperfection : float, default :data:`~clce_fem.reduced.core.IMPERFECTION_RAD`
        Bias (rad) of the programmed helix angles.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> model = MembraneModel(make_case("longitudinal"))
    >>> model.names, model.q_ref
    (('lam', 'eta', 'gamma'), array([1., 1., 0.]))
    """

    names = ("lam", "eta", "gamma")
    i_lam = 0
    i_twist = 2

    def __init__(self, case: Case, imperfection: float = IMPERFECTION_RAD):
        super().__init__(case, imperfection)
        g = case.geometry
        self.weights = np.array([self.wall_volume])
        self.q_ref = np.array([1.0, 1.0, 0.0])
        self.q_scale = np.ones(3)
        self.p_scale = case.material.mu * (g.rout**2 - g.rin**2) / g.rin**2
        self._vol_coef = math.pi * g.rin**2 * g.length

    def admissible(self, q: np.ndarray) -> bool:
        """Whether the stretches ``lam, eta`` are positive (and ``q`` finite).

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(lam, eta, gamma)``.

        Returns
        -------
        bool
            True where the kinematics are defined.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> MembraneModel(make_case("longitudinal")).admissible(np.array([1.0, 0.0, 0.0]))
        False
        """
        return bool(np.all(np.isfinite(q)) and q[0] > 1e-3 and q[1] > 1e-3)

    def kinematics(self, q: np.ndarray):
        """The deformation of the single homogeneous point (N = 1) and its derivatives.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(lam, eta, gamma)``.

        Returns
        -------
        tuple
            ``F (1,3,3)`` (``det F = 1``), ``dF/dq (1,3,3,3)``, ``d2F/dq2 (1,3,3,3,3)`` in the
            ``(z, theta, rho)`` basis.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> F, dF, d2F = MembraneModel(make_case("longitudinal")).kinematics([1.25, 1.0, 0.1])
        >>> F[0]
        array([[1.25, 0.  , 0.  ],
               [0.1 , 1.  , 0.  ],
               [0.  , 0.  , 0.8 ]])
        """
        lam, eta, gamma = q
        F = np.zeros((1, 3, 3))
        F[0, 0, 0], F[0, 1, 0], F[0, 1, 1], F[0, 2, 2] = lam, gamma, eta, 1 / (lam * eta)
        dF = np.zeros((1, 3, 3, 3))
        dF[0, 0, 0, 0] = 1.0
        dF[0, 1, 1, 1] = 1.0
        dF[0, 1, 0, 2] = 1.0
        dF[0, 2, 2, 0] = -1 / (lam**2 * eta)
        dF[0, 2, 2, 1] = -1 / (lam * eta**2)
        d2F = np.zeros((1, 3, 3, 3, 3))
        d2F[0, 2, 2, 0, 0] = 2 / (lam**3 * eta)
        d2F[0, 2, 2, 1, 1] = 2 / (lam * eta**3)
        d2F[0, 2, 2, 0, 1] = d2F[0, 2, 2, 1, 0] = 1 / (lam**2 * eta**2)
        return F, dF, d2F

    def volume(self, q: np.ndarray):
        """The enclosed volume ``V = pi Rin^2 L0 lam eta^2`` with gradient and Hessian.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(lam, eta, gamma)``.

        Returns
        -------
        tuple
            ``V`` (mm^3), ``dV/dq (3,)``, ``d2V/dq2 (3, 3)``.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> model = MembraneModel(make_case("longitudinal"))
        >>> round(float(model.volume([1.0, 1.1, 0.0])[0] / model.volume(model.q_ref)[0]), 4)
        1.21
        """
        lam, eta, _ = q
        c = self._vol_coef
        V = c * lam * eta**2
        dV = c * np.array([eta**2, 2 * lam * eta, 0.0])
        d2V = c * np.array([[0.0, 2 * eta, 0.0], [2 * eta, 2 * lam, 0.0], [0.0, 0.0, 0.0]])
        return V, dV, d2V

    def observables(self, q: np.ndarray) -> dict[str, float]:
        """The table columns at state ``q``.

        Parameters
        ----------
        q : ndarray, shape (3,)
            ``(lam, eta, gamma)``.

        Returns
        -------
        dict of str to float
            Strains (-), twist (deg, positive clockwise seen from the cap end), thickness ratio,
            wavelength (nm), the unknowns, the volume ratio and the mean director angle (deg).

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> row = MembraneModel(make_case("longitudinal")).observables(np.array([1.0, 1.0, 0.01]))
        >>> round(row["twist_deg"], 3)  # phi = gamma L0 / (eta Rout), clockwise positive
        -12.133
        """
        lam, eta, gamma = (float(v) for v in q)
        g = self.case.geometry
        self.evaluate(np.asarray(q, dtype=float), 0.0, 0)
        t = 1 / (lam * eta)
        return {
            "length_strain": lam - 1,
            "diameter_strain": eta - 1,
            # positive clockwise seen from the cap end toward the clamp (= -rotation about +z)
            "twist_deg": -math.degrees(gamma * g.length / (eta * g.rout)),
            "thickness_ratio": t,
            "wavelength_nm": self.case.wavelength0 * t,
            "lam": lam, "eta": eta, "gamma": gamma,
            "volume_ratio": lam * eta**2,
            "director_angle_deg": self.mean_director_angle_deg(),
            **self.ellipticity(q),
        }
