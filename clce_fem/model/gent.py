"""Gent-type finite extensibility of the neo-classical energies (models 1 and 2).

What is implemented. For one helix sample with programmed director ``n0`` let ``w(F, n)`` (kPa)
be the sample energy density of :mod:`clce_fem.model.material` (model 1 or model 2) and

    x(F, n) = 2 w(F, n)/mu - 3,

so that for model 1 ``x = T - 3`` with the neo-classical trace
``T = Tr(F^T l(n)^-1 F l(n0)) + alpha n.F (I - n0 n0) F^T n``, and for model 2
``x = T - 3 + (mu2/mu) g^2`` with ``g = Tr(l0^1/2 F^T l(n)^-1 F l0^1/2 n0 n0) - 1``: the
anisotropic term of model 2 goes *inside* the logarithm (it is part of the stretch measure that
reaches the limit). The Gent variant replaces ``w`` by

    w_G(F, n) = 3 mu/2 - (mu Jm/2) ln(1 - x/Jm),          0 < Jm <= inf (dimensionless),

i.e. ``mu/2 T`` -> ``3 mu/2 - (mu Jm/2) ln(1 - (T - 3)/Jm)`` for model 1. The constant
``3 mu/2`` makes ``w_G = w + O(x^2/Jm)``: ``Jm -> inf`` is the neo-classical energy itself, and
the small-strain modulus does not depend on ``Jm``. Domain: ``x < Jm``; a state with
``x >= Jm`` raises :class:`GentDomainError` (a ``ValueError``) before any logarithm is taken.

Director. ``w_G`` is an increasing function of ``w``, so ``min_n w_G = h(min_n w)`` with the same
minimising director: model 1 keeps its closed form, model 2 its certified sphere minimiser.

Stress and consistent tangent by the chain rule on the relaxed sample quantities
``psi = min_n w`` (``P_s = dpsi/dF``, ``C_s = d2psi/dF2`` including the director relaxation):

    dw_G/dF = f P_s,   d2w_G/dF2 = f C_s + (2 f^2/(mu Jm)) P_s (x) P_s,   f = Jm/(Jm - x).

Two ways to apply it to the helix (``Material.energy``):

* ``"gent"`` (per sample, the honest one): ``Wbar = mean_k w_G(F, n_k)``, every helix layer's
  chains have their own limit;
* ``"gent-averaged"`` (the shortcut): the transform of the helix-averaged energy,
  ``Wbar = 3 mu/2 - (mu Jm/2) ln(1 - xbar/Jm)``, ``xbar = 2 mean_k psi_k/mu - 3``: with frozen
  directors it is the per-point quadratic form ``mu/2 F:D:F`` times one scalar factor.

Both hand per-point NumPy arrays (stress, tangent, directors) to the callers exactly as the
neo-classical kernel does, so the 3D forms do not change. Units: kPa.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.material import response
>>> from clce_fem.model.params import Material
>>> F = np.diag([1.5, 1.5**-0.5, 1.5**-0.5])[None]
>>> n0 = np.array([[1.0, 0.0, 0.0]])
>>> [round(float(response(F, n0, Material(mu=350.0, **kw)).W[0]), 3)
...  for kw in ({}, {"energy": "gent", "jm": 20.0})]  # the limit stiffens
[627.083, 628.602]
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from clce_fem.model.params import Material

#: Helix-sample rows per block of the per-sample kernel (bounds the (rows, 9, 9) temporaries).
_ROWS = 16384


class GentDomainError(ValueError):
    """A state beyond the finite extensibility: ``x = 2w/mu - 3 >= Jm`` at some helix sample.

    Parameters
    ----------
    message : str
        The largest ``x``, ``Jm`` and the number of samples outside the domain.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.gent import GentDomainError, gent_transform
    >>> from clce_fem.model.params import Material
    >>> mat = Material(mu=350.0, energy="gent", jm=20.0)
    >>> try:  # psi = 4200 kPa: x = 2 psi/mu - 3 = 21 > jm
    ...     gent_transform(np.array([[4200.0]]), np.zeros((1, 1, 3, 3)), None, mat)
    ... except GentDomainError as err:
    ...     print(err)
    Gent energy outside its domain: 2w/mu - 3 = 21 >= jm = 20 at 1 helix samples ...
    """


def base_material(mat: Material) -> Material:
    """The neo-classical material (model 1 or 2) that the Gent variant of ``mat`` transforms.

    Parameters
    ----------
    mat : Material
        Any material.

    Returns
    -------
    Material
        ``mat`` with ``energy = "neoclassical"`` and ``jm = inf``.

    Examples
    --------
    >>> from clce_fem.model.gent import base_material
    >>> from clce_fem.model.params import Material
    >>> base_material(Material(mu=350.0, energy="gent", jm=20.0)).energy
    'neoclassical'
    """
    return replace(mat, energy="neoclassical", jm=math.inf)


def gent_transform(psi: np.ndarray, P: np.ndarray, C: np.ndarray | None, mat: Material):
    """Gent transform of the relaxed energies, stresses and tangents of ``k`` helix samples.

    Parameters
    ----------
    psi : ndarray, shape (N, k)
        Relaxed sample energies (kPa); ``k = 1``: the helix average.
    P : ndarray, shape (N, k, 3, 3)
        Their stresses (kPa).
    C : ndarray, shape (N, k, 9, 9), or None
        Their tangents (kPa).
    mat : Material
        ``mu`` (kPa) and ``jm`` (-).

    Returns
    -------
    tuple
        ``(W (N,), P (N,3,3), C (N,9,9) or None)`` in kPa, each averaged over the samples.

    Raises
    ------
    GentDomainError
        If ``x = 2 psi/mu - 3 >= Jm`` anywhere (checked before any logarithm).
    FloatingPointError
        On non-finite energies.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.gent import gent_transform
    >>> from clce_fem.model.params import Material
    >>> mat = Material(mu=350.0, energy="gent", jm=20.0)
    >>> P = 350.0 * np.eye(3)[None, None]
    >>> W, Pg, _ = gent_transform(np.array([[875.0]]), P, None, mat)  # x = 2
    >>> round(float(W[0]), 4), round(float(Pg[0, 0, 0]), 4)  # P times jm/(jm - x) = 10/9
    (893.7618, 388.8889)
    """
    mu, jm = mat.mu, mat.jm
    N, k = psi.shape
    x = 2 * psi / mu - 3
    inside = x < jm
    if not inside.all():
        if not np.all(np.isfinite(x)):
            raise FloatingPointError("non-finite energy in the Gent kernel")
        raise GentDomainError(
            f"Gent energy outside its domain: 2w/mu - 3 = {x.max():.6g} >= jm = {jm:g} at "
            f"{int((~inside).sum())} helix samples (of {x.size} in this block of points): the "
            "finite extensibility is reached")
    f = jm / (jm - x)
    W = 1.5 * mu - (0.5 * mu * jm / k) * np.log1p(-x / jm).sum(axis=1)
    Pf = P.reshape(N, k, 9)
    Pg = (f[:, None, :] @ Pf)[:, 0] / k
    if C is None:
        return W, Pg.reshape(N, 3, 3), None
    Cg = (f[:, None, :] @ C.reshape(N, k, 81))[:, 0].reshape(N, 9, 9)
    Pw = Pf * ((2 / (mu * jm * k)) * f**2)[..., None]
    Cg = Cg / k + Pw.transpose(0, 2, 1) @ Pf
    return W, Pg.reshape(N, 3, 3), Cg


def gent_response(F: np.ndarray, n0: np.ndarray, mat: Material, n_prev: np.ndarray | None,
                  tangent: bool, relax: bool, response: Callable
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
    """Helix-averaged Gent energy, stress and tangent from the neo-classical kernel.

    :func:`clce_fem.model.material.response` dispatches here when ``mat.energy`` is
    ``"gent"`` or ``"gent-averaged"``; ``Jm = inf`` is the neo-classical kernel itself.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    n0 : ndarray, shape (N, Ns, 3) or (Ns, 3)
        Programmed directors.
    mat : Material
        A Gent material (``energy``, ``jm``).
    n_prev : ndarray or None
        Previous directors, as in :func:`~clce_fem.model.material.response`.
    tangent, relax : bool
        Compute the tangent; include the director relaxation in it.
    response : callable
        The neo-classical kernel (passed in so that this module does not import it).

    Returns
    -------
    tuple
        ``(W, P, C, n)`` (kPa), the fields of a :class:`~clce_fem.model.material.Response`.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.gent import gent_response
    >>> from clce_fem.model.material import response
    >>> from clce_fem.model.params import Material
    >>> F = np.diag([1.5, 1.5**-0.5, 1.5**-0.5])[None]
    >>> mat = Material(mu=350.0, energy="gent-averaged", jm=20.0)
    >>> W, P, C, n = gent_response(F, np.array([[1.0, 0.0, 0.0]]), mat, None, True, True,
    ...                            response)
    >>> round(float(W[0]), 3), C.shape
    (628.602, (1, 3, 3, 3, 3))
    """
    base = base_material(mat)
    if math.isinf(mat.jm):
        res = response(F, n0, base, n_prev, tangent, relax)
        return res.W, res.P, res.C, res.n
    F = np.asarray(F, dtype=float)
    N = F.shape[0]
    n0 = np.broadcast_to(n0, (N,) + np.shape(n0)[-2:]) if np.ndim(n0) == 2 else np.asarray(n0)
    ns = n0.shape[1]
    if mat.energy == "gent-averaged":
        res = response(F, n0, base, n_prev, tangent, relax)
        C = None if res.C is None else res.C.reshape(N, 1, 9, 9)
        W, P, C = gent_transform(res.W[:, None], res.P[:, None], C, mat)
        return W, P, None if C is None else C.reshape(N, 3, 3, 3, 3), res.n
    # per sample: every (point, sample) pair is one single-sample "point" of the base kernel
    W, P = np.empty(N), np.empty((N, 3, 3))
    C = np.empty((N, 9, 9)) if tangent else None
    n = np.empty((N, ns, 3))
    step = max(1, _ROWS // ns)
    for s in range(0, N, step):
        sl = slice(s, s + step)
        m = len(F[sl])
        prev = None if n_prev is None else np.asarray(n_prev)[sl].reshape(m * ns, 1, 3)
        res = response(np.repeat(F[sl], ns, axis=0), n0[sl].reshape(m * ns, 1, 3), base, prev,
                       tangent, relax)
        Cs = None if res.C is None else res.C.reshape(m, ns, 9, 9)
        W[sl], P[sl], Cb = gent_transform(res.W.reshape(m, ns), res.P.reshape(m, ns, 3, 3), Cs,
                                          mat)
        if tangent:
            C[sl] = Cb
        n[sl] = res.n.reshape(m, ns, 3)
    return W, P, None if C is None else C.reshape(N, 3, 3, 3, 3), n
