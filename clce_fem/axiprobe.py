"""What the experiment measures, read off an axisymmetric state, and its ``(R, Z)`` fields.

The same columns, units and signs as the 3D :class:`clce_fem.measure.Probe`:

* ``length_strain``: mean axial displacement of the tip face over ``L0`` (area-weighted on the
  revolved face, ``dA = 2 pi R ds``);
* ``diameter_strain`` / ``inner_diameter_strain``: the deformed radius of the outer / inner
  node at mid-length over ``Rout`` / ``Rin``, minus one;
* ``twist_deg``: the tip's rotation, positive clockwise seen from the cap end looking toward
  the clamp (``-phi``), the ``R^2``-weighted mean of ``phi`` over the tip face as in 3D; ``phi``
  is an unknown, so no unwrapping is needed;
* ``thickness_ratio``, ``outer_radial_stretch`` (``1/|F^-T E_R|`` averaged over the outer
  surface within 0.1 ``L0`` of mid-length), ``wavelength_nm``, ``volume_mm3``, ``max_J_error``.

MPI-safe: owned dofs only, then ``allreduce``. Units: mm, deg, nm.
"""

from __future__ import annotations

import math
from pathlib import Path

from mpi4py import MPI

import numpy as np
import ufl
from dolfinx import fem

from . import geometry as geo
from .measure import write_directors


class AxiProbe:
    """Observables of a :class:`clce_fem.axisymmetric.AxisymmetricProblem`."""

    def __init__(self, problem) -> None:
        self.problem = problem
        g = problem.case.geometry
        msh, tags = problem.fibre.mesh, problem.fibre.facet_tags
        self.comm = msh.comm
        V = problem.V
        X = V.tabulate_dof_coordinates()[: V.dofmap.index_map.size_local]
        mid = np.abs(X[:, 1] - g.length / 2) < 1e-9 * g.length
        self.outer = np.flatnonzero(mid & (np.abs(X[:, 0] - g.rout) < 1e-9 * g.rout))
        self.inner = np.flatnonzero(mid & (np.abs(X[:, 0] - g.rin) < 1e-9 * g.rin))
        self.X = X
        self.u = fem.Function(V)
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

    def _sum(self, forms) -> list[float]:
        return [self.comm.allreduce(fem.assemble_scalar(f), op=MPI.SUM) for f in forms]

    def _radius(self, idx: np.ndarray) -> float:
        r = self.X[idx, 0] + self.u.x.array.reshape(-1, 3)[idx, 0]
        total = self.comm.allreduce(np.array([r.sum(), len(idx)], dtype=float), op=MPI.SUM)
        return float(total[0] / total[1])

    def observables(self) -> dict[str, float]:
        """The table columns of the current state (see the module docstring)."""
        p = self.problem
        g, lam0 = p.case.geometry, p.case.wavelength0
        self.u.interpolate(p.w.sub(0))
        uz, area, phi_w, w = self._sum(self._tip)
        phi = phi_w / w
        self.tip_rotation = phi
        r_out, r_in = self._radius(self.outer), self._radius(self.inner)
        s_sum, s_area = self._sum(self._outer_band)
        stretch = s_sum / s_area
        return {
            "length_strain": uz / area / g.length,
            "diameter_strain": r_out / g.rout - 1,
            "twist_deg": -math.degrees(phi),
            "thickness_ratio": (r_out - r_in) / (g.rout - g.rin),
            "wavelength_nm": lam0 * stretch,
            "outer_radial_stretch": stretch,
            "inner_diameter_strain": r_in / g.rin - 1,
            "volume_mm3": p.volume(),
            "max_J_error": p.max_volume_error(),
        }


class AxiFieldWriter:
    """The ``(R, Z)`` fields, one XDMF time step per converged state (time = its row in
    results.csv): ``displacement`` ``(u_R, u_Z)`` (mm), ``rotation`` ``phi`` (rad, about +Z),
    the pressure multiplier (kPa), the cell-wise mean director (components along ``e_r,
    e_theta, e_z``) and its order parameter, the thickness stretch and the predicted
    reflection wavelength (nm). The mesh's ``x`` is ``R``, its ``y`` is ``Z``."""

    def __init__(self, problem, probe: AxiProbe, path, append: bool = False) -> None:
        import basix.ufl
        from dolfinx import io

        self.problem = problem
        msh = problem.fibre.mesh
        cell = msh.basix_cell()
        self.u2 = fem.Function(fem.functionspace(msh, ("Lagrange", 1, (2,))), name="displacement")
        P1 = fem.functionspace(msh, ("Lagrange", 1))
        self.phi = fem.Function(P1, name="rotation")
        self.p1 = fem.Function(P1, name="pressure_multiplier")
        DG0v = fem.functionspace(msh, basix.ufl.element("DG", cell, 0, shape=(3,)))
        DG0 = fem.functionspace(msh, ("DG", 0))
        self.director = fem.Function(DG0v, name="mean_director")
        self.order = fem.Function(DG0, name="director_order")
        self.stretch = fem.Function(DG0, name="thickness_stretch")
        self.wavelength = fem.Function(DG0, name="wavelength_nm")
        self._stretch_expr = fem.Expression(probe.layer_stretch,
                                            DG0.element.interpolation_points)
        u = ufl.split(problem.w)[0]
        self._u2_expr = fem.Expression(ufl.as_vector([u[0], u[2]]),
                                       self.u2.function_space.element.interpolation_points)
        self.path = Path(path)
        mode = "a" if append and self.path.exists() else "w"
        try:
            self.file = io.XDMFFile(msh.comm, str(self.path), mode)
        except RuntimeError:  # not closed cleanly (killed): a new file beside it
            self.path = self.path.with_name(f"{self.path.stem}-resumed.xdmf")
            self.file, mode = io.XDMFFile(msh.comm, str(self.path), "w"), "w"
        if mode == "w":
            self.file.write_mesh(msh)
        self.fields = (self.u2, self.phi, self.p1, self.director, self.order, self.stretch,
                       self.wavelength)

    def write(self, step: int) -> None:
        """Append the current state as time ``step`` (its row of results.csv)."""
        p = self.problem
        self.u2.interpolate(self._u2_expr)
        self.phi.interpolate(p.w.sub(0).sub(1))
        self.p1.interpolate(p.w.sub(1))
        self.stretch.interpolate(self._stretch_expr)
        self.wavelength.x.array[:] = p.case.wavelength0 * self.stretch.x.array
        write_directors(p, self.order, self.director)
        for f in self.fields:
            self.file.write_function(f, float(step))

    def close(self) -> None:
        self.file.close()
