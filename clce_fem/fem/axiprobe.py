"""What the experiment measures, read off an axisymmetric state, and its ``(R, Z)`` fields.

The same columns, units and signs as the 3D :class:`clce_fem.fem.measure.Probe`:

* ``length_strain``: mean axial displacement of the tip face over ``L0`` (area-weighted on the
  revolved face, ``dA = 2 pi R ds``);
* ``diameter_strain`` / ``inner_diameter_strain``: the deformed radius of the outer / inner
  node at mid-length over ``Rout`` / ``Rin``, minus one;
* ``twist_deg``: the tip's rotation, positive clockwise seen from the cap end looking toward
  the clamp (``-phi``), the ``R^2``-weighted mean of ``phi`` over the tip face as in 3D; ``phi``
  is an unknown, so no unwrapping is needed;
* ``thickness_ratio``, ``outer_radial_stretch`` (``1/|F^-T E_R|`` averaged over the outer
  surface within 0.1 ``L0`` of mid-length), ``wavelength_nm``, ``volume_mm3``, ``max_J_error``,
  ``max_J_error_middle`` (the middle third of the free length, in ``Z``).

MPI-safe: owned dofs only, then ``allreduce``. Units: mm, deg, nm.

Examples
--------
>>> probe = problem.probe()  # an AxisymmetricProblem's AxiProbe     # doctest: +SKIP
>>> problem.solve(10.0)[0], round(probe.observables()["twist_deg"], 1)  # doctest: +SKIP
(True, -16.0)
"""

from __future__ import annotations

import math

import numpy as np
import ufl
from dolfinx import fem

from clce_fem.fem import fibremesh as geo
from clce_fem.fem.fields import FieldWriter
from clce_fem.fem.measure import MidLength, table_row


class AxiProbe(MidLength):
    """Observables of a :class:`clce_fem.fem.axisymmetric.AxisymmetricProblem` (the module
    docstring lists them): built once, evaluated per converged state.

    Parameters
    ----------
    problem : AxisymmetricProblem
        The problem on the meridian mesh.

    Attributes
    ----------
    layer_stretch : ufl.core.expr.Expr
        ``1/|F^-T E_R|``, the local stretch of the helix axis.
    tip_rotation : float
        The tip's rotation ``phi`` about +Z of the last measurement (rad).

    Examples
    --------
    >>> from clce_fem.fem.axiprobe import AxiProbe
    >>> probe = AxiProbe(problem)                                     # doctest: +SKIP
    >>> probe.observables()["twist_deg"]  # at rest                   # doctest: +SKIP
    0.0
    """

    def __init__(self, problem) -> None:
        super().__init__(problem, lambda X: X[:, 0], lambda X: X[:, 1])
        g = problem.case.geometry
        msh, tags = problem.fibre.mesh, problem.fibre.facet_tags
        u = ufl.split(problem.w)[0]
        R, Z = ufl.SpatialCoordinate(msh)
        dA = 2 * math.pi * R
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                         metadata={"quadrature_degree": 6})
        self._tip = [fem.form(f * dA * ds(geo.TIP)) for f in (u[2], 1.0, R**2 * u[1], R**2)]
        F = problem.F
        e_R = ufl.as_vector([1.0, 0.0, 0.0])
        self.layer_stretch = 1 / ufl.sqrt(ufl.inner(ufl.inv(F).T * e_R, ufl.inv(F).T * e_R))
        band = ufl.conditional(ufl.lt(abs(Z - g.length / 2), 0.1 * g.length), 1.0, 0.0)
        self._outer_band = [fem.form(f * dA * ds(geo.OUTER))
                            for f in (band * self.layer_stretch, band)]
        self.tip_rotation = 0.0  # (rad) kept for the checkpoint; phi needs no unwrapping

    def _radius(self, idx: np.ndarray) -> float:
        return self._mean(self.X[idx, 0] + self.u.x.array.reshape(-1, 3)[idx, 0])

    def observables(self) -> dict[str, float]:
        """The table columns of the current state (collective).

        Returns
        -------
        dict of str to float
            :func:`clce_fem.fem.measure.table_row` (the module docstring).

        Examples
        --------
        >>> row = probe.observables()                                     # doctest: +SKIP
        >>> row["twist_deg"] == -math.degrees(probe.tip_rotation)         # doctest: +SKIP
        True
        """
        p = self.problem
        self.u.interpolate(p.w.sub(0))
        uz, area, phi_w, w = self._sum(self._tip)
        self.tip_rotation = phi_w / w
        s_sum, s_area = self._sum(self._outer_band)
        return table_row(p, uz / area, self.tip_rotation, self._radius(self.outer),
                         self._radius(self.inner), s_sum / s_area, self.max_volume_error_middle())


class AxiFieldWriter(FieldWriter):
    """The ``(R, Z)`` fields of an axisymmetric run in ``fields.xdmf`` and ``fields.vtkhdf``.

    One step per converged state (time = its row in results.csv): ``displacement``
    ``(u_R, u_Z, 0)`` (mm; a 3-vector, so that pyvista warps the meridian section by it),
    ``rotation`` ``phi`` (rad, about +Z) at the nodes and the other fields of
    :class:`clce_fem.fem.fields.FieldWriter` (multiplier, mean director along
    ``e_r, e_theta, e_z`` and its order, thickness stretch, wavelength, pressure). The mesh's
    ``x`` is ``R``, its ``y`` is ``Z``; :class:`clce_fem.pictures.revolve.RevolvedSeries`
    turns the steps into 3D grids.

    Parameters
    ----------
    problem : AxisymmetricProblem
        The problem whose states are written.
    probe : AxiProbe
        Its probe (the layer stretch).
    path : path
        The XDMF file; the VTKHDF file has the suffix ``.vtkhdf``.
    append : bool
        Add steps to the files of a resumed run.

    Examples
    --------
    >>> from clce_fem.fem.axiprobe import AxiFieldWriter
    >>> writer = AxiFieldWriter(problem, problem.probe(), "run/fields.xdmf")  # doctest: +SKIP
    >>> writer.write(0)                                               # doctest: +SKIP
    >>> writer.close()                                                # doctest: +SKIP
    """

    def _kinematic_fields(self, degree: int) -> list[tuple[fem.Function, object]]:
        msh = self.problem.fibre.mesh
        u2 = fem.Function(fem.functionspace(msh, ("Lagrange", degree, (2,))),
                          name="displacement")
        phi = fem.Function(fem.functionspace(msh, ("Lagrange", degree)), name="rotation")
        u = ufl.split(self.problem.w)[0]
        expr = fem.Expression(ufl.as_vector([u[0], u[2]]),
                              u2.function_space.element.interpolation_points)
        return [(u2, lambda: u2.interpolate(expr)),
                (phi, lambda: phi.interpolate(self.problem.w.sub(0).sub(1)))]
