"""Strong ellipticity of an incompressible energy: the isochoric acoustic tensor's minimum.

At a deformation gradient ``F`` with tangent ``C = d2W/dF2``, a rank-one perturbation
``F + e a N^T`` stays isochoric when ``a . F^-T N = 0`` (``det`` is then constant along the
line), and its curvature is

    q(a, N) = (a (x) N) : C : (a (x) N) = a . Q(N) a,     Q(N)_ik = C_iJkL N_J N_L,

the acoustic tensor ``Q`` restricted to the plane ``a ⊥ F^-T N``. The energy is strongly
elliptic at ``F`` when ``q > 0`` for every unit ``N`` and unit ``a`` in that plane: where it is
not, the energy is lowered by microstructure (:mod:`clce_fem.model.laminate`).

:func:`acoustic_minimum` finds ``min q`` per point: the smallest eigenvalue of the projected
2x2 acoustic tensor on a fixed set of :data:`N_DIRECTIONS` nearly uniform directions of the
unit hemisphere (``N`` and ``-N`` give the same ``q``), then a local refinement of the
:data:`STARTS` lowest: a pattern search on the sphere, which moves to the lowest of the eight
neighbours at angle ``h`` in the tangent plane (diagonals included: ``q`` has kinks where the
two eigenvalues cross) while one is lower, at most three times, then halves ``h``,
:data:`REFINEMENTS` times from half the grid's spacing. Units: those of ``C`` (kPa).

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.ellipticity import acoustic_minimum
>>> from clce_fem.model.material import response
>>> from clce_fem.model.params import Material
>>> mat = Material(mu=350.0, r=1.0, alpha=0.0)  # neo-Hookean: elliptic everywhere
>>> res = response(np.diag([1.5, 1.0, 1 / 1.5])[None], np.array([[0.0, 0.0, 1.0]]), mat)
>>> q, N, a = acoustic_minimum(np.diag([1.5, 1.0, 1 / 1.5])[None], res.C)
>>> bool(q[0] > 0)
True
"""

from __future__ import annotations

import math

import numpy as np

from clce_fem.model import ckernel
from clce_fem.model.sphere import _fibonacci_hemisphere, tangent_basis

#: Directions ``N`` of the fixed search set on the unit hemisphere.
N_DIRECTIONS = 48
#: The lowest directions of the fixed set that the pattern search refines.
STARTS = 3
#: Halvings of the pattern search's angle after the fixed set.
REFINEMENTS = 7

_DIRS = _fibonacci_hemisphere(N_DIRECTIONS)
#: The pattern search's eight neighbours, in the tangent plane's basis (the diagonals too: at a
#: crossing of the acoustic tensor's two eigenvalues ``q`` has a kink along any direction).
_COMPASS = np.array([[math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)] for k in range(8)])
_SPACING = math.sqrt(2 * math.pi / N_DIRECTIONS)  # rad: the set's typical spacing


def projected_curvature(F: np.ndarray, C: np.ndarray, N: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Smallest isochoric rank-one curvature for given normals, and its amplitude direction.

    Parameters
    ----------
    F : ndarray, shape (n, 3, 3)
        Deformation gradients.
    C : ndarray, shape (n, 3, 3, 3, 3) or (n, 9, 9)
        Tangents ``d2W/dF2`` (kPa).
    N : ndarray, shape (n, d, 3)
        ``d`` unit normals per point.

    Returns
    -------
    q : ndarray, shape (n, d)
        ``min_a a . Q(N) a`` over unit ``a ⊥ F^-T N`` (kPa).
    a : ndarray, shape (n, d, 3)
        The minimising unit ``a``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.ellipticity import projected_curvature
    >>> C = np.einsum("ik,jl->ijkl", np.eye(3), np.eye(3))[None]  # W = |F|^2 / 2
    >>> q, a = projected_curvature(np.eye(3)[None], C, np.array([[[0.0, 0.0, 1.0]]]))
    >>> float(q[0, 0]), abs(float(a[0, 0, 2]))
    (1.0, 0.0)
    """
    n, d = N.shape[:2]
    C4 = np.asarray(C).reshape(n, 3, 3, 3, 3)
    Cik = np.ascontiguousarray(C4.transpose(0, 1, 3, 2, 4)).reshape(n, 9, 9)  # (ik, JL)
    NN = (N[:, :, :, None] * N[:, :, None, :]).reshape(n, d, 9)
    Q = np.matmul(NN, Cik.transpose(0, 2, 1)).reshape(n, d, 3, 3)  # Q_ik = C_iJkL N_J N_L
    m = np.matmul(N, np.linalg.inv(F))  # (F^-T N)_i = N_J Finv_Ji
    m /= np.linalg.norm(m, axis=2)[:, :, None]
    t = tangent_basis(m.reshape(-1, 3)).reshape(n, d, 2, 3)
    tQ = np.matmul(t, Q)  # (n, d, 2, 3)
    q00 = np.sum(tQ[:, :, 0] * t[:, :, 0], axis=-1)
    q11 = np.sum(tQ[:, :, 1] * t[:, :, 1], axis=-1)
    q01 = 0.5 * (np.sum(tQ[:, :, 0] * t[:, :, 1], axis=-1)
                 + np.sum(tQ[:, :, 1] * t[:, :, 0], axis=-1))
    half, dif = 0.5 * (q00 + q11), 0.5 * (q00 - q11)
    rad = np.sqrt(dif**2 + q01**2)
    q = half - rad
    # the eigenvector of the smaller eigenvalue: angle phi with tan(2 phi) = 2 q01 / (q00 - q11)
    phi = 0.5 * np.arctan2(-2 * q01, -(q00 - q11))
    a = np.cos(phi)[..., None] * t[:, :, 0] + np.sin(phi)[..., None] * t[:, :, 1]
    return q, a


def acoustic_minimum(F: np.ndarray, C: np.ndarray, start: np.ndarray | None = None,
                     screen: float = np.inf) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The minimum over unit ``N`` of the isochoric rank-one curvature ``q(a, N)``, per point.

    Parameters
    ----------
    F : ndarray, shape (n, 3, 3)
        Deformation gradients.
    C : ndarray, shape (n, 3, 3, 3, 3) or (n, 9, 9)
        Tangents ``d2W/dF2`` (kPa).
    start : ndarray, shape (n, 3), optional
        An extra candidate normal per point (the last minimiser), searched with the fixed set.
    screen : float, default inf
        Points whose minimum over the fixed set is above it (kPa) are not refined, and a
        candidate is left at the refinement whose angle is ``2^-k`` of the first when above
        ``2^-k screen``: a test for the loss of ellipticity needs the minimum only where it is
        near 0 (the fixed set's gap to the minimum, below ``screen``, shrinks with the angle).

    Returns
    -------
    q : ndarray, shape (n,)
        The minimum curvature (kPa): negative where strong ellipticity is lost.
    N : ndarray, shape (n, 3)
        Its normal.
    a : ndarray, shape (n, 3)
        Its amplitude direction (unit, ``a . F^-T N = 0``).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.ellipticity import acoustic_minimum
    >>> C = np.einsum("ik,jl->ijkl", np.eye(3), np.eye(3))[None]
    >>> q, N, a = acoustic_minimum(np.eye(3)[None], C)
    >>> round(float(q[0]), 12)
    1.0
    """
    F = np.asarray(F, dtype=float)
    n = len(F)
    if ckernel.available():
        return _compiled(F, np.reshape(C, (n, 3, 3, 3, 3)), _DIRS, start, REFINEMENTS,
                                0.5 * _SPACING, screen)
    dirs = np.broadcast_to(_DIRS, (n,) + _DIRS.shape)
    if start is not None:
        dirs = np.concatenate([dirs, np.asarray(start, dtype=float)[:, None, :]], axis=1)
    q, a = projected_curvature(F, C, dirs)
    rows = np.arange(n)
    order = np.argsort(q, axis=1)
    best_q, best_N, best_a = (q[rows, order[:, 0]], dirs[rows, order[:, 0]].copy(),
                              a[rows, order[:, 0]])
    near = best_q <= screen
    for k in order[:, :STARTS].T if np.any(near) else []:  # each of the lowest, refined
        cq, cN, ca = q[rows, k], dirs[rows, k].copy(), a[rows, k]
        h, bound = 0.5 * _SPACING, screen
        for _ in range(REFINEMENTS):
            live = cq <= bound  # a candidate above the halved screen cannot reach 0
            if not np.any(live):
                break
            for _move in range(3):  # move while a neighbour is lower, then halve the angle
                t = tangent_basis(cN)
                c, s = math.cos(h), math.sin(h)
                cand = c * cN[:, None, :] + s * np.einsum("dk,nki->ndi", _COMPASS, t)
                qc, ac = projected_curvature(F, C, cand)
                j = np.argmin(qc, axis=1)
                better = (qc[rows, j] < cq) & live
                cq = np.where(better, qc[rows, j], cq)
                cN = np.where(better[:, None], cand[rows, j], cN)
                ca = np.where(better[:, None], ac[rows, j], ca)
                if not np.any(better):
                    break
            h, bound = 0.5 * h, 0.5 * bound
        lower = (cq < best_q) & near
        best_q = np.where(lower, cq, best_q)
        best_N = np.where(lower[:, None], cN, best_N)
        best_a = np.where(lower[:, None], ca, best_a)
    return best_q, best_N, best_a


def _compiled(F: np.ndarray, C: np.ndarray, dirs: np.ndarray, start: np.ndarray | None,
              refine: int, h0: float, screen: float = np.inf
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The compiled twin of ``ellipticity.acoustic_minimum`` (needs the kernel).

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    C : ndarray, shape (N, 3, 3, 3, 3)
        Tangents (kPa).
    dirs : ndarray, shape (d, 3)
        The fixed set of unit normals.
    start : ndarray, shape (N, 3), or None
        One more candidate normal per point.
    refine : int
        Halvings of the pattern search's angle.
    h0 : float
        Its first angle (rad).
    screen : float, default inf
        No refinement where the fixed set's minimum is above it (kPa).

    Returns
    -------
    tuple
        ``q (N,)`` (kPa), ``N (N, 3)``, ``a (N, 3)``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.ellipticity import _compiled
    >>> C = np.einsum("ik,jl->ijkl", np.eye(3), np.eye(3))[None]
    >>> q, N, a = _compiled(np.eye(3)[None], C, np.eye(3), None, 4, 0.3)
    >>> round(float(q[0]), 12)
    1.0
    """
    lib = ckernel._load()
    F, C, dirs = ckernel._c(F), ckernel._c(C), ckernel._c(dirs)
    n = len(F)
    q, Nout, aout = np.empty(n), np.empty((n, 3)), np.empty((n, 3))
    start = None if start is None else ckernel._c(start)
    bad = lib.clce_acoustic(n, F, C, len(dirs), dirs, ckernel._ptr(start), refine, h0,
                            float(screen), q, Nout, aout)
    if bad >= 0:
        raise FloatingPointError(f"singular F at point {bad}")
    return q, Nout, aout
