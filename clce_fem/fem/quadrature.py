"""Quadrature-point data: the bridge between UFL forms and the NumPy material kernel.

The pattern follows dolfiny / dolfinx-external-operator: the stress ``S`` (3x3) and the
consistent tangent ``C`` (3x3x3x3) are coefficients in *quadrature* spaces, the directors are
internal variables in a quadrature space of shape ``(Ns, 3)``, and a plain NumPy kernel fills
them from the deformation gradient evaluated at the quadrature points. The forms therefore stay
tiny (they never see the helix, the eigenproblem or the director update) and compile in
seconds, whatever ``Ns`` or the material model.

Layout: every array handled here is ``(num_points, *value_shape)`` with points ordered cell by
cell (all local cells including ghosts), quadrature points in basix order inside a cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import basix
import basix.ufl
import numpy as np
import ufl
from dolfinx import fem, mesh


@dataclass
class QuadratureRule:
    """Quadrature points on the reference cell for ``degree`` and the cells they cover."""

    mesh: mesh.Mesh
    degree: int

    def __post_init__(self) -> None:
        cell = self.mesh.basix_cell()
        self.points, self.weights = basix.make_quadrature(cell, self.degree)
        imap = self.mesh.topology.index_map(self.mesh.topology.dim)
        self.num_cells = imap.size_local + imap.num_ghosts
        self.cells = np.arange(self.num_cells, dtype=np.int32)
        self.num_points = self.num_cells * len(self.weights)
        self._compiled: dict[int, tuple] = {}  # id(expr) -> (expr, compiled Expression)

    @property
    def measure_metadata(self) -> dict:
        """Metadata that makes a ``ufl.dx`` use exactly these points."""
        return {"quadrature_degree": self.degree, "quadrature_scheme": "default"}

    def space(self, shape: tuple[int, ...] = ()) -> fem.FunctionSpace:
        """A quadrature function space of value shape ``shape`` on these points."""
        el = basix.ufl.quadrature_element(self.mesh.basix_cell(), value_shape=shape,
                                          degree=self.degree)
        return fem.functionspace(self.mesh, el)

    def evaluate(self, expr: ufl.core.expr.Expr) -> np.ndarray:
        """Values of a UFL expression at all points, shape ``(num_points, *expr.ufl_shape)``.

        The compiled :class:`dolfinx.fem.Expression` is kept per expression, so the call in the
        Newton loop does not rebuild it."""
        key = id(expr)
        if key not in self._compiled:
            self._compiled[key] = (expr, fem.Expression(expr, self.points))
        vals = self._compiled[key][1].eval(self.mesh, self.cells)
        return vals.reshape((self.num_points,) + tuple(expr.ufl_shape))

    def cell_of_point(self) -> np.ndarray:
        """The local cell index of every point (num_points,)."""
        return np.repeat(self.cells, len(self.weights))


def assign(f: fem.Function, values: np.ndarray) -> None:
    """Write point values ``(num_points, *shape)`` into a quadrature function ``f``."""
    V = f.function_space
    bs = V.dofmap.index_map_bs
    dofs = V.dofmap.list  # (num_cells, points per cell) in the cell order of the points
    flat = values.reshape(dofs.size, -1)
    arr = f.x.array.reshape(-1, bs)
    arr[dofs.reshape(-1)] = flat
    f.x.scatter_forward()


def read(f: fem.Function, shape: tuple[int, ...]) -> np.ndarray:
    """Point values of a quadrature function ``f`` as ``(num_points, *shape)``."""
    V = f.function_space
    bs = V.dofmap.index_map_bs
    dofs = V.dofmap.list.reshape(-1)
    return f.x.array.reshape(-1, bs)[dofs].reshape((len(dofs),) + shape)
