"""What a thin wall changes: the axial mesh sizes, the plug's radial grading and Newton's
absolute tolerance, all from the wall's aspect ratio ``h/R`` (``h = rout - rin``, ``R = rout``).

A wall is *thin* below :data:`THIN_WALL_RATIO` (``h/R < 1/8``); thicker walls (the paper's
fibres have ``h/R = 0.41``) keep their level's sizes and the solver's tolerance unchanged. On a
thin wall

* the clamp and the plug bend the wall over the shell's boundary-layer length
  ``l_b = sqrt(R h)`` (:func:`boundary_layer`), much shorter than the levels' end layers: the end
  layer length becomes ``min(end_size, 2 l_b / n_wall)``, i.e. ``n_wall / 2`` layers per ``l_b``
  (the level's radial resolution sets its axial one), and the mid-fibre length
  ``min(axial_size, MID_TO_END * end)``, graded geometrically between them as on thick walls
  (:func:`wall_sizes`, used by :func:`clce_fem.fem.mesh.axial_segments`, so the 3D and the
  meridian meshes agree). Near the ends the element aspect ratio is then at most
  ``2 sqrt(R/h)``, in the middle ``2 MID_TO_END sqrt(R/h)``; the layer count grows like
  ``log(R/h)`` in the graded segments and ``sqrt(R/h)`` in the clamp and cap;
* the plug's radial elements (meridian mesh) have the wall's radial size ``h/n_wall`` at the bore
  and grow geometrically towards the axis up to the end layer length (:func:`plug_divisions`)
  instead of staying uniform (``n_wall R/h`` of them);
* the residual's round-off floor (``eps ||K|| ||u||``: the through-wall stiffness and the tip
  load's stretch both grow like ``R/h``) rises above the default absolute tolerance of
  ``1e-9`` mN, so Newton stagnates just above it; the tolerance is scaled by ``(R/(8 h))^2``,
  the floor's measured growth on these meshes (:func:`wall_atol`; validation/REPORT.md, the
  thin-wall section).

NumPy only. Units: mm, mN.

Examples
--------
>>> from clce_fem import make_case
>>> from clce_fem.fem.mesh import LEVELS
>>> from clce_fem.fem.thinwall import is_thin, wall_sizes
>>> thin = make_case("longitudinal", rin=0.84, rout=0.85).geometry
>>> is_thin(make_case("twisted").geometry), is_thin(thin)
(False, True)
>>> s = wall_sizes(thin, LEVELS["coarse"])
>>> round(s.end_size, 4), round(s.axial_size, 4)
(0.0922, 0.3688)
"""

from __future__ import annotations

import math
from dataclasses import replace

from clce_fem.model.params import Geometry

#: Walls with ``h/R`` below this are thin (the rules of the module docstring apply).
THIN_WALL_RATIO: float = 1 / 8
#: On a thin wall, the mid-fibre layer length at most this many end layer lengths.
MID_TO_END: float = 4.0
#: Newton's absolute tolerance grows like ``(THIN_WALL_RATIO R/h)`` to this power.
ATOL_EXPONENT: float = 2.0


def wall_ratio(geometry: Geometry) -> float:
    """The wall's aspect ratio ``h/R = (rout - rin)/rout``.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.thinwall import wall_ratio
    >>> round(wall_ratio(make_case("twisted").geometry), 3)
    0.412
    """
    return geometry.wall / geometry.rout


def is_thin(geometry: Geometry) -> bool:
    """Whether the wall is thin: ``h/R <`` :data:`THIN_WALL_RATIO`.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.thinwall import is_thin
    >>> is_thin(make_case("twisted", rin=0.8, rout=0.85).geometry)
    True
    """
    return wall_ratio(geometry) < THIN_WALL_RATIO


def boundary_layer(geometry: Geometry) -> float:
    """The shell's bending boundary-layer length ``sqrt(R h)`` (mm) at a clamp or a plug.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.thinwall import boundary_layer
    >>> round(boundary_layer(make_case("twisted", rin=0.84, rout=0.85).geometry), 4)
    0.0922
    """
    return math.sqrt(geometry.rout * geometry.wall)


def wall_sizes(geometry: Geometry, sizes):
    """The sizes a mesh of ``geometry`` is made with: ``sizes`` on a thick wall, the thin-wall
    axial lengths (module docstring) on a thin one.

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes
        The level's resolution.

    Returns
    -------
    MeshSizes
        ``sizes`` itself when the wall is thick or the rule does not shorten its layers.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.mesh import LEVELS
    >>> from clce_fem.fem.thinwall import wall_sizes
    >>> wall_sizes(make_case("twisted").geometry, LEVELS["coarse"]) is LEVELS["coarse"]
    True
    >>> s = wall_sizes(make_case("twisted", rin=0.8, rout=0.85).geometry, LEVELS["default"])
    >>> round(s.end_size, 4), round(s.axial_size, 4)
    (0.1374, 0.5)
    """
    if not is_thin(geometry):
        return sizes
    end = min(sizes.end_size, 2 * boundary_layer(geometry) / sizes.n_wall)
    mid = min(sizes.axial_size, MID_TO_END * end)
    if end >= sizes.end_size and mid >= sizes.axial_size:
        return sizes
    return replace(sizes, axial_size=mid, end_axial_size=end)


def plug_divisions(geometry: Geometry, sizes) -> tuple[int, float]:
    """The plug's radial elements on ``[0, rin]`` and their size ratio (axis to bore).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    sizes : MeshSizes
        The level's resolution (the thin-wall rule is applied here).

    Returns
    -------
    tuple of (int, float)
        ``(n, ratio)``: uniform elements of the wall's radial size ``h/n_wall`` (``ratio`` 1)
        on a thick wall; on a thin one elements growing from ``h/n_wall`` at the bore to at
        most the end layer length at the axis, each ``ratio < 1`` times the previous one
        going from the axis to the bore.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.mesh import LEVELS
    >>> from clce_fem.fem.thinwall import plug_divisions
    >>> plug_divisions(make_case("twisted").geometry, LEVELS["coarse"])
    (3, 1.0)
    >>> n, ratio = plug_divisions(make_case("twisted", rin=0.84, rout=0.85).geometry,
    ...                           LEVELS["coarse"])
    >>> n, round(ratio, 3)
    (29, 0.901)
    """
    g, h_wall = geometry, geometry.wall / sizes.n_wall
    uniform = max(2, math.ceil(g.rin / h_wall - 1e-9))
    if not is_thin(g):
        return uniform, 1.0
    h_axis = max(h_wall, wall_sizes(g, sizes).end_size)
    if math.isclose(h_axis, h_wall):
        return uniform, 1.0
    # n from the integral of dR / h(R) with h linear in R, as for the axial layers
    n = max(2, math.ceil(g.rin * math.log(h_axis / h_wall) / (h_axis - h_wall) - 1e-9))
    return n, (h_wall / h_axis) ** (1 / (n - 1))


def wall_atol(geometry: Geometry, atol: float) -> float:
    """Newton's absolute tolerance (mN) for ``geometry``: ``atol`` on a thick wall, scaled by
    ``(THIN_WALL_RATIO R/h)^ATOL_EXPONENT`` on a thin one (module docstring).

    Parameters
    ----------
    geometry : Geometry
        The fibre (mm).
    atol : float
        The thick-wall tolerance (mN).

    Returns
    -------
    float

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.thinwall import wall_atol
    >>> wall_atol(make_case("twisted").geometry, 1e-9)
    1e-09
    >>> f"{wall_atol(make_case('twisted', rin=0.84, rout=0.85).geometry, 1e-9):.2g}"
    '1.1e-07'
    """
    if not is_thin(geometry):
        return atol
    return atol * (THIN_WALL_RATIO / wall_ratio(geometry)) ** ATOL_EXPONENT


def wall_options(options, geometry: Geometry):
    """Solver options with Newton's absolute tolerance set by :func:`wall_atol`.

    Parameters
    ----------
    options : SolverOptions
        The options (their ``atol`` is the thick-wall tolerance).
    geometry : Geometry
        The fibre (mm).

    Returns
    -------
    SolverOptions
        ``options`` itself on a thick wall, else a copy.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.fem.numerics import SolverOptions
    >>> from clce_fem.fem.thinwall import wall_options
    >>> opts = SolverOptions()
    >>> wall_options(opts, make_case("twisted").geometry) is opts
    True
    >>> wall_options(opts, make_case("twisted", rin=0.8, rout=0.85).geometry).atol > opts.atol
    True
    """
    atol = wall_atol(geometry, options.atol)
    return options if atol == options.atol else replace(options, atol=atol)
