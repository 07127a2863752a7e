"""The relaxed energy: the helix-averaged energy convexified by first-order laminates.

Where the energy ``W`` loses strong ellipticity (:mod:`clce_fem.model.ellipticity`) a simple
laminate of two isochoric phases lowers it:

    W1(F) = min over lam in (0, 1), unit N, a with a . F^-T N = 0 of
            f = lam W(F+) + (1 - lam) W(F-),   F+ = F + (1 - lam) a N^T,  F- = F - lam a N^T.

The phases average to ``F`` and keep its volume (``det`` is constant along ``F + e a N^T``
when ``a . F^-T N = 0``). :func:`relaxed_response` solves this local problem at every point
where ``W`` is not elliptic or a laminate was found before (the point's internal variable,
:class:`Laminate`): a Newton method on the 6 unknowns ``z = (lam, a, phi)`` (``phi`` a chart
of ``N`` on the sphere, re-centred at each iteration), restricted to the constraint's null
space, with its Hessian's eigenvalues floored (a descent direction) and a backtracking line
search; the constraint is restored exactly after each step. A new laminate is searched from
the most negative direction ``(a, N)`` of the acoustic tensor and from 24 further normals,
each at its best of a few amplitudes and fractions, Newton from the lowest
(:mod:`clce_fem.model.laminate_newton`).

With the Lagrangian ``L = f + beta g``, ``g = a . F^-T N``, the relaxed stress is ``dL/dF =
lam P(F+) + (1 - lam) P(F-) + beta dg/dF`` (envelope theorem: the multiplier term is the
pressure-like jump across the laminate) and the consistent tangent follows by implicit
differentiation of the optimality conditions: ``d2L/dF2 - B^T K^-1 B`` with ``K`` the 7x7
KKT matrix in ``(z, beta)`` and ``B = d(dL/dz, g)/dF``. The phase energies, stresses and
tangents come from :func:`clce_fem.model.material.response` (compiled where available). The
ideal energy's relaxed envelope is flat along the laminate: ``K`` is then nearly singular, and
is solved with a small shift (:data:`clce_fem.model.laminate_newton.SHIFT`), which stiffens
the tangent by as much. The local solver itself is :mod:`clce_fem.model.laminate_newton`.
Units: kPa.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.laminate import relaxed_response
>>> from clce_fem.model.material import response
>>> from clce_fem.model.params import make_case
>>> case = make_case("longitudinal")
>>> F = np.diag([1 / 1.5, 1.5, 1.0])[None]  # (e_r, e_theta, e_z): a hoop-stretched wall
>>> n0 = np.array([[0.0, np.sin(t), np.cos(t)] for t in 0.15 * np.sin(np.linspace(0, 6, 8))])
>>> res, lam = relaxed_response(response, F, n0, case.material)
>>> bool(lam.active[0]), bool(res.W[0] < res.W_unrelaxed[0])
(True, True)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from clce_fem.model import laminate_newton
from clce_fem.model.case import Material
from clce_fem.model.ellipticity import acoustic_minimum
from clce_fem.model.laminate_newton import _newton, _search, _stress_tangent

#: Relative curvature ``q / mu`` below which a point without a laminate gets one.
ONSET = -1e-8
#: Without diagnosis, the onset test refines the acoustic minimum only below this (over mu).
SCREEN = 0.1


@dataclass
class Laminate:
    """The laminate at ``n`` points: the internal variable of the relaxed energy.

    Parameters
    ----------
    lam : ndarray, shape (n,)
        Volume fraction of phase ``F+`` (-).
    a : ndarray, shape (n, 3)
        Amplitude (-): the phases differ by ``a N^T``.
    N : ndarray, shape (n, 3)
        Unit normal of the layers (reference configuration).
    active : ndarray of bool, shape (n,)
        Whether the point is laminated (else ``lam, a`` are 0).

    Examples
    --------
    >>> from clce_fem.model.laminate import Laminate
    >>> Laminate.none(3).active.tolist()
    [False, False, False]
    """

    lam: np.ndarray
    a: np.ndarray
    N: np.ndarray
    active: np.ndarray

    @classmethod
    def none(cls, n: int) -> Laminate:
        """No laminate at ``n`` points.

        Examples
        --------
        >>> from clce_fem.model.laminate import Laminate
        >>> Laminate.none(2).N.shape
        (2, 3)
        """
        N = np.zeros((n, 3))
        N[:, 2] = 1.0
        return cls(np.zeros(n), np.zeros((n, 3)), N, np.zeros(n, dtype=bool))

    def take(self, idx: np.ndarray) -> Laminate:
        """The laminates at the points ``idx`` (indices or a mask).

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.laminate import Laminate
        >>> len(Laminate.none(4).take(np.array([0, 2])).lam)
        2
        """
        return Laminate(self.lam[idx].copy(), self.a[idx].copy(), self.N[idx].copy(),
                        self.active[idx].copy())

    def put(self, idx: np.ndarray, other: Laminate) -> None:
        """Set the points ``idx`` from ``other`` (in place).

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.laminate import Laminate
        >>> lam = Laminate.none(3)
        >>> lam.put(np.array([1]), Laminate(np.array([0.5]), np.ones((1, 3)),
        ...                                 np.eye(3)[:1], np.array([True])))
        >>> lam.active.tolist()
        [False, True, False]
        """
        self.lam[idx], self.a[idx], self.N[idx] = other.lam, other.a, other.N
        self.active[idx] = other.active

    def to_arrays(self, prefix: str = "laminate_") -> dict[str, np.ndarray]:
        """The arrays of a checkpoint (:meth:`from_arrays` reads them back).

        Examples
        --------
        >>> from clce_fem.model.laminate import Laminate
        >>> sorted(Laminate.none(2).to_arrays())
        ['laminate_N', 'laminate_a', 'laminate_active', 'laminate_lam']
        """
        return {prefix + k: getattr(self, k) for k in ("lam", "a", "N", "active")}

    @classmethod
    def from_arrays(cls, arrays: dict, prefix: str = "laminate_") -> Laminate | None:
        """The laminates in a checkpoint's arrays, or ``None`` if it has none.

        Examples
        --------
        >>> from clce_fem.model.laminate import Laminate
        >>> Laminate.from_arrays(Laminate.none(2).to_arrays()).lam.tolist()
        [0.0, 0.0]
        >>> Laminate.from_arrays({}) is None
        True
        """
        if prefix + "lam" not in arrays:
            return None
        return cls(*(np.array(arrays[prefix + k]) for k in ("lam", "a", "N")),
                   np.array(arrays[prefix + "active"], dtype=bool))

    def copy(self) -> Laminate:
        """An independent copy.

        Examples
        --------
        >>> from clce_fem.model.laminate import Laminate
        >>> Laminate.none(1).copy().lam.tolist()
        [0.0]
        """
        return self.take(np.arange(len(self.lam)))


@dataclass
class RelaxedResponse:
    """The relaxed material response at ``n`` points (what :func:`relaxed_response` returns).

    Parameters
    ----------
    W, P, C, n
        As :class:`clce_fem.model.material.Response` (kPa); ``n`` the directors of the
        unrelaxed state (the laminate's phases have their own).
    W_unrelaxed : ndarray, shape (n,)
        The energy without microstructure (kPa).
    q : ndarray, shape (n,)
        The unrelaxed energy's minimum isochoric rank-one curvature (kPa; NaN where not
        evaluated).
    q_normal : ndarray, shape (n, 3)
        Its normal.
    iterations : int
        Newton iterations of the local solver (the largest over the points).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.laminate import RelaxedResponse
    >>> RelaxedResponse(np.zeros(1), np.zeros((1, 3, 3)), None, np.zeros((1, 1, 3)),
    ...                 np.zeros(1), np.ones(1), np.eye(3)[:1], 0).iterations
    0
    """

    W: np.ndarray
    P: np.ndarray
    C: np.ndarray | None
    n: np.ndarray
    W_unrelaxed: np.ndarray
    q: np.ndarray
    q_normal: np.ndarray
    iterations: int


def unrelaxed(mat: Material) -> Material:
    """The same material with the pointwise energy (the laminate's phases use it).

    Examples
    --------
    >>> from clce_fem.model.laminate import unrelaxed
    >>> from clce_fem.model.params import Material
    >>> unrelaxed(Material(mu=350.0, relaxation="laminate")).relaxation
    'none'
    """
    return dataclasses.replace(mat, relaxation="none")


def relaxed_response(energy: Callable, F: np.ndarray, n0: np.ndarray, mat: Material,
                     start: Laminate | None = None, n_prev: np.ndarray | None = None,
                     tangent: bool = True, diagnose: bool = True, compiled: bool = False,
                     onset: bool = True) -> tuple[RelaxedResponse, Laminate]:
    """The first-order laminate relaxation of the helix-averaged energy at ``F``.

    Parameters
    ----------
    energy : callable
        The pointwise energy: ``energy(F, n0, mat, n_prev, tangent=...)`` returns an object
        with ``W``, ``P``, ``C`` (``(n, 3, 3, 3, 3)``) and the directors ``n``, as
        :func:`clce_fem.model.material.response` (what :mod:`clce_fem.model.material` passes).
    F : ndarray, shape (n, 3, 3)
        Deformation gradients (the isochoric part, for an incompressible solid).
    n0 : ndarray, shape (n, Ns, 3) or (Ns, 3)
        Programmed directors.
    mat : Material
        The elastomer; its ``relaxation`` is not read (the phases use the pointwise energy).
    start : Laminate, optional
        The points' last converged laminates (warm start); ``None``: none.
    n_prev : ndarray, shape like ``n0``, optional
        Previous directors (start the director minimisation).
    tangent : bool, default True
        Compute the consistent tangent ``C``.
    diagnose : bool, default True
        The pointwise energy's ellipticity ``q`` at every point; False: only where there is no
        laminate yet (the onset test; ``q`` is NaN at laminated points).
    onset : bool, default True
        Test the points without a laminate for its onset; False: ``start`` holds the local
        solutions at this very ``F`` (a Jacobian at the state of the last residual), so only
        the laminated points are solved again.
    compiled : bool, default False
        Solve the local problems in C (:func:`clce_fem.model.laminate_newton.compiled`): only
        for ``energy`` the neo-classical :func:`~clce_fem.model.material.response` with model
        1's directors (what :mod:`clce_fem.model.material` passes where the kernel is built).

    Returns
    -------
    RelaxedResponse
        ``W``, ``P``, ``C`` of the relaxed energy (kPa), with the unrelaxed energy and its
        ellipticity ``q`` for reference.
    Laminate
        The laminates found (``active`` False where the pointwise energy is kept).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.laminate import relaxed_response
    >>> from clce_fem.model.material import response
    >>> from clce_fem.model.params import Material
    >>> res, lam = relaxed_response(response, np.eye(3)[None], np.array([[0.0, 0.0, 1.0]]),
    ...                             Material(mu=350.0))
    >>> bool(lam.active[0]), round(float(res.W[0]), 6)  # elliptic at rest: no laminate
    (False, 525.0)
    """
    F = np.asarray(F, dtype=float)
    n = len(F)
    n0 = np.broadcast_to(n0, (n,) + np.shape(n0)[-2:]) if np.ndim(n0) == 2 else np.asarray(n0)
    base_mat = unrelaxed(mat)
    base = energy(F, n0, base_mat, n_prev, tangent=True)
    lam = Laminate.none(n) if start is None else start.copy()
    # the onset test where there is no laminate yet (and, to diagnose, everywhere)
    look = np.ones(n, dtype=bool) if diagnose else ~lam.active & onset
    q, qN, qa = np.full(n, np.nan), lam.N.copy(), np.zeros((n, 3))
    if np.any(look):
        q[look], qN[look], qa[look] = acoustic_minimum(
            F[look], base.C[look], lam.N[look], np.inf if diagnose else SCREEN * mat.mu)
    new = look & ~lam.active & (q < ONSET * mat.mu)
    W, P = base.W.copy(), base.P.copy()
    C = base.C.copy() if tangent else None
    its = 0
    idx = np.flatnonzero(lam.active | new)
    if len(idx) and compiled:
        sl, sa, sN, keep, Wr, Pr, Cr, its = laminate_newton.compiled(
            F[idx], n0[idx], base.n[idx], base_mat, base.W[idx], base.C[idx], new[idx],
            qN[idx], qa[idx], (lam.lam[idx], lam.a[idx], lam.N[idx]), tangent)
        rows = idx[keep]
        W[rows], P[rows] = Wr[keep], Pr[keep]
        if tangent:
            C[rows] = Cr[keep]
        _store(lam, idx, keep, sl, sa, sN, qN)
    elif len(idx):
        sl, sa, sN = lam.lam[idx], lam.a[idx], lam.N[idx]
        fresh = new[idx]
        if np.any(fresh):
            f_idx = idx[fresh]
            sl[fresh], sa[fresh], sN[fresh] = _search(energy, F[f_idx], n0[f_idx], base_mat,
                                                     base.n[f_idx], base.C[f_idx], qN[f_idx],
                                                     qa[f_idx])
        m = np.einsum("nji,nj->ni", np.linalg.inv(F[idx]), sN)
        sa = sa - (np.einsum("ni,ni->n", sa, m) / np.einsum("ni,ni->n", m, m))[:, None] * m
        ph, its = _newton(energy, F[idx], n0[idx], base_mat, base.n[idx], sl, sa, sN)
        keep = ((ph.f < base.W[idx] - 1e-12 * mat.mu) & (ph.lam > 1e-5) & (ph.lam < 1 - 1e-5)
                & (np.linalg.norm(ph.a, axis=1) > 1e-8))
        rows = idx[keep]
        if len(rows):
            Pr, Cr = _stress_tangent(F[rows], ph.subset(keep), tangent, mat.mu)
            W[rows], P[rows] = ph.f[keep], Pr
            if tangent:
                C[rows] = Cr
        _store(lam, idx, keep, ph.lam, ph.a, ph.N, qN)
    return RelaxedResponse(W, P, C, base.n, base.W, q, qN, its), lam


def _store(lam: Laminate, idx, keep, sl, sa, sN, qN) -> None:
    """The converged laminates at the points ``idx``; none where ``keep`` is False."""
    lam.lam[idx] = np.where(keep, sl, 0.0)
    lam.a[idx] = np.where(keep[:, None], sa, 0.0)
    lam.N[idx] = np.where(keep[:, None], sN, qN[idx])
    lam.active[idx] = keep


def level_energy(energy: Callable, level: int) -> Callable:
    """The energy relaxed by laminates of order ``level`` (laminates within laminates).

    Level 0 is ``energy`` itself; level ``k`` is :func:`relaxed_response` applied to level
    ``k - 1``, its laminates searched afresh at every evaluation (a reference for single
    points: each evaluation of level ``k`` solves the local problems of every level below).

    Parameters
    ----------
    energy : callable
        The pointwise energy, as for :func:`relaxed_response`.
    level : int
        The order (``>= 0``).

    Returns
    -------
    callable
        ``f(F, n0, mat, n_prev=None, tangent=True)`` returning a :class:`RelaxedResponse`
        (level 0: what ``energy`` returns).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.laminate import level_energy
    >>> from clce_fem.model.material import response
    >>> from clce_fem.model.params import Material
    >>> F = np.diag([1.05, 1.05, 1 / 1.05**2])[None]  # the ideal energy's fully soft regime
    >>> n0, mat = np.array([[0.0, 0.0, 1.0]]), Material(mu=2.0, r=5.5, alpha=0.0)
    >>> [round(float(level_energy(response, k)(F, n0, mat).W[0]), 4) for k in (1, 2)]
    [3.0073, 3.0]
    """
    if level <= 0:
        return energy
    below = level_energy(energy, level - 1)

    def relaxed(F, n0, mat, n_prev=None, tangent=True):
        return relaxed_response(below, F, n0, mat, None, n_prev, tangent)[0]

    return relaxed
