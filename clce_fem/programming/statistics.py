"""Statistics of a director field as the paper describes one: bias angle, wobble, order.

:func:`director_statistics` reduces the helix samples' directors at radii through the wall to
the quantities the paper assumes or measures: the mean director angle from the fibre axis,
its range through the wall, the wobble about it (the amplitude ``delta`` of the profile
``theta0 + delta sin 2 pi s``), the order parameter of the samples' order tensor and the
largest radial component. Units: deg, rad.

Examples
--------
>>> import numpy as np
>>> from clce_fem.programming.statistics import director_statistics
>>> n = np.tile([0.0, 1.0, 0.0], (8, 1))  # every sample along the hoop direction
>>> director_statistics(n)["bias_deg"], director_statistics(n)["order_parameter"]
(90.0, 1.0)
"""

from __future__ import annotations

import math

import numpy as np

#: Upper end (rad) of the interval ``(top - pi, top]`` the mean director angle is folded to:
#: a little above pi/2 so that a hoop director is +90 deg whatever the sign of a tiny bias.
_FOLD_TOP: float = math.pi / 2 + 0.01


def _fold(x: np.ndarray, top: float = math.pi / 2) -> np.ndarray:
    """Angles (rad) to ``(top - pi, top]``: ``n`` and ``-n`` are one director."""
    return top - (top - x) % np.pi


def director_statistics(n: np.ndarray, weights: np.ndarray | None = None) -> dict[str, float]:
    """Statistics of helix-sample directors at radii through the wall.

    As in :meth:`clce_fem.programming.programmed.Programmed.statistics`.

    Parameters
    ----------
    n : array_like, shape (N, Ns, 3) or (Ns, 3)
        Unit directors in (z, theta, rho) components, ``Ns`` helix samples at ``N`` radii.
    weights : array_like of shape (N,), optional
        Area weights of the radii (default equal).

    Returns
    -------
    dict of str to float
        ``bias_deg``, ``bias_inner_deg``, ``bias_outer_deg``: the bias angle (deg, from the
        fibre axis toward the hoop direction: the principal direction of the samples' order
        tensor; mean, innermost and outermost radius); ``wobble_rms_rad``: the rms deviation of
        the samples from it, ``delta_equivalent_rad = sqrt(2) rms`` (the amplitude of
        ``theta0 + delta sin 2 pi s``); ``order_parameter``: ``S`` of the samples' order
        tensor; ``max_radial_component``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.programming.statistics import director_statistics
    >>> theta = np.radians([30.0, 40.0, 50.0, 40.0])  # four samples about 40 deg
    >>> n = np.stack([np.cos(theta), np.sin(theta), np.zeros(4)], axis=1)
    >>> stats = director_statistics(n)
    >>> round(stats["bias_deg"], 6), round(stats["delta_equivalent_rad"], 4)
    (40.0, 0.1745)
    """
    n = np.asarray(n, dtype=float)
    n = n[None] if n.ndim == 2 else n
    w = np.ones(len(n)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    Q = np.einsum("nsi,nsj->nij", n, n) / n.shape[1]
    vals, vecs = np.linalg.eigh(Q)

    def angle(d: np.ndarray) -> np.ndarray:
        return np.arctan2(d[..., 1], d[..., 0])

    mean = float(_fold(angle(np.linalg.eigh(np.einsum("n,nij->ij", w, Q))[1][:, -1]),
                       _FOLD_TOP))
    bias = mean + _fold(angle(vecs[:, :, -1]) - mean)
    rms = np.sqrt((_fold(angle(n) - bias[:, None]) ** 2).mean(axis=1))
    S = (3 * vals[:, -1] - 1) / 2
    return {"bias_deg": math.degrees(mean), "bias_inner_deg": float(np.degrees(bias[0])),
            "bias_outer_deg": float(np.degrees(bias[-1])), "wobble_rms_rad": float(w @ rms),
            "delta_equivalent_rad": float(math.sqrt(2) * (w @ rms)),
            "order_parameter": float(w @ S),
            "max_radial_component": float(np.abs(n[..., 2]).max())}
