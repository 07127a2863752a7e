"""Closed-form eigen-solvers of small symmetric matrices: the model-1 director.

For model 1 the minimising director of a helix sample is the eigenvector of the smallest
eigenvalue of a symmetric 3x3 matrix ``M`` (docs/model.md section 2.2): no iteration is needed.
:func:`smallest_eigenvector` computes it in closed form for all the points at once (with
:func:`numpy.linalg.eigh` where the two smallest eigenvalues nearly coincide),
:func:`smallest_eigenpair` gives the whole sorted decomposition, and :func:`eigh2` the 2x2
decomposition of the Riemannian Hessians of :mod:`clce_fem.model.sphere`. The sign of an
eigenvector (``n -> -n`` is an exact symmetry) follows a reference director, so that a director
field stays continuous along a load path.

Everything is vectorised over points: arrays have a leading axis ``N``; no Python loop per point.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.eigen import smallest_eigenvector
>>> M = np.array([[[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 3.0]]])
>>> np.round(smallest_eigenvector(M, np.array([[1.0, 0.0, 0.0]])), 4)
array([[ 0.7071, -0.7071,  0.    ]])
"""

from __future__ import annotations

import math

import numpy as np


def smallest_eigenpair(M: np.ndarray, n_prev: np.ndarray | None = None):
    """Eigen-decomposition of symmetric 3x3 matrices, sorted ascending.

    When only ``vec[:, :, 0]`` is needed, :func:`smallest_eigenvector` is faster.

    Parameters
    ----------
    M : ndarray, shape (N, 3, 3)
        Symmetric matrices.
    n_prev : ndarray, shape (N, 3), optional
        Sign reference of the first eigenvector (the head-tail symmetry ``n -> -n`` is exact).

    Returns
    -------
    lam : ndarray, shape (N, 3)
        Ascending eigenvalues.
    vec : ndarray, shape (N, 3, 3)
        Eigenvectors as columns; ``vec[:, :, 0]`` minimises ``n.M n`` on the sphere.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.eigen import smallest_eigenpair
    >>> lam, vec = smallest_eigenpair(np.diag([3.0, 1.0, 2.0])[None], np.array([[0, -1.0, 0]]))
    >>> lam, vec[:, :, 0] + 0.0
    (array([[1., 2., 3.]]), array([[ 0., -1.,  0.]]))
    """
    lam, vec = np.linalg.eigh(M)
    if n_prev is not None:
        sign = np.where(np.einsum("ni,ni->n", vec[:, :, 0], n_prev) < 0, -1.0, 1.0)
        vec[:, :, 0] *= sign[:, None]
    return lam, vec


def _null_vector(m: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Unit null vector ``(3, N)`` of ``M - lam I`` (the largest cross product of two of its rows);
    ``m (6, N)``: the components ``M00, M01, M02, M11, M12, M22``."""
    m00, m01, m02, m11, m12, m22 = m
    a0, a1, a2 = m00 - lam, m11 - lam, m22 - lam
    c = np.empty((3, 3, lam.size))
    c[0, 0], c[0, 1], c[0, 2] = m01 * m12 - m02 * a1, m02 * m01 - a0 * m12, a0 * a1 - m01 * m01
    c[1, 0], c[1, 1], c[1, 2] = m01 * a2 - m02 * m12, m02 * m02 - a0 * a2, a0 * m12 - m01 * m02
    c[2, 0], c[2, 1], c[2, 2] = a1 * a2 - m12 * m12, m12 * m02 - m01 * a2, m01 * m12 - a1 * m02
    sq = np.einsum("kin,kin->kn", c, c)
    k = np.argmax(sq, axis=0)
    cols = np.arange(lam.size)
    return c[k, :, cols].T / np.sqrt(np.maximum(sq[k, cols], 1e-300))


def smallest_eigenvector(M: np.ndarray, ref: np.ndarray, rtol: float = 1e-3) -> np.ndarray:
    """Unit eigenvector ``(N,3)`` of the smallest eigenvalue of symmetric ``M (N,3,3)``.

    Closed form: trigonometric roots of the characteristic cubic, the eigenvector as a cross
    product of two rows of ``M - lam I``, one Rayleigh-quotient refinement of ``lam``. Points
    whose two smallest eigenvalues are closer than ``rtol`` times the spectral radius (where the
    eigenvector is ill-conditioned) fall back to :func:`numpy.linalg.eigh`, which is slower.

    Parameters
    ----------
    M : ndarray, shape (N, 3, 3)
        Symmetric matrices.
    ref : ndarray, shape (N, 3)
        Sign reference: ``n.ref >= 0``, as in :func:`smallest_eigenpair`.
    rtol : float, default 1e-3
        Relative eigenvalue gap below which :func:`numpy.linalg.eigh` is used.

    Returns
    -------
    ndarray, shape (N, 3)
        Unit eigenvectors of the smallest eigenvalues.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.eigen import smallest_eigenvector
    >>> smallest_eigenvector(np.diag([3.0, 1.0, 2.0])[None], np.array([[0, 1.0, 0]])) + 0.0
    array([[0., 1., 0.]])
    """
    m = M.reshape(-1, 9)[:, [0, 1, 2, 4, 5, 8]].T.copy()
    m00, m01, m02, m11, m12, m22 = m
    q = (m00 + m11 + m22) / 3
    d0, d1, d2 = m00 - q, m11 - q, m22 - q
    p = np.sqrt((d0 * d0 + d1 * d1 + d2 * d2 + 2 * (m01 * m01 + m02 * m02 + m12 * m12)) / 6)
    det = d0 * (d1 * d2 - m12 * m12) - m01 * (m01 * d2 - m12 * m02) + m02 * (m01 * m12 - d1 * m02)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.arccos(np.clip(det / (2 * p**3), -1.0, 1.0)) / 3
    lam_max = q + 2 * p * np.cos(phi)
    lam_min = q + 2 * p * np.cos(phi + 2 * math.pi / 3)
    gap = 3 * q - lam_max - 2 * lam_min
    bad = ~(gap > rtol * np.maximum(np.abs(lam_min), np.abs(lam_max)))
    x, y, z = _null_vector(m, np.where(bad, q, lam_min))
    rayleigh = (m00 * x * x + m11 * y * y + m22 * z * z
                + 2 * (m01 * x * y + m02 * x * z + m12 * y * z))
    n = _null_vector(m, rayleigh)
    if bad.any():
        n[:, bad] = np.linalg.eigh(M[bad])[1][:, :, 0].T
    n *= np.where(np.einsum("in,ni->n", n, ref) < 0, -1.0, 1.0)
    return n.T


def eigh2(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form :func:`numpy.linalg.eigh` of symmetric 2x2 matrices (a Jacobi rotation).

    Parameters
    ----------
    H : ndarray, shape (N, 2, 2)
        Symmetric matrices.

    Returns
    -------
    w : ndarray, shape (N, 2)
        Ascending eigenvalues.
    V : ndarray, shape (N, 2, 2)
        Orthonormal eigenvectors as columns.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.eigen import eigh2
    >>> w, V = eigh2(np.array([[[2.0, 1.0], [1.0, 2.0]]]))
    >>> w, np.round(np.abs(V[0, :, 0]), 4)
    (array([[1., 3.]]), array([0.7071, 0.7071]))
    """
    a, b, d = H[:, 0, 0], 0.5 * (H[:, 0, 1] + H[:, 1, 0]), H[:, 1, 1]
    mean, half = 0.5 * (a + d), 0.5 * (a - d)
    rad = np.hypot(half, b)
    theta = 0.5 * np.arctan2(-2 * b, -2 * half)  # the eigenvector of the smaller eigenvalue
    c, s = np.cos(theta), np.sin(theta)
    w = np.stack([mean - rad, mean + rad], axis=1)
    V = np.stack([np.stack([c, -s], axis=1), np.stack([s, c], axis=1)], axis=1)
    return w, V
