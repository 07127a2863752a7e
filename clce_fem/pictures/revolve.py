"""A run's stored fields as pyvista grids for pictures, an axisymmetric run's revolved into 3D.

:class:`FieldSeries` reads the steps of ``fields.vtkhdf``
(:class:`clce_fem.fem.fields.VTKHDFSeries`: VTK reads it directly) or ``fields.xdmf``, through a
flat copy with absolute ``.h5`` paths (:mod:`clce_fem.fem.xdmf`; runs written before it kept
dolfinx's layout, whose ``xi:include`` VTK's XDMF reader cannot follow; no ``h5py`` needed).

:class:`RevolvedSeries` turns each step of an axisymmetric run's ``(R, Z)`` fields
(:class:`clce_fem.fem.axiprobe.AxiFieldWriter`) into the pyvista grid a 3D run would give: every
triangle of the meridian section swept into ``n_theta`` wedges, the point data ``displacement``
the Cartesian displacement of ``x = (R + u_R) e_r(Theta + phi) + (Z + u_Z) e_z`` and the cell
data (``wavelength_nm``, ...) copied to the wedges, so that
:func:`clce_fem.pictures.render.render_run` draws both kinds of run alike. Units: mm, rad, nm,
kPa.

Examples
--------
>>> from clce_fem.pictures.revolve import FieldSeries, RevolvedSeries, is_axisymmetric
>>> with FieldSeries("runs/twisted-axisymmetric/fields.vtkhdf") as series:  # doctest: +SKIP
...     grid = RevolvedSeries(series).grid(pressure=40.0)
>>> grid.n_cells  # 64 wedges per triangle of the meridian mesh     # doctest: +SKIP
34560
"""

from __future__ import annotations

import operator
import os
import tempfile
from pathlib import Path

import numpy as np

#: Wedges around the axis of a revolved grid.
N_THETA: int = 64


def _flat_xdmf(src: Path, folder: Path) -> Path:
    """A flat copy of the XDMF ``src`` in ``folder`` (absolute ``.h5`` paths), which VTK's
    reader follows whichever layout ``src`` has (:func:`clce_fem.fem.xdmf.flatten`)."""
    from clce_fem.fem.xdmf import flatten

    return flatten(src, folder / "flat.xdmf", absolute=True)


#: The VTKHDF version of the field files (2.2) needs this VTK to be read.
VTK_FOR_VTKHDF: tuple[int, int] = (9, 4)


def reads_vtkhdf() -> bool:
    """Whether this VTK reads the runs' ``fields.vtkhdf`` (else use ``fields.xdmf``).

    Examples
    --------
    >>> isinstance(reads_vtkhdf(), bool)
    True
    """
    import vtk

    v = vtk.vtkVersion
    return (v.GetVTKMajorVersion(), v.GetVTKMinorVersion()) >= VTK_FOR_VTKHDF


class FieldSeries:
    """The stored steps of a run's field file as pyvista grids in the reference configuration,
    with point data ``displacement`` (mm) and cell data ``wavelength_nm``, ``mean_director``,
    ... Use as a context manager.

    Parameters
    ----------
    path : path
        ``fields.vtkhdf`` or ``fields.xdmf`` of a run folder.
    rows : list of dict, optional
        The run's ``results.csv`` rows (default: read next to ``path`` if there): the
        pressures of steps whose file does not hold them (XDMF).

    Attributes
    ----------
    times : list of float
        The stored time values: the row of ``results.csv`` (this package's runs), or the
        pressure (kPa; XDMF files of older runs).
    pressures : list of float
        The gauge pressure (kPa) of each step.

    Raises
    ------
    ValueError
        For a file without time steps.

    Examples
    --------
    >>> from clce_fem.pictures.revolve import FieldSeries
    >>> with FieldSeries("runs/twisted/fields.vtkhdf") as series:     # doctest: +SKIP
    ...     grid = series.grid(pressure=20.0)
    ...     print(series.pressures[:3], "wavelength_nm" in grid.cell_data)
    [0.0, 10.0, 20.0] True
    """

    def __init__(self, path: str | os.PathLike, rows: list[dict] | None = None) -> None:
        import pyvista

        src = Path(path).resolve()
        self._tmp = None
        stored: list[float] | None = None
        if src.suffix == ".vtkhdf":
            self._reader = pyvista.get_reader(str(src))
            self.times, stored = self._vtkhdf_steps()
        else:
            self._tmp = tempfile.TemporaryDirectory(prefix="clce-xdmf-")
            self._reader = pyvista.XdmfReader(str(_flat_xdmf(src, Path(self._tmp.name))))
            self.times = [float(t) for t in self._reader.time_values]
        if not self.times:
            raise ValueError(f"{src}: no time steps")
        if rows is None and (src.parent / "results.csv").exists():
            from clce_fem.output.tables import read_csv

            rows = read_csv(src.parent / "results.csv")
        by_row = (rows is not None and len(rows) == len(self.times)
                  and all(abs(t - k) < 1e-9 for k, t in enumerate(self.times)))
        if stored is not None:
            self.pressures = stored
        elif by_row:
            self.pressures = [float(r["pressure_kPa"]) for r in rows]
        else:  # an older file: time = pressure
            self.pressures = list(self.times)

    def _vtkhdf_steps(self) -> tuple[list[float], list[float] | None]:
        """The time values and the field data ``pressure_kPa`` of every step (read with the
        point and cell arrays switched off)."""
        vtk = self._reader.reader
        selections = (vtk.GetPointDataArraySelection(), vtk.GetCellDataArraySelection())
        for s in selections:
            s.DisableAllArrays()
        times, pressures = [], []
        for k in range(vtk.GetNumberOfSteps()):
            vtk.SetStep(k)
            vtk.Update()
            times.append(float(vtk.GetTimeValue()))
            p = vtk.GetOutput().GetFieldData().GetArray("pressure_kPa")
            pressures.append(None if p is None else float(p.GetValue(0)))
        for s in selections:
            s.EnableAllArrays()
        return times, (None if None in pressures else pressures)

    def step_at(self, pressure: float) -> int:
        """The first stored step at ``pressure`` (kPa, to 1e-6 relative).

        An arc-length path may visit a pressure again: use its step then.

        Raises
        ------
        ValueError
            If there is none.

        Examples
        --------
        >>> series.step_at(20.0)  # an open FieldSeries                  # doctest: +SKIP
        2
        """
        tol = 1e-6 * max(1.0, abs(pressure))
        for k, p in enumerate(self.pressures):
            if abs(p - pressure) <= tol:
                return k
        stored = ", ".join(f"{p:g}" for p in self.pressures)
        raise ValueError(f"pressure {pressure:g} kPa is not a stored step; stored: {stored}")

    def grid(self, step: int | None = None, *, pressure: float | None = None):
        """The grid of a stored step.

        Parameters
        ----------
        step : int, optional
            The step's position in :attr:`times` (0, 1, ...).
        pressure : float, optional
            Instead of ``step``: the first step at this pressure (kPa; :meth:`step_at`).

        Returns
        -------
        pyvista.UnstructuredGrid

        Examples
        --------
        >>> series.grid(0).point_data["displacement"].shape[1]            # doctest: +SKIP
        3
        """
        if (step is None) == (pressure is None):
            raise TypeError("grid() takes a step or a pressure (kPa), not both")
        k = self.step_at(pressure) if step is None else operator.index(step)
        if self._tmp is None:
            self._reader.reader.SetStep(k)
        else:
            self._reader.set_active_time_value(self.times[k])
        return self._reader.read()

    def close(self) -> None:
        """Remove the flat XDMF copy, if one was made.

        Examples
        --------
        >>> series.close()                                                # doctest: +SKIP
        """
        if self._tmp is not None:
            self._tmp.cleanup()

    def __enter__(self) -> FieldSeries:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def revolve(grid2d, n_theta: int = N_THETA):
    """The 3D grid of the meridian grid ``grid2d`` swept once around the axis.

    Parameters
    ----------
    grid2d : pyvista.UnstructuredGrid
        Triangles (linear or degree-1 Lagrange) with points ``(R, Z, 0)`` (mm), point data
        ``displacement`` ``(u_R, u_Z[, 0])`` (mm) and ``rotation`` ``phi`` (rad), cell data.
    n_theta : int
        Wedges around the axis.

    Returns
    -------
    pyvista.UnstructuredGrid
        Wedges with the Cartesian ``displacement`` (mm) and the cell data of their triangle.

    Examples
    --------
    >>> import numpy as np
    >>> import pyvista
    >>> tri = pyvista.UnstructuredGrid(np.array([3, 0, 1, 2]), [pyvista.CellType.TRIANGLE],
    ...                                np.array([[0.5, 0, 0], [0.85, 0, 0], [0.85, 1.0, 0]]))
    >>> tri.point_data["displacement"] = np.tile([0.1, 0.0, 0.0], (3, 1))  # u_R = 0.1 mm
    >>> tri.point_data["rotation"] = np.zeros(3)
    >>> tri.cell_data["wavelength_nm"] = [650.0]
    >>> from clce_fem.pictures.revolve import revolve
    >>> wedges = revolve(tri, n_theta=8)
    >>> wedges.n_cells, wedges.point_data["displacement"][2].round(3).tolist()
    (8, [0.1, 0.0, 0.0])
    """
    import pyvista

    cells = grid2d.cells_dict
    tri = np.asarray(cells.get(pyvista.CellType.TRIANGLE,
                               cells.get(pyvista.CellType.LAGRANGE_TRIANGLE)))
    pts = np.asarray(grid2d.points)
    R, Z = pts[:, 0], pts[:, 1]
    npts = len(pts)
    theta = np.linspace(0.0, 2 * np.pi, n_theta, endpoint=False)
    X = np.stack([np.outer(np.cos(theta), R), np.outer(np.sin(theta), R),
                  np.broadcast_to(Z, (n_theta, npts))], axis=-1).reshape(-1, 3)
    wedges = []
    for k in range(n_theta):
        a, b = k * npts, ((k + 1) % n_theta) * npts
        wedges.append(np.hstack([tri + a, tri + b]))
    cells = np.vstack(wedges)
    cells = np.hstack([np.full((len(cells), 1), 6), cells]).ravel()
    types = np.full(len(tri) * n_theta, pyvista.CellType.WEDGE, dtype=np.uint8)
    out = pyvista.UnstructuredGrid(cells, types, X)
    if "displacement" in grid2d.point_data:
        u = np.asarray(grid2d.point_data["displacement"])
        phi = np.asarray(grid2d.point_data.get("rotation", np.zeros(npts)))
        ang = theta[:, None] + phi[None, :]
        r = R + u[:, 0]
        x = np.stack([r * np.cos(ang), r * np.sin(ang),
                      np.broadcast_to(Z + u[:, 1], (n_theta, npts))], axis=-1).reshape(-1, 3)
        out.point_data["displacement"] = x - X
    for name in grid2d.cell_data:
        out.cell_data[name] = np.tile(np.asarray(grid2d.cell_data[name]),
                                      (n_theta,) + (1,) * (np.ndim(grid2d.cell_data[name]) - 1))
    return out


class RevolvedSeries:
    """A :class:`FieldSeries` of an axisymmetric run seen as a 3D one: the same ``times``,
    ``pressures`` and ``grid(step)`` / ``grid(pressure=...)``, the grids revolved
    (:func:`revolve`). Use as a context manager; it closes the series.

    Parameters
    ----------
    series : FieldSeries
        An open series of the meridian fields.
    n_theta : int
        Wedges around the axis.

    Examples
    --------
    >>> import numpy as np
    >>> import pyvista
    >>> tri = pyvista.UnstructuredGrid(np.array([3, 0, 1, 2]), [pyvista.CellType.TRIANGLE],
    ...                                np.array([[0.5, 0, 0], [0.85, 0, 0], [0.85, 1.0, 0]]))
    >>> tri.point_data["displacement"] = np.tile([0.1, 0.0, 0.0], (3, 1))  # u_R = 0.1 mm
    >>> tri.point_data["rotation"] = np.zeros(3)
    >>> tri.cell_data["wavelength_nm"] = [650.0]
    >>> import types
    >>> from clce_fem.pictures.revolve import RevolvedSeries
    >>> series = types.SimpleNamespace(times=[0.0], pressures=[0.0], close=lambda: None,
    ...                                grid=lambda step=None, pressure=None: tri)  # a stand-in
    >>> with RevolvedSeries(series, n_theta=8) as revolved:
    ...     revolved.grid(0).n_cells
    8
    """

    def __init__(self, series: FieldSeries, n_theta: int = N_THETA) -> None:
        self._series = series  # an open FieldSeries of the meridian fields
        self.times, self.pressures = series.times, series.pressures
        self.n_theta = n_theta

    def grid(self, step: int | None = None, *, pressure: float | None = None):
        """The revolved grid of a stored step (:meth:`FieldSeries.grid`).

        Examples
        --------
        >>> RevolvedSeries(series).grid(pressure=40.0).n_cells            # doctest: +SKIP
        34560
        """
        return revolve(self._series.grid(step, pressure=pressure), self.n_theta)

    def close(self) -> None:
        """Close the series.

        Examples
        --------
        >>> revolved.close()                                              # doctest: +SKIP
        """
        self._series.close()

    def __enter__(self) -> RevolvedSeries:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def is_axisymmetric(run_dir: str | os.PathLike) -> bool:
    """Whether the run folder ``run_dir`` holds an axisymmetric run (its ``run.json``).

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> from clce_fem.pictures.revolve import is_axisymmetric
    >>> with tempfile.TemporaryDirectory() as run:
    ...     _ = (Path(run) / "run.json").write_text(json.dumps({"kinematics": "axisymmetric"}))
    ...     is_axisymmetric(run), is_axisymmetric(Path(run) / "missing")
    (True, False)
    """
    import json

    try:
        record = json.loads((Path(run_dir) / "run.json").read_text())
    except (OSError, ValueError):
        return False
    return record.get("kinematics") == "axisymmetric"
