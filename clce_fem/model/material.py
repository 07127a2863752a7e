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
(= mN mm / mm^3) and stresses kPa. The UFL version for forms is :func:`ufl_sample_energy`.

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
from clce_fem.model.director import (
    SphereObjective,
    minimise_on_sphere,
    smallest_eigenvector,
    tangent_basis,
)
from clce_fem.model.gent import gent_response
from clce_fem.model.params import Material

I3 = np.eye(3)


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

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.material import Response
    >>> res = Response(W=np.zeros(2), P=np.zeros((2, 3, 3)), C=None, n=np.zeros((2, 8, 3)))
    >>> res.n.shape
    (2, 8, 3)
    """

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
    >>> from clce_fem.model.material import model1_matrix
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
    >>> from clce_fem.model.material import sample_terms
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
    >>> from clce_fem.model.material import minimise_director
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


def sample_tangent(F: np.ndarray, n0: np.ndarray, n: np.ndarray, mat: Material,
                   relax: bool = True) -> np.ndarray:
    """Second derivative of one sample's ``min_n w`` at a minimising ``n``.

    ``w_FF`` at frozen ``n`` plus (``relax``) the director-relaxation term
    ``- B_a (H^-1)_ab B_b`` with ``t_a`` a tangent basis of the sphere at ``n``,
    ``B_a = d2w/dF dn . t_a`` and ``H_ab = t_a.w_nn.t_b - (n.w_n) delta_ab`` the Riemannian
    Hessian (eigenvalues floored at ``1e-10 mu`` where two eigenvalues of ``M`` coincide).
    Evaluated by the fused kernel of :func:`response` with one sample.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    n0, n : ndarray, shape (N, 3)
        Programmed and minimising directors.
    mat : Material
        The elastomer.
    relax : bool, default True
        Include the director relaxation (False: the frozen-director tangent).

    Returns
    -------
    ndarray, shape (N, 3, 3, 3, 3)
        ``d2 psi/dF dF`` (kPa).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.material import minimise_director, sample_tangent
    >>> from clce_fem.model.params import Material
    >>> mat, n0 = Material(mu=350.0), np.array([[1.0, 0.0, 0.0]])
    >>> F = np.array([[[1.1, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1 / 1.1]]])
    >>> n = minimise_director(F, n0, mat)
    >>> [round(float(sample_tangent(F, n0, n, mat, relax)[0, 1, 0, 1, 0]), 1)
    ...  for relax in (True, False)]  # the director's rotation softens the shear
    [211.5, 1784.1]
    """
    n0, n = np.asarray(n0, dtype=float)[:, None], np.asarray(n, dtype=float)[:, None]
    v = n0 @ np.asarray(F, dtype=float).transpose(0, 2, 1)
    return _block(F, n0, n, v, mat, True, relax)[2].reshape(-1, 3, 3, 3, 3)


_CERT_RTOL = 1e-12  # certificate tolerance of the model-2 global minimum (relative to |K|)
_CHUNK = 2048  # points per block of the fused kernel (keeps its temporaries in cache)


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


def _outer9(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``(x (x) y)`` flattened to 9 components (row-major ``iJ``) over leading axes."""
    return (x[..., :, None] * y[..., None, :]).reshape(x.shape[:-1] + (9,))


def _relaxation_rows(F, n0, n, v, u, nv, gu, g, mat: Material) -> np.ndarray:
    """Rows ``Z (N,Ns,2,9)`` with ``Z^T Z = B^T H^-1 B`` (see :func:`sample_tangent`), kPa^(1/2).

    ``gu = mu G u`` (kPa); ``g`` the model-2 bracket or ``None``. ``H = L L^T`` (Cholesky,
    ``Z = L^-1 B``) where ``H`` is safely positive definite, else the floored spectral form.
    """
    mu, r = mat.mu, mat.r
    g1, gd = _coefficients(mat)
    N, ns = n.shape[:2]
    t = tangent_basis(n.reshape(-1, 3)).reshape(N, ns, 2, 3)
    Ft = t.reshape(N, 2 * ns, 3) @ F  # F^T t_a
    Ft = Ft.reshape(N, ns, 2, 3)
    vt = np.einsum("nsai,nsi->nsa", t, v)
    x_t = gu[:, :, None, :]  # multiplies t_a
    x_n = mu * (g1 * Ft + gd * vt[..., None] * n0[:, :, None, :])  # multiplies n
    H = mu * (g1 * np.einsum("nsai,nsbi->nsab", Ft, Ft) + gd * vt[..., :, None] * vt[..., None, :])
    diag = -np.einsum("nsi,nsi->ns", u, gu)
    extra = None
    if g is not None:
        k = 2 * (r - 1) * mat.mu2 * g
        gt = -2 * (r - 1) * nv[..., None] * vt
        x_t = x_t - (k * nv)[..., None, None] * n0[:, :, None, :]
        x_n = x_n - (k[..., None] * vt)[..., None] * n0[:, :, None, :]
        xF = 2 * (r * v - (r - 1) * nv[..., None] * n)
        extra = mat.mu2 * gt[..., None] * _outer9(xF, n0)[:, :, None, :]
        H += (mat.mu2 * gt[..., :, None] * gt[..., None, :]
              - k[..., None, None] * vt[..., :, None] * vt[..., None, :])
        diag = diag + k * nv**2
    H[..., 0, 0] += diag
    H[..., 1, 1] += diag
    B = _outer9(t, x_t) + _outer9(np.broadcast_to(n[:, :, None], x_n.shape), x_n)
    if extra is not None:
        B += extra
    a, b, d = H[..., 0, 0], H[..., 0, 1], H[..., 1, 1]
    floor = 1e-10 * mu
    ok = 0.5 * (a + d) - np.hypot(0.5 * (a - d), b) > 2 * floor
    Z = np.empty_like(B)
    with np.errstate(invalid="ignore", divide="ignore"):
        l11 = np.sqrt(a)
        l21 = b / l11
        l22 = np.sqrt(d - l21 * l21)
        Z[..., 0, :] = B[..., 0, :] / l11[..., None]
        Z[..., 1, :] = (B[..., 1, :] - l21[..., None] * Z[..., 0, :]) / l22[..., None]
    if not ok.all():
        w, V = np.linalg.eigh(H[~ok])
        Z[~ok] = (V.transpose(0, 2, 1) @ B[~ok]) / np.sqrt(np.maximum(w, floor))[..., None]
    return Z


def _block(F, n0, n, v, mat: Material, tangent: bool, relax: bool):
    """Helix-averaged ``W (N,)``, ``P (N,3,3)``, ``C (N,9,9)`` of one block of points."""
    mu, r = mat.mu, mat.r
    g1, gd = _coefficients(mat)
    N, ns = n.shape[:2]
    u = n @ F  # F^T n
    nv = np.einsum("nsi,nsi->ns", n, v)
    vv = np.einsum("nsi,nsi->ns", v, v)
    w = (r - 1) * vv + g1 * np.einsum("nsi,nsi->ns", u, u) + gd * nv**2
    W = 0.5 * mu * (np.einsum("nij,nij->n", F, F) + w.mean(axis=1))
    gu = mu * (g1 * u + (gd * nv)[..., None] * n0)  # mu G u
    xs = mu * (r - 1) * v  # multiplies n0
    model2 = mat.model == 2 and mat.mu2 > 0
    g = None
    if model2:
        g = r * vv - (r - 1) * nv**2 - 1
        W += 0.5 * mat.mu2 * (g**2).mean(axis=1)
        xs = xs + (2 * mat.mu2 * g)[..., None] * (r * v - (r - 1) * nv[..., None] * n)
    X = np.concatenate([xs, n], axis=1)
    Y = np.concatenate([n0, gu], axis=1)
    P = mu * F + (X.transpose(0, 2, 1) @ Y) / ns
    if not tangent:
        return W, P, None
    beta = np.full((N, ns), mu * (r - 1)) if g is None else mu * (r - 1) + 2 * mat.mu2 * r * g
    S = np.einsum("ns,nsi,nsj->nij", beta, n0, n0) / ns + mu * I3
    Nm = (mu * g1 / ns) * np.einsum("nsi,nsj->nij", n, n)
    rows, wts = [_outer9(n, n0)], [np.full((N, ns), mu * gd) if g is None
                                   else mu * gd - 2 * mat.mu2 * (r - 1) * g]
    if model2:
        rows.append(_outer9(2 * (r * v - (r - 1) * nv[..., None] * n), n0))
        wts.append(np.full((N, ns), mat.mu2))
    if relax:
        Z = _relaxation_rows(F, n0, n, v, u, nv, gu, g, mat)
        rows += [Z[:, :, 0], Z[:, :, 1]]
        wts += [np.full((N, ns), -1.0)] * 2
    A = np.concatenate(rows, axis=1)
    Aw = A * (np.concatenate(wts, axis=1) / ns)[..., None]
    C = Aw.transpose(0, 2, 1) @ A
    C5 = C.reshape(N, 3, 3, 3, 3)
    for i in range(3):
        C5[:, i, :, i, :] += S
        C5[:, :, i, :, i] += Nm
    return W, P, C


def response(F: np.ndarray, n0: np.ndarray, mat: Material, n_prev: np.ndarray | None = None,
             tangent: bool = True, relax: bool = True,
             directors: np.ndarray | None = None) -> Response:
    """Helix-averaged energy, stress and tangent at deformation gradients ``F``.

    All samples are processed at once, in blocks of points, with the tangent assembled as
    ``delta (x) S + N (x) delta + sum_rows w A A^T`` (rank-one rows in ``(N, 9, 9)`` layout).
    A Gent ``mat.energy`` is evaluated by :func:`clce_fem.model.gent.gent_response`.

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
                       into: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None
                       ) -> Response:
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
    if mat.energy == "neoclassical" and ckernel.available():
        n0 = np.broadcast_to(n0, (N,) + np.shape(n0)[-2:]) if np.ndim(n0) == 2 else n0
        return _compiled(F, n0, mat, n_prev, tangent, relax, directors, J=J, into=into)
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
        return Response(res.W, P, C, res.n)
    into[0][into[2]] += P
    if tangent:
        into[1][into[2]] += C
    return Response(res.W, None, None, res.n)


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
    >>> from clce_fem.model.material import ufl_sample_energy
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
