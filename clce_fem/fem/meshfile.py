"""Runs from a mesh file: a ``.msh`` (written by ``clce-fem mesh``, :mod:`clce_fem.fem.meshfolder`,
or made in gmsh) read back into the mesh the problems take.

:func:`read_fibre_mesh` reads a ``.msh`` with the physical groups of
:data:`clce_fem.fem.meridian.PHYSICAL_NAMES` (whatever their ids) into a :class:`MeshFile`
(a :class:`~clce_fem.fem.fibremesh.FibreMesh`): tags renumbered to the standard ids by name,
the geometry from the ``mesh.json`` beside it or, without one, from the node coordinates.
:func:`check_kinematics` and :func:`case_on_mesh` fit a run's kinematics and case to it.
Units: mm.

Examples
--------
>>> from clce_fem.fem.meshfile import read_fibre_mesh
>>> fibre = read_fibre_mesh("meshes/tw/mesh.msh")                  # doctest: +SKIP
>>> fibre.kinematics, fibre.level, fibre.geometry.rout              # doctest: +SKIP
('3d', 'coarse', 0.85)
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mpi4py import MPI

import numpy as np

from clce_fem.fem import meridian
from clce_fem.fem.fibremesh import FibreMesh, recover_geometry
from clce_fem.fem.gmshmesh import _gmsh_session
from clce_fem.fem.mesh import MeshSizes
from clce_fem.fem.meshfolder import FILES
from clce_fem.model.params import Case, Geometry, ParameterError

if TYPE_CHECKING:
    import dolfinx.mesh

#: Cell groups a mesh file must have, and facet groups, per topological dimension; ``clamp``
#: may be absent (a fibre without a needle, ``clamp_length = 0``).
CELL_GROUPS: tuple[str, ...] = ("fibre", "cap")
FACET_GROUPS: dict[int, tuple[str, ...]] = {
    3: ("inner", "cap_inner", "outer", "clamp_end", "tip"),
    2: ("inner", "cap_inner", "outer", "clamp_end", "tip", "axis")}
#: The gmsh element types the solvers take (simplices, straight or quadratic).
ELEMENTS: dict[int, tuple[str, ...]] = {3: ("Tetrahedron 4", "Tetrahedron 10"),
                                        2: ("Triangle 3", "Triangle 6")}
ALLOWED = ("a .msh written by clce-fem mesh, or by gmsh with its physical groups fibre, cap, "
           "inner, cap_inner, outer, clamp, clamp_end, tip (2D: and axis)")


def kinematics_of_dim(tdim: int) -> str:
    """The kinematics a mesh of topological dimension ``tdim`` is for.

    Examples
    --------
    >>> from clce_fem.fem.meshfile import kinematics_of_dim
    >>> kinematics_of_dim(3), kinematics_of_dim(2)
    ('3d', 'axisymmetric')
    """
    return "3d" if tdim == 3 else "axisymmetric"


@dataclass
class MeshFile(FibreMesh):
    """A :class:`~clce_fem.fem.fibremesh.FibreMesh` read from a ``.msh`` file.

    Parameters
    ----------
    mesh, cell_tags, facet_tags, geometry, sizes
        As :class:`~clce_fem.fem.fibremesh.FibreMesh` (``sizes`` from the ``mesh.json``).
    path : Path, optional
        The file.
    level : str, optional
        The level it was made at (from its ``mesh.json``; ``None`` for a mesh made
        elsewhere).

    Examples
    --------
    >>> from clce_fem.fem.meshfile import read_fibre_mesh
    >>> fibre = read_fibre_mesh("meshes/tw/mesh.msh")                  # doctest: +SKIP
    >>> fibre.kinematics, fibre.level                                  # doctest: +SKIP
    ('3d', 'coarse')
    """

    path: Path | None = None
    level: str | None = None

    @property
    def kinematics(self) -> str:
        """``"3d"`` for a tetrahedral mesh, ``"axisymmetric"`` for a meridian one.

        Examples
        --------
        >>> fibre.kinematics  # a MeshFile of a tetrahedral mesh           # doctest: +SKIP
        '3d'
        """
        return kinematics_of_dim(self.mesh.topology.dim)


# --- reading ---------------------------------------------------------------------------------


def read_fibre_mesh(path: str | Path, comm: MPI.Comm = MPI.COMM_WORLD,
                    partitioner: Any = None) -> MeshFile:
    """The fibre mesh of a ``.msh`` file, its tags renumbered to the standard ids by name.

    Rank 0 reads, the mesh is distributed. This is :func:`dolfinx.io.gmsh.read_from_msh` in a
    quiet gmsh session: that function prints gmsh's log and finalises gmsh, which would end a
    caller's own gmsh session.

    Parameters
    ----------
    path : path
        A ``.msh`` written by ``clce-fem mesh`` or made in gmsh with the physical-group names
        of :data:`clce_fem.fem.meridian.PHYSICAL_NAMES` (any ids).
    comm : MPI.Comm
        The communicator the mesh is distributed on.
    partitioner : optional
        Passed to :func:`dolfinx.io.gmsh.model_to_mesh`.

    Returns
    -------
    MeshFile
        The geometry (mm) and level from the ``mesh.json`` beside the file, else the geometry
        from the node coordinates.

    Raises
    ------
    ParameterError
        One line, on every rank: a missing file, or not a fibre mesh.

    Examples
    --------
    >>> from clce_fem.fem.meshfile import read_fibre_mesh
    >>> read_fibre_mesh("meshes/tw/mesh.msh").geometry.rout           # doctest: +SKIP
    0.85
    """
    from dolfinx.io import gmsh as dgmsh

    path = Path(path)
    if comm.rank == 0:
        with _gmsh_session("clce-fibre-file") as gmsh:
            message, tdim, groups = None, 0, {}
            try:
                tdim, groups = _inspect(gmsh, path)
            except ParameterError as err:
                message = str(err)
            comm.bcast((message, tdim, groups), root=0)
            if message:
                raise ParameterError(message)
            data = dgmsh.model_to_mesh(gmsh.model, comm, 0, gdim=tdim, partitioner=partitioner)
    else:
        message, tdim, groups = comm.bcast(None, root=0)
        if message:
            raise ParameterError(message)
        data = dgmsh.model_to_mesh(None, comm, 0, gdim=tdim, partitioner=partitioner)
    msh = data.mesh
    cell_tags = _renumber(msh, tdim, data.cell_tags, groups.get(tdim, {}))
    facet_tags = _renumber(msh, tdim - 1, data.facet_tags, groups.get(tdim - 1, {}))
    fibre = MeshFile(msh, cell_tags, facet_tags, None, None, path)
    meta = _sidecar(path)
    if meta is None:
        fibre.geometry = recover_geometry(msh, cell_tags, facet_tags)
        return fibre
    if meta.get("cells") != fibre.num_cells:
        raise ParameterError(f"mesh_file = '{path}' has {fibre.num_cells} cells and the "
                             f"mesh.json beside it {meta.get('cells')}: allowed a mesh.json "
                             "of this file (write both again with clce-fem mesh, or remove it)")
    fibre.geometry, fibre.level = Geometry(**meta["geometry"]), meta.get("level")
    fibre.sizes = MeshSizes(**meta["sizes"]) if "sizes" in meta else None
    return fibre


def _inspect(gmsh: Any, path: Path) -> tuple[int, dict[int, dict[str, int]]]:
    """Load ``path`` into the current gmsh model and check it is a fibre mesh: its topological
    dimension and its physical groups ``{dim: {name: tag}}``."""
    where = f"mesh_file = '{path}'"
    if not path.is_file():
        raise ParameterError(f"{where}: no such file: allowed {ALLOWED}")
    try:
        gmsh.merge(str(path))
    except Exception as err:  # gmsh raises plain Exceptions for a file it cannot read
        raise ParameterError(f"{where} cannot be read by gmsh ({str(err).strip()}): allowed "
                             f"{ALLOWED}") from None
    groups: dict[int, dict[str, int]] = {}
    for dim, tag in gmsh.model.getPhysicalGroups():
        groups.setdefault(dim, {})[gmsh.model.getPhysicalName(dim, tag)] = tag
    tdim = max(groups, default=0)
    if tdim not in (2, 3):
        raise ParameterError(f"{where} has no physical groups of cells (2D triangles or 3D "
                             f"tetrahedra): allowed {ALLOWED}")
    names = [gmsh.model.mesh.getElementProperties(t)[0]
             for t in gmsh.model.mesh.getElementTypes(tdim)]
    if not names:
        raise ParameterError(f"{where} has no {tdim}D cells (a geometry without its mesh?): "
                             f"allowed {ALLOWED}")
    if any(n not in ELEMENTS[tdim] for n in names):
        raise ParameterError(f"{where} has {tdim}D cells {' + '.join(names)}: allowed "
                             f"{' or '.join(ELEMENTS[tdim])} (one kind)")
    extra = sorted(set(groups[tdim]) - set(CELL_GROUPS))
    missing = [n for n in CELL_GROUPS if n not in groups[tdim]] + \
              [n for n in FACET_GROUPS[tdim] if n not in groups.get(tdim - 1, {})]
    if extra or missing:
        what = f"no physical group '{missing[0]}'" if missing else \
            f"a cell group '{extra[0]}' the solvers do not know"
        raise ParameterError(f"{where} has {what}: allowed {ALLOWED}")
    if tdim == 2:  # the meridian half-plane: x = R >= 0, y = Z, z = 0
        x = gmsh.model.mesh.getNodes()[1].reshape(-1, 3)
        scale = float(np.abs(x).max())
        if np.abs(x[:, 2]).max() > 1e-12 * scale or x[:, 0].min() < -1e-12 * scale:
            raise ParameterError(f"{where} is a 2D mesh outside the meridian half-plane: "
                                 "allowed x = R >= 0, y = Z, z = 0 (mm)")
    return tdim, groups


def _renumber(msh: dolfinx.mesh.Mesh, dim: int, tags: dolfinx.mesh.MeshTags,
              groups: dict[str, int]) -> dolfinx.mesh.MeshTags:
    """``tags`` with the file's ids of ``groups`` replaced by the standard ones (by name);
    entities of groups the solvers do not use are dropped."""
    from dolfinx.mesh import meshtags

    values = np.asarray(tags.values)
    new = np.full(values.shape, -1, dtype=np.int32)
    for name, tag in groups.items():
        if name in meridian.PHYSICAL_NAMES:
            new[values == tag] = meridian.PHYSICAL_NAMES[name]
    keep = new >= 0
    out = meshtags(msh, dim, np.asarray(tags.indices, dtype=np.int32)[keep], new[keep])
    out.name = tags.name
    return out


def _sidecar(path: Path) -> dict | None:
    """The ``mesh.json`` beside ``path`` if it describes that file, else ``None``."""
    side = path.parent / FILES["json"]
    try:
        meta = json.loads(side.read_text())
    except (OSError, ValueError):
        return None
    files = meta.get("files", {}) if isinstance(meta, dict) else {}
    return meta if files.get("msh") == path.name and "geometry" in meta else None


# --- runs from a file ------------------------------------------------------------------------


def check_kinematics(fibre: MeshFile, kinematics: str) -> None:
    """Check that a mesh file is for ``kinematics``.

    Parameters
    ----------
    fibre : MeshFile
        The mesh read.
    kinematics : {"3d", "axisymmetric"}
        The run's kinematics.

    Raises
    ------
    ParameterError
        One line, when the mesh is for the other kinematics.

    Examples
    --------
    >>> from clce_fem.fem.meshfile import check_kinematics
    >>> check_kinematics(read_fibre_mesh("meshes/tw/mesh.msh"), "axisymmetric")
    ...                                                               # doctest: +SKIP
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: mesh_file = 'meshes/tw/mesh.msh' is a 3D mesh, ...
    """
    if fibre.kinematics != kinematics:
        what = "a 2D meridian" if fibre.kinematics == "axisymmetric" else "a 3D"
        raise ParameterError(f"mesh_file = '{fibre.path}' is {what} mesh, for kinematics "
                             f"{fibre.kinematics}, not {kinematics}: allowed --kinematics "
                             f"{fibre.kinematics} with this file (or a mesh made with "
                             f"clce-fem mesh --kinematics {kinematics})")


def case_on_mesh(case: Case, fibre: MeshFile) -> Case:
    """The case on a mesh file: with the mesh's clamp and cap lengths (features of the mesh,
    not options).

    Parameters
    ----------
    case : Case
        The run's case.
    fibre : MeshFile
        The mesh; its ``geometry`` is set to the result's.

    Returns
    -------
    Case

    Raises
    ------
    ParameterError
        One line, when the case's ``rin``, ``rout`` or ``length`` (mm) is not the mesh's.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.meshfile import MeshFile, case_on_mesh
    >>> case = make_case("twisted")
    >>> on_file = MeshFile(None, None, None, replace(case.geometry, clamp_length=2.0),
    ...                    path="mesh.msh")  # the geometry of a mesh file, without its mesh
    >>> case_on_mesh(case, on_file).geometry.clamp_length
    2.0
    >>> case_on_mesh(make_case("twisted", rout=0.9), on_file)
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: rout = 0.9 mm is out of range for mesh_file = ...
    """
    g, f = case.geometry, fibre.geometry
    for name in ("rin", "rout", "length"):
        mine, theirs = getattr(g, name), getattr(f, name)
        if not math.isclose(mine, theirs, rel_tol=1e-6):
            raise ParameterError(f"{name} = {mine:g} mm is out of range for mesh_file = "
                                 f"'{fibre.path}': allowed {theirs:g} mm, the mesh's (give "
                                 f"--{name} {theirs:g}, or mesh the case's geometry with "
                                 "clce-fem mesh)")
    geometry = replace(g, clamp_length=f.clamp_length, cap_length=f.cap_length)
    fibre.geometry = geometry
    return replace(case, geometry=geometry)
