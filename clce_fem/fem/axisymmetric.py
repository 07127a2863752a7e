"""The axisymmetric fibre with twist: exact for every state that keeps the rotational symmetry.

A reference point ``(R, Theta, Z)`` goes to ``x = r e_r(Theta + phi) + z e_z`` with ``r, phi, z``
functions of ``(R, Z)``: the unknowns are ``u = (u_R, phi, u_Z)`` (``u_R = r - R``, ``u_Z =
z - Z`` in mm, the rotation ``phi`` about the axis in rad: exact for any twist, so the tip may
turn by hundreds of degrees) on a triangular mesh of the meridian section
(:mod:`clce_fem.fem.meridian`), with the P1 multiplier ``p``. In the orthonormal cylindrical frames,
rows ``(e_r, e_theta, e_z)`` and columns ``(E_R, E_Theta, E_Z)``,

    F = [[ r_R,      0,    r_Z    ],
         [ r phi_R,  r/R,  r phi_Z ],
         [ z_R,      0,    z_Z    ]],          dV = 2 pi R dR dZ,

and the programmed directors ``n0_k = sin(theta_k) E_Theta + cos(theta_k) E_Z`` are the same
at every point: the material kernel receives these ``F`` exactly as it receives the 3D ones.
``F`` is nonlinear in the unknowns (``r phi_R``), so the Jacobian has a geometric term
``S : d2F[v, du]``. The enclosed volume is the 3D one, ``-1/3 int x . (J F^-T N) dA`` over the
revolved bore and plug face (``dA = 2 pi R ds``), so the follower pressure and its load stiffness
are exact. The plug reaches the axis, where ``u_R = 0`` keeps ``r/R`` finite; ``phi`` there is
the plug's rigid turn. The clamp holds ``u_R = phi = u_Z = 0``.

Units: mm, kPa, mN, rad.

Examples
--------
>>> from clce_fem import make_case
>>> from clce_fem.fem import meridian
>>> from clce_fem.fem.axisymmetric import AxisymmetricProblem
>>> case = make_case("twisted", pmax=40)
>>> fibre = meridian.build_mesh(case.geometry, "coarse")            # doctest: +SKIP
>>> problem = AxisymmetricProblem(case, fibre)                      # doctest: +SKIP
>>> problem.solve(10.0)[0]                                          # doctest: +SKIP
True
"""

from __future__ import annotations

import numpy as np
import ufl
from dolfinx import fem

from clce_fem.fem import fibremesh as geo
from clce_fem.fem.fibremesh import FibreMesh
from clce_fem.fem.meridian import AXIS
from clce_fem.fem.numerics import AXI_FACET_DEGREE as FACET_QUAD_DEGREE
from clce_fem.fem.numerics import AXI_QUAD_DEGREE as QUAD_DEGREE
from clce_fem.fem.numerics import SolverOptions
from clce_fem.fem.problem import MixedProblem
from clce_fem.fem.thinwall import wall_options
from clce_fem.model.director import helix_angles
from clce_fem.model.params import Case


def axisymmetric_options(options: SolverOptions | None = None) -> SolverOptions:
    """Solver options for the axisymmetric forms.

    Parameters
    ----------
    options : SolverOptions, optional
        The options (default ones if None).

    Returns
    -------
    SolverOptions
        ``options`` with the quadrature degree the 2D forms need (:data:`QUAD_DEGREE`, one
        more per displacement degree above 2) unless one was chosen.

    Examples
    --------
    >>> from clce_fem.fem.axisymmetric import axisymmetric_options
    >>> from clce_fem.fem.numerics import SolverOptions
    >>> axisymmetric_options().quad_degree
    4
    >>> axisymmetric_options(SolverOptions(degree=3)).quad_degree
    5
    >>> axisymmetric_options(SolverOptions(quad_degree=6)).quad_degree  # chosen: kept
    6
    """
    from dataclasses import replace

    opts = options or SolverOptions()
    if opts.quad_degree == 2 * (opts.degree - 1):  # the 3D default: raise it
        opts = replace(opts, quad_degree=QUAD_DEGREE + opts.degree - 2)
    return opts


def deformation_gradient(u, R):
    """The deformation gradient of the axisymmetric motion with twist (module docstring).

    Parameters
    ----------
    u : UFL vector
        The unknowns ``(u_R, phi, u_Z)`` (mm, rad, mm) on the meridian mesh.
    R : UFL scalar
        The reference radius (mm), the mesh's ``x``.

    Returns
    -------
    UFL matrix
        ``F`` in the cylindrical frames, rows ``(e_r, e_theta, e_z)``, columns
        ``(E_R, E_Theta, E_Z)``.

    Examples
    --------
    >>> import ufl
    >>> from clce_fem.fem.axisymmetric import deformation_gradient
    >>> R = ufl.SpatialCoordinate(msh)[0]  # msh: a meridian mesh       # doctest: +SKIP
    >>> F = deformation_gradient(ufl.split(w)[0], R)                    # doctest: +SKIP
    >>> F.ufl_shape                                                     # doctest: +SKIP
    (3, 3)
    """
    r = R + u[0]
    g = ufl.grad(u)  # rows: u_R, phi, u_Z; columns: d/dR, d/dZ
    return ufl.as_matrix([[1 + g[0, 0], 0, g[0, 1]],
                          [r * g[1, 0], r / R, r * g[1, 1]],
                          [g[2, 0], 0, 1 + g[2, 1]]])


def variation(u, v, R):
    """The first variation ``dF[v]`` of :func:`deformation_gradient`.

    Parameters
    ----------
    u : UFL vector or None
        The state ``(u_R, phi, u_Z)``; ``None``: the reference state.
    v : UFL vector
        The direction (a test or trial function).
    R : UFL scalar
        The reference radius (mm).

    Returns
    -------
    UFL matrix
        ``dF[v]`` in the cylindrical frames.

    Examples
    --------
    >>> from clce_fem.fem.axisymmetric import variation
    >>> dF = variation(u, ufl.TestFunction(V), R)                       # doctest: +SKIP
    >>> dF.ufl_shape                                                    # doctest: +SKIP
    (3, 3)
    """
    gv = ufl.grad(v)
    if u is None:
        twist = (R * gv[1, 0], R * gv[1, 1])
    else:
        g, r = ufl.grad(u), R + u[0]
        twist = (v[0] * g[1, 0] + r * gv[1, 0], v[0] * g[1, 1] + r * gv[1, 1])
    return ufl.as_matrix([[gv[0, 0], 0, gv[0, 1]],
                          [twist[0], v[0] / R, twist[1]],
                          [gv[2, 0], 0, gv[2, 1]]])


def second_variation(v, du):
    """The second variation ``d2F[v, du]`` of :func:`deformation_gradient` (UFL).

    Only the twist row depends on the unknowns nonlinearly (``r grad(phi)``), so only it is
    nonzero; the Jacobian's geometric term is ``S : d2F[v, du]``.

    Parameters
    ----------
    v, du : UFL vector
        The test and trial directions.

    Returns
    -------
    UFL matrix

    Examples
    --------
    >>> from clce_fem.fem.axisymmetric import second_variation
    >>> second_variation(ufl.TestFunction(V), ufl.TrialFunction(V)).ufl_shape  # doctest: +SKIP
    (3, 3)
    """
    gv, gd = ufl.grad(v), ufl.grad(du)
    return ufl.as_matrix([[0, 0, 0],
                          [du[0] * gv[1, 0] + v[0] * gd[1, 0], 0,
                           du[0] * gv[1, 1] + v[0] * gd[1, 1]],
                          [0, 0, 0]])


class AxisymmetricProblem(MixedProblem):
    """The axisymmetric fibre with twist on its meridian mesh.

    The same interface as the 3D :class:`clce_fem.fem.fibre.FibreProblem`, so the load
    stepping, arc length, damped flow, stability and checkpoints drive either.

    Parameters
    ----------
    case : Case
        The fibre, material, programme and loading.
    fibre : FibreMesh
        The meridian mesh (:func:`clce_fem.fem.meridian.build_mesh`).
    options : SolverOptions, optional
        Numerical options (:func:`axisymmetric_options` raises their quadrature degree).

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem import meridian
    >>> from clce_fem.fem.axisymmetric import AxisymmetricProblem
    >>> case = make_case("twisted", pmax=40)
    >>> problem = AxisymmetricProblem(case, meridian.build_mesh(case.geometry, "coarse"))
    ...                                                               # doctest: +SKIP
    >>> problem.solve(10.0)[0]                                        # doctest: +SKIP
    True
    """

    kinematics = "axisymmetric"
    CAP_TAG = geo.CAP

    def __init__(self, case: Case, fibre: FibreMesh, options: SolverOptions | None = None):
        opts = wall_options(axisymmetric_options(options), case.geometry)
        super().__init__(case, fibre, opts)
        self._fourier = None  # the non-axisymmetric stability, made on first use

    def _programmed_directors(self) -> tuple[np.ndarray, None]:
        theta = helix_angles(self.case.programme, self.case.geometry.rout) + self.opts.imperfection
        n0 = np.zeros((self.rule.num_points, theta.size, 3))
        n0[:, :, 1], n0[:, :, 2] = np.sin(theta), np.cos(theta)  # (E_R, E_Theta, E_Z)
        return n0, None

    def _kinematics(self, u, v, du) -> dict:
        msh, tags = self.fibre.mesh, self.fibre.facet_tags
        X = ufl.SpatialCoordinate(msh)
        R, Z = X[0], X[1]
        self.radius = R
        F = deformation_gradient(u, R)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                         metadata={"quadrature_degree": FACET_QUAD_DEGREE})
        N2 = ufl.FacetNormal(msh)
        N = ufl.as_vector([N2[0], 0, N2[1]])
        x = ufl.as_vector([R + u[0], 0, Z + u[2]])  # the position in the turned frame
        cof = ufl.det(F) * ufl.inv(F).T
        area = 2 * np.pi * R
        loaded = ds(geo.INNER) + ds(geo.CAP_INNER)
        return {"F": F, "dF": variation(u, v, R), "dF_trial": variation(u, du, R),
                "d2F": second_variation(v, du), "weight": area,
                "volume": -ufl.dot(x, cof * N) / 3 * area * loaded,
                "tip_work": u[2] * area * ds(geo.TIP), "tip_area": area * ds(geo.TIP),
                "bcs": self._clamp_and_axis()}

    def _clamp_and_axis(self) -> list:
        tags, fdim = self.fibre.facet_tags, self.fibre.mesh.topology.dim - 1
        fixed = np.concatenate([tags.find(geo.CLAMP), tags.find(geo.CLAMP_END)])
        dofs = fem.locate_dofs_topological((self.W.sub(0), self.V), fdim, fixed)
        bcs = [fem.dirichletbc(fem.Function(self.V), dofs, self.W.sub(0))]
        V_r = self.W.sub(0).sub(0)
        Vr = V_r.collapse()[0]
        axis = fem.locate_dofs_topological((V_r, Vr), fdim, tags.find(AXIS))
        bcs.append(fem.dirichletbc(fem.Function(Vr), axis, V_r))
        return bcs

    def metric(self, u, v) -> ufl.Form:
        """The damped flow's metric ``int dF0[u] : dF0[v] dV`` (UFL form).

        ``dF0`` is the variation of ``F`` at the reference state: the physical displacement
        gradient (``phi`` enters as ``R grad(phi)``, a length).

        Parameters
        ----------
        u, v : UFL vector
            The trial and test displacements.

        Returns
        -------
        ufl.Form

        Examples
        --------
        >>> u = ufl.split(ufl.TrialFunction(problem.W))[0]                # doctest: +SKIP
        >>> v = ufl.split(ufl.TestFunction(problem.W))[0]                 # doctest: +SKIP
        >>> D = fem.form(problem.metric(u, v))                            # doctest: +SKIP
        """
        return self.dx(ufl.inner(variation(None, u, self.radius),
                                 variation(None, v, self.radius)))

    def stability(self, wavenumbers=None) -> dict[str, int | bool]:
        """The stability columns of a converged state, against every wavenumber checked.

        Parameters
        ----------
        wavenumbers : iterable of int, optional
            The circumferential wavenumbers ``m >= 1`` (default
            :data:`clce_fem.fem.fourier.DEFAULT_WAVENUMBERS`;
            :class:`clce_fem.fem.fourier.FourierStability`).

        Returns
        -------
        dict
            ``negative_modes_m0`` (the axisymmetric tangent's inertia),
            ``negative_modes_m<m>`` per wavenumber, ``negative_modes`` the count the 3D
            inertia would give for these ``m`` (``n_0 + 2 sum n_m``: each non-axisymmetric
            mode comes with its turned copy) and ``stable`` (none).

        Examples
        --------
        >>> problem.solve(10.0)[0]                                        # doctest: +SKIP
        True
        >>> problem.stability((1, 2))                                     # doctest: +SKIP
        {'stable': True, 'negative_modes': 0, 'negative_modes_m0': 0, 'negative_modes_m1': 0,
         'negative_modes_m2': 0}
        """
        from clce_fem.fem.fourier import DEFAULT_WAVENUMBERS, FourierStability

        if self._fourier is None:
            self._fourier = FourierStability(self)
        n0 = self.num_negative_modes()  # also brings the tangent up to date
        counts = self._fourier.counts(DEFAULT_WAVENUMBERS if wavenumbers is None
                                      else wavenumbers)
        total = n0 + 2 * sum(counts.values())
        return {"stable": total == 0, "negative_modes": total, "negative_modes_m0": n0,
                **{f"negative_modes_m{m}": n for m, n in counts.items()}}

    def probe(self):
        """The observer of an axisymmetric state (:class:`clce_fem.fem.axiprobe.AxiProbe`).

        Examples
        --------
        >>> probe = problem.probe()                                       # doctest: +SKIP
        >>> probe.observables()["length_strain"]  # at rest               # doctest: +SKIP
        0.0
        """
        from clce_fem.fem.axiprobe import AxiProbe

        return AxiProbe(self)

    def field_writer(self, probe, path, append: bool = False):
        """The writer of the ``(R, Z)`` fields (:class:`clce_fem.fem.axiprobe.AxiFieldWriter`).

        Parameters
        ----------
        probe : AxiProbe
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
        from clce_fem.fem.axiprobe import AxiFieldWriter

        return AxiFieldWriter(self, probe, path, append=append)
