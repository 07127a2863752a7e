"""What a reduced model supplies: its unknowns, integration points, enclosed volume and
observables, all independent of the material.

A reduced model describes the fibre by a handful of unknowns ``q`` (membrane: ``lam, eta,
gamma``; thick wall: ``a, lam, tau``). :class:`ReducedKinematics` is the interface: each model
(:class:`~clce_fem.reduced.membrane.MembraneModel`,
:class:`~clce_fem.reduced.thickwall.ThickWallModel`) sets the unknowns' names, reference
state and scales and implements the kinematics, the volume and the observables, from which
:class:`~clce_fem.reduced.core.ReducedModel` builds the energy and its exact derivatives.

Examples
--------
>>> from clce_fem.reduced.kinematics import ReducedKinematics
>>> from clce_fem.reduced.membrane import MembraneModel
>>> issubclass(MembraneModel, ReducedKinematics), MembraneModel.names
(True, ('lam', 'eta', 'gamma'))
"""

from __future__ import annotations

import numpy as np


class ReducedKinematics:
    """The interface of a reduced model's kinematics, to be provided by the subclasses.

    Attributes
    ----------
    names : tuple of str
        The unknowns.
    i_lam, i_twist : int
        Indices of the axial stretch and of the twist unknown.
    weights : ndarray, shape (N,)
        The reference volume (mm^3) each integration point stands for (sum = wall volume).
    q_ref, q_scale : ndarray, shape (m,)
        The reference (rest) state and the unknowns' scales.
    p_scale : float
        The pressure scale (kPa).

    Examples
    --------
    >>> from clce_fem.reduced.kinematics import ReducedKinematics
    >>> from clce_fem.reduced.thickwall import ThickWallModel
    >>> issubclass(ThickWallModel, ReducedKinematics), ThickWallModel.i_lam
    (True, 1)
    """

    names: tuple[str, ...] = ()
    i_lam: int = 0
    i_twist: int = 2
    weights: np.ndarray
    q_ref: np.ndarray
    q_scale: np.ndarray
    p_scale: float

    def kinematics(self, q: np.ndarray):
        """Deformation gradients at the integration points, with their derivatives.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.

        Returns
        -------
        tuple
            ``F (N,3,3)``, ``dF/dq (N,3,3,m)``, ``d2F/dq2 (N,3,3,m,m)`` in the ``(z, theta,
            rho)`` basis.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.reduced.kinematics import ReducedKinematics
        >>> ReducedKinematics().kinematics(np.zeros(3))
        Traceback (most recent call last):
            ...
        NotImplementedError
        """
        raise NotImplementedError

    def volume(self, q: np.ndarray):
        """Enclosed volume with its gradient and Hessian.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.

        Returns
        -------
        tuple
            ``V`` (mm^3), ``dV/dq (m,)``, ``d2V/dq2 (m, m)``.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.reduced.kinematics import ReducedKinematics
        >>> ReducedKinematics().volume(np.zeros(3))
        Traceback (most recent call last):
            ...
        NotImplementedError
        """
        raise NotImplementedError

    def admissible(self, q: np.ndarray) -> bool:
        """Whether the kinematics are defined at ``q`` (positive stretches).

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.

        Returns
        -------
        bool
            Here: all finite; subclasses also require positive stretches.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.reduced.kinematics import ReducedKinematics
        >>> ReducedKinematics().admissible(np.array([1.0, np.nan, 0.0]))
        False
        """
        return bool(np.all(np.isfinite(q)))

    def observables(self, q: np.ndarray) -> dict[str, float]:
        """The table columns at state ``q``.

        Parameters
        ----------
        q : ndarray, shape (m,)
            The unknowns.

        Returns
        -------
        dict of str to float
            Strains (-), twist (deg), thickness ratio (-), wavelength (nm) and extras.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.reduced.kinematics import ReducedKinematics
        >>> ReducedKinematics().observables(np.zeros(3))
        Traceback (most recent call last):
            ...
        NotImplementedError
        """
        raise NotImplementedError
