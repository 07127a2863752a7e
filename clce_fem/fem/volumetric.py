"""The mixed form's volumetric terms at the quadrature points: ``J``, the cofactor, the
multiplier's stress and tangent (with the optional penalty). Units: kPa."""

from __future__ import annotations

import numpy as np

from clce_fem.model import ckernel


def volumetric(F: np.ndarray, p: np.ndarray, kappa: np.ndarray | None, tangent: bool):
    """The mixed form's volumetric terms at ``F (N,3,3)`` (all ``det F > 0``) with ``p (N,)``
    the multiplier plus the penalty's ``kappa (J - 1)`` (kPa): ``J``, ``cof = J F^-T``, the
    stress ``S = p cof`` and, with ``tangent``, ``C = p d2J/dF2 + kappa cof (x) cof`` (kPa;
    ``kappa`` None: no penalty), i.e. ``C_iJkL = p J (FiT_iJ FiT_kL - FiT_iL FiT_kJ) + ...``.
    The compiled kernel when available (:func:`clce_fem.model.ckernel.volumetric`)."""
    if ckernel.available():
        out = ckernel.volumetric(F, p, kappa, tangent)
        if out is not None:
            return out
    J = np.linalg.det(F)
    FiT = np.linalg.inv(F).transpose(0, 2, 1)
    cof = J[:, None, None] * FiT
    S = p[:, None, None] * cof
    C = None
    if tangent:
        C = (p * J)[:, None, None, None, None] * (
            FiT[:, :, :, None, None] * FiT[:, None, None, :, :]
            - FiT[:, :, None, None, :] * FiT.transpose(0, 2, 1)[:, None, :, :, None])
        if kappa is not None:
            C += kappa[:, None, None, None, None] * (cof[:, :, :, None, None]
                                                     * cof[:, None, None, :, :])
    return J, cof, S, C
