"""Quadrature-point data: the bridge between UFL forms and the NumPy material kernel.

The pattern follows dolfiny / dolfinx-external-operator: the stress ``S`` (3x3) and the
consistent tangent ``C`` (3x3x3x3) are coefficients in *quadrature* spaces, the directors are
internal variables in a quadrature space of shape ``(Ns, 3)``, and a plain NumPy kernel fills
them from the deformation gradient evaluated at the quadrature points. The forms therefore stay
tiny (they never see the helix, the eigenproblem or the director update) and compile in
seconds, whatever ``Ns`` or the material model.

Layout: every array handled here is ``(num_points, *value_shape)`` with points ordered cell by
cell (all local cells including ghosts), quadrature points in basix order inside a cell.

Examples
--------
>>> from mpi4py import MPI
>>> import dolfinx
>>> from clce_fem.fem.quadrature import QuadratureRule
>>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
>>> rule.num_cells, len(rule.weights), rule.num_points
(6, 4, 24)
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
    """Quadrature points on the reference cell for ``degree`` and the cells they cover.

    Parameters
    ----------
    mesh : dolfinx.mesh.Mesh
        The mesh (every local cell, ghosts included, is covered).
    degree : int
        The quadrature degree.

    Attributes
    ----------
    points, weights : ndarray
        The basix rule on the reference cell.
    num_cells, num_points : int
        Local cells (with ghosts) and the points on them.

    Examples
    --------
    >>> from mpi4py import MPI
    >>> import dolfinx
    >>> from clce_fem.fem.quadrature import QuadratureRule
    >>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
    >>> rule.points.shape, rule.num_points
    ((4, 3), 24)
    """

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
        """Metadata that makes a ``ufl.dx`` use exactly these points.

        Examples
        --------
        >>> from mpi4py import MPI
        >>> import dolfinx
        >>> from clce_fem.fem.quadrature import QuadratureRule
        >>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
        >>> rule.measure_metadata
        {'quadrature_degree': 2, 'quadrature_scheme': 'default'}
        """
        return {"quadrature_degree": self.degree, "quadrature_scheme": "default"}

    def space(self, shape: tuple[int, ...] = ()) -> fem.FunctionSpace:
        """A quadrature function space of value shape ``shape`` on these points.

        Examples
        --------
        >>> from mpi4py import MPI
        >>> import dolfinx
        >>> from clce_fem.fem.quadrature import QuadratureRule
        >>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
        >>> V = rule.space((3, 3))  # the stress's
        >>> V.dofmap.index_map_bs, V.dofmap.list.shape
        (9, (6, 4))
        """
        el = basix.ufl.quadrature_element(self.mesh.basix_cell(), value_shape=shape,
                                          degree=self.degree)
        return fem.functionspace(self.mesh, el)

    def evaluate(self, expr: ufl.core.expr.Expr) -> np.ndarray:
        """Values of a UFL expression at all points, shape ``(num_points, *expr.ufl_shape)``.

        The compiled :class:`dolfinx.fem.Expression` is kept per expression, so the call in the
        Newton loop does not rebuild it.

        Examples
        --------
        >>> import ufl
        >>> from mpi4py import MPI
        >>> import dolfinx
        >>> from clce_fem.fem.quadrature import QuadratureRule
        >>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
        >>> rule.evaluate(ufl.SpatialCoordinate(rule.mesh)).shape
        (24, 3)
        """
        key = id(expr)
        if key not in self._compiled:
            self._compiled[key] = (expr, fem.Expression(expr, self.points))
        vals = self._compiled[key][1].eval(self.mesh, self.cells)
        return vals.reshape((self.num_points,) + tuple(expr.ufl_shape))

    def cell_of_point(self) -> np.ndarray:
        """The local cell index of every point, shape ``(num_points,)``.

        Examples
        --------
        >>> from mpi4py import MPI
        >>> import dolfinx
        >>> from clce_fem.fem.quadrature import QuadratureRule
        >>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
        >>> rule.cell_of_point()[:6]  # four points per cell
        array([0, 0, 0, 0, 1, 1], dtype=int32)
        """
        return np.repeat(self.cells, len(self.weights))


def assign(f: fem.Function, values: np.ndarray) -> None:
    """Write point values ``(num_points, *shape)`` into a quadrature function ``f``.

    Examples
    --------
    >>> from mpi4py import MPI
    >>> import numpy as np
    >>> import dolfinx
    >>> from clce_fem.fem.quadrature import QuadratureRule, assign, read
    >>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
    >>> f = dolfinx.fem.Function(rule.space((3,)))
    >>> assign(f, np.tile([1.0, 2.0, 3.0], (rule.num_points, 1)))
    >>> read(f, (3,))[0]
    array([1., 2., 3.])
    """
    V = f.function_space
    bs = V.dofmap.index_map_bs
    dofs = V.dofmap.list  # (num_cells, points per cell) in the cell order of the points
    flat = values.reshape(dofs.size, -1)
    arr = f.x.array.reshape(-1, bs)
    arr[dofs.reshape(-1)] = flat
    f.x.scatter_forward()


def read(f: fem.Function, shape: tuple[int, ...]) -> np.ndarray:
    """Point values of a quadrature function ``f`` as ``(num_points, *shape)``.

    Examples
    --------
    >>> from mpi4py import MPI
    >>> import numpy as np
    >>> import dolfinx
    >>> from clce_fem.fem.quadrature import QuadratureRule, assign, read
    >>> rule = QuadratureRule(dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1), 2)
    >>> f = dolfinx.fem.Function(rule.space(()))
    >>> assign(f, np.arange(rule.num_points, dtype=float))
    >>> read(f, ()).shape, float(read(f, ())[5])
    ((24,), 5.0)
    """
    V = f.function_space
    bs = V.dofmap.index_map_bs
    dofs = V.dofmap.list.reshape(-1)
    return f.x.array.reshape(-1, bs)[dofs].reshape((len(dofs),) + shape)
