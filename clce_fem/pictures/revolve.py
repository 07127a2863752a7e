"""The fields of an axisymmetric run, revolved into 3D grids for pictures.

:class:`RevolvedSeries` reads the ``(R, Z)`` fields of an axisymmetric run's ``fields.xdmf``
(:class:`clce_fem.fem.axiprobe.AxiFieldWriter`) and turns each time step into the pyvista grid a 3D
run would give: every triangle of the meridian section swept into ``n_theta`` wedges, the
point data ``displacement`` the Cartesian displacement of ``x = (R + u_R) e_r(Theta + phi) +
(Z + u_Z) e_z`` and the cell data (``wavelength_nm``, ...) copied to the wedges, so that
:func:`clce_fem.pictures.render.render_run` draws both kinds of run alike. Units: mm, rad, nm.
"""

from __future__ import annotations

import os

import numpy as np

#: Wedges around the axis of a revolved grid.
N_THETA: int = 64


def revolve(grid2d, n_theta: int = N_THETA):
    """The 3D grid of the meridian grid ``grid2d`` (points ``(R, Z, 0)``; point data
    ``displacement (u_R, u_Z)`` and ``rotation``; triangles) swept once around the axis."""
    import pyvista

    tri = np.asarray(grid2d.cells_dict[pyvista.CellType.TRIANGLE])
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
    """A :class:`clce_fem.pictures.render.FieldSeries` of an axisymmetric run seen as a 3D one: the
    same ``times`` and ``grid(t)``, the grids revolved (:func:`revolve`). Use as a context
    manager; it closes the series."""

    def __init__(self, series, n_theta: int = N_THETA) -> None:
        self._series = series  # an open clce_fem.pictures.render.FieldSeries of the meridian fields
        self.times = series.times
        self.n_theta = n_theta

    def grid(self, time: float):
        """The revolved grid at the stored time nearest to ``time``."""
        return revolve(self._series.grid(time), self.n_theta)

    def close(self) -> None:
        self._series.close()

    def __enter__(self) -> RevolvedSeries:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def is_axisymmetric(run_dir: str | os.PathLike) -> bool:
    """Whether the run folder ``run_dir`` holds an axisymmetric run (its ``run.json``)."""
    import json
    from pathlib import Path

    try:
        record = json.loads((Path(run_dir) / "run.json").read_text())
    except (OSError, ValueError):
        return False
    return record.get("kinematics") == "axisymmetric"
