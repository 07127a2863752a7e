"""One helix sample's energy: the non-ideal neo-classical ``w(F, n)``, its stress at a frozen
director, its minimising director, and its UFL version.

For one helix sample with programmed director ``n0`` and current director ``n`` (|n| = 1)

    w(F, n) = mu/2 [ Tr(F^T l(n)^-1 F l(n0)) + alpha n.F (I - n0 n0) F^T n ]            (model 1)
            + mu2/2 ( Tr(l0^1/2 F^T l(n)^-1 F l0^1/2 n0 n0) - 1 )^2                   (model 2)

    l(n) = r^(-1/3) (I + (r - 1) n n).

With ``A = F l0 F^T``, ``G = alpha (I - n0 n0) - c l0``, ``c = r^(1/3) (1 - 1/r)`` and
``u = F^T n`` the model-1 part is ``mu/2 [r^(1/3) tr A + u.G u]``, i.e. ``n.M n`` with
``M = F G F^T``: the minimising director is the smallest eigenvector of ``M`` (closed form,
:mod:`clce_fem.model.eigen`). With ``v = F n0`` the model-2 term's bracket is
``g = r |v|^2 - (r - 1)(n.v)^2 - 1``; its director is minimised on the sphere
(:mod:`clce_fem.model.sphere`) and certified as the global minimum.

The helix average, its stress and consistent tangent are :func:`clce_fem.model.material.response`
(the fused kernel of :mod:`clce_fem.model.tangent`). All kernels are plain NumPy on arrays of
deformation gradients ``F (N, 3, 3)`` in any orthonormal basis (the director arrays must use the
same one). Units: moduli kPa, so energies are kPa (= mN mm / mm^3) and stresses kPa. The UFL
version for forms is :func:`ufl_sample_energy`.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.energy import sample_terms
>>> from clce_fem.model.params import Material
>>> n0 = np.array([[1.0, 0.0, 0.0]])
>>> round(float(sample_terms(np.eye(3)[None], n0, n0, Material(mu=350.0))["w"][0]), 6)
525.0
"""

from __future__ import annotations

import numpy as np

from clce_fem.model import ckernel
from clce_fem.model.case import Material
from clce_fem.model.eigen import smallest_eigenvector
from clce_fem.model.sphere import SphereObjective, minimise_on_sphere

I3 = np.eye(3)


def _sample_matrices(F: np.ndarray, n0: np.ndarray, mat: Material):
    r = mat.r
    c = r ** (1 / 3) * (1 - 1 / r)
    nn0 = np.einsum("ni,nj->nij", n0, n0)
    l0 = r ** (-1 / 3) * (I3 + (r - 1) * nn0)
    G = mat.alpha * (I3 - nn0) - c * l0
    return l0, G


def model1_matrix(F: np.ndarray, n0: np.ndarray, mat: Material) -> np.ndarray:
    """The matrix ``M`` of model 1's ``w = mu/2 [r^(1/3) tr(F l0 F^T) + n.M n]``.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    n0 : ndarray, shape (N, 3)
        Programmed directors of one helix sample.
    mat : Material
        The elastomer (``r``, ``alpha``).

    Returns
    -------
    ndarray, shape (N, 3, 3)
        ``M = F G F^T`` (dimensionless); its smallest eigenvector is the director.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.energy import model1_matrix
    >>> from clce_fem.model.params import Material
    >>> M = model1_matrix(np.eye(3)[None], np.array([[1.0, 0.0, 0.0]]), Material(mu=350.0))
    >>> np.round(np.diag(M[0]), 4)  # lowest along n0: the director stays programmed
    array([-4.5   , -0.7682, -0.7682])
    """
    _, G = _sample_matrices(F, n0, mat)
    return np.einsum("nij,njk,nlk->nil", F, G, F)


def sample_terms(F: np.ndarray, n0: np.ndarray, n: np.ndarray, mat: Material
                 ) -> dict[str, np.ndarray]:
    """Energy and stress of one helix sample at a frozen director.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    n0, n : ndarray, shape (N, 3)
        Programmed and current directors.
    mat : Material
        The elastomer (model 1 or 2; moduli kPa).

    Returns
    -------
    dict
        ``"w"`` (N,): energy density (kPa); ``"w_F"`` (N, 3, 3): ``dw/dF`` (kPa). The tangent
        is :func:`sample_tangent`.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.energy import sample_terms
    >>> from clce_fem.model.params import Material
    >>> n0 = np.array([[1.0, 0.0, 0.0]])
    >>> F = np.diag([1.2, 1.0, 1 / 1.2])[None]
    >>> round(float(sample_terms(F, n0, n0, Material(mu=350.0))["w"][0]), 4)
    548.5278
    """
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
    """``f(n) = mu/2 n.M n + mu2/2 g(n)^2`` with ``g = r|v|^2 - 1 - (r-1)(n.v)^2`` (kPa)."""

    def __init__(self, M: np.ndarray, v: np.ndarray, mat: Material):
        self.M, self.v, self.mat = M, v, mat
        self.c0 = mat.r * np.einsum("ni,ni->n", v, v) - 1
        # n.M n = m6 . (x^2, y^2, z^2, 2xy, 2xz, 2yz)
        self.m6 = M.reshape(-1, 9)[:, [0, 4, 8, 1, 2, 5]].copy()

    @staticmethod
    def _quad(n: np.ndarray) -> np.ndarray:
        x, y, z = n[..., 0], n[..., 1], n[..., 2]
        return np.stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z], axis=-1)

    def values(self, dirs, idx):
        mu, mu2, r = self.mat.mu, self.mat.mu2, self.mat.r
        g = self.c0[idx, None] - (r - 1) * (self.v[idx] @ dirs.T) ** 2
        return 0.5 * mu * (self.m6[idx] @ self._quad(dirs).T) + 0.5 * mu2 * g**2

    def global_gap(self, n: np.ndarray) -> np.ndarray:
        """``n.K n - lam_min(K)`` (kPa) with ``K = mu M - 2 mu2 (r-1) g(n) v v`` at ``n (N,3)``.

        ``f = mu/2 a + mu2/2 (c0 - (r-1) b)^2`` is convex in ``(a, b) = (n.M n, (n.v)^2)``, so
        ``f(m) >= f(n) + (m.K m - n.K n)/2`` for every unit ``m``: ``n`` is within half this gap
        of the global minimum (a certificate; zero exactly when ``n`` is a smallest
        eigenvector of ``K``).
        """
        mu, mu2, r = self.mat.mu, self.mat.mu2, self.mat.r
        g = self.c0 - (r - 1) * np.einsum("ni,ni->n", n, self.v) ** 2
        K = mu * self.M - (2 * mu2 * (r - 1) * g)[:, None, None] * (self.v[:, :, None]
                                                                  * self.v[:, None, :])
        e = smallest_eigenvector(K, n)
        return np.einsum("ni,nij,nj->n", n, K, n) - np.einsum("ni,nij,nj->n", e, K, e)

    def evaluate(self, n, idx, order=2):
        mu, mu2, r = self.mat.mu, self.mat.mu2, self.mat.r
        v = self.v[idx]
        nv = np.einsum("ni,ni->n", n, v)
        g = self.c0[idx] - (r - 1) * nv**2
        val = 0.5 * mu * np.einsum("nk,nk->n", self.m6[idx], self._quad(n)) + 0.5 * mu2 * g**2
        if order < 2:
            return (val,)
        M = self.M[idx]
        Mn = (M @ n[:, :, None])[:, :, 0]
        g_n = -2 * (r - 1) * nv[:, None] * v
        grad = mu * Mn + mu2 * g[:, None] * g_n
        hess = mu * M + mu2 * (g_n[:, :, None] * g_n[:, None, :]
                               - (2 * (r - 1) * g)[:, None, None] * v[:, :, None] * v[:, None, :])
        return val, grad, hess


def minimise_director(F: np.ndarray, n0: np.ndarray, mat: Material,
                      n_prev: np.ndarray | None = None) -> np.ndarray:
    """The director minimising ``w(F, n)`` for one helix sample.

    Model 1: smallest eigenvector of ``M`` (closed form). Model 2: Riemannian Newton from
    ``n_prev`` (else the model-1 director), certified as the global minimum by
    :meth:`_Model2Objective.global_gap`; uncertified points get :func:`minimise_on_sphere` seeded
    with ``n_prev``, the model-1 director and its fixed search grid.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    n0 : ndarray, shape (N, 3)
        Programmed directors.
    mat : Material
        The elastomer.
    n_prev : ndarray, shape (N, 3), optional
        Previous directors (model 2's start; the sign reference).

    Returns
    -------
    ndarray, shape (N, 3)
        Unit directors.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.energy import minimise_director
    >>> from clce_fem.model.params import Material
    >>> F = np.array([[[1.1, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1 / 1.1]]])  # a shear
    >>> n = minimise_director(F, np.array([[1.0, 0.0, 0.0]]), Material(mu=350.0))
    >>> round(float(np.degrees(np.arctan2(n[0, 1], n[0, 0]))), 2)  # rotates with the shear
    17.4
    """
    F = np.asarray(F, dtype=float)
    n0 = np.asarray(n0, dtype=float)[:, None]
    return _directors(F, n0, n0 @ F.transpose(0, 2, 1), mat,
                      None if n_prev is None else np.asarray(n_prev)[:, None])[:, 0]

_CERT_RTOL = 1e-12  # certificate tolerance of the model-2 global minimum (relative to |K|)


def _coefficients(mat: Material) -> tuple[float, float]:
    """``G = g1 I + gd n0 n0`` (dimensionless): ``g1 = alpha - (1 - 1/r)``,
    ``gd = -alpha - (1 - 1/r)(r - 1)``."""
    c = 1 - 1 / mat.r
    return mat.alpha - c, -mat.alpha - c * (mat.r - 1)


def _directors(F: np.ndarray, n0: np.ndarray, v: np.ndarray | None, mat: Material,
               n_prev: np.ndarray | None) -> np.ndarray:
    """Minimising directors ``(N,Ns,3)`` of all samples at once; ``v = F n0 (N,Ns,3)`` (computed
    here if ``None``).

    ``M = F G F^T = g1 F F^T + gd v v``; model 1: its smallest eigenvector (the compiled kernel
    when available); model 2: the sphere minimiser seeded as in :func:`minimise_director`.
    """
    g1, gd = _coefficients(mat)
    N, ns = n0.shape[:2]
    model1 = mat.model == 1 or mat.mu2 == 0
    if model1 and ckernel.available():
        return ckernel.directors_model1(F, n0, n0 if n_prev is None else n_prev, g1, gd,
                                        iso=False)
    v = n0 @ F.transpose(0, 2, 1) if v is None else v
    M = (g1 * np.einsum("nij,nkj->nik", F, F))[:, None] + gd * v[..., :, None] * v[..., None, :]
    M = M.reshape(-1, 3, 3)
    ref = (n0 if n_prev is None else n_prev).reshape(-1, 3)
    n1 = smallest_eigenvector(M, ref)
    if model1:
        return n1.reshape(N, ns, 3)
    f = _Model2Objective(M, v.reshape(-1, 3), mat)
    # Newton from the first seed only; points it does not certify as the global minimum get the
    # full multi-seed search (previous director, model-1 director, grid).
    n = minimise_on_sphere(f, [n1 if n_prev is None else n_prev.reshape(-1, 3)], grid=False)
    vv = np.einsum("ni,ni->n", f.v, f.v)
    K_norm = mat.mu * np.linalg.norm(M, axis=(1, 2)) + 2 * mat.mu2 * (mat.r - 1) * vv * (
        mat.r * vv + 1)  # bounds |K| (kPa)
    bad = ~(f.global_gap(n) <= _CERT_RTOL * K_norm)
    if bad.any():
        sub = _Model2Objective(M[bad], f.v[bad], mat)
        seeds = [n1[bad]] if n_prev is None else [n_prev.reshape(-1, 3)[bad], n1[bad]]
        n[bad] = minimise_on_sphere(sub, seeds)
    return (n * np.where(np.einsum("ni,ni->n", n, ref) < 0, -1.0, 1.0)[:, None]).reshape(N, ns, 3)


def ufl_sample_energy(F, n0, n, mat: Material):
    """UFL expression of one sample's energy density at a frozen director (needs UFL).

    Parameters
    ----------
    F : UFL 3x3 tensor
        Deformation gradient.
    n0, n : UFL 3-vectors
        Programmed and current directors (e.g. quadrature-space coefficients).
    mat : Material
        The elastomer.

    Returns
    -------
    UFL expression
        The energy density (kPa), as :func:`sample_terms`'s ``w``.

    Examples
    --------
    >>> import ufl  # doctest: +SKIP
    >>> from clce_fem.model.energy import ufl_sample_energy
    >>> from clce_fem.model.params import Material
    >>> e_z = ufl.as_vector([1.0, 0.0, 0.0])  # doctest: +SKIP
    >>> F = ufl.as_matrix([[1.2, 0, 0], [0, 1, 0], [0, 0, 1 / 1.2]])  # doctest: +SKIP
    >>> round(float(ufl_sample_energy(F, e_z, e_z, Material(mu=350.0))), 4)  # doctest: +SKIP
    548.5278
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
