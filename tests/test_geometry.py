"""Tests of the fibre mesh (clce_fem.fem.mesh): volumes, areas, tags, node planes, levels, I/O.

The wall and plug are polyhedra whose boundary nodes lie on the circles, equally spaced
(``n_circ`` of them), so their volumes and areas equal the regular-``n_circ``-gon values exactly
(to round-off): those are the reference values, not the circle's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytestmark = pytest.mark.dolfinx

pytest.importorskip("mpi4py")
from mpi4py import MPI  # noqa: E402  (first: it loads the MPI library dolfinx links to)

pytest.importorskip("dolfinx")
pytest.importorskip("gmsh")

import dolfinx.fem  # noqa: E402
import dolfinx.mesh  # noqa: E402
import gmsh  # noqa: E402
import ufl  # noqa: E402

from clce_fem.fem import fibremesh as T  # noqa: E402
from clce_fem.fem import gmshmesh as B  # noqa: E402
from clce_fem.fem import mesh as G  # noqa: E402
from clce_fem.model.params import Geometry, ParameterError  # noqa: E402
from clce_fem.model.presets import GEOMETRY  # noqa: E402

TWISTED = Geometry(**GEOMETRY["twisted"])  # Table 1: rin 0.5, rout 0.85, length 15 mm


def polygon_area(r: float, n: int) -> float:
    """Area (mm^2) of the regular n-gon inscribed in the circle of radius r (mm)."""
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


def polygon_perimeter(r: float, n: int) -> float:
    """Perimeter (mm) of the regular n-gon inscribed in the circle of radius r (mm)."""
    return 2 * n * r * math.sin(math.pi / n)


def integrate(fm: T.FibreMesh, measure: str, tag: int | None = None) -> float:
    """Volume (mm^3, ``dx``) or area (mm^2, ``ds``) of a tagged group (all when ``tag`` None)."""
    data = fm.cell_tags if measure == "dx" else fm.facet_tags
    m = ufl.Measure(measure, domain=fm.mesh, subdomain_data=data)
    form = 1.0 * (m if tag is None else m(tag))
    local = dolfinx.fem.assemble_scalar(dolfinx.fem.form(form))
    return fm.mesh.comm.allreduce(local, op=MPI.SUM)


@pytest.fixture(scope="module")
def coarse() -> T.FibreMesh:
    return B.build_mesh(TWISTED, "coarse", comm=MPI.COMM_WORLD)


def test_volumes_are_the_polygon_values(coarse: T.FibreMesh) -> None:
    g, n = TWISTED, G.LEVELS["coarse"].n_circ
    fibre = (polygon_area(g.rout, n) - polygon_area(g.rin, n)) * g.length
    cap = polygon_area(g.rin, n) * g.cap_length
    assert integrate(coarse, "dx", T.FIBRE) == pytest.approx(fibre, rel=1e-10)
    assert integrate(coarse, "dx", T.CAP) == pytest.approx(cap, rel=1e-10)
    # and the polygon is within its faceting error of the true circle: 1 - sin(x)/x, x = 2pi/n
    assert fibre == pytest.approx(math.pi * (g.rout**2 - g.rin**2) * g.length, rel=0.03)


def test_pressure_loaded_area(coarse: T.FibreMesh) -> None:
    g, n = TWISTED, G.LEVELS["coarse"].n_circ
    bore = polygon_perimeter(g.rin, n) * (g.length - g.clamp_length - g.cap_length)
    assert integrate(coarse, "ds", T.INNER) == pytest.approx(bore, rel=1e-10)
    assert integrate(coarse, "ds", T.CAP_INNER) == pytest.approx(polygon_area(g.rin, n), rel=1e-10)
    clamp = polygon_perimeter(g.rin, n) * g.clamp_length
    assert integrate(coarse, "ds", T.CLAMP) == pytest.approx(clamp, rel=1e-10)
    outer = polygon_perimeter(g.rout, n) * g.length
    assert integrate(coarse, "ds", T.OUTER) == pytest.approx(outer, rel=1e-10)
    end = polygon_area(g.rout, n) - polygon_area(g.rin, n)
    assert integrate(coarse, "ds", T.CLAMP_END) == pytest.approx(end, rel=1e-10)
    assert integrate(coarse, "ds", T.TIP) == pytest.approx(polygon_area(g.rout, n), rel=1e-10)


def test_every_boundary_facet_tagged_exactly_once(coarse: T.FibreMesh) -> None:
    mesh, tags, comm = coarse.mesh, coarse.facet_tags, coarse.mesh.comm
    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(tdim - 1, tdim)
    owned = mesh.topology.index_map(tdim - 1).size_local
    boundary = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    tagged = tags.indices[tags.indices < owned]
    assert np.unique(tags.indices).size == tags.indices.size
    assert np.array_equal(np.sort(tagged), np.sort(boundary[boundary < owned]))
    values = set().union(*comm.allgather(set(np.unique(tags.values).tolist())))
    assert values == {T.INNER, T.CAP_INNER, T.OUTER, T.CLAMP, T.CLAMP_END, T.TIP}
    groups = sum(integrate(coarse, "ds", t) for t in sorted(values))
    assert groups == pytest.approx(integrate(coarse, "ds"), rel=1e-12)
    cells = set().union(*comm.allgather(set(np.unique(coarse.cell_tags.values).tolist())))
    assert cells == {T.FIBRE, T.CAP}
    assert coarse.cell_tags.indices.size == mesh.topology.index_map(tdim).size_local


def test_no_facet_in_two_gmsh_groups() -> None:
    # gmsh level: no triangle of one physical group repeats one of another (dolfinx would hide it)
    with B._gmsh_session("check") as gm:
        B._build_model(gm, TWISTED, G.LEVELS["coarse"])
        seen: set[tuple[int, ...]] = set()
        total = 0
        for dim, tag in gm.model.getPhysicalGroups(2):
            for entity in gm.model.getEntitiesForPhysicalGroup(dim, tag):
                types, _, nodes = gm.model.mesh.getElements(2, entity)
                assert list(types) == [2]  # 3-node triangles only
                tri = np.sort(nodes[0].reshape(-1, 3), axis=1)
                seen |= {tuple(t) for t in tri}
                total += len(tri)
        assert len(seen) == total
        assert list(gm.model.mesh.getElementTypes(3)) == [4]  # 4-node tetrahedra only


def test_mid_length_circle_is_made_of_nodes(coarse: T.FibreMesh) -> None:
    g, n = TWISTED, G.LEVELS["coarse"].n_circ
    x = np.concatenate(coarse.mesh.comm.allgather(coarse.mesh.geometry.x))
    on = np.isclose(x[:, 2], 0.5 * g.length, atol=1e-12) & np.isclose(
        np.hypot(x[:, 0], x[:, 1]), g.rout, atol=1e-12)
    x = np.unique(np.round(x[on], 12), axis=0)  # nodes shared between ranks counted once
    angles = np.sort(np.mod(np.arctan2(x[:, 1], x[:, 0]), 2 * np.pi))
    assert angles.size == n
    assert np.allclose(np.diff(angles), 2 * np.pi / n, atol=1e-9)


@pytest.mark.parametrize("level", list(G.LEVELS))
def test_each_level_builds(level: str) -> None:
    fm = B.build_mesh(TWISTED, level)
    assert fm.mesh.topology.cell_name() == "tetrahedron"
    assert fm.num_cells == pytest.approx(G.estimate_cells(TWISTED, level), rel=0.05)
    assert fm.sizes == G.LEVELS[level] and fm.geometry == TWISTED
    assert not gmsh.isInitialized()  # gmsh finalised after the call


def test_odd_circumference_and_no_clamp() -> None:
    g, n = Geometry(1.15, 1.5, 13.0, clamp_length=0.0, cap_length=0.5), 10
    fm = B.build_mesh(g, G.MeshSizes(n_wall=1, n_circ=n, axial_size=1.5))
    fibre = (polygon_area(g.rout, n) - polygon_area(g.rin, n)) * g.length
    assert integrate(fm, "dx", T.FIBRE) == pytest.approx(fibre, rel=1e-10)
    assert T.CLAMP not in fm.facet_tags.values
    bore = polygon_perimeter(g.rin, n) * (g.length - g.cap_length)
    assert integrate(fm, "ds", T.INNER) == pytest.approx(bore, rel=1e-10)


def test_axial_grading() -> None:
    s, g = G.LEVELS["default"], TWISTED
    segs = G.axial_segments(g, s)
    assert [z0 for z0, _, _ in segs] == [0.0, g.clamp_length, 0.5 * g.length,
                                         g.length - g.cap_length]
    for z0, z1, heights in segs:
        assert heights[-1] == pytest.approx(1.0) and np.all(np.diff(heights) > 0)
        dz = np.diff(np.concatenate([[0.0], heights])) * (z1 - z0)
        assert dz.max() <= s.axial_size * 1.01 and dz.min() >= s.end_size * 0.8


def test_write_read_round_trip(tmp_path, coarse: T.FibreMesh) -> None:
    path = B.write_msh(TWISTED, "coarse", tmp_path / "sub" / "twisted_coarse.msh")
    assert path.is_file() and not gmsh.isInitialized()
    back = B.read_mesh(path, MPI.COMM_WORLD)
    assert back.num_cells == coarse.num_cells and back.num_vertices == coarse.num_vertices
    assert back.geometry == TWISTED  # recovered from the node coordinates
    for tag in (T.INNER, T.OUTER, T.TIP):
        assert integrate(back, "ds", tag) == pytest.approx(integrate(coarse, "ds", tag))


def test_user_gmsh_session_survives() -> None:
    gmsh.initialize()
    try:
        gmsh.model.add("mine")
        B.build_mesh(TWISTED, "coarse")
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "mine"
    finally:
        gmsh.finalize()


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"n_wall": 0, "n_circ": 16, "axial_size": 1.0}, "n_wall"),
    ({"n_wall": 2.5, "n_circ": 16, "axial_size": 1.0}, "n_wall"),
    ({"n_wall": 2, "n_circ": 7, "axial_size": 1.0}, "n_circ"),
    ({"n_wall": 2, "n_circ": 16, "axial_size": 0.0}, "axial_size"),
    ({"n_wall": 2, "n_circ": 16, "axial_size": float("nan")}, "axial_size"),
    ({"n_wall": 2, "n_circ": 16, "axial_size": "big"}, "axial_size"),
    ({"n_wall": 2, "n_circ": 16, "axial_size": 1.0, "end_axial_size": -0.1}, "end_axial_size"),
])
def test_bad_sizes_raise(kwargs: dict, name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        G.MeshSizes(**kwargs)


def test_bad_level_and_too_big_mesh_raise(tmp_path) -> None:
    with pytest.raises(ParameterError, match="sizes"):
        B.build_mesh(TWISTED, "medium")
    huge = G.MeshSizes(n_wall=20, n_circ=400, axial_size=0.01)
    with pytest.raises(ParameterError, match="cells"):
        B.build_mesh(TWISTED, huge)
    with pytest.raises(ParameterError, match="cells"):
        B.write_msh(TWISTED, huge, tmp_path / "huge.msh")
    assert not (tmp_path / "huge.msh").exists() and not gmsh.isInitialized()


def test_curved_level_puts_the_surfaces_on_the_cylinders() -> None:
    """``coarse-p2``: quadratic tetrahedra whose nodes (edge midpoints included) lie on the
    bore and outer cylinders, so the fibre's volume is the annulus' to the quadrature and
    geometry error of a curved P2 map (far below the inscribed polygon's)."""
    g, n = Geometry(1.15, 1.5, 13.0, clamp_length=0.0, cap_length=0.5), 10
    sizes = G.resolve_sizes("coarse-p2")
    assert sizes == G.MeshSizes(**{**G.LEVELS["coarse"].__dict__, "order": 2})
    fm = B.build_mesh(g, G.MeshSizes(n_wall=1, n_circ=n, axial_size=1.5, order=2))
    assert fm.mesh.geometry.cmaps[0].degree == 2
    x = fm.mesh.geometry.x
    for tag, radius in ((T.OUTER, g.rout), (T.INNER, g.rin)):
        facets = fm.facet_tags.find(tag)
        nodes = dolfinx.mesh.entities_to_geometry(fm.mesh, 2, facets).reshape(-1)
        assert nodes.size == 6 * facets.size  # six nodes per quadratic triangle
        assert np.allclose(np.hypot(x[nodes, 0], x[nodes, 1]), radius, rtol=1e-9)
    exact = math.pi * (g.rout**2 - g.rin**2) * g.length
    straight = (polygon_area(g.rout, n) - polygon_area(g.rin, n)) * g.length
    curved = integrate(fm, "dx", T.FIBRE)
    assert abs(curved / exact - 1) < 0.02 * abs(straight / exact - 1)
    with pytest.raises(ParameterError, match="order"):
        G.MeshSizes(n_wall=1, n_circ=10, axial_size=1.0, order=3)


def test_polygon_area_defect():
    """The inscribed n-gon's missing area: 1 - sin(2 pi/n)/(2 pi/n), falling like 1/n^2."""
    assert G.polygon_area_defect(24) == pytest.approx(0.011384, rel=1e-4)
    assert G.polygon_area_defect(48) == pytest.approx(G.polygon_area_defect(24) / 4, rel=1e-2)
