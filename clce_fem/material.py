"""Constitutive model: the helix-averaged non-ideal neo-classical energy and its derivatives.

For one helix sample with programmed director ``n0`` and current director ``n`` (|n| = 1)

    w(F, n) = mu/2 [ Tr(F^T l(n)^-1 F l(n0)) + alpha n.F (I - n0 n0) F^T n ]            (model 1)
            + mu2/2 ( Tr(l0^1/2 F^T l(n)^-1 F l0^1/2 n0 n0) - 1 )^2                   (model 2)

    l(n) = r^(-1/3) (I + (r - 1) n n).

With ``A = F l0 F^T``, ``G = alpha (I - n0 n0) - c l0``, ``c = r^(1/3) (1 - 1/r)`` and
``u = F^T n`` the model-1 part is ``mu/2 [r^(1/3) tr A + u.G u]``, i.e. ``n.M n`` with
``M = F G F^T``: the minimising director is the smallest eigenvector of ``M`` (closed form). With
``v = F n0`` the model-2 term's bracket is ``g = r |v|^2 - (r - 1)(n.v)^2 - 1``.

The helix average is ``Wbar(F) = mean_k min_n w(F, n; n0_k)``. Since each ``n_k`` minimises,
the stress is ``dw/dF`` at frozen directors (envelope theorem). The consistent tangent adds, per
sample, the director-relaxation term ``- w_Fn H^-1 w_nF`` with ``H`` the Riemannian Hessian of
``w`` in ``n`` on the sphere; for model 1 this is ``-mu sum_k (n_k.dM n)^2/(lam_k - lam_1)``.

All kernels are plain NumPy on arrays of deformation gradients ``F (N, 3, 3)`` in any orthonormal
basis (the director arrays must use the same one). Units: moduli kPa, so energies are kPa
(= mJ/mm^3... i.e. mN mm / mm^3) and stresses kPa. The UFL version for forms is
:func:`ufl_sample_energy`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .director import SphereObjective, minimise_on_sphere, smallest_eigenpair, tangent_basis
from .params import Material

I3 = np.eye(3)


@dataclass
class Response:
    """Helix-averaged energy ``W (N,)`` (kPa), first Piola stress ``P (N,3,3)`` (kPa), consistent
    tangent ``C (N,3,3,3,3)`` (kPa, ``None`` if not asked) and directors ``n (N,Ns,3)``."""

    W: np.ndarray
    P: np.ndarray
    C: np.ndarray | None
    n: np.ndarray


def _sample_matrices(F: np.ndarray, n0: np.ndarray, mat: Material):
    r = mat.r
    c = r ** (1 / 3) * (1 - 1 / r)
    nn0 = np.einsum("ni,nj->nij", n0, n0)
    l0 = r ** (-1 / 3) * (I3 + (r - 1) * nn0)
    G = mat.alpha * (I3 - nn0) - c * l0
    return l0, G


def model1_matrix(F: np.ndarray, n0: np.ndarray, mat: Material) -> np.ndarray:
    """``M = F G F^T`` (N,3,3): model 1's ``w = mu/2 [r^(1/3) tr(F l0 F^T) + n.M n]``."""
    _, G = _sample_matrices(F, n0, mat)
    return np.einsum("nij,njk,nlk->nil", F, G, F)


def sample_terms(F: np.ndarray, n0: np.ndarray, n: np.ndarray, mat: Material
                 ) -> dict[str, np.ndarray]:
    """Energy ``w (N,)`` (kPa) and stress ``w_F (N,3,3)`` (kPa) of one helix sample at frozen
    director; ``F (N,3,3)``, ``n0, n (N,3)``. The tangent is :func:`sample_tangent`."""
    mu, r = mat.mu, mat.r
    l0, G = _sample_matrices(F, n0, mat)
    r3 = r ** (1 / 3)
    Fl0 = F @ l0
    u = np.einsum("nji,nj->ni", F, n)
    Gu = np.einsum("nij,nj->ni", G, u)
    w = 0.5 * mu * (r3 * np.einsum("nij,nij->n", Fl0, F) + np.einsum("ni,ni->n", u, Gu))
    w_F = mu * (r3 * Fl0 + n[:, :, None] * Gu[:, None, :])
    if mat.model == 2 and mat.mu2 > 0:
        v = np.einsum("nij,nj->ni", F, n0)
        nv = np.einsum("ni,ni->n", n, v)
        g = r * np.einsum("ni,ni->n", v, v) - (r - 1) * nv**2 - 1
        g_F = 2 * (r * v - (r - 1) * nv[:, None] * n)[:, :, None] * n0[:, None, :]
        w = w + 0.5 * mat.mu2 * g**2
        w_F = w_F + mat.mu2 * g[:, None, None] * g_F
    return {"w": w, "w_F": w_F}


class _Model2Objective(SphereObjective):
    """``f(n) = mu/2 n.M n + mu2/2 g(n)^2`` with ``g = r|v|^2 - 1 - (r-1)(n.v)^2``."""

    def __init__(self, M: np.ndarray, v: np.ndarray, mat: Material):
        self.M, self.v, self.mat = M, v, mat
        self.c0 = mat.r * np.einsum("ni,ni->n", v, v) - 1

    def evaluate(self, n, idx, order=2):
        mu, mu2, r = self.mat.mu, self.mat.mu2, self.mat.r
        M, v = self.M[idx], self.v[idx]
        nv = np.einsum("ni,ni->n", n, v)
        Mn = np.einsum("nij,nj->ni", M, n)
        g = self.c0[idx] - (r - 1) * nv**2
        val = 0.5 * mu * np.einsum("ni,ni->n", n, Mn) + 0.5 * mu2 * g**2
        if order < 2:
            return (val,)
        g_n = -2 * (r - 1) * nv[:, None] * v
        grad = mu * Mn + mu2 * g[:, None] * g_n
        hess = mu * M + mu2 * (np.einsum("ni,nj->nij", g_n, g_n)
                               - 2 * (r - 1) * g[:, None, None] * np.einsum("ni,nj->nij", v, v))
        return val, grad, hess


def minimise_director(F: np.ndarray, n0: np.ndarray, mat: Material,
                      n_prev: np.ndarray | None = None) -> np.ndarray:
    """The director ``n (N,3)`` minimising ``w(F, n)`` for one helix sample.

    Model 1: smallest eigenvector of ``M`` (closed form). Model 2: :func:`minimise_on_sphere`
    seeded with ``n_prev`` and the model-1 director (plus its fixed search grid).
    """
    M = model1_matrix(F, n0, mat)
    lam, vec = smallest_eigenpair(M, n_prev if n_prev is not None else n0)
    if mat.model == 1 or mat.mu2 == 0:
        return vec[:, :, 0]
    f = _Model2Objective(M, np.einsum("nij,nj->ni", F, n0), mat)
    seeds = [vec[:, :, 0]]
    if n_prev is not None:
        seeds.insert(0, n_prev.copy())
    n = minimise_on_sphere(f, seeds)
    ref = n_prev if n_prev is not None else n0
    return n * np.where(np.einsum("ni,ni->n", n, ref) < 0, -1.0, 1.0)[:, None]


def sample_tangent(F: np.ndarray, n0: np.ndarray, n: np.ndarray, mat: Material,
                   relax: bool = True) -> np.ndarray:
    """Second derivative of one sample's ``min_n w`` at a minimising ``n``: ``(N, 3, 3, 3, 3)``.

    ``w_FF`` at frozen ``n`` plus (``relax``) the director-relaxation term
    ``- B_a (H^-1)_ab B_b`` with ``t_a`` a tangent basis of the sphere at ``n``,
    ``B_a = d2w/dF dn . t_a`` and ``H_ab = t_a.w_nn.t_b - (n.w_n) delta_ab`` the Riemannian
    Hessian (eigenvalues floored at ``1e-10 mu`` where two eigenvalues of ``M`` coincide).
    Written with broadcasting and batched matmuls on ``(N, 9, 9)`` blocks for speed.
    """
    mu, r = mat.mu, mat.r
    N = len(F)
    l0, G = _sample_matrices(F, n0, mat)
    C = mu * (r ** (1 / 3) * I3[None, :, None, :, None] * l0[:, None, :, None, :]
              + (n[:, :, None, None, None] * n[:, None, None, :, None]) * G[:, None, :, None, :])
    model2 = mat.model == 2 and mat.mu2 > 0
    if model2:
        v = np.einsum("nij,nj->ni", F, n0)
        nv = np.einsum("ni,ni->n", n, v)
        g = r * np.einsum("ni,ni->n", v, v) - (r - 1) * nv**2 - 1
        g_F = 2 * (r * v - (r - 1) * nv[:, None] * n)[:, :, None] * n0[:, None, :]
        K = r * I3 - (r - 1) * n[:, :, None] * n[:, None, :]
        C += mat.mu2 * (g_F[:, :, :, None, None] * g_F[:, None, None, :, :]
                        + 2 * g[:, None, None, None, None] * K[:, :, None, :, None]
                        * (n0[:, None, :, None, None] * n0[:, None, None, None, :]))
    if not relax:
        return C
    t = tangent_basis(n)
    u = np.einsum("nji,nj->ni", F, n)
    Gu = np.einsum("nij,nj->ni", G, u)
    Ft = np.einsum("nji,naj->nai", F, t)  # F^T t_a
    GFt = np.einsum("nij,naj->nai", G, Ft)
    B = mu * (t[:, :, :, None] * Gu[:, None, None, :] + n[:, None, :, None] * GFt[:, :, None, :])
    H = mu * (np.einsum("nai,nbi->nab", Ft, GFt)
              - np.einsum("ni,ni->n", u, Gu)[:, None, None] * np.eye(2))
    if model2:
        g_n = -2 * (r - 1) * nv[:, None] * v
        gt = np.einsum("ni,nai->na", g_n, t)
        vt = np.einsum("ni,nai->na", v, t)
        B += mat.mu2 * (g_F[:, None] * gt[:, :, None, None] - 2 * (r - 1) * g[:, None, None, None]
                        * (vt[:, :, None, None] * n[:, None, :, None]
                           + nv[:, None, None, None] * t[:, :, :, None]) * n0[:, None, None, :])
        H += mat.mu2 * (gt[:, :, None] * gt[:, None, :] - 2 * (r - 1) * g[:, None, None]
                        * vt[:, :, None] * vt[:, None, :]
                        + (2 * (r - 1) * g * nv**2)[:, None, None] * np.eye(2))
    w, V = np.linalg.eigh(H)
    w = np.maximum(w, 1e-10 * mu)
    Hinv = np.einsum("nab,nb,ncb->nac", V, 1 / w, V)
    B9 = B.reshape(N, 2, 9)
    C -= (B9.transpose(0, 2, 1) @ (Hinv @ B9)).reshape(N, 3, 3, 3, 3)
    return C


def response(F: np.ndarray, n0: np.ndarray, mat: Material, n_prev: np.ndarray | None = None,
             tangent: bool = True, relax: bool = True) -> Response:
    """Helix-averaged energy, stress and tangent at deformation gradients ``F (N,3,3)``.

    ``n0 (N,Ns,3)`` (or ``(Ns,3)``, shared by all points): programmed directors; ``n_prev``
    (same shape): previous directors (model 2 starts from them; model 1 aligns signs).
    ``relax = False`` gives the frozen-director Jacobian instead of the consistent one.
    """
    F = np.asarray(F, dtype=float)
    N = F.shape[0]
    n0 = np.broadcast_to(n0, (N,) + np.shape(n0)[-2:]) if np.ndim(n0) == 2 else n0
    ns = n0.shape[1]
    W = np.zeros(N)
    P = np.zeros((N, 3, 3))
    C = np.zeros((N, 3, 3, 3, 3)) if tangent else None
    n_all = np.empty((N, ns, 3))
    for k in range(ns):
        n0k = np.ascontiguousarray(n0[:, k])
        nk = minimise_director(F, n0k, mat, None if n_prev is None else n_prev[:, k])
        n_all[:, k] = nk
        terms = sample_terms(F, n0k, nk, mat)
        W += terms["w"]
        P += terms["w_F"]
        if tangent:
            C += sample_tangent(F, n0k, nk, mat, relax)
    W /= ns
    P /= ns
    if tangent:
        C /= ns
    return Response(W, P, C, n_all)


def isochoric_response(F: np.ndarray, n0: np.ndarray, mat: Material,
                       n_prev: np.ndarray | None = None, tangent: bool = True,
                       relax: bool = True) -> Response:
    """:func:`response` evaluated on the isochoric part ``Fb = J^(-1/3) F``, with the stress and
    tangent pulled back to ``F`` by the chain rule (for near-incompressible mixed forms)."""
    F = np.asarray(F, dtype=float)
    J = np.linalg.det(F)
    if np.any(J <= 0):
        raise FloatingPointError(f"inverted element: det F = {J.min():.3g} <= 0")
    j3 = J ** (-1 / 3)
    Fb = j3[:, None, None] * F
    res = response(Fb, n0, mat, n_prev, tangent, relax)
    FiT = np.linalg.inv(F).transpose(0, 2, 1)
    Pb = res.P
    PbF = np.einsum("nij,nij->n", Pb, F)
    P = j3[:, None, None] * (Pb - (PbF / 3)[:, None, None] * FiT)
    C = None
    if tangent:
        Cb = res.C.reshape(-1, 9, 9)
        f, fit = F.reshape(-1, 9), FiT.reshape(-1, 9)
        X = Cb - (Cb @ f[:, :, None]) * fit[:, None, :] / 3
        X = X - fit[:, :, None] * (f[:, None, :] @ X) / 3
        A = (Pb - (PbF / 3)[:, None, None] * FiT).reshape(-1, 9)
        Q = A[:, :, None] * fit[:, None, :] + fit[:, :, None] * Pb.reshape(-1, 1, 9)
        Q -= PbF[:, None, None] * (FiT[:, :, None, None, :]  # FiT_iL FiT_kJ
                                   * FiT.transpose(0, 2, 1)[:, None, :, :, None]).reshape(-1, 9, 9)
        C = ((j3**2)[:, None, None] * X - (j3 / 3)[:, None, None] * Q).reshape(-1, 3, 3, 3, 3)
    return Response(res.W, P, C, res.n)


def ufl_sample_energy(F, n0, n, mat: Material):
    """UFL expression of one sample's energy density (kPa) at frozen director ``n``.

    ``F`` a UFL 3x3 tensor, ``n0, n`` UFL 3-vectors (e.g. quadrature-space coefficients).
    """
    import ufl

    r, Id = mat.r, ufl.Identity(3)
    linv = r ** (1 / 3) * (Id - (1 - 1 / r) * ufl.outer(n, n))
    l0 = r ** (-1 / 3) * (Id + (r - 1) * ufl.outer(n0, n0))
    w = 0.5 * mat.mu * (ufl.tr(F.T * linv * F * l0)
                        + mat.alpha * ufl.inner(n, F * (Id - ufl.outer(n0, n0)) * F.T * n))
    if mat.model == 2 and mat.mu2 > 0:
        v = F * n0
        g = r * ufl.inner(v, linv * v) * r ** (-1 / 3) - 1
        w = w + 0.5 * mat.mu2 * g**2
    return w
