"""What the experiment measures, read off the 3D solution, and the fields written to XDMF.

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
  ``wavelength_nm = wavelength0 * outer_radial_stretch`` (physics.md section 6).

All reductions are MPI-safe (owned entities only, then ``allreduce``). Units: mm, deg, nm.
"""

from __future__ import annotations

import math
from pathlib import Path

from mpi4py import MPI

import numpy as np
import ufl
from dolfinx import fem

from clce_fem.fem import mesh as geo
from clce_fem.fem.quadrature import read


class MidLength:
    """What every probe shares: the owned displacement nodes of the outer and inner surface at
    mid-length (:attr:`outer`, :attr:`inner`), the displacement ``u`` there, sums over ranks.
    ``radius(X)`` and ``z(X)`` (mm) read a node's reference radius and height."""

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

    def _sum(self, forms) -> list[float]:
        return [self.comm.allreduce(fem.assemble_scalar(f), op=MPI.SUM) for f in forms]

    def _mean(self, values: np.ndarray) -> float:
        """The mean of per-node ``values`` over every rank's nodes."""
        local = np.array([values.sum(), len(values)], dtype=float)
        total = self.comm.allreduce(local, op=MPI.SUM)
        return float(total[0] / total[1])


class Probe(MidLength):
    """Observables of a :class:`clce_fem.fem.fibre.FibreProblem` (built once, evaluated per
    step)."""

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
        self._tip = [fem.form(f * ds(geo.TIP)) for f in (u[2], 1.0, rho2 * angle, rho2)]
        e_R = ufl.as_vector([Xs[0], Xs[1], 0]) / ufl.sqrt(rho2)
        F = problem.F
        self.layer_stretch = 1 / ufl.sqrt(ufl.inner(ufl.inv(F).T * e_R, ufl.inv(F).T * e_R))
        band = ufl.conditional(ufl.lt(abs(Xs[2] - g.length / 2), 0.1 * g.length), 1.0, 0.0)
        # one quadrature rule for both integrals of the band average (UFL would pick a low
        # degree for the indicator alone and a high one for the stretch: at u = 0 their ratio
        # was 0.889 instead of 1, measured by the validation suite)
        dsb = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                          metadata={"quadrature_degree": 4})
        self._outer_band = [fem.form(f * dsb(geo.OUTER)) for f in (band * self.layer_stretch,
                                                                     band)]

    @property
    def tip_rotation(self) -> float:
        """The last measured rotation of the tip about +z (rad, unwrapped)."""
        return self._phi_ref

    @tip_rotation.setter
    def tip_rotation(self, phi: float) -> None:  # the reference of the next measurement
        self._phi_ref = phi
        self._cos.value, self._sin.value = math.cos(phi), math.sin(phi)

    def _mean_radius(self, idx: np.ndarray) -> float:
        x = self.X[idx] + self.u.x.array.reshape(-1, 3)[idx]
        return self._mean(np.hypot(x[:, 0], x[:, 1]))

    def observables(self) -> dict[str, float]:
        """The table columns of the current state (see the module docstring)."""
        p = self.problem
        self.u.interpolate(p.w.sub(0))
        uz, area, ang, w = self._sum(self._tip)
        phi = self._phi_ref + ang / w  # rotation about +z (rad), unwrapped
        self.tip_rotation = phi
        r_out, r_in = self._mean_radius(self.outer), self._mean_radius(self.inner)
        s_sum, s_area = self._sum(self._outer_band)
        return table_row(p, uz / area, phi, r_out, r_in, s_sum / s_area)


def table_row(problem, tip_uz: float, phi: float, r_out: float, r_in: float,
              stretch: float) -> dict[str, float]:
    """The observables' columns (shared by every kinematics) from the tip's mean axial
    displacement ``tip_uz`` (mm), its rotation ``phi`` about +z (rad), the mid-length outer
    and inner radii (mm) and the outer surface's layer stretch."""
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
    }


def write_directors(problem, order: fem.Function, director: fem.Function) -> None:
    """Fill the cell-wise (DG0) ``order`` parameter and ``director`` (the frame of ``F``) of
    ``problem``'s helix samples: the largest eigenpair of their mean Q tensor per cell."""
    n = read(problem.directors, (problem.case.programme.ns, 3))
    nq = len(problem.rule.weights)
    Q = np.einsum("pki,pkj->pij", n, n).reshape(-1, nq, 3, 3).mean(axis=1) / n.shape[1]
    lam, vec = np.linalg.eigh(Q)
    msh = problem.fibre.mesh
    ncell = msh.topology.index_map(msh.topology.dim).size_local
    dofs = order.function_space.dofmap.list[:ncell, 0]
    order.x.array[dofs] = 1.5 * lam[:ncell, 2] - 0.5
    director.x.array.reshape(-1, 3)[dofs] = vec[:ncell, :, 2]
    for f in (order, director):
        f.x.scatter_forward()


class FieldWriter:
    """Fields for ParaView/pyvista, one XDMF time step per converged state (time = its row in
    results.csv):
    displacement (P1), pressure multiplier ``p`` (kPa), mean director and its order parameter
    (cell-wise, from the helix samples' Q tensor), layer (thickness) stretch and predicted
    reflection wavelength (nm)."""

    def __init__(self, problem, probe: Probe, path, append: bool = False) -> None:
        import basix.ufl
        from dolfinx import io

        self.problem = problem
        msh = problem.fibre.mesh
        cell = msh.basix_cell()

        deg = msh.geometry.cmaps[0].degree  # XDMF: nodal fields of the mesh's own degree
        self.kinematic = self._kinematic_fields(deg)
        self.p1 = fem.Function(fem.functionspace(msh, ("Lagrange", deg)),
                               name="pressure_multiplier")
        DG0v = fem.functionspace(msh, basix.ufl.element("DG", cell, 0, shape=(3,)))
        DG0 = fem.functionspace(msh, ("DG", 0))
        self.director = fem.Function(DG0v, name="mean_director")
        self.order = fem.Function(DG0, name="director_order")
        self.stretch = fem.Function(DG0, name="thickness_stretch")
        self.wavelength = fem.Function(DG0, name="wavelength_nm")
        self._stretch_expr = fem.Expression(probe.layer_stretch,
                                            DG0.element.interpolation_points)
        self.path = Path(path)
        self.file = None
        if append:  # a resumed run: add steps to the file (its mesh is already there)
            try:
                self.file = io.XDMFFile(msh.comm, str(self.path), "a")
            except RuntimeError:  # missing, or not closed cleanly (killed): a new file
                k = 1
                while self.path.with_name(f"{self.path.stem}-resumed{k}.xdmf").exists():
                    k += 1
                self.path = self.path.with_name(f"{self.path.stem}-resumed{k}.xdmf")
        if self.file is None:
            self.file = io.XDMFFile(msh.comm, str(self.path), "w")
            self.file.write_mesh(msh)
        self.fields = (*(f for f, _ in self.kinematic), self.p1, self.director, self.order,
                       self.stretch, self.wavelength)

    def _kinematic_fields(self, degree: int) -> list[tuple[fem.Function, object]]:
        """The fields of the motion with their update: the displacement (mm, Cartesian)."""
        msh = self.problem.fibre.mesh
        u = fem.Function(fem.functionspace(msh, ("Lagrange", degree, (3,))),
                         name="displacement")
        return [(u, lambda: u.interpolate(self.problem.w.sub(0)))]

    def write(self, step: int) -> None:
        """Append the current state as time ``step`` (the row of results.csv, whose
        ``pressure_kPa`` is the pressure: it is not monotonic along an arc-length path)."""
        p = self.problem
        for _, update in self.kinematic:
            update()
        self.p1.interpolate(p.w.sub(1))
        self.stretch.interpolate(self._stretch_expr)
        self.wavelength.x.array[:] = p.case.wavelength0 * self.stretch.x.array
        write_directors(p, self.order, self.director)
        for f in self.fields:
            self.file.write_function(f, float(step))

    def close(self) -> None:
        self.file.close()
