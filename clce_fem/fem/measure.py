"""What the experiment measures, read off the 3D solution (:class:`Probe`); the fields written
to XDMF and VTKHDF are :mod:`clce_fem.fem.fields`.

* ``length_strain``: mean axial displacement of the tip face (cap end) over ``L0``;
* ``diameter_strain``: mean deformed radius of the outer mid-length circle (its mesh vertices)
  over ``Rout``, minus one;
* ``twist_deg``: rotation of the tip face about the axis, positive **clockwise seen from the cap
  end looking toward the clamp** (i.e. a negative rotation about +z), the ``rho^2``-weighted mean
  over the face, measured relative to the previous state so that it is continuous past
  +-180 deg (observe every converged state in order);
* ``thickness_ratio``: deformed wall thickness at mid-length (outer minus inner mean radius) over
  the reference wall;
* ``outer_radial_stretch``: the local stretch of the helix axis (layer spacing
  ``1/|F^-T e_R|``) on the outer surface near mid-length, where the reflected light comes from;
  ``wavelength_nm = wavelength0 * outer_radial_stretch`` (docs/model.md section 10);
* ``max_J_error`` / ``max_J_error_middle``: ``max |J - 1|`` at the quadrature points of the
  whole fibre / of the middle third of its free length (:func:`middle_third`), away from the
  clamp's and the plug's corners.
* 3D only, what an axisymmetric state has 0 of: ``tip_offset_mm``, the sideways displacement of
  the tip face's centre (a bent fibre, ``m = 1``), and ``ovality``, the outer mid-length
  circle's largest minus smallest radius about its own centre, over their mean (an oval
  section, ``m = 2``).

All reductions are MPI-safe (owned entities only, then ``allreduce``). Units: mm, deg, nm.

Examples
--------
>>> probe = problem.probe()  # a FibreProblem's Probe                # doctest: +SKIP
>>> problem.solve(10.0)[0], round(probe.observables()["diameter_strain"], 3)  # doctest: +SKIP
(True, 0.009)
"""

from __future__ import annotations

import math

from mpi4py import MPI

import numpy as np
import ufl
from dolfinx import fem

from clce_fem.fem import fibremesh as geo
from clce_fem.fem.quadrature import read


class MidLength:
    """What every probe shares: the mid-length nodes and the sums over ranks.

    Parameters
    ----------
    problem : MixedProblem
        The problem whose states are measured.
    radius, z : callable
        ``radius(X)`` and ``z(X)``: the reference radius and height (mm) of the displacement
        nodes ``X (n, 3)``.

    Attributes
    ----------
    outer, inner : ndarray
        The owned displacement nodes of the outer and inner surface at mid-length.
    X : ndarray
        The owned nodes' reference coordinates (mm).
    u : dolfinx.fem.Function
        The displacement, interpolated there by each measurement.
    middle : ndarray of bool
        The quadrature points of the fibre in the middle third of its free length
        (:func:`middle_third`), for :meth:`max_volume_error_middle`.

    Examples
    --------
    >>> from clce_fem.fem.measure import MidLength
    >>> mid = MidLength(problem, lambda X: X[:, 0], lambda X: X[:, 1])  # doctest: +SKIP
    >>> len(mid.outer) > 0  # on the rank owning part of the mid-length circle  # doctest: +SKIP
    True
    """

    def __init__(self, problem, radius, z) -> None:
        self.problem = problem
        g = problem.case.geometry
        self.comm = problem.fibre.mesh.comm
        V = problem.V
        X = V.tabulate_dof_coordinates()[: V.dofmap.index_map.size_local]
        R, mid = radius(X), np.abs(z(X) - g.length / 2) < 1e-9 * g.length
        self.outer = np.flatnonzero(mid & (np.abs(R - g.rout) < 1e-9 * g.rout))
        self.inner = np.flatnonzero(mid & (np.abs(R - g.rin) < 1e-9 * g.rin))
        self.X = X
        self.u = fem.Function(V)
        Xq = problem.rule.evaluate(ufl.SpatialCoordinate(problem.fibre.mesh))
        self.middle = problem.in_fibre & middle_third(g, z(Xq))

    def max_volume_error_middle(self) -> float:
        """``max |J - 1|`` over the quadrature points of :attr:`middle` (collective).

        From the last material update, as
        :meth:`~clce_fem.fem.problem.MixedProblem.max_volume_error` over the whole fibre,
        whose maximum sits at the re-entrant corners of the clamp and the plug.

        Examples
        --------
        >>> probe = problem.probe()                                       # doctest: +SKIP
        >>> probe.max_volume_error_middle() <= problem.max_volume_error()  # doctest: +SKIP
        True
        """
        dJ = read(self.problem.volume_change, ())[self.middle]  # J - 1
        local = float(np.abs(dJ).max()) if dJ.size else 0.0
        return self.comm.allreduce(local, op=MPI.MAX)

    def _sum(self, forms) -> list[float]:
        return [self.comm.allreduce(fem.assemble_scalar(f), op=MPI.SUM) for f in forms]

    def _mean(self, values: np.ndarray) -> float:
        """The mean of per-node ``values`` over every rank's nodes."""
        local = np.array([values.sum(), len(values)], dtype=float)
        total = self.comm.allreduce(local, op=MPI.SUM)
        return float(total[0] / total[1])


class Probe(MidLength):
    """Observables of a :class:`clce_fem.fem.fibre.FibreProblem`: built once, evaluated per
    converged state (the module docstring lists them).

    Parameters
    ----------
    problem : FibreProblem
        The 3D problem.

    Attributes
    ----------
    layer_stretch : ufl.core.expr.Expr
        ``1/|F^-T e_R|``, the local stretch of the helix axis (the fields' wavelength).

    Examples
    --------
    >>> from clce_fem.fem.measure import Probe
    >>> probe = Probe(problem)                                        # doctest: +SKIP
    >>> probe.observables()["length_strain"]  # at rest               # doctest: +SKIP
    0.0
    """

    def __init__(self, problem) -> None:
        super().__init__(problem, lambda X: np.hypot(X[:, 0], X[:, 1]), lambda X: X[:, 2])
        g = problem.case.geometry
        msh, tags = problem.fibre.mesh, problem.fibre.facet_tags
        u = ufl.split(problem.w)[0]
        Xs = ufl.SpatialCoordinate(msh)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags)
        rho2 = Xs[0] ** 2 + Xs[1] ** 2
        x = Xs + u
        # rotation measured relative to the last one (no branch cut of atan2 at +-180 deg):
        # x is turned back by phi_ref before the angle is taken, and phi_ref added again
        self._phi_ref = 0.0
        self._cos, self._sin = fem.Constant(msh, 1.0), fem.Constant(msh, 0.0)
        xr0 = self._cos * x[0] + self._sin * x[1]
        xr1 = -self._sin * x[0] + self._cos * x[1]
        angle = ufl.atan2(Xs[0] * xr1 - Xs[1] * xr0, Xs[0] * xr0 + Xs[1] * xr1)
        self._tip = [fem.form(f * ds(geo.TIP)) for f in (u[2], 1.0, rho2 * angle, rho2, u[0],
                                                          u[1])]
        e_R = ufl.as_vector([Xs[0], Xs[1], 0]) / ufl.sqrt(rho2)
        F = problem.F
        self.layer_stretch = 1 / ufl.sqrt(ufl.inner(ufl.inv(F).T * e_R, ufl.inv(F).T * e_R))
        band = ufl.conditional(ufl.lt(abs(Xs[2] - g.length / 2), 0.1 * g.length), 1.0, 0.0)
        # one quadrature rule for both integrals of the band average, else their ratio is off
        # at u = 0 (the colour defect of validation/REPORT.md)
        dsb = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                          metadata={"quadrature_degree": 4})
        self._outer_band = [fem.form(f * dsb(geo.OUTER)) for f in (band * self.layer_stretch,
                                                                     band)]

    @property
    def tip_rotation(self) -> float:
        """The last measured rotation of the tip about +z (rad, unwrapped).

        Setting it (a checkpoint's, a seed's) makes it the reference of the next measurement.

        Examples
        --------
        >>> probe.tip_rotation = -0.35  # rad, a restored state's         # doctest: +SKIP
        >>> probe.tip_rotation                                            # doctest: +SKIP
        -0.35
        """
        return self._phi_ref

    @tip_rotation.setter
    def tip_rotation(self, phi: float) -> None:  # the reference of the next measurement
        self._phi_ref = phi
        self._cos.value, self._sin.value = math.cos(phi), math.sin(phi)

    def _mean_radius(self, idx: np.ndarray) -> float:
        x = self.X[idx] + self.u.x.array.reshape(-1, 3)[idx]
        return self._mean(np.hypot(x[:, 0], x[:, 1]))

    def observables(self) -> dict[str, float]:
        """The table columns of the current state (collective).

        Returns
        -------
        dict of str to float
            :func:`table_row` (see the module docstring); the tip rotation measured is kept as
            the reference of the next call.

        Examples
        --------
        >>> row = probe.observables()                                     # doctest: +SKIP
        >>> sorted(row)[:3]                                               # doctest: +SKIP
        ['diameter_strain', 'inner_diameter_strain', 'length_strain']
        """
        p = self.problem
        self.u.interpolate(p.w.sub(0))
        uz, area, ang, w, ux, uy = self._sum(self._tip)
        phi = self._phi_ref + ang / w  # rotation about +z (rad), unwrapped
        self.tip_rotation = phi
        r_out, r_in = self._mean_radius(self.outer), self._mean_radius(self.inner)
        s_sum, s_area = self._sum(self._outer_band)
        row = table_row(p, uz / area, phi, r_out, r_in, s_sum / s_area,
                        self.max_volume_error_middle())
        row["tip_offset_mm"] = math.hypot(ux, uy) / area
        row["ovality"] = self._ovality()
        return row

    def _ovality(self) -> float:
        """The outer mid-length circle's radial spread about its centre over its mean radius."""
        x = (self.X[self.outer] + self.u.x.array.reshape(-1, 3)[self.outer])[:, :2]
        centre = np.array([self._mean(x[:, 0]), self._mean(x[:, 1])])
        r = np.hypot(*(x - centre).T)
        big = self.comm.allreduce(float(r.max()) if r.size else -np.inf, op=MPI.MAX)
        small = self.comm.allreduce(float(r.min()) if r.size else np.inf, op=MPI.MIN)
        return (big - small) / self._mean(r)


def middle_third(geometry, z: np.ndarray) -> np.ndarray:
    """Which reference heights ``z`` (mm) lie in the middle third of the fibre's free length.

    The free length runs from the clamp's end (``clamp_length``) to the plug's inner face
    (``length - cap_length``), where the wall is neither held nor bonded.

    Parameters
    ----------
    geometry : Geometry
        The fibre.
    z : array_like
        Reference heights (mm).

    Returns
    -------
    ndarray of bool

    Examples
    --------
    >>> from clce_fem.fem.measure import middle_third
    >>> from clce_fem.model.params import Geometry
    >>> g = Geometry(rin=0.5, rout=0.85, length=15.0)  # free from z = 1 to z = 14.5 mm
    >>> middle_third(g, [1.0, 5.4, 5.6, 9.9, 10.1, 14.0]).tolist()
    [False, False, True, True, False, False]
    """
    z0, z1 = geometry.clamp_length, geometry.length - geometry.cap_length
    z = np.asarray(z, dtype=float)
    return (z > z0 + (z1 - z0) / 3) & (z < z1 - (z1 - z0) / 3)


def table_row(problem, tip_uz: float, phi: float, r_out: float, r_in: float,
              stretch: float, J_error_middle: float = math.nan) -> dict[str, float]:
    """The observables' columns, shared by every kinematics, from what was measured.

    Parameters
    ----------
    problem : MixedProblem
        Its ``case`` (geometry, initial wavelength), ``volume()`` and ``max_volume_error()``.
    tip_uz : float
        The tip's mean axial displacement (mm).
    phi : float
        The tip's rotation about +z (rad); the twist column is ``-phi`` in degrees.
    r_out, r_in : float
        The mean deformed outer and inner radii at mid-length (mm).
    stretch : float
        The outer surface's layer stretch.
    J_error_middle : float, optional
        ``max |J - 1|`` in the middle third of the free length
        (:meth:`MidLength.max_volume_error_middle`).

    Returns
    -------
    dict of str to float
        ``length_strain``, ``diameter_strain``, ``twist_deg``, ``thickness_ratio``,
        ``wavelength_nm``, ``outer_radial_stretch``, ``inner_diameter_strain``,
        ``volume_mm3``, ``max_J_error``, ``max_J_error_middle``.

    Examples
    --------
    >>> import math, types
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.measure import table_row
    >>> problem = types.SimpleNamespace(case=make_case("twisted"), volume=lambda: 11.8,
    ...                                 max_volume_error=lambda: 1e-3)
    >>> row = table_row(problem, -0.15, math.radians(-20), 0.9, 0.56, 1.05)
    >>> round(row["twist_deg"], 6), round(row["diameter_strain"], 4), row["wavelength_nm"]
    (20.0, 0.0588, 682.5)
    >>> table_row(problem, -0.15, 0.0, 0.9, 0.56, 1.05, 2e-4)["max_J_error_middle"]
    0.0002
    """
    g, lam0 = problem.case.geometry, problem.case.wavelength0
    return {
        "length_strain": tip_uz / g.length,
        "diameter_strain": r_out / g.rout - 1,
        "twist_deg": -math.degrees(phi),
        "thickness_ratio": (r_out - r_in) / (g.rout - g.rin),
        "wavelength_nm": lam0 * stretch,
        "outer_radial_stretch": stretch,
        "inner_diameter_strain": r_in / g.rin - 1,
        "volume_mm3": problem.volume(),
        "max_J_error": problem.max_volume_error(),
        "max_J_error_middle": J_error_middle,
    }
