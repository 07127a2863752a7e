"""The mesh folder of ``clce-fem mesh``: a fibre meshed at a level and written as files.

:func:`write_mesh_folder` meshes a geometry (mm) at a level of either kinematics (the 3D
tetrahedral mesh of :mod:`clce_fem.fem.gmshmesh` or the 2D meridian mesh of
:mod:`clce_fem.fem.meridian`) and writes, into one folder (:data:`FILES`),

* ``mesh.msh``: the gmsh mesh (format 4.1) with its physical groups: the cells (``fibre``,
  ``cap``) and the facets the solvers use (``inner``, ``cap_inner``, ``outer``, ``clamp``,
  ``clamp_end``, ``tip``; 2D also ``axis``), ids :data:`clce_fem.fem.meridian.PHYSICAL_NAMES`;
* ``mesh.xdmf`` + ``mesh.h5``: the same mesh with its cell and facet tags, for ParaView;
* ``mesh.geo_unrolled``: gmsh's geometry of the model (points, circles, surfaces, volumes,
  physical groups). gmsh does not keep the extrusion layers in it, so meshing it again in gmsh
  gives gmsh's own unstructured mesh of the same fibre, not the level's mesh;
* ``mesh.json``: the geometry (mm), the level and its sizes, the cell count, the tag ids.

Runs read the ``.msh`` back with :func:`clce_fem.fem.meshfile.read_fibre_mesh`. Units: mm.

Examples
--------
>>> from clce_fem.fem.meshfolder import FILES
>>> FILES["msh"], FILES["json"]
('mesh.msh', 'mesh.json')
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

from mpi4py import MPI

import numpy as np

from clce_fem.fem import gmshmesh, meridian, mesh
from clce_fem.fem.fibremesh import FibreMesh
from clce_fem.fem.gmshmesh import _gmsh_session, mesh_or_fail
from clce_fem.fem.mesh import MeshSizes, axial_segments
from clce_fem.model.params import Geometry

#: The names of the files of a mesh folder.
FILES: dict[str, str] = {"msh": "mesh.msh", "xdmf": "mesh.xdmf", "h5": "mesh.h5",
                         "geo_unrolled": "mesh.geo_unrolled", "json": "mesh.json"}


def _modules(kinematics: str):
    """The module of the levels and sizes, and the one of the gmsh model, of ``kinematics``."""
    return (meridian, meridian) if kinematics == "axisymmetric" else (mesh, gmshmesh)


def write_mesh_folder(geometry: Geometry, kinematics: str, level: str, output: str | Path,
                      comm: MPI.Comm = MPI.COMM_WORLD, extra: dict | None = None) -> dict:
    """Mesh a fibre at a level and write the mesh folder (the module docstring; collective).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    kinematics : {"3d", "axisymmetric"}
        The tetrahedral or the meridian mesh.
    level : str
        A level of that kinematics.
    output : path
        The folder (:data:`FILES`); rank 0 writes it.
    comm : MPI.Comm
        gmsh runs on its rank 0.
    extra : dict, optional
        Further entries of ``mesh.json``.

    Returns
    -------
    dict
        The ``mesh.json`` record, its ``files`` the paths written.

    Raises
    ------
    ParameterError
        One line: a level of the other kinematics, a mesh too large, a geometry gmsh cannot
        mesh.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.meshfolder import write_mesh_folder
    >>> rec = write_mesh_folder(make_case("twisted").geometry, "axisymmetric", "coarse",
    ...                         "meshes/tw-axi")                     # doctest: +SKIP
    >>> rec["cell_type"], rec["files"]["msh"].name                     # doctest: +SKIP
    ('triangle', 'mesh.msh')
    """
    import gmsh as gmsh_module
    from dolfinx.io import XDMFFile
    from dolfinx.io import gmsh as dgmsh

    levels, builder = _modules(kinematics)
    sizes = levels.resolve_sizes(level)
    levels.check_mesh_size(geometry, sizes)
    out = Path(output)
    paths = {key: out / name for key, name in FILES.items()}
    tdim = 3 if kinematics == "3d" else 2
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        with _gmsh_session(f"clce-fibre-{kinematics}") as gmsh:
            mesh_or_fail(comm, lambda: builder._build_model(gmsh, geometry, sizes), geometry)
            _write_geo(gmsh, paths["geo_unrolled"], geometry, kinematics, level, sizes)
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.write(str(paths["msh"]))
            data = dgmsh.model_to_mesh(gmsh.model, comm, 0, gdim=tdim)
    else:
        mesh_or_fail(comm, None, geometry)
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
                           for z0, z1, h in axial_segments(geometry, sizes)],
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
