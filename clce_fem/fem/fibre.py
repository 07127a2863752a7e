"""The 3D finite-element problem: a pressurised CLCE tube with clamp and end cap.

Unknowns: displacement ``u`` (P2) and pressure-like Lagrange multiplier ``p`` (P1), the
Taylor-Hood pair, which is free of volumetric locking (``SolverOptions(degree=3)``: P3-P2).
The total potential energy is

    Pi(u, p) = int Wbar(Fb) dX + int p (J - 1) dX - P V(u) - f_tip . u_tip,

``Fb = J^(-1/3) F`` the isochoric part (the material energy is written for det F = 1), ``Wbar``
the helix-averaged non-ideal neo-classical energy of the fibre (or a stiff neo-Hookean solid in
the adhesive cap), ``V`` the enclosed volume and ``P`` the gauge pressure (kPa):

    V(u) = - 1/3 int_{bore + cap face} x . (J F^-T N) dA       (x = X + u),

whose first variation is exactly the follower load ``-P J F^-T N`` and whose second variation is
the (symmetric, because the loaded surface is closed by fixed parts) load stiffness.

The material part never enters UFL as an energy: the stress ``S = dWbar/dF`` and the consistent
tangent ``C`` are quadrature-space coefficients filled by the NumPy kernel
:func:`clce_fem.model.material.isochoric_response` from ``F`` at the quadrature points every time
SNES asks for a residual. That update also re-minimises the directors (one per helix sample, held
in a quadrature function), so the residual is the derivative at frozen directors and the
Jacobian contains the director-relaxation term: Newton converges quadratically.

Units: mm, kPa, mN.

Examples
--------
>>> from clce_fem import make_case
>>> from clce_fem.fem.fibre import FibreProblem
>>> from clce_fem.fem.gmshmesh import build_mesh
>>> case = make_case("twisted", pmax=40)
>>> problem = FibreProblem(case, build_mesh(case.geometry, "coarse"))  # doctest: +SKIP
>>> problem.solve(10.0)                                             # doctest: +SKIP
(True, 9, 'CONVERGED_FNORM_ABS')
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import ufl
from dolfinx import fem

from clce_fem.fem import fibremesh as geo
from clce_fem.fem.numerics import (
    SolverOptions,
    facet_degree,
)
from clce_fem.fem.problem import MixedProblem
from clce_fem.fem.thinwall import wall_options
from clce_fem.fem.volumetric import volumetric  # noqa: F401  (re-exported: clce_fem.fem.fibre.volumetric)
from clce_fem.model.director import (
    cylindrical_basis,
    helix_angles,
    programmed_directors,
    user_directors,
)
from clce_fem.model.network import Network
from clce_fem.model.params import Case, ParameterError


class FibreProblem(MixedProblem):
    """The 3D fibre: displacement ``u`` (Cartesian components, mm) on a tetrahedral mesh of the
    wall, the clamp and the plug; :meth:`solve` finds equilibrium at a pressure (kPa).

    Parameters
    ----------
    case : Case
        The fibre, material, programme and loading.
    fibre : FibreMesh
        The tetrahedral mesh (:func:`clce_fem.fem.gmshmesh.build_mesh`).
    options : SolverOptions, optional
        Numerical options.
    director_field : callable, optional
        User-supplied programmed directors: a function of the reference points ``X (N, 3)``
        (mm) returning ``n0 (N, Ns, 3)`` (one per helix sample; ``(N, 3)`` for a nematic
        field, repeated over the samples), normalised here. Default: the case's programme,
        ``cos(theta(s)) e_z + sin(theta(s)) e_theta``.
    networks : callable, optional
        A re-referenced (programmed) fibre instead: a function of ``X (N, 3)`` returning the
        :class:`~clce_fem.model.network.Network` list at those points (Cartesian components;
        :meth:`clce_fem.programming.programmed.Programmed.networks_3d`); its first network's
        directors are the ones written out.

    Raises
    ------
    ParameterError
        Given both ``director_field`` and ``networks``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.fibre import FibreProblem
    >>> from clce_fem.fem.gmshmesh import build_mesh
    >>> case = make_case("longitudinal")
    >>> fibre = build_mesh(case.geometry, "coarse")                    # doctest: +SKIP
    >>> axial = lambda X: np.tile([0.0, 0.0, 1.0], (len(X), 1))  # a nematic field along z
    >>> problem = FibreProblem(case, fibre, director_field=axial)      # doctest: +SKIP
    >>> problem.solve(10.0)[0]                                         # doctest: +SKIP
    True
    """

    kinematics = "3d"
    CAP_TAG = geo.CAP

    def __init__(self, case: Case, fibre: geo.FibreMesh, options: SolverOptions | None = None,
                 director_field: Callable[[np.ndarray], np.ndarray] | None = None,
                 networks: Callable[[np.ndarray], list[Network]] | None = None):
        if director_field is not None and networks is not None:
            raise ParameterError("give either director_field or networks, not both")
        self._director_field = director_field
        self._networks_of = networks
        super().__init__(case, fibre, wall_options(options or SolverOptions(), case.geometry))

    def _programmed_directors(self) -> tuple[np.ndarray, list[Network] | None]:
        case = self.case
        X = self.rule.evaluate(ufl.SpatialCoordinate(self.fibre.mesh))
        e_z, e_theta, _ = cylindrical_basis(X)
        if self._networks_of is not None:
            networks = self._networks_of(X.copy())
            return networks[0].n0, networks
        if self._director_field is None:
            theta = helix_angles(case.programme, case.geometry.rout) + self.opts.imperfection
            return programmed_directors(theta, e_z, e_theta), None
        return user_directors(self._director_field, X, case.programme.ns), None

    def _kinematics(self, u, v, du) -> dict:
        msh, tags = self.fibre.mesh, self.fibre.facet_tags
        F = ufl.Identity(3) + ufl.grad(u)
        # the facet integrands are polynomials: their exact degree, not UFL's far higher
        # estimate (the assembly time: benchmarks/RESULTS.md)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                         metadata={"quadrature_degree": facet_degree(self.opts.degree)})
        X, N = ufl.SpatialCoordinate(msh), ufl.FacetNormal(msh)
        cof = ufl.det(F) * ufl.inv(F).T
        loaded = ds(geo.INNER) + ds(geo.CAP_INNER)
        fdim = msh.topology.dim - 1
        fixed = np.concatenate([tags.find(geo.CLAMP), tags.find(geo.CLAMP_END)])
        dofs = fem.locate_dofs_topological((self.W.sub(0), self.V), fdim, fixed)
        zero = fem.Function(self.V)
        return {"F": F, "dF": ufl.grad(v), "dF_trial": ufl.grad(du), "d2F": None,
                "weight": None, "volume": -ufl.dot(X + u, cof * N) / 3 * loaded,
                "tip_work": u[2] * ds(geo.TIP), "tip_area": 1.0 * ds(geo.TIP),
                "bcs": [fem.dirichletbc(zero, dofs, self.W.sub(0))]}

    def probe(self):
        """The observer of a 3D state (:class:`clce_fem.fem.measure.Probe`).

        Examples
        --------
        >>> probe = problem.probe()                                       # doctest: +SKIP
        >>> probe.observables()["wavelength_nm"]  # at rest: the case's   # doctest: +SKIP
        650.0
        """
        from clce_fem.fem.measure import Probe

        return Probe(self)

    def field_writer(self, probe, path, append: bool = False):
        """The writer of the 3D fields (:class:`clce_fem.fem.fields.FieldWriter`).

        Parameters
        ----------
        probe : Probe
            The problem's probe.
        path : path
            ``fields.xdmf`` of the run folder (and ``fields.vtkhdf`` beside it).
        append : bool
            Add steps to the files of a resumed run.

        Examples
        --------
        >>> writer = problem.field_writer(problem.probe(), "run/fields.xdmf")  # doctest: +SKIP
        >>> writer.write(0)                                               # doctest: +SKIP
        """
        from clce_fem.fem.fields import FieldWriter

        return FieldWriter(self, probe, path, append=append)
