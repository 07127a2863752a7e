"""The resolution of the fibre's 3D mesh: its levels and sizes, the axial layering, and the
cell count known before gmsh runs, refused when the mesh would not fit in memory. The tags and
the mesh object are :mod:`clce_fem.fem.fibremesh`, the gmsh construction
:mod:`clce_fem.fem.gmshmesh`; NumPy only.

The fibre is a tube ``rin < rho < rout``, ``0 < z < length`` (mm), clamped over
``0 < z < clamp_length`` and capped over ``length - cap_length < z < length``. Axial layers are
``axial_size`` (mm) long in the middle of the fibre and graded geometrically to
``end_axial_size`` towards the clamp edge and the cap, where the clamp and plug concentrate
strain; the clamp and cap segments are uniform at ``end_axial_size`` (:func:`axial_segments`).
On a thin wall (``h/R < 1/8``) both lengths shrink with the wall's boundary-layer length
``sqrt(R h)`` (:mod:`clce_fem.fem.thinwall`).

Examples
--------
>>> from clce_fem import make_case
>>> from clce_fem.fem.mesh import LEVELS, estimate_cells
>>> LEVELS["coarse"]
MeshSizes(n_wall=2, n_circ=16, axial_size=1.0, end_axial_size=0.5, order=1)
>>> estimate_cells(make_case("twisted").geometry, "coarse")
4557
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from clce_fem.model.params import Geometry, ParameterError

#: Refuse meshes estimated above this many tetrahedra on any machine (see :func:`max_cells`).
MAX_CELLS: int = 5_000_000
#: Memory (bytes) per tetrahedron of the 3D solve (MUMPS LU included), rounded up: the LU
#: factors per cell grow with the cross-section.
BYTES_PER_CELL: int = 100_000


@dataclass(frozen=True)
class MeshSizes:
    """The resolution of a fibre mesh.

    Parameters
    ----------
    n_wall : int
        Tetrahedra (2D: triangles) through the wall, >= 1.
    n_circ : int
        Elements around the circumference, >= 8 (unused by the meridian mesh).
    axial_size : float
        Axial layer length mid-fibre (mm).
    end_axial_size : float, optional
        Axial layer length at the clamp and cap ends (mm), graded to from ``axial_size``;
        ``None``: uniform ``axial_size``.
    order : {1, 2}
        The geometry's polynomial degree: 1, straight-sided tetrahedra (the bore and the outer
        surface are inscribed polygons), or 2, quadratic tetrahedra whose edge midpoints lie
        on the cylinders (curved surfaces; the P2 displacement is then isoparametric).

    Raises
    ------
    ParameterError
        For a value out of range (one line naming it).

    Examples
    --------
    >>> from clce_fem.fem.mesh import MeshSizes
    >>> MeshSizes(n_wall=2, n_circ=16, axial_size=1.0, end_axial_size=0.5)
    MeshSizes(n_wall=2, n_circ=16, axial_size=1.0, end_axial_size=0.5, order=1)
    >>> MeshSizes(n_wall=0, n_circ=16, axial_size=1.0)
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: n_wall = 0 is out of range: allowed integer n_wall >= 1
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
        """Axial layer length (mm) at the clamp and cap ends.

        Examples
        --------
        >>> from clce_fem.fem.mesh import MeshSizes
        >>> MeshSizes(n_wall=2, n_circ=16, axial_size=1.0).end_size
        1.0
        """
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
    """Relative area a straight-sided mesh loses on a circle.

    A regular ``n_circ``-gon inscribed in a circle has ``1 - sin(2 pi/n) / (2 pi/n)`` less
    area (0 on curved meshes). The straight-sided meshes' diameter strains are low by about
    this much (validation/REPORT.md).

    Parameters
    ----------
    n_circ : int
        Elements around the circumference.

    Returns
    -------
    float
        The area defect (dimensionless).

    Examples
    --------
    >>> from clce_fem.fem.mesh import polygon_area_defect
    >>> round(polygon_area_defect(16), 4)
    0.0255
    """
    a = 2 * math.pi / n_circ
    return 1 - math.sin(a) / a


def level_names() -> tuple[str, ...]:
    """Every 3D mesh level name: the :data:`LEVELS` and their curved variants.

    Examples
    --------
    >>> from clce_fem.fem.mesh import level_names
    >>> level_names()
    ('coarse', 'default', 'fine', 'coarse-p2', 'default-p2', 'fine-p2')
    """
    return tuple(LEVELS) + tuple(name + CURVED_SUFFIX for name in LEVELS)


def resolve_sizes(sizes: MeshSizes | str) -> MeshSizes:
    """The :class:`MeshSizes` of a level name (or ``sizes`` itself).

    Parameters
    ----------
    sizes : MeshSizes or str
        Sizes, a :data:`LEVELS` name, or ``<level>-p2``: the same level with quadratic
        geometry (``order = 2``).

    Returns
    -------
    MeshSizes

    Raises
    ------
    ParameterError
        For an unknown name.

    Examples
    --------
    >>> from clce_fem.fem.mesh import resolve_sizes
    >>> resolve_sizes("coarse-p2")
    MeshSizes(n_wall=2, n_circ=16, axial_size=1.0, end_axial_size=0.5, order=2)
    """
    if isinstance(sizes, MeshSizes):
        return sizes
    if isinstance(sizes, str) and sizes in LEVELS:
        return LEVELS[sizes]
    if isinstance(sizes, str) and sizes.removesuffix(CURVED_SUFFIX) in LEVELS:
        return replace(LEVELS[sizes.removesuffix(CURVED_SUFFIX)], order=2)
    raise ParameterError(f"sizes = {sizes!r} is out of range: allowed a MeshSizes or one of "
                         + " | ".join(level_names()))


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
    """The axial extrusion segments of the mesh.

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes
        The resolution.

    Returns
    -------
    list of (float, float, list of float)
        ``(z0, z1, cumulative heights)`` per segment: clamp (left out when
        ``clamp_length == 0``), the two halves of the free bore, the cap (mm; the heights are
        fractions of ``z1 - z0``, the last 1.0).

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.mesh import LEVELS, axial_segments
    >>> segs = axial_segments(make_case("twisted").geometry, LEVELS["coarse"])
    >>> [(z0, z1, len(heights)) for z0, z1, heights in segs]
    [(0.0, 1.0, 2), (1.0, 7.5, 10), (7.5, 14.5, 10), (14.5, 15.0, 1)]
    """
    from clce_fem.fem.thinwall import wall_sizes

    s = wall_sizes(geometry, sizes)
    g, h, he = geometry, s.axial_size, s.end_size
    zc, zm, zp = g.clamp_length, 0.5 * g.length, g.length - g.cap_length
    segs = [(zc, zm, _graded(zm - zc, he, h)), (zm, zp, _graded(zp - zm, h, he)),
            (zp, g.length, _graded(g.cap_length, he, he))]
    if zc > 0:
        segs.insert(0, (0.0, zc, _graded(zc, he, he)))
    return segs


def estimate_cells(geometry: Geometry, sizes: MeshSizes | str) -> int:
    """The number of tetrahedra the mesh will have, from the sizes alone.

    Exact for the wall, ~5 % for the plug; no list of layers is made, so it is cheap for any
    size.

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
    >>> from clce_fem.fem.mesh import estimate_cells
    >>> estimate_cells(make_case("twisted").geometry, "default")
    20075
    """
    from clce_fem.fem.thinwall import wall_sizes

    s = wall_sizes(geometry, resolve_sizes(sizes))
    g, h, he = geometry, s.axial_size, s.end_size
    zc, zm, zp = g.clamp_length, 0.5 * g.length, g.length - g.cap_length
    cap_layers = _n_layers(g.cap_length, he, he)
    layers = (_n_layers(zm - zc, he, h) + _n_layers(zp - zm, h, he) + cap_layers
              + (_n_layers(zc, he, he) if zc > 0 else 0))
    disk_triangles = s.n_circ**2 / (math.sqrt(3) * math.pi)  # disk of edge 2 pi rin / n_circ
    return int(3 * 2 * s.n_wall * s.n_circ * layers + 3 * disk_triangles * cap_layers)


def machine_memory() -> int:
    """Physical memory of this machine (bytes), or its cgroup limit when lower; 0 if unknown.

    Examples
    --------
    >>> from clce_fem.fem.mesh import machine_memory
    >>> machine_memory() > 0
    True
    """
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return 0
    cgroup = Path("/sys/fs/cgroup/memory.max")
    limit = cgroup.read_text().strip() if cgroup.is_file() else "max"
    return min(total, int(limit)) if limit.isdigit() else total


def max_cells() -> int:
    """Largest mesh (tetrahedra) accepted on this machine.

    What fits in :func:`machine_memory` at :data:`BYTES_PER_CELL` (the whole machine, whatever
    the number of MPI ranks on it), never above :data:`MAX_CELLS`.

    Examples
    --------
    >>> from clce_fem.fem.mesh import BYTES_PER_CELL, MAX_CELLS, machine_memory, max_cells
    >>> max_cells() == min(MAX_CELLS, machine_memory() // BYTES_PER_CELL)
    True
    """
    memory = machine_memory()
    return MAX_CELLS if memory <= 0 else min(MAX_CELLS, memory // BYTES_PER_CELL)


def check_mesh_size(geometry: Geometry, sizes: MeshSizes | str) -> int:
    """The estimated cell count of a mesh that fits in memory (checked before gmsh runs).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes or str
        The resolution or a level name.

    Returns
    -------
    int
        :func:`estimate_cells`.

    Raises
    ------
    ParameterError
        One line, when the mesh would be larger than :func:`max_cells`.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.mesh import check_mesh_size
    >>> check_mesh_size(make_case("twisted").geometry, "coarse")
    4557
    >>> check_mesh_size(make_case("twisted", length=1e6).geometry, "coarse")
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: mesh size = ~... cells is out of range: allowed ...
    """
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
