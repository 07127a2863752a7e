"""The mixed form's volumetric terms at the quadrature points: ``J``, the cofactor, the
multiplier's stress and tangent (with the optional penalty). Units: kPa.

Examples
--------
>>> import numpy as np
>>> from clce_fem.fem.volumetric import volumetric
>>> J, cof, S, C = volumetric(np.eye(3)[None], np.array([2.0]), None, tangent=False)
>>> float(J[0]), S[0].diagonal().tolist(), C
(1.0, [2.0, 2.0, 2.0], None)
"""

from __future__ import annotations

import numpy as np

from clce_fem.model import ckernel


def volumetric(F: np.ndarray, p: np.ndarray, kappa: np.ndarray | None, tangent: bool):
    """The mixed form's volumetric terms at the quadrature points.

    The compiled kernel when available (:func:`clce_fem.model.ckernel.volumetric`), else
    NumPy.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients, all ``det F > 0``.
    p : ndarray, shape (N,)
        The multiplier plus the penalty's ``kappa (J - 1)`` (kPa).
    kappa : ndarray of shape (N,) or None
        The volumetric penalty (kPa); ``None``: no penalty.
    tangent : bool
        Whether to compute ``C``.

    Returns
    -------
    J : ndarray, shape (N,)
    cof : ndarray, shape (N, 3, 3)
        ``J F^-T``.
    S : ndarray, shape (N, 3, 3)
        The stress ``p cof`` (kPa).
    C : ndarray of shape (N, 3, 3, 3, 3) or None
        ``p d2J/dF2 + kappa cof (x) cof`` (kPa), i.e.
        ``C_iJkL = p J (FiT_iJ FiT_kL - FiT_iL FiT_kJ) + ...``; ``None`` without ``tangent``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.fem.volumetric import volumetric
    >>> F = np.diag([2.0, 1.0, 0.5])[None]  # isochoric: J = 1
    >>> J, cof, S, C = volumetric(F, np.array([3.0]), None, tangent=True)
    >>> float(J[0]), cof[0].diagonal().tolist(), S[0].diagonal().tolist(), C.shape
    (1.0, [0.5, 1.0, 2.0], [1.5, 3.0, 6.0], (1, 3, 3, 3, 3))
    """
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
