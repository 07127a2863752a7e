"""The fields of a run's converged states, written as they are computed: ``fields.xdmf``
(+ ``.h5``; ParaView, meshio) and ``fields.vtkhdf`` (pyvista, ParaView), one step per state at
time = its row in results.csv (:class:`FieldWriter`, :class:`VTKHDFSeries`).

Collective: every rank writes its owned entities (XDMF) or hands them to rank 0 (VTKHDF).
Units: mm, kPa, nm.

Examples
--------
>>> writer = problem.field_writer(probe, "run/fields.xdmf")          # doctest: +SKIP
>>> writer.write(0)  # the state of results.csv's row 0                # doctest: +SKIP
>>> writer.close()                                                    # doctest: +SKIP
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from dolfinx import fem

from clce_fem.fem.ellipticity import write_microstructure
from clce_fem.fem.measure import Probe
from clce_fem.fem.quadrature import read
from clce_fem.fem.xdmf import dolfinx_name, flatten


def write_directors(problem, order: fem.Function, director: fem.Function) -> None:
    """The cell-wise mean director of the helix samples and its order parameter.

    Per cell, the largest eigenpair of the samples' mean Q tensor ``<n (x) n>`` over the cell's
    quadrature points: ``S = (3 lambda_max - 1)/2`` and its eigenvector (in the frame of
    ``F``: Cartesian in 3D, ``(e_r, e_theta, e_z)`` axisymmetric).

    Parameters
    ----------
    problem : MixedProblem
        Its current ``directors`` (quadrature function of shape ``(Ns, 3)``).
    order : dolfinx.fem.Function
        DG0 scalar, filled with ``S`` (owned cells; ghosts updated).
    director : dolfinx.fem.Function
        DG0 3-vector, filled with the mean director.

    Examples
    --------
    >>> from clce_fem.fem.fields import write_directors
    >>> write_directors(problem, writer.order, writer.director)        # doctest: +SKIP
    >>> float(writer.order.x.array.max()) <= 1.0                        # doctest: +SKIP
    True
    """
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
    """A temporal VTKHDF file of a mesh's fields, which pyvista and ParaView open as it is.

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

    Raises
    ------
    ImportError
        Without ``h5py`` (on every rank, before any writes).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.fem.fields import VTKHDFSeries
    >>> series = VTKHDFSeries(msh, "fields.vtkhdf")  # collective       # doctest: +SKIP
    >>> n = msh.geometry.index_map().size_local                          # doctest: +SKIP
    >>> series.append(0.0, {"displacement": np.zeros((n, 3))}, {}, {"pressure_kPa": 0.0})
    ...                                                               # doctest: +SKIP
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
        """Add the step ``time`` (collective).

        Stored steps at ``time`` or later (a resumed run recording a row again) are replaced;
        the file is closed again when the step is written.

        Parameters
        ----------
        time : float
            The step's time value (the row of results.csv).
        point, cell : dict of str to ndarray
            Values at the owned geometry nodes / owned cells, ``(n,)`` or ``(n, k)``.
        field : dict of str to float
            One number per step each (``pressure_kPa``, kPa).

        Examples
        --------
        >>> series.append(1.0, {"displacement": u}, {"wavelength_nm": lam},
        ...               {"pressure_kPa": 10.0})                     # doctest: +SKIP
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
    """The fields of every converged state of a 3D problem, in two files.

    ``fields.xdmf`` (+ ``.h5``) and ``fields.vtkhdf`` (:class:`VTKHDFSeries`; not without
    ``h5py``), one step per state at time = its row in results.csv (pressures repeat along an
    arc-length path): ``displacement`` (mm) and ``pressure_multiplier`` (kPa) at the mesh's
    nodes; per cell ``mean_director`` and its ``director_order`` (the helix samples' Q tensor),
    ``thickness_stretch``, ``wavelength_nm`` (nm); the step's ``pressure_kPa``: a constant cell
    field (XDMF), field data (VTKHDF).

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

    Examples
    --------
    >>> from clce_fem.fem.fields import FieldWriter
    >>> writer = FieldWriter(problem, problem.probe(), "run/fields.xdmf")  # doctest: +SKIP
    >>> writer.write(0)                                               # doctest: +SKIP
    >>> writer.close()                                                # doctest: +SKIP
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
        self.microstructure = {"ellipticity": fem.Function(DG0, name="ellipticity")}
        if problem.laminate is not None:  # the relaxed energy's internal variable
            self.microstructure.update(
                {n: fem.Function(DG0, name=n) for n in ("laminate_fraction",
                 "laminate_volume_fraction", "laminate_amplitude")},
                laminate_normal=fem.Function(DG0v, name="laminate_normal"))
        self._stretch_expr = fem.Expression(probe.layer_stretch,
                                            DG0.element.interpolation_points)
        self.path = Path(path)
        self.file = None
        # dolfinx writes its own XDMF beside, rewritten flat as `path` after every step
        # (clce_fem.fem.xdmf); a folder of an earlier version goes on in its own fields.xdmf
        legacy = append and self.path.exists() and not dolfinx_name(self.path).exists()
        if append:  # a resumed run: add steps to the file (its mesh is already there)
            try:
                self.file = io.XDMFFile(msh.comm, str(self._dolfinx_path(legacy)), "a")
            except RuntimeError:  # missing, or not closed cleanly (killed): a new file
                self.path = msh.comm.bcast(_resumed_name(self.path), root=0)
                legacy = False
        if self.file is None:
            self.file = io.XDMFFile(msh.comm, str(self._dolfinx_path(legacy)), "w")
            self.file.write_mesh(msh)
        self._flat = not legacy
        self.cell_fields = (self.director, self.order, self.stretch, self.wavelength,
                            *self.microstructure.values())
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
        """Bring every field to the current state at ``pressure`` (kPa); nothing is written.

        Examples
        --------
        >>> writer.update(10.0)                                           # doctest: +SKIP
        >>> float(writer.pressure.x.array[0])                             # doctest: +SKIP
        10.0
        """
        p = self.problem
        for _, update in self.kinematic:
            update()
        self.p1.interpolate(p.w.sub(1))
        self.stretch.interpolate(self._stretch_expr)
        self.wavelength.x.array[:] = p.case.wavelength0 * self.stretch.x.array
        self.pressure.x.array[:] = pressure
        write_directors(p, self.order, self.director)
        write_microstructure(p, self.microstructure)

    def write(self, step: int, pressure: float | None = None) -> None:
        """Append the current state as time ``step`` to both files.

        Parameters
        ----------
        step : int
            The state's row in results.csv (the time value of the step).
        pressure : float, optional
            The state's gauge pressure (kPa; default: the problem's applied pressure).

        Examples
        --------
        >>> writer.write(3, pressure=30.0)  # results.csv's row 3           # doctest: +SKIP
        """
        if pressure is None:
            pressure = float(self.problem.pressure.value)
        self.update(pressure)
        self.write_xdmf(step)
        self.write_vtkhdf(step, pressure)

    def write_xdmf(self, step: int) -> None:
        """Append the fields (as they are, see :meth:`update`) to the XDMF file at time ``step``.

        Examples
        --------
        >>> writer.update(30.0)                                           # doctest: +SKIP
        >>> writer.write_xdmf(3)                                          # doctest: +SKIP
        """
        for f in self.fields:
            self.file.write_function(f, float(step))
        if self._flat and self.problem.fibre.mesh.comm.rank == 0:  # its XML is on rank 0
            flatten(self._dolfinx_path(False), self.path)

    def _dolfinx_path(self, legacy: bool) -> Path:
        """The file dolfinx writes: beside :attr:`path`, or (an earlier version's) itself."""
        return self.path if legacy else dolfinx_name(self.path)

    def write_vtkhdf(self, step: int, pressure: float) -> None:
        """Append the fields (as they are) to the VTKHDF file at time ``step``, with the field
        data ``pressure_kPa`` (kPa); nothing without ``h5py``.

        Examples
        --------
        >>> writer.update(30.0)                                           # doctest: +SKIP
        >>> writer.write_vtkhdf(3, 30.0)                                  # doctest: +SKIP
        """
        if self.vtkhdf is None:
            return
        point = {f.name: _owned(f, self._nodes[f.name]) for f in self.point_fields}
        cell = {f.name: _owned(f, self._cells) for f in self.cell_fields}
        self.vtkhdf.append(float(step), point, cell, {"pressure_kPa": pressure})

    def close(self) -> None:
        """Close the XDMF file (the VTKHDF file is closed after every step).

        Examples
        --------
        >>> writer.close()                                                # doctest: +SKIP
        """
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
