"""The gmsh construction of the 3D fibre mesh (gmsh -> DOLFINx): :func:`build_mesh`,
:func:`write_msh`, :func:`read_mesh`. Its tags are :mod:`clce_fem.fem.fibremesh`, its levels
and sizes :mod:`clce_fem.fem.mesh`; the mesh files of ``clce-fem mesh`` are
:mod:`clce_fem.fem.meshfile`.

How the mesh is made (built-in gmsh kernel): the annular cross-section at ``z = 0`` is cut into
four annular sectors, each a transfinite ``n_wall x n_k`` grid (``sum n_k = n_circ``, the sector
angles chosen so the ``n_circ`` boundary nodes are equally spaced), split into triangles with
alternating diagonals. It is extruded along z in segments ``[0, clamp_length]``,
``[clamp_length, length/2]``, ``[length/2, length - cap_length]`` and
``[length - cap_length, length]`` (:func:`clce_fem.fem.mesh.axial_segments`); gmsh extrusion
*without* ``recombine`` subdivides every prism into three tetrahedra (conformingly), so the wall
has exactly ``n_wall`` tets through the thickness, ``n_circ`` around and controlled axial
layers, all linear tets, no prisms. The plug's disk at ``z = length - cap_length`` is an
unstructured triangulation (size = the bore's circumferential spacing) extruded with the last
wall segment, so it shares the wall's nodes. The segment ends make ``z = clamp_length``,
``length/2`` and ``length - cap_length`` node planes: the mid-length circle
``rho = rout, z = length/2`` consists of ``n_circ`` mesh nodes.

gmsh runs on rank 0 only; :func:`dolfinx.io.gmsh.model_to_mesh` distributes the mesh. Physical
groups are the tags of :mod:`clce_fem.fem.fibremesh` (names in
:data:`clce_fem.fem.fibremesh.PHYSICAL_NAMES`). Units: mm.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from mpi4py import MPI

import numpy as np

from clce_fem.fem.fibremesh import (
    CAP,
    CAP_INNER,
    CLAMP,
    CLAMP_END,
    FIBRE,
    INNER,
    OUTER,
    PHYSICAL_NAMES,
    TIP,
    FibreMesh,
    recover_geometry,
)
from clce_fem.fem.mesh import MeshSizes, axial_segments, check_mesh_size, resolve_sizes
from clce_fem.model.params import Geometry, ParameterError


@contextmanager
def _gmsh_session(name: str) -> Iterator[Any]:
    """A fresh, quiet gmsh model; finalises gmsh afterwards if this call initialised it."""
    import gmsh

    owner = not gmsh.isInitialized()
    if owner:
        gmsh.initialize(interruptible=False)
    terminal = gmsh.option.getNumber("General.Terminal")
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add(name)
    try:
        yield gmsh
    finally:
        gmsh.model.remove()
        gmsh.option.setNumber("General.Terminal", terminal)
        if owner:
            gmsh.finalize()


def _sector_counts(n_circ: int) -> list[int]:
    """Elements on each of the four quarter arcs (sum ``n_circ``, each below half the circle)."""
    return [n_circ // 4 + (1 if k < n_circ % 4 else 0) for k in range(4)]


def _radius_z(gmsh: Any, point: int) -> tuple[float, float]:
    x, y, z = gmsh.model.getValue(0, point, [])
    return math.hypot(x, y), z


def _build_model(gmsh: Any, geometry: Geometry, sizes: MeshSizes) -> None:
    """Define geometry, physical groups and generate the 3D mesh in the current gmsh model."""
    geo = gmsh.model.geo
    rin, rout, n_wall, n_circ = geometry.rin, geometry.rout, sizes.n_wall, sizes.n_circ
    counts = _sector_counts(n_circ)
    angles = np.concatenate([[0.0], np.cumsum(counts)]) * 2 * math.pi / n_circ
    h_disk = 2 * math.pi * rin / n_circ
    segs = axial_segments(geometry, sizes)
    z0 = segs[0][0]

    centre = geo.addPoint(0, 0, z0, h_disk)
    p_in = [geo.addPoint(rin * math.cos(a), rin * math.sin(a), z0, h_disk) for a in angles[:4]]
    p_out = [geo.addPoint(rout * math.cos(a), rout * math.sin(a), z0, h_disk) for a in angles[:4]]
    arc_in = [geo.addCircleArc(p_in[k], centre, p_in[(k + 1) % 4]) for k in range(4)]
    arc_out = [geo.addCircleArc(p_out[k], centre, p_out[(k + 1) % 4]) for k in range(4)]
    radial = [geo.addLine(p_in[k], p_out[k]) for k in range(4)]
    section = []
    for k in range(4):
        loop = geo.addCurveLoop([arc_in[k], radial[(k + 1) % 4], -arc_out[k], -radial[k]])
        section.append(geo.addPlaneSurface([loop]))
        geo.mesh.setTransfiniteCurve(arc_in[k], counts[k] + 1)
        geo.mesh.setTransfiniteCurve(arc_out[k], counts[k] + 1)
        geo.mesh.setTransfiniteCurve(radial[k], n_wall + 1)
        geo.mesh.setTransfiniteSurface(section[-1], "Alternate")

    groups: dict[int, list[int]] = {tag: [] for tag in PHYSICAL_NAMES.values()}
    groups[CLAMP_END] = list(section)
    tops = [(2, s) for s in section]
    disk = None
    for i, (za, zb, heights) in enumerate(segs):
        last = i == len(segs) - 1
        if last:  # the plug's inner face, bounded by the bore arcs of the current top
            geo.synchronize()
            arcs = [c for _, c in gmsh.model.getBoundary(tops, combined=False, oriented=False)
                    if all(math.isclose(_radius_z(gmsh, p)[0], rin, rel_tol=1e-9) for p in
                           (q for _, q in gmsh.model.getBoundary([(1, c)], oriented=False)))]
            disk = geo.addPlaneSurface([geo.addCurveLoop(arcs, reorient=True)])
            groups[CAP_INNER].append(disk)
        base = tops + ([(2, disk)] if last else [])
        out = geo.extrude(base, 0, 0, zb - za, [1] * len(heights), heights, recombine=False)
        stride = 6  # per sector: top, volume, laterals (inner arc, radial, outer arc, radial)
        tops = [out[stride * k] for k in range(4)]
        groups[FIBRE] += [out[stride * k + 1][1] for k in range(4)]
        groups[OUTER] += [out[stride * k + 4][1] for k in range(4)]
        bore = [out[stride * k + 2][1] for k in range(4)]
        if last:
            groups[CAP].append(out[4 * stride + 1][1])
            groups[TIP] += [t for _, t in tops] + [out[4 * stride][1]]
        elif za < geometry.clamp_length:
            groups[CLAMP] += bore
        else:
            groups[INNER] += bore
    geo.synchronize()
    for name, tag in PHYSICAL_NAMES.items():
        if groups[tag]:
            dim = 3 if tag in (FIBRE, CAP) else 2
            gmsh.model.addPhysicalGroup(dim, groups[tag], tag=tag, name=name)

    gmsh.option.setNumber("Mesh.MeshSizeMax", h_disk)
    gmsh.option.setNumber("Mesh.ElementOrder", sizes.order)
    gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)  # midpoints on the curved CAD
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.model.mesh.generate(3)


def mesh_or_fail(comm: MPI.Comm, build, geometry: Geometry) -> None:
    """Run a gmsh construction on rank 0 and fail alike on every rank.

    Parameters
    ----------
    comm : MPI.Comm
        The communicator of the mesh.
    build : callable or None
        ``build()`` makes the gmsh model (rank 0; ``None`` on the other ranks).
    geometry : Geometry
        The fibre being meshed (mm), named in the message.

    Raises
    ------
    ParameterError
        One line, on every rank, if gmsh cannot mesh ``geometry``.

    Examples
    --------
    >>> from mpi4py import MPI
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.gmshmesh import mesh_or_fail
    >>> def build():
    ...     raise Exception("no volume")
    >>> mesh_or_fail(MPI.COMM_SELF, build, make_case("twisted").geometry)
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: geometry rin = 0.5, rout = 0.85, length = 15 mm cannot
    be meshed (no volume): allowed a tube gmsh can mesh at this level
    """
    message = None
    if comm.rank == 0:
        try:
            build()
        except Exception as err:  # gmsh raises plain Exceptions; a bad geometry, not a bug
            why = str(err).strip() or type(err).__name__
            message = (f"geometry rin = {geometry.rin:g}, rout = {geometry.rout:g}, length = "
                       f"{geometry.length:g} mm cannot be meshed ({why}): allowed a tube gmsh "
                       "can mesh at this level")
    message = comm.bcast(message, root=0)
    if message:
        raise ParameterError(message)


def build_mesh(geometry: Geometry, sizes: MeshSizes | str = "default",
               comm: MPI.Comm = MPI.COMM_WORLD, msh_path: str | Path | None = None,
               partitioner: Any = None) -> FibreMesh:
    """The distributed 3D mesh of a fibre (gmsh on rank 0).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes or str
        The resolution or a level name (:data:`clce_fem.fem.mesh.LEVELS`, ``<level>-p2``).
    comm : MPI.Comm
        The communicator the mesh is distributed on.
    msh_path : path, optional
        Rank 0 also writes the gmsh model there.
    partitioner : optional
        Passed to :func:`dolfinx.io.gmsh.model_to_mesh`.

    Returns
    -------
    FibreMesh

    Raises
    ------
    ParameterError
        A mesh too large for the memory (before gmsh runs), or one gmsh cannot make.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.gmshmesh import build_mesh
    >>> fibre = build_mesh(make_case("twisted").geometry, "coarse")  # doctest: +SKIP
    >>> fibre.sizes.n_circ                                            # doctest: +SKIP
    16
    """
    from dolfinx.io import gmsh as dgmsh

    s = resolve_sizes(sizes)
    check_mesh_size(geometry, s)
    if comm.rank == 0:
        with _gmsh_session("clce-fibre") as gmsh:
            mesh_or_fail(comm, lambda: _build_model(gmsh, geometry, s), geometry)
            if msh_path is not None:
                Path(msh_path).parent.mkdir(parents=True, exist_ok=True)
                gmsh.write(str(msh_path))
            data = dgmsh.model_to_mesh(gmsh.model, comm, 0, gdim=3, partitioner=partitioner)
    else:
        mesh_or_fail(comm, None, geometry)
        data = dgmsh.model_to_mesh(None, comm, 0, gdim=3, partitioner=partitioner)
    return FibreMesh(data.mesh, data.cell_tags, data.facet_tags, geometry, s)


def write_msh(geometry: Geometry, sizes: MeshSizes | str, path: str | Path) -> Path:
    """Write the 3D mesh of a fibre to a gmsh file (serial, no DOLFINx).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes or str
        The resolution or a level name.
    path : path
        The ``.msh`` file (format 4.1); its folder is made.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.gmshmesh import write_msh
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_msh(make_case("twisted").geometry, "coarse", Path(tmp) / "fibre.msh")
    ...     path.stat().st_size > 0
    True
    """
    s = resolve_sizes(sizes)
    check_mesh_size(geometry, s)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with _gmsh_session("clce-fibre") as gmsh:
        _build_model(gmsh, geometry, s)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(str(path))
    return path


def read_mesh(path: str | Path, comm: MPI.Comm = MPI.COMM_WORLD,
              geometry: Geometry | None = None, partitioner: Any = None) -> FibreMesh:
    """Read a ``.msh`` written by :func:`write_msh` (rank 0 reads, the mesh is distributed).

    Parameters
    ----------
    path : path
        The gmsh file.
    comm : MPI.Comm
        The communicator the mesh is distributed on.
    geometry : Geometry, optional
        The fibre (mm); default: recovered from the node coordinates
        (:func:`clce_fem.fem.fibremesh.recover_geometry`).
    partitioner : optional
        Passed to :func:`dolfinx.io.gmsh.model_to_mesh`.

    Returns
    -------
    FibreMesh
        Its ``sizes`` are ``None``. For files made elsewhere (tags by name) use
        :func:`clce_fem.fem.meshfile.read_fibre_mesh`.

    Raises
    ------
    FileNotFoundError
        Without the file.

    Examples
    --------
    >>> from clce_fem.fem.gmshmesh import read_mesh
    >>> read_mesh("fibre.msh").geometry                            # doctest: +SKIP
    Geometry(rin=0.5, rout=0.85, length=15.0, clamp_length=1.0, cap_length=0.5)
    """
    from dolfinx.io import gmsh as dgmsh

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no mesh file {path}")
    if comm.rank == 0:
        with _gmsh_session("clce-fibre-read") as gmsh:
            gmsh.merge(str(path))
            data = dgmsh.model_to_mesh(gmsh.model, comm, 0, gdim=3, partitioner=partitioner)
    else:
        data = dgmsh.model_to_mesh(None, comm, 0, gdim=3, partitioner=partitioner)
    if geometry is None:
        geometry = recover_geometry(data.mesh, data.cell_tags, data.facet_tags)
    return FibreMesh(data.mesh, data.cell_tags, data.facet_tags, geometry, None)
