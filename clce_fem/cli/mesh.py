"""The ``clce-fem mesh`` command: the mesh of a fibre at a level, written as files.

``clce-fem mesh --alignment twisted --kinematics 3d --mesh coarse`` writes
``meshes/twisted-3d-coarse/``: ``mesh.msh`` (gmsh, with the physical groups the solvers use),
``mesh.xdmf`` + ``mesh.h5`` (ParaView, cell and facet tags), ``mesh.geo_unrolled`` (gmsh's
geometry) and ``mesh.json`` (:mod:`clce_fem.fem.meshfolder`). ``clce-fem inflate --mesh-file
meshes/twisted-3d-coarse/mesh.msh`` runs on that mesh. Exit codes: 0 written, 2 bad input (one
line naming the parameter and its allowed range). Units: mm.

Examples
--------
>>> from clce_fem.cli.mesh import main
>>> main(["--kinematics", "axisymmetric", "--mesh", "coarse", "--output", "meshes/tw"])
...                                                               # doctest: +SKIP
files: meshes/tw/mesh.msh, meshes/tw/mesh.xdmf, meshes/tw/mesh.geo_unrolled,
meshes/tw/mesh.json (98 triangle cells)
0
"""

from __future__ import annotations

import sys
from pathlib import Path

from mpi4py import MPI

from clce_fem.cli.options import case_from_args
from clce_fem.cli.parsers import mesh_parser
from clce_fem.model.params import ParameterError


def main(argv: list[str] | None = None) -> int:
    """``clce-fem mesh [options]``; returns the exit code.

    Examples
    --------
    >>> from clce_fem.cli.mesh import main
    >>> main(["--kinematics", "axisymmetric", "--mesh", "coarse-p2"])  # a 3D level
    2
    """
    args = mesh_parser().parse_args(argv)
    case = case_from_args(args)  # a bad geometry: one line, exit 2
    comm = MPI.COMM_WORLD
    from clce_fem.fem import meshfolder
    from clce_fem.solvers import runner

    try:
        level, _ = runner.check_options(args.kinematics, args.mesh, None)
        out = Path(args.output or
                   f"meshes/{case.programme.alignment}-{args.kinematics}-{level}")
        record = meshfolder.write_mesh_folder(case.geometry, args.kinematics, level, out, comm,
                                            extra={"alignment": case.programme.alignment})
    except ParameterError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if comm.rank == 0:
        files = record["files"]
        print("files: " + ", ".join(str(files[k]) for k in ("msh", "xdmf", "geo_unrolled", "json"))
              + f" ({record['cells']} {record['cell_type']} cells)")
    return 0
