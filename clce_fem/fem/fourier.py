"""Stability of an axisymmetric state against modes that break the symmetry.

About a converged state of :class:`clce_fem.fem.axisymmetric.AxisymmetricProblem` perturb the 3D
position by ``dx = a e_r + b e_theta + c e_z`` (components in the state's own turned frame) and
the multiplier by ``dp``. Because ``e_r, e_theta`` turn with ``theta = Theta + phi``, the
reference gradient of ``dx`` has the columns (rows ``e_r, e_theta, e_z``)

    d/dR:           (a_R - b phi_R,  b_R + a phi_R,  c_R)
    (1/R) d/dTheta: ((a_Theta - b)/R, (b_Theta + a)/R, c_Theta/R)
    d/dZ:           (a_Z - b phi_Z,  b_Z + a phi_Z,  c_Z)

which is linear in ``(a, b, c)`` with no second-order term (a displacement perturbation), so the
second variation of the total potential energy is

    d2Pi = int dF : C : dF + 2 dp cof : dF dV - P d2V[dx, dx],

``C`` the consistent tangent the material kernel left at the quadrature points (directors
relaxed, multiplier term included), ``d2V`` the enclosed volume's second variation (the follower
pressure's load stiffness). For a circumferential wavenumber ``m`` write
``(a, b, c, dp) = Re[(a, b, c, dp)^(R, Z) exp(i m Theta)]``: ``d/dTheta -> i m`` and the
``Theta`` integral of a product of two such fields is ``pi Re(X conj(Y))``. The form is then a
Hermitian one on 2D fields, assembled here as the real symmetric form of twice the size in the
real and imaginary parts, which couple (a twisted state has no mirror symmetry about a meridian
plane). Every complex mode appears twice in it (times ``i``: the same mode turned by a quarter
wave), so the count of negative eigenvalues (MUMPS' inertia) is halved after removing the
multiplier's saddle-point share.

Regularity on the axis (the plug's ``R = 0``): ``m = 0``: ``a = b = 0``; ``m = 1``: ``c = 0``,
``dp = 0`` and ``b^ = i a^`` (a sideways shift), imposed by writing ``b^ = d^ + i a^`` with
``d^ = 0`` there; ``m >= 2``: everything vanishes. The clamp holds ``a = b = c = 0``.

``m = 0`` repeats the axisymmetric tangent's count in other coordinates (a test checks it); the
3D inertia of the same state is ``n_0 + 2 sum_{m >= 1} n_m`` over every ``m``.

Examples
--------
>>> from clce_fem.fem.fourier import FourierStability
>>> problem.solve(10.0)[0]  # an AxisymmetricProblem                  # doctest: +SKIP
True
>>> FourierStability(problem).counts((1, 2))                        # doctest: +SKIP
{1: 0, 2: 0}
"""

from __future__ import annotations

import basix.ufl
import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc

from clce_fem.fem import fibremesh as geo
from clce_fem.fem.linsolve import inertia_negative
from clce_fem.fem.meridian import AXIS
from clce_fem.fem.numerics import AXI_FACET_DEGREE

#: The circumferential wavenumbers checked at every state by default.
DEFAULT_WAVENUMBERS: tuple[int, ...] = (1, 2, 3, 4)


def _cof2(G, H):
    """The symmetric bilinear cofactor: ``cof(A) = _cof2(A, A)`` for 3x3 ``A``; column ``k`` of
    ``cof(A)`` is the cross product of the other two columns."""
    col = [ufl.as_vector([G[i, k] for i in range(3)]) for k in range(3)]
    hol = [ufl.as_vector([H[i, k] for i in range(3)]) for k in range(3)]
    cols = [(ufl.cross(col[(k + 1) % 3], hol[(k + 2) % 3])
             + ufl.cross(hol[(k + 1) % 3], col[(k + 2) % 3])) / 2 for k in range(3)]
    return ufl.as_matrix([[cols[k][i] for k in range(3)] for i in range(3)])


def perturbation_gradient(dx, phi, R, m: int, derivative: bool):
    """One part of the perturbation's gradient ``dF^ = L0(x^) + i m L1(x^)`` (UFL).

    Parameters
    ----------
    dx : UFL vector
        One real field of components ``(a, b, c)`` (mm) in the state's turned frame.
    phi : UFL scalar
        The state's rotation about the axis (rad).
    R : UFL scalar
        The reference radius (mm).
    m : int
        The circumferential wavenumber (unused: the caller multiplies ``L1`` by ``m``).
    derivative : bool
        ``False``: ``L0`` (the terms without ``d/dTheta``); ``True``: ``L1``, the
        ``d/dTheta`` terms over ``i m``.

    Returns
    -------
    UFL matrix
        Rows ``(e_r, e_theta, e_z)``, columns ``(E_R, E_Theta, E_Z)``.

    Examples
    --------
    >>> from clce_fem.fem.fourier import perturbation_gradient
    >>> L1 = perturbation_gradient(dx, phi, R, 2, derivative=True)      # doctest: +SKIP
    >>> L1.ufl_shape                                                    # doctest: +SKIP
    (3, 3)
    """
    a, b, c = dx[0], dx[1], dx[2]
    if derivative:
        return ufl.as_matrix([[0, a / R, 0], [0, b / R, 0], [0, c / R, 0]])
    ga, gb, gc, gphi = ufl.grad(a), ufl.grad(b), ufl.grad(c), ufl.grad(phi)
    return ufl.as_matrix([[ga[0] - b * gphi[0], -b / R, ga[1] - b * gphi[1]],
                          [gb[0] + a * gphi[0], a / R, gb[1] + a * gphi[1]],
                          [gc[0], 0, gc[1]]])


class FourierStability:
    """The unstable modes of an axisymmetric state that break the symmetry (module docstring).

    The bilinear form of each wavenumber is built once, on first use; every count assembles
    it at the problem's current state.

    Parameters
    ----------
    problem : AxisymmetricProblem
        The problem whose converged states are checked.

    Examples
    --------
    >>> from clce_fem.fem.fourier import FourierStability
    >>> stability = FourierStability(problem)                          # doctest: +SKIP
    >>> stability.count(1)  # at a converged state                     # doctest: +SKIP
    0
    """

    def __init__(self, problem) -> None:
        self.problem = problem
        msh = problem.fibre.mesh
        cell = msh.basix_cell()
        k = problem.opts.degree
        Ve = basix.ufl.element("Lagrange", cell, k, shape=(3,))
        Qe = basix.ufl.element("Lagrange", cell, k - 1)
        self.W = fem.functionspace(msh, basix.ufl.mixed_element([Ve, Qe, Ve, Qe]))
        self.U = fem.Function(self.W)
        self._forms: dict[int, tuple] = {}

    def _form(self, m: int):
        """The bilinear form and boundary conditions of wavenumber ``m`` (built once)."""
        if m in self._forms:
            return self._forms[m]
        pb = self.problem
        msh, tags = pb.fibre.mesh, pb.fibre.facet_tags
        u = ufl.split(pb.w)[0]
        R, Z = ufl.SpatialCoordinate(msh)
        ur, pr, ui, pi_ = ufl.split(self.U)
        shift = 1.0 if m == 1 else 0.0  # b^ = d^ + i a^: the unknowns are (a, d, c)

        def components(x_re, x_im):
            b_re, b_im = x_re[1] - shift * x_im[0], x_im[1] + shift * x_re[0]
            return (ufl.as_vector([x_re[0], b_re, x_re[2]]),
                    ufl.as_vector([x_im[0], b_im, x_im[2]]))

        dx_re, dx_im = components(ur, ui)
        phi = u[1]
        dF_re = (perturbation_gradient(dx_re, phi, R, m, False)
                 - m * perturbation_gradient(dx_im, phi, R, m, True))
        dF_im = (perturbation_gradient(dx_im, phi, R, m, False)
                 + m * perturbation_gradient(dx_re, phi, R, m, True))
        F, C, cof = pb.F, pb.C, pb.cofactor
        i, j, kk, ll = ufl.indices(4)
        x = ufl.as_vector([R + u[0], 0, Z + u[2]])
        N2 = ufl.FacetNormal(msh)
        N = ufl.as_vector([N2[0], 0, N2[1]])

        def energy(dF, dxp, dp):
            return (ufl.as_tensor(C[i, j, kk, ll] * dF[kk, ll], (i, j))[i, j] * dF[i, j]
                    + 2 * dp * ufl.inner(cof, dF))

        def volume2(dF, dxp):  # d2V[dx, dx] = -1/3 (2 dx . Dcof[dF] N + x . D2cof[dF, dF] N)
            return -(2 * ufl.dot(dxp, 2 * _cof2(F, dF) * N)
                     + ufl.dot(x, 2 * _cof2(dF, dF) * N)) / 3

        dV = ufl.Measure("dx", domain=msh, metadata=pb.rule.measure_metadata)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                         metadata={"quadrature_degree": AXI_FACET_DEGREE})
        loaded = ds(geo.INNER) + ds(geo.CAP_INNER)
        Q = ((energy(dF_re, dx_re, pr) + energy(dF_im, dx_im, pi_)) * R * dV
             - pb.pressure * (volume2(dF_re, dx_re) + volume2(dF_im, dx_im)) * R * loaded)
        v, dw = ufl.TestFunction(self.W), ufl.TrialFunction(self.W)
        form = fem.form(ufl.derivative(ufl.derivative(Q, self.U, v), self.U, dw))
        bcs, n_fixed_p = self._conditions(m)
        self._forms[m] = (form, bcs, n_fixed_p)
        return self._forms[m]

    def _conditions(self, m: int) -> tuple[list, int]:
        """Clamp and axis conditions of wavenumber ``m``; also the number of multiplier dofs
        they fix."""
        tags, fdim = self.problem.fibre.facet_tags, self.problem.fibre.mesh.topology.dim - 1
        clamp = np.concatenate([tags.find(geo.CLAMP), tags.find(geo.CLAMP_END)])
        axis = tags.find(AXIS)
        # m = 1: the unknowns are (a, d, c) with b^ = d^ + i a^; d = c = 0 on the axis
        fixed_on_axis = {0: (0, 1), 1: (1, 2)}.get(m, (0, 1, 2))
        bcs, n_p = [], 0
        for part in (0, 2):  # the real and the imaginary displacement
            sub = self.W.sub(part)
            V, _ = sub.collapse()
            dofs = fem.locate_dofs_topological((sub, V), fdim, clamp)
            bcs.append(fem.dirichletbc(fem.Function(V), dofs, sub))
            for comp in fixed_on_axis:
                s = sub.sub(comp)
                Vc, _ = s.collapse()
                bcs.append(fem.dirichletbc(fem.Function(Vc), fem.locate_dofs_topological(
                    (s, Vc), fdim, axis), s))
            if m >= 1:  # the multiplier vanishes on the axis
                s = self.W.sub(part + 1)
                Vq, _ = s.collapse()
                dofs = fem.locate_dofs_topological((s, Vq), fdim, axis)
                bcs.append(fem.dirichletbc(fem.Function(Vq), dofs, s))
                n_p += self.problem.comm.allreduce(
                    int(np.sum(dofs[1] < Vq.dofmap.index_map.size_local)))
        return bcs, n_p

    def count(self, m: int) -> int:
        """The number of unstable complex modes of wavenumber ``m`` of the current state.

        The state must be converged and its material coefficients up to date (after the
        problem's ``update_material``).

        Parameters
        ----------
        m : int
            The circumferential wavenumber, >= 1 (0 repeats the axisymmetric count).

        Returns
        -------
        int

        Examples
        --------
        >>> problem.update_material(tangent=True)                         # doctest: +SKIP
        >>> FourierStability(problem).count(2)                            # doctest: +SKIP
        0
        """
        form, bcs, n_fixed_p = self._form(m)
        A = fem_petsc.assemble_matrix(form, bcs)
        A.assemble()
        neg = inertia_negative(A, self.problem.comm)
        A.destroy()
        n_p = self.W.sub(1).collapse()[0].dofmap.index_map.size_global
        return (neg - (2 * n_p - n_fixed_p)) // 2

    def counts(self, wavenumbers=DEFAULT_WAVENUMBERS) -> dict[int, int]:
        """:meth:`count` for each ``m`` of ``wavenumbers``.

        Examples
        --------
        >>> FourierStability(problem).counts((1, 2, 3))                   # doctest: +SKIP
        {1: 0, 2: 0, 3: 0}
        """
        return {m: self.count(m) for m in wavenumbers}
