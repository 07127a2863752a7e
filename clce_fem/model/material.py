"""The material response: the helix-averaged non-ideal neo-classical energy, its stress and
consistent tangent, and their isochoric pull-back for mixed forms.

:func:`response` gives, at deformation gradients ``F``, the helix average
``Wbar(F) = mean_k min_n w(F, n; n0_k)`` of the sample energy ``w`` (model 1 or 2,
:mod:`clce_fem.model.energy`, which also minimises the directors), the stress ``dWbar/dF`` at
the minimising directors and the consistent tangent with their relaxation
(:mod:`clce_fem.model.tangent`); a Gent energy goes to :mod:`clce_fem.model.gent`.
:func:`isochoric_response` is the same on ``J^(-1/3) F``, pulled back to ``F``. Both use the
compiled kernel (:mod:`clce_fem.model.ckernel`) when it is available, else the NumPy kernels.

All kernels work on arrays of deformation gradients ``F (N, 3, 3)`` in any orthonormal basis (the
director arrays must use the same one). Units: moduli kPa, so energies are kPa
(= mN mm / mm^3) and stresses kPa. The UFL version of the sample energy for forms is
:func:`clce_fem.model.energy.ufl_sample_energy`.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.material import response
>>> from clce_fem.model.params import Material
>>> res = response(np.eye(3)[None], np.array([[1.0, 0.0, 0.0]]), Material(mu=350.0))
>>> round(float(res.W[0]), 6)  # 3 mu/2 in the reference state
525.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clce_fem.model import ckernel
from clce_fem.model.case import Material
from clce_fem.model.energy import _directors
from clce_fem.model.gent import gent_response
from clce_fem.model.laminate import Laminate, relaxed_response
from clce_fem.model.tangent import _block

_CHUNK = 2048  # points per block of the fused kernel (keeps its temporaries in cache)


@dataclass
class Response:
    """The material response at ``N`` points (what :func:`response` returns).

    Parameters
    ----------
    W : ndarray, shape (N,)
        Helix-averaged energy density (kPa).
    P : ndarray, shape (N, 3, 3)
        First Piola stress (kPa).
    C : ndarray, shape (N, 3, 3, 3, 3), or None
        Consistent tangent ``dP/dF`` (kPa); ``None`` if not asked for.
    n : ndarray, shape (N, Ns, 3)
        The minimising current directors.
    laminate : Laminate, optional
        With ``relaxation = "laminate"``: the laminates at the points
        (:class:`clce_fem.model.laminate.Laminate`).
    q : ndarray, shape (N,), optional
        With ``relaxation = "laminate"``: the pointwise energy's minimum isochoric rank-one
        curvature (kPa, :mod:`clce_fem.model.ellipticity`).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.material import Response
    >>> res = Response(W=np.zeros(2), P=np.zeros((2, 3, 3)), C=None, n=np.zeros((2, 8, 3)))
    >>> res.n.shape
    (2, 8, 3)
    """

    W: np.ndarray
    P: np.ndarray | None
    C: np.ndarray | None
    n: np.ndarray
    laminate: Laminate | None = None
    q: np.ndarray | None = None


def response(F: np.ndarray, n0: np.ndarray, mat: Material, n_prev: np.ndarray | None = None,
             tangent: bool = True, relax: bool = True,
             directors: np.ndarray | None = None, laminate: Laminate | None = None
             ) -> Response:
    """Helix-averaged energy, stress and tangent at deformation gradients ``F``.

    All samples are processed at once, in blocks of points, with the tangent assembled as
    ``delta (x) S + N (x) delta + sum_rows w A A^T`` (rank-one rows in ``(N, 9, 9)`` layout).
    A Gent ``mat.energy`` is evaluated by :func:`clce_fem.model.gent.gent_response`; with
    ``mat.relaxation = "laminate"`` the energy is relaxed by laminates
    (:func:`clce_fem.model.laminate.relaxed_response`).

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    n0 : ndarray, shape (N, Ns, 3) or (Ns, 3)
        Programmed directors (``(Ns, 3)``: shared by all points).
    mat : Material
        The elastomer (kPa).
    n_prev : ndarray, shape like ``n0``, optional
        Previous directors (model 2 starts from them; model 1 aligns signs).
    tangent : bool, default True
        Compute ``C``.
    relax : bool, default True
        False: the frozen-director Jacobian instead of the consistent one.
    directors : ndarray, shape (N, Ns, 3), optional
        The minimising directors at this very ``F``, if known (the solver's Jacobian at the
        state of its last residual): the local minimisation is skipped.
    laminate : Laminate, optional
        With ``mat.relaxation = "laminate"``: the laminates to start from (the last ones at
        these points); ``None``: searched afresh.

    Returns
    -------
    Response
        ``W`` (kPa), ``P`` (kPa), ``C`` (kPa or None) and the directors ``n``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.material import response
    >>> from clce_fem.model.params import Material
    >>> F = np.array([[[1.1, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1 / 1.1]]])
    >>> res = response(np.repeat(F, 4, axis=0), np.array([[1.0, 0.0, 0.0]]), Material(mu=350.0))
    >>> res.W.shape, res.C.shape, round(float(res.W[0]), 3)
    ((4,), (4, 3, 3, 3, 3), 536.54)
    """
    if mat.relaxation == "laminate":
        rr, lam = relaxed_response(response, F, n0, mat, laminate, n_prev, tangent,
                                   compiled=_compiled_laminate(mat))
        return Response(rr.W, rr.P, rr.C, rr.n, lam, rr.q)
    if mat.energy != "neoclassical":
        return Response(*gent_response(F, n0, mat, n_prev, tangent, relax, response))
    F = np.asarray(F, dtype=float)
    N = F.shape[0]
    n0 = np.broadcast_to(n0, (N,) + np.shape(n0)[-2:]) if np.ndim(n0) == 2 else np.asarray(n0)
    if ckernel.available():
        return _compiled(F, n0, mat, n_prev, tangent, relax, directors)
    v = n0 @ F.transpose(0, 2, 1)  # F n0
    n_all = _directors(F, n0, v, mat, n_prev) if directors is None else directors
    W, P = np.empty(N), np.empty((N, 3, 3))
    C = np.empty((N, 9, 9)) if tangent else None
    for s in range(0, N, _CHUNK):
        sl = slice(s, s + _CHUNK)
        Wb, Pb, Cb = _block(F[sl], n0[sl], n_all[sl], v[sl], mat, tangent, relax)
        W[sl], P[sl] = Wb, Pb
        if tangent:
            C[sl] = Cb
    return Response(W, P, None if C is None else C.reshape(N, 3, 3, 3, 3), n_all)


def _pullback(F: np.ndarray, Pb: np.ndarray, Cb: np.ndarray | None):
    """Chain rule from ``Fb = J^(-1/3) F`` to ``F`` for a block: ``(P (N,3,3), C (N,9,9))``."""
    J = np.linalg.det(F)
    j3 = J ** (-1 / 3)
    FiT = np.linalg.inv(F).transpose(0, 2, 1)
    PbF = np.einsum("nij,nij->n", Pb, F)
    A = Pb - (PbF / 3)[:, None, None] * FiT
    P = j3[:, None, None] * A
    if Cb is None:
        return P, None
    N = len(F)
    f, fit = F.reshape(N, 9), FiT.reshape(N, 9)
    Cb = Cb.reshape(N, 9, 9)
    a = np.einsum("nij,nj->ni", Cb, f)
    b = np.einsum("nj,nji->ni", f, Cb)
    s = np.einsum("ni,ni->n", a, f)
    j2 = (j3**2)[:, None]
    x = -(j2 / 3) * a + (j2 * s[:, None] / 9) * fit - (j3[:, None] / 3) * A.reshape(N, 9)
    y = -(j2 / 3) * b - (j3[:, None] / 3) * Pb.reshape(N, 9)
    C = j2[:, :, None] * Cb + x[:, :, None] * fit[:, None, :] + fit[:, :, None] * y[:, None, :]
    T = FiT[:, :, None, None, :] * FiT.transpose(0, 2, 1)[:, None, :, :, None]  # FiT_iL FiT_kJ
    C += (j3 * PbF / 3)[:, None, None] * T.reshape(N, 9, 9)
    return P, C


def isochoric_response(F: np.ndarray, n0: np.ndarray, mat: Material,
                       n_prev: np.ndarray | None = None, tangent: bool = True,
                       relax: bool = True, directors: np.ndarray | None = None,
                       into: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None,
                       laminate: Laminate | None = None, onset: bool = True) -> Response:
    """:func:`response` on the isochoric part ``Fb = J^(-1/3) F``, pulled back to ``F``.

    The stress and tangent follow by the chain rule (for near-incompressible mixed forms).

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients, ``det F > 0`` (else ``FloatingPointError``).
    n0, mat, n_prev, tangent, relax, directors
        As in :func:`response`.
    into : tuple (P_all, C_all, rows), optional
        Add the stress and tangent of point ``k`` to row ``rows[k]`` of the C-contiguous
        ``P_all (M,3,3)``, ``C_all (M,3,3,3,3)`` (the solver's quadrature arrays) instead of
        returning them.
    laminate : Laminate, optional
        With ``mat.relaxation = "laminate"``: the points' last converged laminates, from which
        the local solver starts (``None``: searched afresh). With ``directors`` given they are
        this very state's, and no new laminate is looked for.
    onset : bool, default True
        Look for new laminates where there is none (False: only the existing ones are
        solved again).

    Returns
    -------
    Response
        As :func:`response`; ``P`` and ``C`` are ``None`` with ``into``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.material import isochoric_response
    >>> from clce_fem.model.params import Material
    >>> F = np.array([[[1.1, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1 / 1.1]]])
    >>> res = isochoric_response(2 * F, np.array([[1.0, 0.0, 0.0]]), Material(mu=350.0))
    >>> round(float(res.W[0]), 3)  # that of F itself: det F = 1
    536.54
    >>> abs(float(np.sum(res.P * 2 * F))) < 1e-9  # P : F = 0: no volumetric stress
    True
    """
    F = np.asarray(F, dtype=float)
    J = np.linalg.det(F)
    if np.any(J <= 0):
        raise FloatingPointError(f"inverted element: det F = {J.min():.3g} <= 0")
    N = len(F)
    if mat.relaxation == "laminate":
        rr, lam = relaxed_response(response, (J ** (-1 / 3))[:, None, None] * F, n0, mat,
                                   laminate, n_prev, tangent, diagnose=False,
                                   compiled=_compiled_laminate(mat),
                                   onset=onset and directors is None)
        res = Response(rr.W, rr.P, None if rr.C is None else rr.C.reshape(N, 9, 9), rr.n, lam,
                       rr.q)
    elif mat.energy == "neoclassical" and ckernel.available():
        n0 = np.broadcast_to(n0, (N,) + np.shape(n0)[-2:]) if np.ndim(n0) == 2 else n0
        return _compiled(F, n0, mat, n_prev, tangent, relax, directors, J=J, into=into)
    else:
        res = response((J ** (-1 / 3))[:, None, None] * F, n0, mat, n_prev, tangent, relax,
                       directors)
    P = np.empty((N, 3, 3))
    C = np.empty((N, 9, 9)) if tangent else None
    for s in range(0, N, _CHUNK):
        sl = slice(s, s + _CHUNK)
        Pk, Ck = _pullback(F[sl], res.P[sl], None if C is None else res.C[sl])
        P[sl] = Pk
        if tangent:
            C[sl] = Ck
    C = None if C is None else C.reshape(N, 3, 3, 3, 3)
    if into is None:
        return Response(res.W, P, C, res.n, res.laminate, res.q)
    into[0][into[2]] += P
    if tangent:
        into[1][into[2]] += C
    return Response(res.W, None, None, res.n, res.laminate, res.q)


def _compiled_laminate(mat: Material) -> bool:
    """Whether the relaxed energy's local problems of ``mat`` are solved in C (``laminate.c``
    knows the neo-classical energy with model 1's directors)."""
    return (mat.energy == "neoclassical" and (mat.model == 1 or mat.mu2 == 0)
            and ckernel.available())


def _compiled(F: np.ndarray, n0: np.ndarray, mat: Material, n_prev: np.ndarray | None,
              tangent: bool, relax: bool, directors: np.ndarray | None,
              J: np.ndarray | None = None, into=None) -> Response:
    """:func:`response` (``J`` None) or :func:`isochoric_response` (``J = det F``: on
    ``J^(-1/3) F``) by the compiled kernel (:mod:`clce_fem.model.ckernel`). The isochoric ``F`` is
    formed here only when the directors must be minimised (not for Newton's Jacobian, whose
    directors are known)."""
    if directors is None:
        Fb = F if J is None else (J ** (-1 / 3))[:, None, None] * F
        directors = _directors(Fb, n0, None, mat, n_prev)
    W, P, C = ckernel.response(F, n0, directors, mat.mu, mat.r, mat.alpha, mat.mu2,
                               mat.model == 2 and mat.mu2 > 0, tangent, relax, J is not None,
                               into)
    return Response(W, P, None if C is None else C.reshape(-1, 3, 3, 3, 3), directors)
