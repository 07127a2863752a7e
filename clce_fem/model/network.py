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
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from clce_fem.model.material import Response, isochoric_response, response
from clce_fem.model.params import Material


@dataclass
class Network:
    """One network: weight ``w`` (fraction of the shear modulus, ``0 < w <= 1``), programmed
    directors ``n0 (N, Ns, 3)`` in its own stress-free state, and the map ``A (N, 3, 3)`` from
    that state to the reference (``None``: the identity)."""

    weight: float
    n0: np.ndarray
    A: np.ndarray | None = None

    def restrict(self, mask: np.ndarray) -> Network:
        """The same network at the points ``mask`` only."""
        return Network(self.weight, self.n0[mask], None if self.A is None else self.A[mask])


def networks_response(F: np.ndarray, networks: Sequence[Network], mat: Material,
                      n_prev: np.ndarray | None = None, tangent: bool = True,
                      isochoric: bool = False) -> Response:
    """Energy (kPa), stress ``P (N,3,3)`` (kPa) and tangent ``C (N,3,3,3,3)`` of the sum of
    ``networks`` at ``F (N,3,3)``; ``isochoric`` evaluates each network on the isochoric part
    of ``F A_i`` (the 3D mixed form), otherwise on ``F A_i`` itself (the exactly incompressible
    reduced models). The returned directors are those of the first network; ``n_prev`` (its
    previous directors) starts its minimisation."""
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
