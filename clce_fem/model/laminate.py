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
search; the constraint is restored exactly after each step. A new laminate starts from the
most negative direction ``(a, N)`` of the acoustic tensor at ``lam = 1/2``, its amplitude the
best of :data:`AMPLITUDES`.

With the Lagrangian ``L = f + beta g``, ``g = a . F^-T N``, the relaxed stress is ``dL/dF =
lam P(F+) + (1 - lam) P(F-) + beta dg/dF`` (envelope theorem: the multiplier term is the
pressure-like jump across the laminate) and the consistent tangent follows by implicit
differentiation of the optimality conditions: ``d2L/dF2 - B^T K^-1 B`` with ``K`` the 7x7
KKT matrix in ``(z, beta)`` and ``B = d(dL/dz, g)/dF``. The phase energies, stresses and
tangents come from :func:`clce_fem.model.material.response` (compiled where available). The
ideal energy's relaxed envelope is flat along the laminate: ``K`` is then nearly singular, and
is solved with a small shift (:data:`SHIFT`), which stiffens the tangent by as much.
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

from clce_fem.model.case import Material
from clce_fem.model.ellipticity import acoustic_minimum, projected_curvature
from clce_fem.model.sphere import _fibonacci_hemisphere, tangent_basis

#: Amplitudes ``|a|`` tried for a new laminate (at ``lam = 1/2``).
AMPLITUDES = (0.05, 0.1, 0.2, 0.35, 0.6, 0.9, 1.3, 1.8, 2.4)
#: Volume fractions tried for a new laminate.
FRACTIONS = (0.2, 0.5, 0.8)
#: Normals (nearly uniform on the hemisphere) from which a new laminate is also started.
START_NORMALS = 24
_NORMALS = _fibonacci_hemisphere(START_NORMALS)
#: Starts of the search for a new laminate that Newton follows (the lowest by amplitude scan),
#: and their iteration limit.
STARTS, SEARCH_ITERATIONS = 8, 25
#: Relative curvature ``q / mu`` below which a point without a laminate gets one.
ONSET = -1e-8
#: Without diagnosis, the onset test refines the acoustic minimum only below this (over mu).
SCREEN = 0.1
#: Newton's tolerance on the reduced gradient (relative to ``mu``) and its iteration limit.
GRADIENT_TOL, MAX_ITERATIONS = 1e-10, 60
#: The shift (relative to ``mu``) of the KKT matrix in the tangent: the flat laminate direction.
SHIFT = 1e-9
_STATS = None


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


def _phases(F, lam, a, N):
    D = a[:, :, None] * N[:, None, :]
    return F + (1 - lam)[:, None, None] * D, F - lam[:, None, None] * D, D


class _Phases:
    """Energies, stresses and tangents of both phases of laminates at their points."""

    def __init__(self, energy, F, n0, mat, n_prev, lam, a, N, tangent=True):
        Fp, Fm, self.D = _phases(F, lam, a, N)
        k = len(F)
        res = energy(np.concatenate([Fp, Fm]), np.concatenate([n0, n0]), mat,
                       None if n_prev is None else np.concatenate([n_prev, n_prev]),
                       tangent=tangent)
        self.lam, self.a, self.N = lam, a, N
        self.W = res.W[:k], res.W[k:]
        self.P = res.P[:k], res.P[k:]
        if tangent:
            self.C = res.C[:k].reshape(k, 9, 9), res.C[k:].reshape(k, 9, 9)
        self.f = lam * self.W[0] + (1 - lam) * self.W[1]

    def subset(self, idx: np.ndarray) -> _Phases:
        sub = _Phases.__new__(_Phases)
        for name in ("lam", "a", "N", "D", "f"):
            setattr(sub, name, getattr(self, name)[idx])
        for name in ("W", "P", "C"):
            setattr(sub, name, tuple(x[idx] for x in getattr(self, name)))
        return sub


def _derivatives(F: np.ndarray, ph: _Phases):
    """Gradient ``L_z``, Hessian ``L_zz``, constraint gradient ``g_z`` and ``beta``."""
    k, lam, a, N, D = len(F), ph.lam, ph.a, ph.N, ph.D
    l1 = lam * (1 - lam)
    dP = ph.P[0] - ph.P[1]
    Pbar = lam[:, None, None] * ph.P[0] + (1 - lam)[:, None, None] * ph.P[1]
    Cbar = lam[:, None, None] * ph.C[0] + (1 - lam)[:, None, None] * ph.C[1]
    Chat = (1 - lam)[:, None, None] * ph.C[0] + lam[:, None, None] * ph.C[1]
    dC = ph.C[0] - ph.C[1]
    t = tangent_basis(N)
    J = np.zeros((k, 3, 3, 5))  # dD / d(a, phi)
    for i in range(3):
        J[:, i, :, i] = N
    J[:, :, :, 3] = a[:, :, None] * t[:, None, 0]
    J[:, :, :, 4] = a[:, :, None] * t[:, None, 1]
    J = J.reshape(k, 9, 5)
    d = D.reshape(k, 9)
    fD = l1[:, None, None] * dP
    flam = ph.W[0] - ph.W[1] - np.einsum("nij,nij->n", Pbar, D)
    grad = np.concatenate([flam[:, None], np.einsum("npw,np->nw", J, fD.reshape(k, 9))], axis=1)
    H = np.zeros((k, 6, 6))
    H[:, 0, 0] = -2 * np.einsum("nij,nij->n", dP, D) + np.einsum("np,npq,nq->n", d, Cbar, d)
    flamD = (1 - 2 * lam)[:, None] * dP.reshape(k, 9) - l1[:, None] * np.einsum("npq,nq->np",
                                                                               dC, d)
    H[:, 0, 1:] = H[:, 1:, 0] = np.einsum("npw,np->nw", J, flamD)
    H[:, 1:, 1:] = l1[:, None, None] * (J.transpose(0, 2, 1) @ (Chat @ J))
    fDt = np.einsum("nij,nsj->nis", fD, t)  # f_D[i, :] . t_s
    H[:, 1:4, 4:6] += fDt
    H[:, 4:6, 1:4] += fDt.transpose(0, 2, 1)
    aDN = np.einsum("ni,nij,nj->n", a, fD, N)
    H[:, 4, 4] -= aDN
    H[:, 5, 5] -= aDN
    Fi = np.linalg.inv(F)
    m = np.einsum("nji,nj->ni", Fi, N)  # F^-T N
    c = np.einsum("nij,nj->ni", Fi, a)  # F^-1 a
    g = np.einsum("ni,ni->n", a, m)
    gz = np.concatenate([np.zeros((k, 1)), m, np.einsum("ni,nsi->ns", c, t)], axis=1)
    beta = -np.einsum("nw,nw->n", gz, grad) / np.einsum("nw,nw->n", gz, gz)
    Hg = np.zeros((k, 6, 6))
    FiTt = np.einsum("nji,nsj->nis", Fi, t)  # (F^-T t_s)_i
    Hg[:, 1:4, 4:6] = FiTt
    Hg[:, 4:6, 1:4] = FiTt.transpose(0, 2, 1)
    Hg[:, 4, 4] = Hg[:, 5, 5] = -g
    H += beta[:, None, None] * Hg
    extra = dict(J=J, dP=dP, Pbar=Pbar, Cbar=Cbar, dC=dC, l1=l1, m=m, c=c, Fi=Fi, t=t, d=d)
    return grad + beta[:, None] * gz, H, gz, beta, extra


def _null_space(gz: np.ndarray) -> np.ndarray:
    """An orthonormal basis ``(k, 6, 5)`` of the plane orthogonal to each ``g_z``: the
    columns but one of the Householder reflection that maps ``g_z`` to a coordinate axis."""
    k = len(gz)
    v = gz / np.linalg.norm(gz, axis=1)[:, None]
    axis = np.argmax(np.abs(v), axis=1)
    w = v.copy()
    w[np.arange(k), axis] -= np.sign(v[np.arange(k), axis])
    H = np.eye(6) - 2 * w[:, :, None] * w[:, None, :] / np.einsum("ni,ni->n", w, w)[:, None, None]
    keep = np.argsort(np.arange(6)[None, :] == axis[:, None], axis=1, kind="stable")[:, :5]
    return np.take_along_axis(H, keep[:, None, :], axis=2)


def _step(F, lam, a, N, dz, scale):
    """The trial laminate ``z + scale dz``, with the constraint ``a . F^-T N = 0`` restored."""
    s = scale[:, None]
    t = tangent_basis(N)
    lam2 = np.clip(lam + s[:, 0] * dz[:, 0], 1e-6, 1 - 1e-6)
    a2 = a + s * dz[:, 1:4]
    N2 = N + (s * dz[:, 4:5]) * t[:, 0] + (s * dz[:, 5:6]) * t[:, 1]
    N2 /= np.linalg.norm(N2, axis=1)[:, None]
    m = np.einsum("nji,nj->ni", np.linalg.inv(F), N2)
    a2 -= (np.einsum("ni,ni->n", a2, m) / np.einsum("ni,ni->n", m, m))[:, None] * m
    return lam2, a2, N2


def _search(energy, F, n0, mat, n_prev, C, N, adir):
    """The best laminates from several starts: the acoustic tensor's most negative direction
    ``(adir, N)`` and the softest ``a`` of each of :data:`START_NORMALS`, each at its best
    amplitude of :data:`AMPLITUDES` and fraction of :data:`FRACTIONS`; Newton from the
    :data:`STARTS` lowest."""
    k = len(F)
    grid = np.broadcast_to(_NORMALS, (k,) + _NORMALS.shape)
    dirs = np.concatenate([N[:, None], grid], axis=1)
    _, adirs = projected_curvature(F, C, dirs)
    adirs[:, 0] = adir
    nd = dirs.shape[1]
    best, amp = np.full((k, nd), np.inf), np.zeros((k, nd))
    frac = np.full((k, nd), 0.5)
    Fr, n0r = np.repeat(F, nd, axis=0), np.repeat(n0, nd, axis=0)
    nr = None if n_prev is None else np.repeat(n_prev, nd, axis=0)
    for lam in FRACTIONS:
        for s in AMPLITUDES:
            f = _Phases(energy, Fr, n0r, mat, nr, np.full(k * nd, lam), s * adirs.reshape(-1, 3),
                        dirs.reshape(-1, 3), False).f.reshape(k, nd)
            better = f < best
            amp[better], frac[better], best[better] = s, lam, f[better]
    top = np.argsort(best, axis=1)[:, :STARTS]
    rows = np.arange(k)[:, None]
    a0 = (amp[rows, top][:, :, None] * adirs[rows, top]).reshape(-1, 3)
    N0 = dirs[rows, top].reshape(-1, 3)
    nr = None if n_prev is None else np.repeat(n_prev, STARTS, axis=0)
    ph, _ = _newton(energy, np.repeat(F, STARTS, axis=0), np.repeat(n0, STARTS, axis=0), mat, nr,
                    frac[rows, top].ravel(), a0, N0, SEARCH_ITERATIONS)
    j = np.argmin(ph.f.reshape(k, STARTS), axis=1) + STARTS * np.arange(k)
    return ph.lam[j], ph.a[j], ph.N[j]


def _newton(energy, F, n0, mat, n_prev, lam, a, N, max_iterations=MAX_ITERATIONS):
    """Minimise the laminate energy from ``(lam, a, N)``: the final phases and iterations."""
    mu = mat.mu
    ph = _Phases(energy, F, n0, mat, n_prev, lam, a, N)
    todo = np.arange(len(F))
    for it in range(max_iterations):
        grad, H, gz, _, _ = _derivatives(F[todo], ph.subset(todo))
        Z = _null_space(gz)
        gr = np.einsum("nwv,nw->nv", Z, grad)
        done = np.linalg.norm(gr, axis=1) <= GRADIENT_TOL * mu
        if np.all(done):
            return ph, it
        todo, Z, gr, H = todo[~done], Z[~done], gr[~done], H[~done]
        Hr = Z.transpose(0, 2, 1) @ H @ Z
        ev, V = np.linalg.eigh(Hr)
        floor = 1e-6 * np.maximum(np.abs(ev).max(axis=1), mu * 1e-6)[:, None]
        ev = np.maximum(np.abs(ev), floor)  # a descent direction where H is not convex
        dr = -np.einsum("nvk,nk,nuk,nu->nv", V, 1 / ev, V, gr)
        dz = np.einsum("nwv,nv->nw", Z, dr)
        big = np.maximum(np.abs(dz[:, 0]) / 0.25, np.linalg.norm(dz[:, 1:], axis=1) / 0.5)
        scale = 1 / np.maximum(big, 1.0)
        slope = np.einsum("nv,nv->n", gr, dr)
        f0 = ph.f[todo]
        pending = np.ones(len(todo), dtype=bool)
        for _ in range(12):  # backtracking (Armijo)
            idx = np.flatnonzero(pending)
            trial = _step(F[todo[idx]], ph.lam[todo[idx]], ph.a[todo[idx]], ph.N[todo[idx]],
                          dz[idx], scale[idx])
            tph = _Phases(energy, F[todo[idx]], n0[todo[idx]], mat,
                          None if n_prev is None else n_prev[todo[idx]], *trial)
            ok = tph.f <= f0[idx] + 1e-4 * scale[idx] * slope[idx] + 1e-14 * mu
            _assign(ph, todo[idx[ok]], tph, ok)
            pending[idx[ok]] = False
            scale[idx[~ok]] *= 0.5
            if not np.any(pending):
                break
        if np.any(pending):  # no decrease along the step: at the round-off floor
            todo = todo[~pending]
            if len(todo) == 0:
                return ph, it + 1
    return ph, max_iterations


def _assign(ph: _Phases, rows: np.ndarray, new: _Phases, ok: np.ndarray) -> None:
    """Copy the accepted trial laminates ``new[ok]`` into ``ph`` at ``rows``."""
    for name in ("lam", "a", "N", "D", "f"):
        getattr(ph, name)[rows] = getattr(new, name)[ok]
    for name in ("W", "P", "C"):
        for mine, theirs in zip(getattr(ph, name), getattr(new, name), strict=True):
            mine[rows] = theirs[ok]


def _stress_tangent(F: np.ndarray, ph: _Phases, tangent: bool, mu: float):
    """The relaxed stress ``dL/dF`` and, with ``tangent``, ``d2L/dF2 - B^T K^-1 B``."""
    k = len(F)
    grad, H, gz, beta, x = _derivatives(F, ph)
    m, c, Fi = x["m"], x["c"], x["Fi"]
    gF = -(m[:, :, None] * c[:, None, :])
    P = x["Pbar"] + beta[:, None, None] * gF
    if not tangent:
        return P, None
    gFF = (np.einsum("nli,nk,nj->nijkl", Fi, m, c) + np.einsum("ni,njk,nl->nijkl", m, Fi, c))
    LFF = x["Cbar"] + beta[:, None, None] * gFF.reshape(k, 9, 9)
    B = np.zeros((k, 7, 9))
    B[:, 0] = (x["dP"].reshape(k, 9) - np.einsum("npq,nq->np", x["Cbar"], x["d"]))
    B[:, 1:6] = x["l1"][:, None, None] * np.einsum("npq,nqw->nwp", x["dC"], x["J"])
    for i in range(3):  # the multiplier's term: d(dg/dF)/da_i = -m (x) F^-1 e_i
        B[:, 1 + i] -= beta[:, None] * (m[:, :, None] * Fi[:, None, :, i]).reshape(k, 9)
    FiTt = np.einsum("nji,nsj->nsi", Fi, x["t"])
    for s in range(2):  # d(dg/dF)/dphi_s = -(F^-T t_s) (x) F^-1 a
        B[:, 4 + s] -= beta[:, None] * (FiTt[:, s, :, None] * c[:, None, :]).reshape(k, 9)
    B[:, 6] = gF.reshape(k, 9)
    K = np.zeros((k, 7, 7))
    K[:, :6, :6] = H + SHIFT * mu * np.eye(6)
    K[:, :6, 6] = K[:, 6, :6] = gz
    C = LFF - np.einsum("nap,nab->npb", B, np.linalg.solve(K, B))
    return P, C.reshape(k, 3, 3, 3, 3)


def relaxed_response(energy: Callable, F: np.ndarray, n0: np.ndarray, mat: Material,
                     start: Laminate | None = None, n_prev: np.ndarray | None = None,
                     tangent: bool = True, diagnose: bool = True
                     ) -> tuple[RelaxedResponse, Laminate]:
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
    look = np.ones(n, dtype=bool) if diagnose else ~lam.active
    q, qN, qa = np.full(n, np.nan), lam.N.copy(), np.zeros((n, 3))
    if np.any(look):
        q[look], qN[look], qa[look] = acoustic_minimum(
            F[look], base.C[look], lam.N[look], np.inf if diagnose else SCREEN * mat.mu)
    new = look & ~lam.active & (q < ONSET * mat.mu)
    W, P = base.W.copy(), base.P.copy()
    C = base.C.copy() if tangent else None
    its = 0
    idx = np.flatnonzero(lam.active | new)
    if len(idx):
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
        if _STATS is not None:
            _STATS.append((int(fresh.sum()), int((fresh & ~keep).sum()),
                           float(np.min(q[idx[fresh & ~keep]], initial=0)) / mat.mu))
        rows = idx[keep]
        if len(rows):
            Pr, Cr = _stress_tangent(F[rows], ph.subset(keep), tangent, mat.mu)
            W[rows], P[rows] = ph.f[keep], Pr
            if tangent:
                C[rows] = Cr
        lam.lam[idx] = np.where(keep, ph.lam, 0.0)
        lam.a[idx] = np.where(keep[:, None], ph.a, 0.0)
        lam.N[idx] = np.where(keep[:, None], ph.N, qN[idx])
        lam.active[idx] = keep
    return RelaxedResponse(W, P, C, base.n, base.W, q, qN, its), lam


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
