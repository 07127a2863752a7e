"""Re-referenced networks: the energy of an elastomer whose stress-free state was moved by bond
exchange (the programming step of :mod:`clce_fem.programming.simulate`).

During programming the network is held in a deformed state ``F_p`` while boronic-ester bonds
exchange. A fraction ``f`` of the network re-forms in that state: it is stress free there and
its cross-linking directors are the directors it had then. The rest keeps its original
reference and directors. Both share the deformation, so the energy density per unit volume of
the configuration used as the mesh (the reference of the solver) is the sum over networks

    W(F) = sum_i w_i Wbar(F A_i; n0_i),

with ``F`` the deformation from that reference, ``A_i`` the map from network ``i``'s own
stress-free state to the reference (identity for the network re-formed in the reference
itself) and ``w_i`` its weight (``f`` and ``1 - f``). The stress and the tangent follow by the
chain rule, ``P = sum w_i P_i(F A_i) A_i^T`` and ``C_iJkL = sum w C_iMkN A_JM A_LN``.

Assumption (stated): every network minimises its own director. Bond exchange can give the
re-formed network the directors of the old one at the moment of programming (that is what
re-referencing does), but later both networks are attached to the same mesogens and should
share one director; sharing is exact for ``f = 1`` and ``f = 0`` (one network) and an
approximation in between, where it makes the mixture slightly softer.

Everything is plain NumPy with a leading point axis ``N`` (the solver's quadrature points, or a
reduced model's integration points). Units: kPa.

Examples
--------
>>> import numpy as np
>>> from clce_fem.model.network import Network, networks_response
>>> from clce_fem.model.params import Material
>>> F = np.diag([1.2, 1.2**-0.5, 1.2**-0.5])[None]
>>> reformed = Network(1.0, np.tile([1.0, 0.0, 0.0], (1, 8, 1)), A=np.linalg.inv(F))
>>> res = networks_response(F, [reformed], Material(mu=350.0), isochoric=True)
>>> float(np.abs(res.P).max()) < 1e-9  # re-formed in the state F: stress free there
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from clce_fem.model.material import Response, isochoric_response, response
from clce_fem.model.params import Material


@dataclass
class Network:
    """One network of a re-referenced elastomer.

    Parameters
    ----------
    weight : float
        Fraction of the shear modulus, ``0 < weight <= 1``.
    n0 : ndarray, shape (N, Ns, 3)
        Programmed directors in the network's own stress-free state.
    A : ndarray, shape (N, 3, 3), optional
        Map from that state to the reference; ``None``: the identity.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.network import Network
    >>> net = Network(0.8, np.tile([1.0, 0.0, 0.0], (5, 8, 1)))
    >>> net.weight, net.n0.shape, net.A
    (0.8, (5, 8, 3), None)
    """

    weight: float
    n0: np.ndarray
    A: np.ndarray | None = None

    def restrict(self, mask: np.ndarray) -> Network:
        """The same network at some of the points only.

        Parameters
        ----------
        mask : ndarray of bool or int, shape (N,) or (k,)
            The points kept.

        Returns
        -------
        Network
            The same weight; ``n0`` and ``A`` at those points.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.model.network import Network
        >>> net = Network(1.0, np.zeros((2, 8, 3)), A=np.repeat(np.eye(3)[None], 2, axis=0))
        >>> part = net.restrict(np.array([True, False]))
        >>> part.n0.shape, part.A.shape
        ((1, 8, 3), (1, 3, 3))
        """
        return Network(self.weight, self.n0[mask], None if self.A is None else self.A[mask])


def networks_response(F: np.ndarray, networks: Sequence[Network], mat: Material,
                      n_prev: np.ndarray | None = None, tangent: bool = True,
                      isochoric: bool = False) -> Response:
    """Energy, stress and tangent of a sum of networks.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients from the reference (the mesh).
    networks : sequence of Network
        The networks, weights summing to 1 for the full shear modulus.
    mat : Material
        The elastomer (kPa).
    n_prev : ndarray, shape (N, Ns, 3), optional
        Previous directors of the first network (start of its minimisation).
    tangent : bool, default True
        Compute the tangent.
    isochoric : bool, default False
        Evaluate each network on the isochoric part of ``F A_i`` (the 3D mixed form), else on
        ``F A_i`` itself (the exactly incompressible reduced models).

    Returns
    -------
    Response
        ``W`` (kPa), ``P`` (N,3,3) (kPa), ``C`` (N,3,3,3,3) (kPa) or None, and the first
        network's directors.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.material import response
    >>> from clce_fem.model.network import Network, networks_response
    >>> from clce_fem.model.params import Material
    >>> n0, mat = np.tile([1.0, 0.0, 0.0], (1, 8, 1)), Material(mu=350.0)
    >>> F = np.diag([1.2, 1.2**-0.5, 1.2**-0.5])[None]
    >>> halves = [Network(0.5, n0), Network(0.5, n0, A=np.eye(3)[None])]
    >>> bool(np.allclose(networks_response(F, halves, mat).P, response(F, n0, mat).P))
    True
    """
    kernel = isochoric_response if isochoric else response
    F = np.asarray(F, dtype=float)
    N = len(F)
    W, P = np.zeros(N), np.zeros((N, 3, 3))
    C = np.zeros((N, 3, 3, 3, 3)) if tangent else None
    n = None
    for k, net in enumerate(networks):
        A = net.A
        FA = F if A is None else F @ A
        res = kernel(FA, net.n0, mat, n_prev=n_prev if k == 0 else None, tangent=tangent)
        if k == 0:
            n = res.n
        W += net.weight * res.W
        if A is None:
            P += net.weight * res.P
            if tangent:
                C += net.weight * res.C
            continue
        P += net.weight * (res.P @ A.transpose(0, 2, 1))
        if tangent:
            C += net.weight * np.einsum("niMkN,nJM,nLN->niJkL", res.C, A, A, optimize=True)
    return Response(W, P, C, n)
