"""Triangular mesh of the fibre's meridian half-plane ``(R, Z)`` for the axisymmetric solver.

The wall ``rin < R < rout``, ``0 < Z < length`` and the adhesive plug ``0 < R < rin``,
``length - cap_length < Z < length`` (mm), one conforming mesh: the meridian section of the 3D
fibre of :mod:`clce_fem.fem.gmshmesh`, with the same facet tags (``CLAMP`` the bore over the needle,
``CLAMP_END`` the end ``Z = 0``, ``INNER`` and ``CAP_INNER`` the loaded bore and plug face,
``OUTER``, ``TIP``) plus :data:`AXIS`, the plug's segment of the axis ``R = 0``.

How it is made (built-in gmsh kernel): the radial segment ``[rin, rout]`` at ``Z = 0`` is a
transfinite line of ``n_wall`` elements, extruded along ``Z`` in the same graded segments as the
3D mesh (:func:`clce_fem.fem.mesh.axial_segments`), each quadrilateral split into two triangles;
the plug's segment ``[0, rin]`` (elements of the wall's radial size; on a thin wall growing
towards the axis, :func:`clce_fem.fem.thinwall.plug_divisions`) is extruded with the last one,
so the two share their nodes. Wall and axial resolution therefore match the 3D level of the
same name exactly, and ``Z = length/2`` is a node line. Units: mm.

Examples
--------
>>> from clce_fem import make_case
>>> from clce_fem.fem import meridian
>>> meridian.estimate_triangles(make_case("twisted").geometry, "fine")
540
>>> fibre = meridian.build_mesh(make_case("twisted").geometry, "fine")  # doctest: +SKIP
>>> fibre.num_cells                                                  # doctest: +SKIP
540
"""

from __future__ import annotations

import math
from dataclasses import replace

from mpi4py import MPI

from clce_fem.fem import fibremesh as geo
from clce_fem.fem.fibremesh import FibreMesh
from clce_fem.fem.gmshmesh import _gmsh_session, mesh_or_fail
from clce_fem.fem.mesh import LEVELS as LEVELS_3D
from clce_fem.fem.mesh import MeshSizes, axial_segments
from clce_fem.fem.thinwall import plug_divisions
from clce_fem.model.kinds import KINDS
from clce_fem.model.params import Geometry, ParameterError

#: Facet tag of the plug's segment of the axis (``u_R = 0`` there).
AXIS: int = 17
#: Physical-group names of the 2D mesh -> tag.
PHYSICAL_NAMES: dict[str, int] = {**geo.PHYSICAL_NAMES, "axis": AXIS}
#: The 3D levels (same wall and axial resolution) and finer ones, which only the 2D mesh can
#: afford; ``n_circ`` is unused here.
LEVELS: dict[str, MeshSizes] = {
    **LEVELS_3D,
    "finer": MeshSizes(n_wall=6, n_circ=48, axial_size=0.25, end_axial_size=0.125),
    "finest": MeshSizes(n_wall=8, n_circ=64, axial_size=0.175, end_axial_size=0.0875),
    "ultra": MeshSizes(n_wall=12, n_circ=96, axial_size=0.125, end_axial_size=0.0625),
}
#: The level the axisymmetric runs use unless told: converged to 1e-3 in every observable
#: (validation/REPORT.md, the axisymmetric section).
DEFAULT_LEVEL: str = KINDS["axisymmetric"].default_level
#: Refuse 2D meshes above this many triangles (a mistyped size, not a real need).
MAX_TRIANGLES: int = 2_000_000


def level_names() -> tuple[str, ...]:
    """The names of the axisymmetric mesh levels.

    Examples
    --------
    >>> from clce_fem.fem.meridian import level_names
    >>> level_names()
    ('coarse', 'default', 'fine', 'finer', 'finest', 'ultra')
    """
    return tuple(LEVELS)


def resolve_sizes(sizes: MeshSizes | str) -> MeshSizes:
    """The :class:`~clce_fem.fem.mesh.MeshSizes` of an axisymmetric level (or ``sizes``).

    Straight-sided always: the meridian section has no curved boundary.

    Parameters
    ----------
    sizes : MeshSizes or str
        Sizes (their ``order`` is set to 1) or a :data:`LEVELS` name.

    Returns
    -------
    MeshSizes

    Raises
    ------
    ParameterError
        For a name that is not an axisymmetric level.

    Examples
    --------
    >>> from clce_fem.fem.meridian import resolve_sizes
    >>> resolve_sizes("finer").n_wall
    6
    >>> resolve_sizes("coarse-p2")
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: mesh = 'coarse-p2' is out of range: allowed one of ...
    """
    if isinstance(sizes, MeshSizes):
        return replace(sizes, order=1)
    if isinstance(sizes, str) and sizes in LEVELS:
        return LEVELS[sizes]
    raise ParameterError(f"mesh = {sizes!r} is out of range: allowed one of "
                         + " | ".join(LEVELS) + " (axisymmetric levels)")


def _plug_divisions(geometry: Geometry, sizes: MeshSizes) -> int:
    """Radial elements of the plug (:func:`clce_fem.fem.thinwall.plug_divisions`)."""
    return plug_divisions(geometry, sizes)[0]


def estimate_triangles(geometry: Geometry, sizes: MeshSizes | str) -> int:
    """The number of triangles of the meridian mesh (exact), from the sizes alone.

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes or str
        The resolution or a level name.

    Returns
    -------
    int

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.meridian import estimate_triangles
    >>> estimate_triangles(make_case("twisted").geometry, "coarse")
    98
    """
    s = resolve_sizes(sizes)
    layers = [len(h) for _, _, h in axial_segments(geometry, s)]
    return 2 * (s.n_wall * sum(layers) + _plug_divisions(geometry, s) * layers[-1])


def check_mesh_size(geometry: Geometry, sizes: MeshSizes | str) -> int:
    """The triangle count of a meridian mesh below :data:`MAX_TRIANGLES` (checked before gmsh).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes or str
        The resolution or a level name.

    Returns
    -------
    int
        :func:`estimate_triangles`.

    Raises
    ------
    ParameterError
        One line, above :data:`MAX_TRIANGLES`.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.meridian import check_mesh_size
    >>> check_mesh_size(make_case("twisted").geometry, "ultra")
    4488
    """
    n = estimate_triangles(geometry, sizes)
    if n > MAX_TRIANGLES:
        raise ParameterError(f"mesh size = {n} triangles is out of range: allowed <= "
                             f"{MAX_TRIANGLES} (a coarser --mesh level or a shorter fibre)")
    return n


def _build_model(gmsh, geometry: Geometry, sizes: MeshSizes) -> None:
    """Geometry, physical groups and the 2D mesh in the current gmsh model."""
    g, model = geometry, gmsh.model.geo
    segs = axial_segments(g, sizes)
    p_in, p_out = model.addPoint(g.rin, segs[0][0], 0), model.addPoint(g.rout, segs[0][0], 0)
    wall = model.addLine(p_in, p_out)
    model.mesh.setTransfiniteCurve(wall, sizes.n_wall + 1)
    groups: dict[int, list[int]] = {tag: [] for tag in PHYSICAL_NAMES.values()}
    groups[geo.CLAMP_END].append(wall)
    plug = None
    for i, (za, zb, heights) in enumerate(segs):
        base = [(1, wall)]
        if i == len(segs) - 1:  # the plug's inner face, extruded with the last wall segment
            axis_point = model.addPoint(0.0, za, 0)
            plug = model.addLine(axis_point, _point_at(gmsh, wall, 0))
            n, ratio = plug_divisions(g, sizes)
            model.mesh.setTransfiniteCurve(plug, n + 1, "Progression", ratio)
            groups[geo.CAP_INNER].append(plug)
            base.append((1, plug))
        out = model.extrude(base, 0, zb - za, 0, [1] * len(heights), heights, recombine=False)
        # per extruded curve: its top, the surface and the two laterals (sorted by R below)
        wall = out[0][1]
        groups[geo.FIBRE].append(out[1][1])
        laterals = [abs(out[2][1]), abs(out[3][1])]
        if plug is not None:
            groups[geo.CAP].append(out[5][1])
            groups[geo.TIP] += [abs(wall), abs(out[4][1])]
            laterals += [abs(out[6][1]), abs(out[7][1])]
        model.synchronize()
        for c in laterals:
            r0, _, _, r1, _, _ = gmsh.model.getBoundingBox(1, c)
            if math.isclose(r0, g.rout) and math.isclose(r1, g.rout):
                groups[geo.OUTER].append(c)
            elif r1 < 1e-12 * g.rout:
                groups[AXIS].append(c)
            elif plug is None and math.isclose(r0, g.rin) and math.isclose(r1, g.rin):
                groups[geo.CLAMP if za < g.clamp_length else geo.INNER].append(c)
    model.synchronize()
    for name, tag in PHYSICAL_NAMES.items():
        if groups[tag]:
            dim = 2 if tag in (geo.FIBRE, geo.CAP) else 1
            gmsh.model.addPhysicalGroup(dim, groups[tag], tag=tag, name=name)
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.model.mesh.generate(2)


def _point_at(gmsh, curve: int, which: int) -> int:
    """The ``which``-th end point (0 or 1) of ``curve`` (built-in kernel, before sync)."""
    gmsh.model.geo.synchronize()
    return gmsh.model.getBoundary([(1, curve)], oriented=False)[which][1]


def build_mesh(geometry: Geometry, sizes: MeshSizes | str = DEFAULT_LEVEL,
               comm: MPI.Comm = MPI.COMM_WORLD, msh_path=None) -> FibreMesh:
    """The distributed meridian mesh of a fibre (gmsh on rank 0; ``x`` is ``R``, ``y`` is ``Z``).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes or str
        The resolution or a level name (default :data:`DEFAULT_LEVEL`).
    comm : MPI.Comm
        The communicator the mesh is distributed on.
    msh_path : path, optional
        Rank 0 also writes the gmsh model there.

    Returns
    -------
    FibreMesh
        With the 3D tags and :data:`AXIS`.

    Raises
    ------
    ParameterError
        A mesh above :data:`MAX_TRIANGLES`, or one gmsh cannot make.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.meridian import build_mesh
    >>> fibre = build_mesh(make_case("twisted").geometry, "coarse")    # doctest: +SKIP
    >>> fibre.num_cells, fibre.mesh.topology.dim                       # doctest: +SKIP
    (98, 2)
    """
    from dolfinx.io import gmsh as dgmsh

    s = resolve_sizes(sizes)
    check_mesh_size(geometry, s)
    if comm.rank == 0:
        with _gmsh_session("clce-fibre-rz") as gmsh:
            mesh_or_fail(comm, lambda: _build_model(gmsh, geometry, s), geometry)
            if msh_path is not None:
                gmsh.write(str(msh_path))
            data = dgmsh.model_to_mesh(gmsh.model, comm, 0, gdim=2)
    else:
        mesh_or_fail(comm, None, geometry)
        data = dgmsh.model_to_mesh(None, comm, 0, gdim=2)
    return FibreMesh(data.mesh, data.cell_tags, data.facet_tags, geometry, s)
