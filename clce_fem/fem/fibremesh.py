"""The tagged fibre mesh the finite-element problems take: the cell and facet tags (the gmsh
physical groups), :class:`FibreMesh`, and the geometry read back off a mesh
(:func:`recover_geometry`).

The fibre is a tube ``rin < rho < rout``, ``0 < z < length`` (mm) along the z axis. The bore is
sealed at ``z = length`` by an adhesive plug ``rho < rin``, ``length - cap_length < z < length``
bonded to the wall (one conforming mesh), and a needle is glued into the bore over
``0 < z < clamp_length``: the solver holds the bore surface there (:data:`CLAMP`) and the end
annulus ``z = 0`` (:data:`CLAMP_END`) fixed. The bore between clamp and cap (:data:`INNER`) and
the plug's inner face (:data:`CAP_INNER`) carry the pressure. The meridian mesh
(:mod:`clce_fem.fem.meridian`) has the same tags. Levels and sizes: :mod:`clce_fem.fem.mesh`;
the construction: :mod:`clce_fem.fem.gmshmesh`. Units: mm.

Examples
--------
>>> from clce_fem.fem.fibremesh import PHYSICAL_NAMES
>>> PHYSICAL_NAMES["inner"], PHYSICAL_NAMES["tip"]
(11, 16)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from clce_fem.model.params import Geometry, ParameterError

if TYPE_CHECKING:
    import dolfinx.mesh

    from clce_fem.fem.mesh import MeshSizes

#: Volume tags: the LCE tube wall and the adhesive plug.
FIBRE: int = 1
CAP: int = 2
#: Facet tags. INNER: bore surface clamp_length < z < length - cap_length (pressure);
#: CAP_INNER: the plug's inner face disk z = length - cap_length (pressure); OUTER: rho = rout;
#: CLAMP: bore surface 0 < z < clamp_length (fixed); CLAMP_END: annulus z = 0 (fixed);
#: TIP: end face z = length (tube annulus + plug disk; the tip load acts here).
INNER: int = 11
CAP_INNER: int = 12
OUTER: int = 13
CLAMP: int = 14
CLAMP_END: int = 15
TIP: int = 16
#: Physical-group names (as written to .msh files) -> tag.
PHYSICAL_NAMES: dict[str, int] = {"fibre": FIBRE, "cap": CAP, "inner": INNER,
                                  "cap_inner": CAP_INNER, "outer": OUTER, "clamp": CLAMP,
                                  "clamp_end": CLAMP_END, "tip": TIP}


@dataclass
class FibreMesh:
    """A distributed fibre mesh with its tags and the geometry it discretises.

    Parameters
    ----------
    mesh : dolfinx.mesh.Mesh
        The tetrahedral (3D) or triangular (meridian) mesh; lengths in mm.
    cell_tags : dolfinx.mesh.MeshTags
        :data:`FIBRE` and :data:`CAP`.
    facet_tags : dolfinx.mesh.MeshTags
        :data:`INNER` ... :data:`TIP` (the meridian mesh also its ``AXIS``).
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes, optional
        The resolution it was made at (``None``: a mesh read from elsewhere).

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.gmshmesh import build_mesh
    >>> fibre = build_mesh(make_case("twisted").geometry, "coarse")  # doctest: +SKIP
    >>> fibre.num_cells                                               # doctest: +SKIP
    4608
    """

    mesh: dolfinx.mesh.Mesh
    cell_tags: dolfinx.mesh.MeshTags
    facet_tags: dolfinx.mesh.MeshTags
    geometry: Geometry
    sizes: MeshSizes | None = None

    @property
    def num_cells(self) -> int:
        """Global number of cells (tetrahedra, or triangles of a meridian mesh).

        Examples
        --------
        >>> fibre.num_cells  # a FibreMesh                            # doctest: +SKIP
        4608
        """
        return self.mesh.topology.index_map(self.mesh.topology.dim).size_global

    @property
    def num_vertices(self) -> int:
        """Global number of mesh vertices.

        Examples
        --------
        >>> fibre.num_vertices  # a FibreMesh                         # doctest: +SKIP
        1202
        """
        return self.mesh.topology.index_map(0).size_global


def recover_geometry(mesh: dolfinx.mesh.Mesh, cell_tags: dolfinx.mesh.MeshTags,
                     facet_tags: dolfinx.mesh.MeshTags) -> Geometry:
    """The :class:`Geometry` a tagged fibre mesh spans, read off its nodes.

    The bore and outer nodes lie on their circles, so ``rin``, ``rout``, ``length`` and the
    clamp and cap lengths are read off the node coordinates (3D: ``rho = hypot(x, y)``, axis
    ``z``; 2D: ``R = x``, ``Z = y``). Collective.

    Parameters
    ----------
    mesh : dolfinx.mesh.Mesh
        The mesh (mm).
    cell_tags, facet_tags : dolfinx.mesh.MeshTags
        Its tags, with the standard ids (:data:`PHYSICAL_NAMES`).

    Returns
    -------
    Geometry

    Raises
    ------
    ParameterError
        When the fibre does not start at ``z = 0``.

    Examples
    --------
    >>> from clce_fem.fem.fibremesh import recover_geometry
    >>> recover_geometry(fibre.mesh, fibre.cell_tags, fibre.facet_tags)  # doctest: +SKIP
    Geometry(rin=0.5, rout=0.85, length=15.0, clamp_length=1.0, cap_length=0.5)
    """
    from mpi4py import MPI

    from dolfinx.mesh import entities_to_geometry

    x, comm, tdim = mesh.geometry.x, mesh.comm, mesh.topology.dim
    mesh.topology.create_connectivity(tdim - 1, 0)
    rho = np.hypot(x[:, 0], x[:, 1]) if tdim == 3 else x[:, 0]
    z = x[:, tdim - 1]

    def nodes(dim: int, tags: dolfinx.mesh.MeshTags, value: int) -> np.ndarray:
        entities = tags.find(value)
        if not entities.size:
            return np.empty(0, dtype=np.int64)
        return entities_to_geometry(mesh, dim, entities).reshape(-1)

    def reduce(values: np.ndarray, op: MPI.Op, empty: float) -> float:
        local = float(values.max() if op == MPI.MAX else values.min()) if values.size else empty
        return comm.allreduce(local, op=op)

    fib, cap = nodes(tdim, cell_tags, FIBRE), nodes(tdim, cell_tags, CAP)
    clamp = nodes(tdim - 1, facet_tags, CLAMP)
    length = reduce(z, MPI.MAX, -math.inf)
    start = reduce(z, MPI.MIN, math.inf)
    if abs(start) > 1e-9 * length:
        raise ParameterError(f"mesh z_min = {start:g} mm is out of range: allowed a fibre "
                             "from z = 0 (the clamped end) to z = length (the cap)")
    return Geometry(rin=round(reduce(rho[fib], MPI.MIN, math.inf), 12),
                    rout=round(reduce(rho, MPI.MAX, -math.inf), 12), length=round(length, 12),
                    clamp_length=round(reduce(z[clamp], MPI.MAX, 0.0), 12),
                    cap_length=round(length - reduce(z[cap], MPI.MIN, math.inf), 12))
