"""The cholesteric helix as a sub-grid set of directors: the programme's profiles.

The helix axis is radial and its pitch (~0.35 um) is ~1000x smaller than the wall, so every
material point carries ``Ns`` helix samples ``s_k = (k + 1/2)/Ns`` with programmed directors

    n0_k = cos(theta(s_k)) e_z + sin(theta(s_k)) e_theta,

and each sample its own current director ``n_k`` (an internal variable). This module holds the
``theta(s)`` profiles, the programmed directors and a user's director field; the local
minimisers over the unit sphere are in :mod:`clce_fem.model.eigen` (model 1: the smallest
eigenvector of a symmetric 3x3 matrix, closed form, :func:`smallest_eigenpair`) and
:mod:`clce_fem.model.sphere` (model 2: a vectorised Riemannian Newton method from several seeds,
:func:`minimise_on_sphere`), both re-exported here.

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

from clce_fem.model.case import Programme
from clce_fem.model.checks import ParameterError
from clce_fem.model.eigen import smallest_eigenpair
from clce_fem.model.sphere import minimise_on_sphere

__all__ = ["Profile", "helix_samples", "helix_angles", "programmed_directors",
           "cylindrical_basis", "user_directors", "smallest_eigenpair", "minimise_on_sphere"]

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
