"""The local director minimisation over the unit sphere (model 2's director).

Model 2's energy is quartic in the director, so its minimisation is no eigenproblem. An objective
is a :class:`SphereObjective` (even in ``n``, independent at ``N`` points);
:func:`minimise_on_sphere` minimises it by a vectorised Riemannian Newton method on the sphere
started from several seeds (e.g. the previous director, the model-1 eigenvectors, the stretch
direction and the best point of a fixed spherical grid), with a negative-curvature escape, so
that the point it returns is always a local minimum and, in practice, the global one (tested
against a dense search). :func:`tangent_basis` spans the sphere's tangent planes.

Everything is vectorised over points: arrays have a leading axis ``N``; no Python loop per point.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.sphere import tangent_basis
>>> t = tangent_basis(np.array([[0.6, 0.8, 0.0]]))
>>> np.round(t @ np.array([0.6, 0.8, 0.0]), 12) + 0.0  # orthogonal to n
array([[0., 0.]])
"""

from __future__ import annotations

import math

import numpy as np

from clce_fem.model.eigen import eigh2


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
    >>> from clce_fem.model.sphere import tangent_basis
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
    >>> from clce_fem.model.sphere import SphereObjective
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
        >>> from clce_fem.model.sphere import SphereObjective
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
        >>> from clce_fem.model.sphere import SphereObjective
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
    >>> from clce_fem.model.sphere import SphereObjective, minimise_on_sphere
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
