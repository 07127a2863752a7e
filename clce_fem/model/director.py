"""The cholesteric helix as a sub-grid set of directors, and the local director minimisation.

The helix axis is radial and its pitch (~0.35 um) is ~1000x smaller than the wall, so every
material point carries ``Ns`` helix samples ``s_k = (k + 1/2)/Ns`` with programmed directors

    n0_k = cos(theta(s_k)) e_z + sin(theta(s_k)) e_theta,

and each sample its own current director ``n_k`` (an internal variable). This module holds the
``theta(s)`` profiles and the two local minimisers over the unit sphere:

* model 1: ``n`` is the eigenvector of the smallest eigenvalue of a symmetric 3x3 matrix
  (closed form, :func:`smallest_eigenpair`);
* model 2: no eigenproblem; a vectorised Riemannian Newton method on the sphere started from
  several seeds (the previous director, the model-1 eigenvectors, the stretch direction and the
  best point of a fixed spherical grid), with a negative-curvature escape, so that the point it
  returns is always a local minimum and, in practice, the global one (tested against a dense
  search) - :func:`minimise_on_sphere`.

Everything is vectorised over points: arrays have a leading axis ``N``; no Python loop per point.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.director import helix_angles
>>> from clce_fem.model.params import Programme
>>> np.round(np.degrees(helix_angles(Programme("twisted", ns=4), rout=0.85)), 2)
array([23.05, 23.05,  6.85,  6.85])
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from clce_fem.model.params import ParameterError, Programme

Profile = Callable[[np.ndarray], np.ndarray]


def helix_samples(ns: int) -> np.ndarray:
    """Midpoint positions of the helix samples over one pitch.

    Parameters
    ----------
    ns : int
        Number of samples.

    Returns
    -------
    ndarray, shape (ns,)
        ``s_k = (k + 1/2)/ns`` (fractions of the pitch).

    Examples
    --------
    >>> from clce_fem.model.director import helix_samples
    >>> helix_samples(4)
    array([0.125, 0.375, 0.625, 0.875])
    """
    return (np.arange(ns) + 0.5) / ns


def helix_angles(programme: Programme, rout: float, profile: Profile | None = None) -> np.ndarray:
    """Angles ``theta(s_k)`` between the programmed directors ``n0`` and the fibre axis.

    Profiles (docs/model.md section 3): polydomain ``2 pi s``; longitudinal ``delta sin 2 pi s``;
    circumferential ``pi/2 + delta sin 2 pi s``; twisted ``theta0 + delta sin 2 pi s`` with
    ``theta0`` the bias angle of the twist density. A left-handed fibre is the mirror image:
    ``theta -> -theta``.

    Parameters
    ----------
    programme : Programme
        Alignment, hand, ``delta``, ``theta0``, twist density and ``ns``.
    rout : float
        Outer radius (mm), for the bias angle of a twisted fibre.
    profile : callable, optional
        A user function of ``s`` (array of fractions of the pitch) returning the angles
        (rad); replaces all of the above.

    Returns
    -------
    ndarray, shape (Ns,)
        Angles (rad).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.director import helix_angles
    >>> from clce_fem.model.params import Programme
    >>> np.degrees(helix_angles(Programme("circumferential", delta=0.0, ns=2), rout=1.5))
    array([90., 90.])
    >>> np.round(np.degrees(helix_angles(Programme("twisted", hand="left", delta=0.0, ns=2),
    ...                                  rout=0.85)), 2)
    array([-14.95, -14.95])
    """
    s = helix_samples(programme.ns)
    if profile is not None:
        theta = np.asarray(profile(s), dtype=float)
        if theta.shape != s.shape or not np.all(np.isfinite(theta)):
            raise ValueError(f"profile(s) must return {s.size} finite angles (rad)")
        return theta
    if programme.alignment == "polydomain":
        return 2 * math.pi * s
    theta0, delta = programme.mean_angle(rout)
    theta = theta0 + delta * np.sin(2 * math.pi * s)
    return -theta if programme.hand == "left" else theta


def programmed_directors(theta: np.ndarray, e_z: np.ndarray, e_theta: np.ndarray) -> np.ndarray:
    """Programmed directors ``n0 = cos(theta) e_z + sin(theta) e_theta``.

    Parameters
    ----------
    theta : ndarray, shape (Ns,)
        Helix angles (rad), e.g. from :func:`helix_angles`.
    e_z, e_theta : ndarray, shape (N, 3) or (3,)
        The local axial and hoop unit vectors.

    Returns
    -------
    ndarray, shape (N, Ns, 3)
        Unit directors.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.director import programmed_directors
    >>> n0 = programmed_directors(np.array([0.0, np.pi / 2]), np.array([1.0, 0.0, 0.0]),
    ...                           np.array([0.0, 1.0, 0.0]))
    >>> n0.shape, np.round(n0[0], 6) + 0.0
    ((1, 2, 3), array([[1., 0., 0.],
           [0., 1., 0.]]))
    """
    e_z = np.atleast_2d(e_z)[:, None, :]
    e_theta = np.atleast_2d(e_theta)[:, None, :]
    return np.cos(theta)[None, :, None] * e_z + np.sin(theta)[None, :, None] * e_theta


def cylindrical_basis(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cylindrical unit vectors at points about the z axis.

    Parameters
    ----------
    x : ndarray, shape (N, 3)
        Reference points (mm).

    Returns
    -------
    tuple of ndarray, each shape (N, 3)
        ``(e_z, e_theta, e_rho)``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.director import cylindrical_basis
    >>> e_z, e_theta, e_rho = cylindrical_basis(np.array([[0.0, 2.0, 5.0]]))
    >>> e_theta + 0.0, e_rho
    (array([[-1.,  0.,  0.]]), array([[0., 1., 0.]]))
    """
    rho = np.hypot(x[:, 0], x[:, 1])
    rho = np.where(rho > 1e-14, rho, 1.0)
    e_rho = np.stack([x[:, 0] / rho, x[:, 1] / rho, np.zeros(len(x))], axis=1)
    e_theta = np.stack([-x[:, 1] / rho, x[:, 0] / rho, np.zeros(len(x))], axis=1)
    e_z = np.zeros_like(e_rho)
    e_z[:, 2] = 1.0
    return e_z, e_theta, e_rho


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
    >>> from clce_fem.model.director import smallest_eigenpair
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
    >>> from clce_fem.model.director import smallest_eigenvector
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
    >>> from clce_fem.model.director import eigh2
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


def tangent_basis(n: np.ndarray) -> np.ndarray:
    """Orthonormal tangent vectors of the unit sphere.

    Parameters
    ----------
    n : ndarray, shape (N, 3)
        Unit vectors.

    Returns
    -------
    ndarray, shape (N, 2, 3)
        ``t1, t2`` orthogonal to ``n`` and to each other, ``t2 = n x t1``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.director import tangent_basis
    >>> tangent_basis(np.array([[0.0, 0.0, 1.0]]))
    array([[[1., 0., 0.],
            [0., 1., 0.]]])
    """
    k = np.argmin(np.abs(n), axis=1)
    a = np.zeros_like(n)
    a[np.arange(len(n)), k] = 1.0
    t1 = a - np.einsum("ni,ni->n", a, n)[:, None] * n
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(n, t1)
    return np.stack([t1, t2], axis=1)


def _fibonacci_hemisphere(m: int) -> np.ndarray:
    """``m`` nearly uniform unit vectors with z >= 0 (a fixed search grid)."""
    k = np.arange(m) + 0.5
    z = k / m
    phi = math.pi * (1 + 5**0.5) * k
    s = np.sqrt(1 - z**2)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)


_GRID = _fibonacci_hemisphere(48)


class SphereObjective:
    """An even objective on the unit sphere at ``N`` independent points (a base class).

    Subclasses implement :meth:`evaluate`; :func:`minimise_on_sphere` minimises them.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.director import SphereObjective
    >>> class Quadratic(SphereObjective):  # f(n) = n.A n at each point
    ...     def __init__(self, A):
    ...         self.A = A
    ...     def evaluate(self, n, idx, order=2):
    ...         A = self.A[idx]
    ...         val = np.einsum("ni,nij,nj->n", n, A, n)
    ...         return (val,) if order < 2 else (val, 2 * (A @ n[:, :, None])[:, :, 0], 2 * A)
    >>> f = Quadratic(np.diag([3.0, 1.0, 2.0])[None])
    >>> f.evaluate(np.array([[0.0, 0.0, 1.0]]), np.array([0]), order=0)
    (array([2.]),)
    """

    def evaluate(self, n: np.ndarray, idx: np.ndarray, order: int = 2):
        """The objective at the points ``idx`` (to be implemented by subclasses).

        Parameters
        ----------
        n : ndarray, shape (len(idx), 3)
            Unit directors.
        idx : ndarray of int
            The points.
        order : {0, 2}
            0: the value only; 2: also the Euclidean gradient and Hessian.

        Returns
        -------
        tuple
            ``(value (len(idx),),)`` or ``(value, gradient (len(idx), 3), Hessian
            (len(idx), 3, 3))``.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.director import SphereObjective
        >>> SphereObjective().evaluate(np.zeros((1, 3)), np.array([0]))
        Traceback (most recent call last):
            ...
        NotImplementedError
        """
        raise NotImplementedError

    def values(self, dirs: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Values at ``m`` fixed directors shared by the points ``idx``.

        Override with a vectorised form where possible.

        Parameters
        ----------
        dirs : ndarray, shape (m, 3)
            Unit directors.
        idx : ndarray of int
            The points.

        Returns
        -------
        ndarray, shape (len(idx), m)
            The objective of each point at each director.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.director import SphereObjective
        >>> class Axial(SphereObjective):  # f(n) = n_z^2
        ...     def evaluate(self, n, idx, order=2):
        ...         return (n[:, 2] ** 2,)
        >>> Axial().values(np.eye(3), np.array([0, 1]))
        array([[0., 0., 1.],
               [0., 0., 1.]])
        """
        return np.stack([self.evaluate(np.broadcast_to(d, (len(idx), 3)), idx, order=0)[0]
                         for d in dirs], axis=1)


class _Tiled(SphereObjective):
    """``k`` stacked copies of an objective over ``N`` points (one Newton run for all seeds)."""

    def __init__(self, f: SphereObjective, n_points: int):
        self.f, self.n_points = f, n_points

    def evaluate(self, n, idx, order=2):
        return self.f.evaluate(n, idx % self.n_points, order)


def _riemannian(n: np.ndarray, grad: np.ndarray, hess: np.ndarray):
    """Tangent basis, Riemannian gradient (N,2) and Hessian (N,2,2) on the sphere at ``n``."""
    t = tangent_basis(n)
    g = (t @ grad[:, :, None])[:, :, 0]
    radial = np.einsum("ni,ni->n", n, grad)
    H = t @ hess @ t.transpose(0, 2, 1)
    H[:, 0, 0] -= radial
    H[:, 1, 1] -= radial
    return t, g, H


def _newton_on_sphere(f: SphereObjective, n: np.ndarray, tol: float, maxit: int) -> np.ndarray:
    """Damped Riemannian Newton with backtracking and a negative-curvature escape.

    Each iteration works only on the points not yet converged; a point is converged when its
    Riemannian gradient is below ``tol`` (relative) and its Riemannian Hessian is positive
    definite, so the result is a local minimum wherever the iteration converged.
    """
    n = n / np.linalg.norm(n, axis=1)[:, None]
    idx = np.arange(len(n))
    val, grad, hess = f.evaluate(n, idx)
    for _ in range(maxit):
        if idx.size == 0:
            break
        scale = np.maximum(np.abs(val), 1.0)
        t, g, H = _riemannian(n[idx], grad, hess)
        w, V = eigh2(H)
        gnorm = np.linalg.norm(g, axis=1)
        small = gnorm <= tol * scale
        keep = ~(small & (w[:, 0] > 0))
        if not keep.all():
            idx, val, g, t, w, V, small, scale = (a[keep] for a in (idx, val, g, t, w, V, small,
                                                                     scale))
        if idx.size == 0:
            break
        # Newton step on |H| with its eigenvalues floored (always a descent direction) ...
        floor = np.maximum(1e-8 * scale, 1e-3 * np.abs(w).max(axis=1))
        wp = np.maximum(np.abs(w), floor[:, None])
        d = -(V @ ((V.transpose(0, 2, 1) @ g[:, :, None]) / wp[:, :, None]))[:, :, 0]
        # ... plus a push along negative curvature where the gradient vanishes at a saddle.
        neg = (w[:, 0] <= 0) & small
        d[neg] += 0.3 * V[neg, :, 0]
        step = (d[:, None, :] @ t)[:, 0]
        step *= np.minimum(1.0, 1.0 / np.maximum(np.linalg.norm(step, axis=1), 1e-300))[:, None]
        alpha = np.ones(idx.size)
        pending = np.ones(idx.size, dtype=bool)
        n_act = n[idx]
        for _ls in range(40):
            k = np.flatnonzero(pending)
            if k.size == 0:
                break
            trial = n_act[k] + alpha[k, None] * step[k]
            trial /= np.linalg.norm(trial, axis=1)[:, None]
            fv = f.evaluate(trial, idx[k], order=0)[0]
            ok = fv <= val[k] + 1e-15 * scale[k]
            acc = k[ok]
            n[idx[acc]] = trial[ok]
            pending[acc] = False
            alpha[k[~ok]] *= 0.5
        # points whose line search failed have stagnated: keep them as they are and stop them
        moved = ~pending
        if not moved.all():
            idx = idx[moved]
        if idx.size == 0:
            break
        val, grad, hess = f.evaluate(n[idx], idx)
    return n


def minimise_on_sphere(f: SphereObjective, seeds: list[np.ndarray], tol: float = 1e-11,
                       maxit: int = 60, grid: bool = True) -> np.ndarray:
    """Minimise the even objective ``f`` over the unit sphere at ``N`` independent points.

    Each seed is polished by a Riemannian Newton method (all seeds in one stacked run) and the
    lowest result is kept (ties go to the earliest seed).

    Parameters
    ----------
    f : SphereObjective
        The objective.
    seeds : list of ndarray, each shape (N, 3)
        Starting directors.
    tol : float, default 1e-11
        Relative tolerance of the Riemannian gradient.
    maxit : int, default 60
        Most Newton iterations.
    grid : bool, default True
        Add the best point of a fixed 48-point hemispherical grid as one more seed.

    Returns
    -------
    ndarray, shape (N, 3)
        Unit directors, each a local minimum where the iteration converged.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.director import SphereObjective, minimise_on_sphere
    >>> class Quadratic(SphereObjective):  # f(n) = n.A n: the smallest eigenvector wins
    ...     def evaluate(self, n, idx, order=2):
    ...         A = np.diag([3.0, 1.0, 2.0])
    ...         val = np.einsum("ni,ij,nj->n", n, A, n)
    ...         return (val,) if order < 2 else (val, 2 * n @ A, np.broadcast_to(2 * A,
    ...                                                                        (len(n), 3, 3)))
    >>> np.round(np.abs(minimise_on_sphere(Quadratic(), [np.array([[1.0, 1.0, 1.0]])])), 6)
    array([[0., 1., 0.]])
    """
    N = len(seeds[0])
    seeds = [np.asarray(s, dtype=float) for s in seeds]
    if grid:
        best = np.concatenate([np.argmin(f.values(_GRID, np.arange(i, min(i + 4096, N))), axis=1)
                               for i in range(0, N, 4096)])
        seeds.append(_GRID[best])
    seeds = np.concatenate(seeds)
    n = _newton_on_sphere(_Tiled(f, N), seeds, tol, maxit)
    vals = f.evaluate(n, np.arange(len(n)) % N, order=0)[0].reshape(-1, N)
    best = np.argmin(vals, axis=0)
    return n.reshape(-1, N, 3)[best, np.arange(N)]


def user_directors(field: Callable[[np.ndarray], np.ndarray], X: np.ndarray,
                    ns: int) -> np.ndarray:
    """Evaluate and check a user director field at points.

    Parameters
    ----------
    field : callable
        ``field(X)`` returning ``(N, 3)`` (the same at every helix sample) or ``(N, Ns, 3)``
        finite non-zero vectors.
    X : ndarray, shape (N, 3)
        Reference points (mm).
    ns : int
        Helix samples per point.

    Returns
    -------
    ndarray, shape (N, Ns, 3)
        Unit directors.

    Raises
    ------
    ParameterError
        On a wrong shape, or a zero or non-finite vector.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.director import user_directors
    >>> X = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, 3.0]])
    >>> n0 = user_directors(lambda X: np.tile([0.0, 0.0, 2.0], (len(X), 1)), X, ns=4)
    >>> n0.shape, n0[0, 0]
    ((2, 4, 3), array([0., 0., 1.]))
    """
    n0 = np.asarray(field(X.copy()), dtype=float)
    if n0.shape == (len(X), 3):
        n0 = np.repeat(n0[:, None, :], ns, axis=1)
    if n0.shape != (len(X), ns, 3):
        raise ParameterError(f"director_field returned shape {n0.shape}: allowed (N, 3) or "
                             f"(N, Ns, 3) = ({len(X)}, {ns}, 3) for N points")
    norm = np.linalg.norm(n0, axis=-1, keepdims=True)
    if not np.all(np.isfinite(n0)) or np.any(norm < 1e-12):
        raise ParameterError("director_field returned a zero or non-finite vector: allowed "
                             "finite non-zero vectors (normalised here)")
    return n0 / norm
