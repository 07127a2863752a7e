"""The local problem of the relaxed energy: a first-order laminate's energy, its Newton method
and its consistent stress and tangent (:mod:`clce_fem.model.laminate` is the public face).

The unknowns at a point are ``z = (lam, a, phi)``: the volume fraction, the amplitude and a chart
``phi`` of the layers' normal ``N`` on the sphere, re-centred at every iteration, with the
volume constraint ``g = a . F^-T N = 0``. :func:`_newton` minimises ``f = lam W(F+) + (1 - lam)
W(F-)`` in the constraint's null space (:func:`_null_space`, a Householder reflection), its
Hessian's eigenvalues floored where it is not convex and an Armijo line search (:func:`_step`
restores the constraint exactly); :func:`_search` starts new laminates; :func:`_stress_tangent`
gives ``dL/dF`` and ``d2L/dF2 - B^T K^-1 B`` from the 7x7 KKT matrix ``K``. The phases'
energies, stresses and tangents come from the energy callable passed in (:class:`_Phases`).
:func:`compiled` is the same local solver in C (``laminate.c``), for the neo-classical energy
with model 1's directors; these functions are its reference. Units: kPa.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.laminate_newton import _phases
>>> Fp, Fm, D = _phases(np.eye(3)[None], np.array([0.5]), np.array([[0.2, 0.0, 0.0]]),
...                     np.array([[0.0, 0.0, 1.0]]))
>>> float(Fp[0, 0, 2]), float(Fm[0, 0, 2])  # the phases average to F
(0.1, -0.1)
"""

from __future__ import annotations

import numpy as np

from clce_fem.model import ckernel
from clce_fem.model.ellipticity import projected_curvature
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
#: Newton's tolerance on the reduced gradient (relative to ``mu``) and its iteration limit.
GRADIENT_TOL, MAX_ITERATIONS = 1e-10, 60
#: The shift (relative to ``mu``) of the KKT matrix in the tangent: the flat laminate direction.
SHIFT = 1e-9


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


def compiled(F: np.ndarray, n0: np.ndarray, ref: np.ndarray, mat, W: np.ndarray,
             C: np.ndarray, fresh: np.ndarray, qN: np.ndarray, qa: np.ndarray,
             start: tuple[np.ndarray, np.ndarray, np.ndarray], tangent: bool):
    """The local solver of :func:`_search`, :func:`_newton` and :func:`_stress_tangent` in C.

    Parameters
    ----------
    F : ndarray, shape (k, 3, 3)
        Isochoric deformation gradients.
    n0, ref : ndarray, shape (k, Ns, 3)
        Programmed directors and the directors' sign references.
    mat : Material
        A neo-classical elastomer with model 1's directors (kPa).
    W, C : ndarray, shapes (k,) and (k, 3, 3, 3, 3)
        The pointwise energy and tangent at ``F`` (kPa).
    fresh : ndarray of bool, shape (k,)
        Search a new laminate from the acoustic pair ``(qa, qN)`` (each ``(k, 3)``) and
        :data:`START_NORMALS` normals; elsewhere start from ``start = (lam, a, N)``.
    tangent : bool
        Compute the consistent tangent.

    Returns
    -------
    tuple
        ``(lam, a, N, keep, W, P, C, iterations)``: the converged laminates, whether each lowers
        the energy, the relaxed energy, stress and tangent where it does (kPa; ``W`` elsewhere
        as given, ``P`` and ``C`` unset there) and the most Newton iterations of a point.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.laminate_newton import compiled
    >>> from clce_fem.model.material import response
    >>> from clce_fem.model.params import make_case
    >>> mat = make_case("longitudinal").material
    >>> F = np.diag([1 / 1.5, 1.5, 1.0])[None]
    >>> n0 = np.array([[[0.0, np.sin(t), np.cos(t)] for t in 0.15 * np.sin(np.linspace(0, 6, 8))]])
    >>> base = response(F, n0, mat)
    >>> out = compiled(F, n0, base.n, mat, base.W, base.C, np.array([True]),
    ...                np.array([[0.0, 0.6, 0.8]]), np.array([[1.0, 0.0, 0.0]]),
    ...                (np.zeros(1), np.zeros((1, 3)), np.eye(3)[:1]), True)
    >>> bool(out[3][0]), bool(out[4][0] < base.W[0])  # laminated, and lower
    (True, True)
    """
    lib = ckernel._load()
    c = ckernel._c
    k, ns = len(F), n0.shape[1]
    lam, a, N = (np.array(x, dtype=float, order="C") for x in start)
    keep = np.zeros(k, dtype=np.intc)
    Wout, P = np.array(W, dtype=float), np.empty((k, 3, 3))
    Cout = np.empty((k, 3, 3, 3, 3)) if tangent else None
    its = lib.clce_laminate(
        k, ns, c(F), c(n0), c(ref), mat.mu, mat.r, mat.alpha, c(W), c(C),
        np.ascontiguousarray(fresh, dtype=np.intc), c(qN), c(qa), len(_NORMALS), c(_NORMALS),
        len(AMPLITUDES), c(np.array(AMPLITUDES)), len(FRACTIONS), c(np.array(FRACTIONS)),
        STARTS, SEARCH_ITERATIONS, MAX_ITERATIONS, GRADIENT_TOL, SHIFT, int(tangent), lam, a, N,
        keep, Wout, P, ckernel._ptr(Cout))
    if its < 0:
        raise FloatingPointError(f"inverted laminate state: det F <= 0 at point {-its - 1}")
    return lam, a, N, keep.astype(bool), Wout, P, Cout, int(its)
