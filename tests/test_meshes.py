"""Tests of the mesh files: ``clce-fem mesh`` (clce_fem.cli.mesh, clce_fem.fem.meshfile) and
runs from ``--mesh-file`` (clce_fem.solvers.runner). Coarse levels only: the writes take about
a second, the runs (axisymmetric, two pressure steps) under a second each."""

from __future__ import annotations

import contextlib
import io
import json
import math
from dataclasses import asdict

import numpy as np
import pytest

pytestmark = pytest.mark.dolfinx

pytest.importorskip("mpi4py")
from mpi4py import MPI  # noqa: E402  (first: it loads the MPI library dolfinx links to)

pytest.importorskip("dolfinx")
pytest.importorskip("gmsh")

import gmsh  # noqa: E402
from dolfinx.io import XDMFFile  # noqa: E402

from clce_fem.cli import inflate as inflate_command  # noqa: E402
from clce_fem.cli import main as cli  # noqa: E402
from clce_fem.cli.parsers import COMMANDS  # noqa: E402
from clce_fem.fem import fibremesh as T  # noqa: E402
from clce_fem.fem import gmshmesh as B  # noqa: E402
from clce_fem.fem import meridian, meshfile  # noqa: E402
from clce_fem.fem import mesh as G  # noqa: E402
from clce_fem.model.params import Geometry  # noqa: E402
from clce_fem.model.presets import GEOMETRY  # noqa: E402
from clce_fem.output.tables import read_csv  # noqa: E402
from clce_fem.solvers import runner  # noqa: E402

TWISTED = Geometry(**GEOMETRY["twisted"])  # Table 1: rin 0.5, rout 0.85, length 15 mm
BUILD = {"3d": B.build_mesh, "axisymmetric": meridian.build_mesh}
#: A short axisymmetric programme (two pressure steps to 4 kPa).
SHORT = ["--pmax", "4", "--dp", "2", "--no-stability", "--kinematics", "axisymmetric",
         "--quiet"]


def _exit_code(argv: list[str]) -> int:
    try:
        return cli.main(argv)
    except SystemExit as err:
        return err.code


def _counts(tags) -> dict[int, int]:
    """Global number of entities per tag value (owned and ghost entities counted once per
    rank, the same on both sides of a comparison)."""
    values = np.concatenate(MPI.COMM_WORLD.allgather(np.asarray(tags.values)))
    return dict(zip(*(a.tolist() for a in np.unique(values, return_counts=True)), strict=True))


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> dict[str, tuple]:
    """The coarse 3D and axisymmetric folders written by ``clce-fem mesh``, with the line each
    printed."""
    root = tmp_path_factory.mktemp("meshes")
    made = {}
    for kind in ("3d", "axisymmetric"):
        out, text = root / f"twisted-{kind}-coarse", io.StringIO()
        with contextlib.redirect_stdout(text):
            assert cli.main(["mesh", "--kinematics", kind, "--mesh", "coarse",
                             "--output", str(out)]) == 0
        made[kind] = (out, text.getvalue())
    return made


def test_mesh_is_a_command(capsys) -> None:
    assert "mesh" in cli.HANDLERS and "mesh" in COMMANDS
    assert _exit_code(["mesh", "--help"]) == 0
    assert "--kinematics" in capsys.readouterr().out


@pytest.mark.parametrize("kind", ["3d", "axisymmetric"])
def test_mesh_writes_the_folder(folders, kind) -> None:
    out, printed = folders[kind]
    files = [out / n for n in ("mesh.msh", "mesh.xdmf", "mesh.h5", "mesh.geo_unrolled",
                               "mesh.json")]
    assert all(f.is_file() and f.stat().st_size > 0 for f in files)
    assert len(printed.strip().splitlines()) == 1 and printed.startswith("files: ")
    assert all(str(out / n) in printed for n in ("mesh.msh", "mesh.xdmf", "mesh.geo_unrolled",
                                                 "mesh.json"))
    ref = BUILD[kind](TWISTED, "coarse")
    meta = json.loads((out / "mesh.json").read_text())
    assert (meta["kinematics"], meta["level"], meta["units"]) == (kind, "coarse", "mm")
    assert meta["geometry"] == asdict(TWISTED) and meta["cells"] == ref.num_cells
    assert meta["sizes"] == asdict(G.LEVELS["coarse"])
    names = set(T.PHYSICAL_NAMES) | ({"axis"} if kind == "axisymmetric" else set())
    assert meta["tags"] == {n: meridian.PHYSICAL_NAMES[n] for n in names}
    geo_text = (out / "mesh.geo_unrolled").read_text()
    assert all(f'("{n}")' in geo_text for n in names)  # the physical groups, by name


@pytest.mark.parametrize("kind", ["3d", "axisymmetric"])
def test_msh_and_xdmf_read_back(folders, kind) -> None:
    out, _ = folders[kind]
    ref = BUILD[kind](TWISTED, "coarse")
    back = meshfile.read_fibre_mesh(out / "mesh.msh")
    assert back.kinematics == kind and back.level == "coarse" and back.geometry == TWISTED
    assert back.num_cells == ref.num_cells and back.num_vertices == ref.num_vertices
    assert _counts(back.facet_tags) == _counts(ref.facet_tags)
    assert _counts(back.cell_tags) == _counts(ref.cell_tags)
    assert np.allclose(back.mesh.geometry.x, ref.mesh.geometry.x, atol=1e-12)
    with XDMFFile(MPI.COMM_WORLD, str(out / "mesh.xdmf"), "r") as f:
        msh = f.read_mesh()
        msh.topology.create_connectivity(msh.topology.dim - 1, msh.topology.dim)
        facets = f.read_meshtags(msh, name="facet_tags")
    assert msh.topology.index_map(msh.topology.dim).size_global == ref.num_cells
    assert _counts(facets) == _counts(ref.facet_tags)


def test_a_users_gmsh_mesh_is_read_by_names(folders, tmp_path) -> None:
    """gmsh's own mesh of the written ``.geo_unrolled`` (new group ids, no mesh.json): the tags
    come back renumbered by name and the geometry from the nodes."""
    mine = tmp_path / "mine.msh"
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(folders["axisymmetric"][0] / "mesh.geo_unrolled"))
        assert gmsh.model.getPhysicalGroups(1)[0][1] != T.INNER  # gmsh renumbered them
        gmsh.model.mesh.generate(2)
        gmsh.write(str(mine))
    finally:
        gmsh.finalize()
    back = meshfile.read_fibre_mesh(mine)
    assert back.kinematics == "axisymmetric" and back.level is None and back.sizes is None
    assert back.geometry == TWISTED
    assert set(_counts(back.facet_tags)) == set(meridian.PHYSICAL_NAMES.values()) - {1, 2}
    assert set(_counts(back.cell_tags)) == {T.FIBRE, T.CAP}


def test_run_from_the_file_is_the_run_from_the_level(folders, tmp_path) -> None:
    msh = folders["axisymmetric"][0] / "mesh.msh"
    level, from_file = tmp_path / "level", tmp_path / "file"
    assert inflate_command.main([*SHORT, "--mesh", "coarse", "--output", str(level)]) == 0
    assert inflate_command.main([*SHORT, "--mesh-file", str(msh),
                                 "--output", str(from_file)]) == 0
    a, b = read_csv(level / "results.csv"), read_csv(from_file / "results.csv")
    assert len(a) == len(b) == 3
    for ra, rb in zip(a, b, strict=True):
        for key, value in ra.items():
            if key == "wall_time_s":
                continue
            if isinstance(value, float) and math.isfinite(value):
                assert rb[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
            else:
                assert rb[key] == value, key
    record = json.loads((from_file / "run.json").read_text())
    assert record["mesh_file"] == str(msh.resolve()) and record["mesh_level"] == "coarse"
    assert record["mesh"]["cells"] == json.loads((level / "run.json").read_text())[
        "mesh"]["cells"]


def test_check_options_with_a_file(folders) -> None:
    msh = folders["axisymmetric"][0] / "mesh.msh"
    assert runner.check_options("axisymmetric", None, None, msh) == (None, "none")
    assert runner.check_options("3d", None, None, msh) == (None, "axisymmetric")


@pytest.mark.parametrize(("argv", "words"), [
    (["--kinematics", "3d", "--mesh-file", "AXI"], ["mesh_file", "axisymmetric", "3d"]),
    (["--kinematics", "axisymmetric", "--mesh", "coarse", "--mesh-file", "AXI"],
     ["--mesh", "--mesh-file"]),
    (["--kinematics", "axisymmetric", "--mesh-file", "MISSING"], ["mesh_file", "no such file"]),
    (["--kinematics", "axisymmetric", "--mesh-file", "AXI", "--rout", "0.9"],
     ["rout", "0.85"]),
    (["--kinematics", "axisymmetric", "--mesh-file", "TEXT"], ["mesh_file", "gmsh"]),
])
def test_bad_mesh_files_exit_2(folders, tmp_path, capsys, argv, words) -> None:
    text = tmp_path / "notes.msh"
    text.write_text("not a mesh\n")
    where = {"AXI": str(folders["axisymmetric"][0] / "mesh.msh"),
             "MISSING": str(tmp_path / "missing.msh"), "TEXT": str(text)}
    argv = [where.get(a, a) for a in argv]
    assert _exit_code(["inflate", *argv, "--quiet", "--output", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: "), err
    assert all(w in err for w in words), err


@pytest.mark.parametrize(("argv", "words"), [
    (["--kinematics", "axisymmetric", "--mesh", "coarse-p2"], ["mesh", "axisymmetric"]),
    (["--kinematics", "3d", "--mesh", "ultra"], ["mesh", "3d", "coarse"]),
    (["--kinematics", "membrane"], ["kinematics"]),
    (["--rin", "0.9"], ["rout", "rin"]),
])
def test_bad_mesh_command_exits_2(tmp_path, capsys, argv, words) -> None:
    assert _exit_code(["mesh", *argv, "--output", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: "), err
    assert all(w in err for w in words), err
    assert not (tmp_path / "m" / "mesh.msh").exists()
