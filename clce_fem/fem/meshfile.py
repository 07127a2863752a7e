"""Mesh files of the fibre: the folder ``clce-fem mesh`` writes, and runs from a ``.msh`` file.

:func:`write_mesh_folder` meshes a geometry (mm) at a level of either kinematics (the 3D
tetrahedral mesh of :mod:`clce_fem.fem.mesh` or the 2D meridian mesh of
:mod:`clce_fem.fem.meridian`) and writes, into one folder,

* ``mesh.msh``: the gmsh mesh (format 4.1) with its physical groups: the cells (``fibre``,
  ``cap``) and the facets the solvers use (``inner``, ``cap_inner``, ``outer``, ``clamp``,
  ``clamp_end``, ``tip``; 2D also ``axis``), ids :data:`clce_fem.fem.meridian.PHYSICAL_NAMES`;
* ``mesh.xdmf`` + ``mesh.h5``: the same mesh with its cell and facet tags, for ParaView;
* ``mesh.geo_unrolled``: gmsh's geometry of the model (points, circles, surfaces, volumes,
  physical groups). gmsh does not keep the extrusion layers in it, so meshing it again in gmsh
  gives gmsh's own unstructured mesh of the same fibre, not the level's mesh;
* ``mesh.json``: the geometry (mm), the level and its sizes, the cell count, the tag ids.

:func:`read_fibre_mesh` reads such a ``.msh`` (or one a user made in gmsh with the same
physical-group names, whatever their ids) back into the :class:`~clce_fem.fem.mesh.FibreMesh`
the problems take: tags renumbered to the standard ids by name, the geometry from the
``mesh.json`` beside it or, without one, from the node coordinates. Units: mm.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mpi4py import MPI

import numpy as np

from clce_fem.fem import meridian
from clce_fem.fem import mesh as geo
from clce_fem.fem.mesh import FibreMesh, MeshSizes
from clce_fem.model.params import Case, Geometry, ParameterError

if TYPE_CHECKING:
    import dolfinx.mesh

#: The names of the files of a mesh folder.
FILES: dict[str, str] = {"msh": "mesh.msh", "xdmf": "mesh.xdmf", "h5": "mesh.h5",
                         "geo_unrolled": "mesh.geo_unrolled", "json": "mesh.json"}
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
    """The kinematics a mesh of topological dimension ``tdim`` is for."""
    return "3d" if tdim == 3 else "axisymmetric"


def _module(kinematics: str):
    return meridian if kinematics == "axisymmetric" else geo


@dataclass
class MeshFile(FibreMesh):
    """A :class:`FibreMesh` read from a ``.msh`` file: ``path``, and the ``level`` it was made
    at (from its ``mesh.json``; ``None`` for a mesh made elsewhere)."""

    path: Path | None = None
    level: str | None = None

    @property
    def kinematics(self) -> str:
        """``"3d"`` for a tetrahedral mesh, ``"axisymmetric"`` for a meridian one."""
        return kinematics_of_dim(self.mesh.topology.dim)


# --- writing ---------------------------------------------------------------------------------


def write_mesh_folder(geometry: Geometry, kinematics: str, level: str, output: str | Path,
                      comm: MPI.Comm = MPI.COMM_WORLD, extra: dict | None = None) -> dict:
    """Mesh ``geometry`` (mm) at ``level`` for ``kinematics`` and write the folder ``output``
    (:data:`FILES`); ``extra`` goes into ``mesh.json``. Returns that record (its ``files``:
    the paths written). gmsh runs on rank 0; raises :class:`ParameterError` (one line) for a
    level of the other kinematics, a mesh too large or a geometry gmsh cannot mesh.
    """
    import gmsh as gmsh_module
    from dolfinx.io import XDMFFile
    from dolfinx.io import gmsh as dgmsh

    module = _module(kinematics)
    sizes = module.resolve_sizes(level)
    module.check_mesh_size(geometry, sizes)
    out = Path(output)
    paths = {key: out / name for key, name in FILES.items()}
    tdim = 3 if kinematics == "3d" else 2
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        with geo._gmsh_session(f"clce-fibre-{kinematics}") as gmsh:
            geo.mesh_or_fail(comm, lambda: module._build_model(gmsh, geometry, sizes), geometry)
            _write_geo(gmsh, paths["geo_unrolled"], geometry, kinematics, level, sizes)
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.write(str(paths["msh"]))
            data = dgmsh.model_to_mesh(gmsh.model, comm, 0, gdim=tdim)
    else:
        geo.mesh_or_fail(comm, None, geometry)
        data = dgmsh.model_to_mesh(None, comm, 0, gdim=tdim)
    fibre = FibreMesh(data.mesh, data.cell_tags, data.facet_tags, geometry, sizes)
    _write_xdmf(XDMFFile, fibre, paths["xdmf"])
    present = set(np.unique(np.concatenate(comm.allgather(
        np.concatenate([fibre.cell_tags.values, fibre.facet_tags.values])))).tolist())
    record = {
        "written_by": "clce-fem mesh", "kinematics": kinematics, "level": level, "units": "mm",
        **(extra or {}),
        "geometry": asdict(geometry), "sizes": asdict(sizes),
        "axial_segments": [{"z0": z0, "z1": z1, "layers": len(h)}
                           for z0, z1, h in geo.axial_segments(geometry, sizes)],
        "cells": fibre.num_cells, "vertices": fibre.num_vertices,
        "cell_type": fibre.mesh.topology.cell_name(),
        "geometry_degree": fibre.mesh.geometry.cmaps[0].degree,
        "tags": {name: tag for name, tag in meridian.PHYSICAL_NAMES.items() if tag in present},
        "files": {key: name for key, name in FILES.items() if key != "json"},
        "gmsh": gmsh_module.__version__,
    }
    if comm.rank == 0:
        paths["json"].write_text(json.dumps(record, indent=2) + "\n")
    return {**record, "files": paths}


def _write_geo(gmsh: Any, path: Path, geometry: Geometry, kinematics: str, level: str,
               sizes: MeshSizes) -> None:
    """gmsh's ``.geo_unrolled`` of the current model, with a header saying what it is and the
    mesh options that make gmsh's own mesh of it usable (order, format)."""
    gmsh.write(str(path))
    g = geometry
    head = (f"// clce-fem mesh: {kinematics} fibre, level {level}; rin {g.rin:g}, rout "
            f"{g.rout:g}, length {g.length:g}, clamp {g.clamp_length:g}, cap "
            f"{g.cap_length:g} mm\n// The level's mesh is mesh.msh: gmsh keeps no extrusion "
            "layers here, so meshing\n// this file gives gmsh's own mesh (same physical-group "
            "names, new ids).\n")
    # the element size of the level's cross-section (3D: the bore's circumferential spacing,
    # as the plug disk is meshed; 2D: the radial one), else gmsh's mesh of it would be coarse
    h = 2 * math.pi * g.rin / sizes.n_circ if kinematics == "3d" else g.wall / sizes.n_wall
    tail = (f"Mesh.MeshSizeMax = {h!r};\nMesh.ElementOrder = {sizes.order};\n"
            "Mesh.SecondOrderLinear = 0;\nMesh.MshFileVersion = 4.1;\n")
    path.write_text(head + path.read_text() + tail)


def _write_xdmf(xdmf_file: Any, fibre: FibreMesh, path: Path) -> None:
    """The mesh with its cell tags and facet tags (named ``cell_tags``, ``facet_tags``)."""
    msh, tdim = fibre.mesh, fibre.mesh.topology.dim
    msh.topology.create_connectivity(tdim - 1, tdim)
    fibre.cell_tags.name, fibre.facet_tags.name = "cell_tags", "facet_tags"
    with xdmf_file(msh.comm, str(path), "w") as f:
        f.write_mesh(msh)
        f.write_meshtags(fibre.cell_tags, msh.geometry)
        f.write_meshtags(fibre.facet_tags, msh.geometry)


# --- reading ---------------------------------------------------------------------------------


def read_fibre_mesh(path: str | Path, comm: MPI.Comm = MPI.COMM_WORLD,
                    partitioner: Any = None) -> MeshFile:
    """The mesh of the ``.msh`` file ``path`` (rank 0 reads, the mesh is distributed), with
    its tags renumbered to the standard ids by physical-group name; raises
    :class:`ParameterError` (one line, every rank) for a file that is missing or not a fibre.

    This is :func:`dolfinx.io.gmsh.read_from_msh` in a quiet gmsh session: that function
    prints gmsh's log and finalises gmsh, which would end a caller's own gmsh session.
    """
    from dolfinx.io import gmsh as dgmsh

    path = Path(path)
    if comm.rank == 0:
        with geo._gmsh_session("clce-fibre-file") as gmsh:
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


def recover_geometry(mesh: dolfinx.mesh.Mesh, cell_tags: dolfinx.mesh.MeshTags,
                     facet_tags: dolfinx.mesh.MeshTags) -> Geometry:
    """The :class:`Geometry` (mm) a tagged fibre mesh spans (3D: ``rho = hypot(x, y)``, axis
    ``z``; 2D: ``R = x``, ``Z = y``): the bore and outer nodes lie on their circles, so
    ``rin``, ``rout``, ``length`` and the clamp and cap lengths are read off the nodes."""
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

    fib, cap = nodes(tdim, cell_tags, geo.FIBRE), nodes(tdim, cell_tags, geo.CAP)
    clamp = nodes(tdim - 1, facet_tags, geo.CLAMP)
    length = reduce(z, MPI.MAX, -math.inf)
    start = reduce(z, MPI.MIN, math.inf)
    if abs(start) > 1e-9 * length:
        raise ParameterError(f"mesh z_min = {start:g} mm is out of range: allowed a fibre "
                             "from z = 0 (the clamped end) to z = length (the cap)")
    return Geometry(rin=round(reduce(rho[fib], MPI.MIN, math.inf), 12),
                    rout=round(reduce(rho, MPI.MAX, -math.inf), 12), length=round(length, 12),
                    clamp_length=round(reduce(z[clamp], MPI.MAX, 0.0), 12),
                    cap_length=round(length - reduce(z[cap], MPI.MIN, math.inf), 12))


# --- runs from a file ------------------------------------------------------------------------


def check_kinematics(fibre: MeshFile, kinematics: str) -> None:
    """Raise :class:`ParameterError` (one line) unless ``fibre`` is a mesh for
    ``kinematics``."""
    if fibre.kinematics != kinematics:
        what = "a 2D meridian" if fibre.kinematics == "axisymmetric" else "a 3D"
        raise ParameterError(f"mesh_file = '{fibre.path}' is {what} mesh, for kinematics "
                             f"{fibre.kinematics}, not {kinematics}: allowed --kinematics "
                             f"{fibre.kinematics} with this file (or a mesh made with "
                             f"clce-fem mesh --kinematics {kinematics})")


def case_on_mesh(case: Case, fibre: MeshFile) -> Case:
    """``case`` with the clamp and cap lengths of the mesh ``fibre`` (they are features of the
    mesh, not options); raises :class:`ParameterError` (one line) when the case's ``rin``,
    ``rout`` or ``length`` (mm) is not the mesh's. Sets ``fibre.geometry`` to the result's."""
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
