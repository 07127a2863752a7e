"""What the experiment measures, read off the 3D solution, and the fields written to XDMF and
VTKHDF.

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
  ``wavelength_nm = wavelength0 * outer_radial_stretch`` (docs/model.md section 10).

All reductions are MPI-safe (owned entities only, then ``allreduce``). Units: mm, deg, nm.
"""

from __future__ import annotations

import math
import warnings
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


def _resumed_name(path: Path) -> Path:
    """The first free ``<stem>-resumed<k><suffix>`` next to ``path``."""
    k = 1
    while path.with_name(f"{path.stem}-resumed{k}{path.suffix}").exists():
        k += 1
    return path.with_name(f"{path.stem}-resumed{k}{path.suffix}")


def _grow(group, name: str, values: np.ndarray) -> int:
    """Append ``values`` (rows) to the resizable dataset ``group[name]``; returns the row
    where they start."""
    values = np.asarray(values)
    if name not in group:
        # a chunk is one step's data (read in one piece), or 128 single-number steps
        chunk = (min(len(values), 1 << 16) if len(values) > 1 else 128, *values.shape[1:])
        group.create_dataset(name, data=values, maxshape=(None, *values.shape[1:]),
                             chunks=chunk)
        return 0
    d = group[name]
    start = d.shape[0]
    d.resize(start + len(values), axis=0)
    d[start:] = values
    return start


class VTKHDFSeries:
    """One temporal VTKHDF file of a mesh's fields, which pyvista and ParaView open as it is.

    The mesh is written by :func:`dolfinx.io.vtkhdf.write_mesh` (collective: VTK node order,
    global numbering); each :meth:`append` adds a step of point (geometry node), cell and field
    data. dolfinx's ``write_point_data``/``write_cell_data`` cannot (0.11: one array named ``u``;
    point and cell data together fail): rank 0 appends with ``h5py`` what it gathered, closing
    the file after each step (a killed run leaves a readable file).

    Parameters
    ----------
    msh : dolfinx.mesh.Mesh
        The mesh whose geometry nodes and cells the data live on.
    path : path
        The file (``fields.vtkhdf``).
    append : bool
        Add steps to an existing file of the same mesh (a resumed run); a missing file is
        started anew, a file of another mesh (or unreadable) gets a ``-resumed<k>`` name.
    """

    def __init__(self, msh, path, append: bool = False) -> None:
        import h5py  # noqa: F401  (fail here, before any rank writes)
        from dolfinx.io import vtkhdf

        self.comm, self.path, self.rank0 = msh.comm, Path(path), msh.comm.rank == 0
        state = "missing"
        if append:  # owned points in rank order: the file's global order
            pts = self.comm.gather(msh.geometry.x[: msh.geometry.index_map().size_local], 0)
            state = self.comm.bcast(self._same_mesh(np.concatenate(pts)) if self.rank0
                                    else None, root=0)
        if state == "other":
            self.path = self.comm.bcast(_resumed_name(self.path) if self.rank0 else None, 0)
        if state != "same":
            vtkhdf.write_mesh(str(self.path), msh)

    def _same_mesh(self, points: np.ndarray) -> str:
        """"same" if the file holds these points, "missing" if there is no file, "other"."""
        import h5py

        if not self.path.exists():
            return "missing"
        try:
            with h5py.File(self.path, "r") as f:
                stored = f["VTKHDF/Points"][:]
        except (OSError, KeyError):
            return "other"
        return "same" if stored.shape == points.shape and np.allclose(stored, points) else "other"

    def append(self, time: float, point: dict[str, np.ndarray], cell: dict[str, np.ndarray],
               field: dict[str, float]) -> None:
        """Add the step ``time`` (collective); stored steps at ``time`` or later (a resumed
        run recording a row again) are replaced.

        Parameters
        ----------
        time : float
            The step's time value (the row of results.csv).
        point, cell : dict of str to ndarray
            Values at the owned geometry nodes / owned cells, ``(n,)`` or ``(n, k)``.
        field : dict of str to float
            One number per step each (``pressure_kPa``, kPa).
        """
        data = {("Point", k): v for k, v in point.items()}
        data |= {("Cell", k): v for k, v in cell.items()}
        parts = self.comm.gather(data, root=0)
        if not self.rank0:
            return
        import h5py

        whole = {key: np.concatenate([p[key] for p in parts]) for key in data}
        whole |= {("Field", k): np.array([float(v)]) for k, v in field.items()}
        with h5py.File(self.path, "a", libver=("v110", "latest")) as f:
            steps = f.require_group("VTKHDF/Steps")
            if "Values" in steps:
                self._cut(f, int(np.searchsorted(steps["Values"][:], time)))
            for name, value in (("Values", float(time)), ("NumberOfParts", 1)):
                _grow(steps, name, [value])
            for name in ("PartOffsets", "PointOffsets", "CellOffsets", "ConnectivityIdOffsets"):
                _grow(steps, name, [0])  # one mesh for every step
            for (kind, name), values in whole.items():
                start = _grow(f.require_group(f"VTKHDF/{kind}Data"), name, values)
                _grow(steps.require_group(f"{kind}DataOffsets"), name, [start])
                if kind == "Field":  # (components, tuples) of the step's field data
                    _grow(steps.require_group("FieldDataSizes"), name, [[1, 1]])
            steps.attrs["NSteps"] = np.int32(len(steps["Values"]))

    @staticmethod
    def _cut(f, nsteps: int) -> None:
        """Keep the first ``nsteps`` steps of the open file ``f``."""
        import h5py

        steps = f["VTKHDF/Steps"]
        if nsteps >= len(steps["Values"]):
            return
        for kind in ("Point", "Cell", "Field"):
            for name, offsets in steps.get(f"{kind}DataOffsets", {}).items():
                f[f"VTKHDF/{kind}Data/{name}"].resize(int(offsets[nsteps]), axis=0)
        steps.visititems(lambda _, d: d.resize(nsteps, axis=0)
                         if isinstance(d, h5py.Dataset) else None)
        steps.attrs["NSteps"] = np.int32(nsteps)


class FieldWriter:
    """The fields of every converged state in ``fields.xdmf`` (+ ``.h5``) and ``fields.vtkhdf``
    (:class:`VTKHDFSeries`; not without ``h5py``), one step per state at time = its row in
    results.csv (pressures repeat along an arc-length path): ``displacement`` (mm) and
    ``pressure_multiplier`` (kPa) at the mesh's nodes; per cell ``mean_director`` and its
    ``director_order`` (the helix samples' Q tensor), ``thickness_stretch``, ``wavelength_nm``
    (nm); the step's ``pressure_kPa``: a constant cell field (XDMF), field data (VTKHDF).

    Parameters
    ----------
    problem : MixedProblem
        The problem whose state is written.
    probe : Probe
        Its probe (the layer stretch expression).
    path : path
        The XDMF file; the VTKHDF file is the same name with the suffix ``.vtkhdf``.
    append : bool
        Add steps to the files of a resumed run.
    """

    def __init__(self, problem, probe: Probe, path, append: bool = False) -> None:
        import basix.ufl
        from dolfinx import io

        self.problem = problem
        msh = problem.fibre.mesh
        cell = msh.basix_cell()

        deg = msh.geometry.cmaps[0].degree  # nodal fields of the mesh's own degree: its nodes
        self.kinematic = self._kinematic_fields(deg)
        self.p1 = fem.Function(fem.functionspace(msh, ("Lagrange", deg)),
                               name="pressure_multiplier")
        DG0v = fem.functionspace(msh, basix.ufl.element("DG", cell, 0, shape=(3,)))
        DG0 = fem.functionspace(msh, ("DG", 0))
        self.director = fem.Function(DG0v, name="mean_director")
        self.order = fem.Function(DG0, name="director_order")
        self.stretch = fem.Function(DG0, name="thickness_stretch")
        self.wavelength = fem.Function(DG0, name="wavelength_nm")
        self.pressure = fem.Function(DG0, name="pressure_kPa")
        self._stretch_expr = fem.Expression(probe.layer_stretch,
                                            DG0.element.interpolation_points)
        self.path = Path(path)
        self.file = None
        if append:  # a resumed run: add steps to the file (its mesh is already there)
            try:
                self.file = io.XDMFFile(msh.comm, str(self.path), "a")
            except RuntimeError:  # missing, or not closed cleanly (killed): a new file
                self.path = msh.comm.bcast(_resumed_name(self.path), root=0)
        if self.file is None:
            self.file = io.XDMFFile(msh.comm, str(self.path), "w")
            self.file.write_mesh(msh)
        self.cell_fields = (self.director, self.order, self.stretch, self.wavelength)
        # displacement last: meshio's TimeSeriesReader reads the file's last time series only
        self.fields = (self.p1, *self.cell_fields, self.pressure,
                       *(f for f, _ in reversed(self.kinematic)))
        ncell = msh.topology.index_map(msh.topology.dim).size_local
        self._cells = DG0.dofmap.list[:ncell, 0]
        self.point_fields = (*(f for f, _ in self.kinematic), self.p1)
        self._nodes = {f.name: _node_dofs(msh, f.function_space) for f in self.point_fields}
        self.vtkhdf = None
        try:
            self.vtkhdf = VTKHDFSeries(msh, self.path.with_suffix(".vtkhdf"), append)
        except ImportError:
            if msh.comm.rank == 0:
                warnings.warn("h5py is not installed: no fields.vtkhdf (fields.xdmf only); "
                              "pip install h5py", stacklevel=2)

    def _kinematic_fields(self, degree: int) -> list[tuple[fem.Function, object]]:
        """The fields of the motion with their update: the displacement (mm, Cartesian)."""
        msh = self.problem.fibre.mesh
        u = fem.Function(fem.functionspace(msh, ("Lagrange", degree, (3,))),
                         name="displacement")
        return [(u, lambda: u.interpolate(self.problem.w.sub(0)))]

    def update(self, pressure: float) -> None:
        """Bring every field to the current state at ``pressure`` (kPa)."""
        p = self.problem
        for _, update in self.kinematic:
            update()
        self.p1.interpolate(p.w.sub(1))
        self.stretch.interpolate(self._stretch_expr)
        self.wavelength.x.array[:] = p.case.wavelength0 * self.stretch.x.array
        self.pressure.x.array[:] = pressure
        write_directors(p, self.order, self.director)

    def write(self, step: int, pressure: float | None = None) -> None:
        """Append the current state as time ``step`` to both files.

        Parameters
        ----------
        step : int
            The state's row in results.csv (the time value of the step).
        pressure : float, optional
            The state's gauge pressure (kPa; default: the problem's applied pressure).
        """
        if pressure is None:
            pressure = float(self.problem.pressure.value)
        self.update(pressure)
        self.write_xdmf(step)
        self.write_vtkhdf(step, pressure)

    def write_xdmf(self, step: int) -> None:
        """Append the fields (as they are) to the XDMF file at time ``step``."""
        for f in self.fields:
            self.file.write_function(f, float(step))

    def write_vtkhdf(self, step: int, pressure: float) -> None:
        """Append the fields (as they are) to the VTKHDF file at time ``step``, with the field
        data ``pressure_kPa`` (kPa)."""
        if self.vtkhdf is None:
            return
        point = {f.name: _owned(f, self._nodes[f.name]) for f in self.point_fields}
        cell = {f.name: _owned(f, self._cells) for f in self.cell_fields}
        self.vtkhdf.append(float(step), point, cell, {"pressure_kPa": pressure})

    def close(self) -> None:
        """Close the XDMF file (the VTKHDF file is closed after every step)."""
        self.file.close()


def _node_dofs(msh, V) -> np.ndarray:
    """The (blocked) dof of ``V`` at each owned geometry node of ``msh``: ``V`` is a Lagrange
    space of the geometry's degree, whose cell-local dofs are the coordinate element's nodes."""
    node = np.empty(msh.geometry.x.shape[0], dtype=np.int32)
    node[msh.geometry.dofmaps[0].ravel()] = V.dofmap.list.ravel()
    return node[: msh.geometry.index_map().size_local]


def _owned(f: fem.Function, idx: np.ndarray) -> np.ndarray:
    """``f``'s values at the (blocked) dofs ``idx``: ``(n,)``, or ``(n, 3)`` with a zero third
    component for a 2-vector (pyvista warps by 3-vectors)."""
    bs = f.function_space.dofmap.index_map_bs
    values = f.x.array.reshape(-1, bs)[idx]
    return values[:, 0] if bs == 1 else np.pad(values, ((0, 0), (0, 3 - bs)))
