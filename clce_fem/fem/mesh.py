"""Tetrahedral mesh of the hollow fibre, its adhesive end cap and the clamp (gmsh -> DOLFINx).

The fibre is a tube ``rin < rho < rout``, ``0 < z < length`` (mm) along the z axis. The bore is
sealed at ``z = length`` by an adhesive plug ``rho < rin``, ``length - cap_length < z < length``
bonded to the wall (one conforming mesh), and a needle is glued into the bore over
``0 < z < clamp_length``: the solver holds the bore surface there (``CLAMP``) and the end
annulus ``z = 0`` (``CLAMP_END``) fixed. The bore between clamp and cap (``INNER``) and the
plug's inner face (``CAP_INNER``) carry the pressure.

How the mesh is made (built-in gmsh kernel): the annular cross-section at ``z = 0`` is cut into
four annular sectors, each a transfinite ``n_wall x n_k`` grid (``sum n_k = n_circ``, the sector
angles chosen so the ``n_circ`` boundary nodes are equally spaced), split into triangles with
alternating diagonals. It is extruded along z in segments ``[0, clamp_length]``,
``[clamp_length, length/2]``, ``[length/2, length - cap_length]`` and
``[length - cap_length, length]``; gmsh extrusion *without* ``recombine`` subdivides every prism
into three tetrahedra (conformingly), so the wall has exactly ``n_wall`` tets through the
thickness, ``n_circ`` around and controlled axial layers, all linear tets, no prisms. The
plug's disk at ``z = length - cap_length`` is an unstructured triangulation (size = the bore's
circumferential spacing) extruded with the last wall segment, so it shares the wall's nodes.
The segment ends make ``z = clamp_length``, ``length/2`` and ``length - cap_length`` node
planes: the mid-length circle ``rho = rout, z = length/2`` consists of ``n_circ`` mesh nodes.

Axial layers are ``axial_size`` (mm) long in the middle of the fibre and graded geometrically to
``end_axial_size`` towards the clamp edge and the cap, where the clamp and plug concentrate
strain; the clamp and cap segments are uniform at ``end_axial_size``.

gmsh runs on rank 0 only; :func:`dolfinx.io.gmsh.model_to_mesh` distributes the mesh. Physical
groups are the module constants below (names in :data:`PHYSICAL_NAMES`). The mesh files
(``clce-fem mesh``, runs from ``--mesh-file``) are :mod:`clce_fem.fem.meshfile`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mpi4py import MPI

import numpy as np

from clce_fem.model.params import Geometry, ParameterError

if TYPE_CHECKING:
    import dolfinx.mesh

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
#: Refuse meshes estimated above this many tetrahedra on any machine (see :func:`max_cells`).
MAX_CELLS: int = 5_000_000
#: Memory (bytes) per tetrahedron of the 3D solve: a coarse twisted run (5376 cells, 28811
#: unknowns, MUMPS LU) peaks at 560 MB, ~85 kB per cell above the libraries' ~100 MB; rounded
#: up, since the LU factors per cell grow with the cross-section (~75 kB alone at ``fine``).
BYTES_PER_CELL: int = 100_000


@dataclass(frozen=True)
class MeshSizes:
    """Mesh resolution: ``n_wall`` tets through the wall, ``n_circ`` around the circumference,
    axial layer length ``axial_size`` (mm) mid-fibre, graded to ``end_axial_size`` (mm; ``None``:
    uniform ``axial_size``) at the clamp and cap ends. ``order``: the geometry's polynomial
    degree, 1 (straight-sided tetrahedra: the bore and the outer surface are inscribed
    polygons) or 2 (quadratic tetrahedra whose edge midpoints lie on the cylinders, so the
    surfaces are curved; the P2 displacement is then isoparametric).
    """

    n_wall: int
    n_circ: int
    axial_size: float
    end_axial_size: float | None = None
    order: int = 1

    def __post_init__(self) -> None:
        if self.order not in (1, 2):
            raise ParameterError(f"order = {self.order!r} is out of range: allowed 1 or 2 "
                                 "(the mesh geometry's degree)")
        for name, value, low in (("n_wall", self.n_wall, 1), ("n_circ", self.n_circ, 8)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ParameterError(f"{name} = {value!r} is out of range: allowed integer "
                                     f"{name} >= {low}")
        for name, value in (("axial_size", self.axial_size),
                            ("end_axial_size", self.end_axial_size)):
            if name == "end_axial_size" and value is None:
                continue
            try:
                ok = math.isfinite(float(value)) and float(value) > 0
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ParameterError(f"{name} = {value!r} is out of range: allowed "
                                     f"0 < {name} < inf (mm)")

    @property
    def end_size(self) -> float:
        """Axial layer length (mm) at the clamp and cap ends."""
        return self.axial_size if self.end_axial_size is None else float(self.end_axial_size)


#: Named resolutions (to be tuned by the convergence study; keep them all here).
LEVELS: dict[str, MeshSizes] = {
    "coarse": MeshSizes(n_wall=2, n_circ=16, axial_size=1.0, end_axial_size=0.5),
    "default": MeshSizes(n_wall=3, n_circ=24, axial_size=0.5, end_axial_size=0.25),
    "fine": MeshSizes(n_wall=4, n_circ=32, axial_size=0.35, end_axial_size=0.175),
}


#: Suffix of a level name that asks for its quadratic (curved) geometry, e.g. ``default-p2``.
CURVED_SUFFIX: str = "-p2"


def polygon_area_defect(n_circ: int) -> float:
    """Relative area a straight-sided mesh loses on a circle: a regular ``n_circ``-gon inscribed
    in it has ``1 - sin(2 pi/n) / (2 pi/n)`` less area (dimensionless; 0 on curved meshes). The
    straight-sided meshes' diameter strains are low by about this much (validation/REPORT.md)."""
    a = 2 * math.pi / n_circ
    return 1 - math.sin(a) / a


def level_names() -> tuple[str, ...]:
    """Every mesh level name: the :data:`LEVELS` and their curved variants (``coarse-p2``...)."""
    return tuple(LEVELS) + tuple(name + CURVED_SUFFIX for name in LEVELS)


def resolve_sizes(sizes: MeshSizes | str) -> MeshSizes:
    """``sizes`` itself, or the :data:`LEVELS` entry of that name; ``<level>-p2`` is the same
    level with quadratic geometry (``order = 2``)."""
    if isinstance(sizes, MeshSizes):
        return sizes
    if isinstance(sizes, str) and sizes in LEVELS:
        return LEVELS[sizes]
    if isinstance(sizes, str) and sizes.removesuffix(CURVED_SUFFIX) in LEVELS:
        return replace(LEVELS[sizes.removesuffix(CURVED_SUFFIX)], order=2)
    raise ParameterError(f"sizes = {sizes!r} is out of range: allowed a MeshSizes or one of "
                         + " | ".join(level_names()))


@dataclass
class FibreMesh:
    """The distributed mesh with its cell tags (:data:`FIBRE`, :data:`CAP`), facet tags
    (:data:`INNER` ... :data:`TIP`) and the geometry (mm) it discretises.
    """

    mesh: dolfinx.mesh.Mesh
    cell_tags: dolfinx.mesh.MeshTags
    facet_tags: dolfinx.mesh.MeshTags
    geometry: Geometry
    sizes: MeshSizes | None = None

    @property
    def num_cells(self) -> int:
        """Global number of tetrahedra."""
        return self.mesh.topology.index_map(self.mesh.topology.dim).size_global

    @property
    def num_vertices(self) -> int:
        """Global number of mesh vertices."""
        return self.mesh.topology.index_map(0).size_global


# --- axial layering --------------------------------------------------------------------------


def _n_layers(span: float, h0: float, h1: float) -> int:
    """Number of axial layers over ``span`` grading from length ``h0`` to ``h1`` (mm)."""
    if math.isclose(h0, h1):
        return max(1, math.ceil(span / h0 - 1e-9))
    a = math.log(h1 / h0)  # n = integral of dz / h(z), h linear
    return max(1, math.ceil(span * a / (h1 - h0) - 1e-9))


def _graded(span: float, h0: float, h1: float) -> list[float]:
    """Cumulative layer heights (fractions of ``span``, last 1.0) grading geometrically from
    layer length ``h0`` at the start to ``h1`` at the end (mm); uniform when ``h0 == h1``.
    """
    n = _n_layers(span, h0, h1)
    if math.isclose(h0, h1):
        return [(k + 1) / n for k in range(n)]
    a = math.log(h1 / h0)
    return [math.expm1(a * (k + 1) / n) / math.expm1(a) for k in range(n)]


def axial_segments(geometry: Geometry, sizes: MeshSizes) -> list[tuple[float, float, list[float]]]:
    """The extrusion segments ``(z0, z1, cumulative heights)`` (mm, fractions of ``z1 - z0``).

    The clamp segment is left out when ``clamp_length == 0``.
    """
    g, h, he = geometry, sizes.axial_size, sizes.end_size
    zc, zm, zp = g.clamp_length, 0.5 * g.length, g.length - g.cap_length
    segs = [(zc, zm, _graded(zm - zc, he, h)), (zm, zp, _graded(zp - zm, h, he)),
            (zp, g.length, _graded(g.cap_length, he, he))]
    if zc > 0:
        segs.insert(0, (0.0, zc, _graded(zc, he, he)))
    return segs


def _sector_counts(n_circ: int) -> list[int]:
    """Elements on each of the four quarter arcs (sum ``n_circ``, each below half the circle)."""
    return [n_circ // 4 + (1 if k < n_circ % 4 else 0) for k in range(4)]


def estimate_cells(geometry: Geometry, sizes: MeshSizes | str) -> int:
    """Number of tetrahedra the mesh will have (exact for the wall, ~5 % for the plug),
    counted from the sizes alone (no list of layers: cheap for any size)."""
    s = resolve_sizes(sizes)
    g, h, he = geometry, s.axial_size, s.end_size
    zc, zm, zp = g.clamp_length, 0.5 * g.length, g.length - g.cap_length
    cap_layers = _n_layers(g.cap_length, he, he)
    layers = (_n_layers(zm - zc, he, h) + _n_layers(zp - zm, h, he) + cap_layers
              + (_n_layers(zc, he, he) if zc > 0 else 0))
    disk_triangles = s.n_circ**2 / (math.sqrt(3) * math.pi)  # disk of edge 2 pi rin / n_circ
    return int(3 * 2 * s.n_wall * s.n_circ * layers + 3 * disk_triangles * cap_layers)


def machine_memory() -> int:
    """Physical memory of this machine (bytes), or its cgroup limit when lower; 0 if unknown."""
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return 0
    cgroup = Path("/sys/fs/cgroup/memory.max")
    limit = cgroup.read_text().strip() if cgroup.is_file() else "max"
    return min(total, int(limit)) if limit.isdigit() else total


def max_cells() -> int:
    """Largest mesh (tetrahedra) accepted: what fits in :func:`machine_memory` at
    :data:`BYTES_PER_CELL` (the whole machine, whatever the number of MPI ranks on it), never
    above :data:`MAX_CELLS`."""
    memory = machine_memory()
    return MAX_CELLS if memory <= 0 else min(MAX_CELLS, memory // BYTES_PER_CELL)


def check_mesh_size(geometry: Geometry, sizes: MeshSizes | str) -> int:
    """The estimated cell count of ``geometry`` (mm) at ``sizes``; raises
    :class:`ParameterError` (one line) when that mesh would not fit in memory. Runs before gmsh."""
    n, limit = estimate_cells(geometry, sizes), max_cells()
    if n > limit:
        memory = machine_memory()
        where = (f"{memory / 2**30:.1f} GiB of memory at ~{BYTES_PER_CELL // 1000} kB per cell"
                 if memory > 0 and limit < MAX_CELLS else "the hard ceiling")
        raise ParameterError(
            f"mesh size = ~{n} cells is out of range: allowed <= {limit} cells on this machine "
            f"({where}; a coarser --mesh level, a shorter fibre, or fewer n_wall/n_circ and "
            "longer axial_size/end_axial_size)")
    return n


# --- gmsh model ------------------------------------------------------------------------------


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
    """Run ``build()`` on rank 0 (``None`` elsewhere) and raise the same one-line
    :class:`ParameterError` on every rank if gmsh cannot mesh ``geometry``."""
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


# --- public API ------------------------------------------------------------------------------


def build_mesh(geometry: Geometry, sizes: MeshSizes | str = "default",
               comm: MPI.Comm = MPI.COMM_WORLD, msh_path: str | Path | None = None,
               partitioner: Any = None) -> FibreMesh:
    """Mesh ``geometry`` (mm) at resolution ``sizes`` (a :class:`MeshSizes` or a :data:`LEVELS`
    name) on ``comm``; gmsh runs on rank 0, which also writes ``msh_path`` if given.
    ``partitioner`` is passed to :func:`dolfinx.io.gmsh.model_to_mesh`.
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
    """Write the mesh of ``geometry`` at ``sizes`` to the gmsh file ``path`` (serial, no DOLFINx);
    returns the path.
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

    ``geometry`` (mm) defaults to the one recovered from the mesh: the nodes of the bore and the
    outer surface lie on the circles, so ``rin``, ``rout``, ``length``, ``cap_length`` and
    ``clamp_length`` are read off the node coordinates.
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
        from clce_fem.fem.meshfile import recover_geometry

        geometry = recover_geometry(data.mesh, data.cell_tags, data.facet_tags)
    return FibreMesh(data.mesh, data.cell_tags, data.facet_tags, geometry, None)
