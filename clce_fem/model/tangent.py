"""The helix average's stress and consistent tangent: the fused NumPy kernel.

The helix average is ``Wbar(F) = mean_k min_n w(F, n; n0_k)`` (``w``: :mod:`clce_fem.model.energy`).
Since each ``n_k`` minimises, the stress is ``dw/dF`` at frozen directors (envelope theorem). The
consistent tangent adds, per sample, the director-relaxation term ``- w_Fn H^-1 w_nF`` with ``H``
the Riemannian Hessian of ``w`` in ``n`` on the sphere; for model 1 this is
``-mu sum_k (n_k.dM n)^2/(lam_k - lam_1)``.

One block of points is evaluated with all its samples at once, the tangent assembled as
``delta (x) S + N (x) delta + sum_rows w A A^T`` (rank-one rows in ``(N, 9, 9)`` layout);
:func:`clce_fem.model.material.response` runs it block by block. It is the reference that the
compiled kernel (:mod:`clce_fem.model.ckernel`) translates. Units: kPa.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.tangent import sample_tangent
>>> from clce_fem.model.params import Material
>>> n0 = np.array([[1.0, 0.0, 0.0]])
>>> C = sample_tangent(np.eye(3)[None], n0, n0, Material(mu=350.0))
>>> C.shape, bool(np.allclose(C, C.transpose(0, 3, 4, 1, 2)))  # major symmetry
((1, 3, 3, 3, 3), True)
"""

from __future__ import annotations

import numpy as np

from clce_fem.model.case import Material
from clce_fem.model.energy import I3, _coefficients
from clce_fem.model.sphere import tangent_basis


def sample_tangent(F: np.ndarray, n0: np.ndarray, n: np.ndarray, mat: Material,
                   relax: bool = True) -> np.ndarray:
    """Second derivative of one sample's ``min_n w`` at a minimising ``n``.

    ``w_FF`` at frozen ``n`` plus (``relax``) the director-relaxation term
    ``- B_a (H^-1)_ab B_b`` with ``t_a`` a tangent basis of the sphere at ``n``,
    ``B_a = d2w/dF dn . t_a`` and ``H_ab = t_a.w_nn.t_b - (n.w_n) delta_ab`` the Riemannian
    Hessian (eigenvalues floored at ``1e-10 mu`` where two eigenvalues of ``M`` coincide).
    Evaluated by the fused kernel of :func:`~clce_fem.model.material.response` with one sample.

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
    >>> from clce_fem.model.energy import minimise_director
    >>> from clce_fem.model.tangent import sample_tangent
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
