"""One inflation run of either finite-element kinematics, from a case to a run folder.

:func:`inflate` builds the mesh (of a level, or read from a ``.msh`` file) and the problem of
``kinematics`` ("axisymmetric" or "3d"), drives :class:`clce_fem.solvers.inflation.Inflation`
and writes the run record. A 3D run seeded by the axisymmetric solver (``seed="axisymmetric"``)
first runs the whole programme axisymmetrically (into ``OUTPUT/axisymmetric``; seconds), then
starts every 3D pressure step from that run's state at the same pressure, revolved onto the 3D
mesh (:mod:`clce_fem.solvers.seed`). Units: mm, kPa.

Examples
--------
>>> from clce_fem.solvers.runner import check_options
>>> check_options("3d", None, None)  # the default mesh, seeded
('default', 'axisymmetric')
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from mpi4py import MPI

from clce_fem.fem.numerics import SolverOptions
from clce_fem.model.kinds import FINITE_ELEMENTS, KINDS, kind
from clce_fem.model.params import Case, ParameterError
from clce_fem.output.findings import describe, stability_findings
from clce_fem.solvers.inflation import Inflation, RunResult, StepControl

#: The seeds a 3D run can start its steps from (:attr:`clce_fem.model.kinds.Kind.seeds`).
SEEDS: tuple[str, ...] = (*KINDS["3d"].seeds, "none")


def mesh_levels(kinematics: str) -> tuple[str, ...]:
    """The mesh level names of ``kinematics`` (``"axisymmetric"`` or ``"3d"``).

    Examples
    --------
    >>> from clce_fem.solvers.runner import mesh_levels
    >>> mesh_levels("axisymmetric")
    ('coarse', 'default', 'fine', 'finer', 'finest', 'ultra')
    """
    return KINDS[kinematics].level_names()


def default_mesh(kinematics: str) -> str:
    """The mesh level a run of ``kinematics`` uses unless told.

    Examples
    --------
    >>> from clce_fem.solvers.runner import default_mesh
    >>> default_mesh("3d"), default_mesh("axisymmetric")
    ('default', 'fine')
    """
    return KINDS[kinematics].default_level


def check_options(kinematics: str, mesh: str | None, seed: str | None,
                  mesh_file: str | Path | None = None) -> tuple[str | None, str]:
    """The mesh level and seed of a run, resolved and checked before anything is built.

    Parameters
    ----------
    kinematics : {"axisymmetric", "3d"}
        The finite-element kinematics.
    mesh : str or None
        A mesh level of ``kinematics`` (None: :func:`default_mesh`).
    seed : {"axisymmetric", "none"} or None
        None: "axisymmetric" for 3D runs, "none" for axisymmetric ones.
    mesh_file : path, optional
        A ``.msh`` in place of a level: ``mesh`` must then be None, and comes back None.

    Returns
    -------
    tuple of (str or None, str)
        ``(mesh, seed)``.

    Raises
    ------
    ParameterError
        One line, for a combination that does not exist.

    Examples
    --------
    >>> from clce_fem.solvers.runner import check_options
    >>> check_options("axisymmetric", None, None), check_options("3d", "coarse", "none")
    (('fine', 'none'), ('coarse', 'none'))
    >>> check_options("axisymmetric", None, "axisymmetric")
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: seed = 'axisymmetric' needs kinematics 3d ...
    """
    kind(kinematics, FINITE_ELEMENTS)  # one line for a reduced or an unknown kind
    if mesh_file is not None:
        if mesh is not None:
            raise ParameterError(f"mesh = {mesh!r} and mesh_file = '{mesh_file}' are both "
                                 "given: allowed one of --mesh LEVEL or --mesh-file PATH")
        if not Path(mesh_file).is_file():
            raise ParameterError(f"mesh_file = '{mesh_file}': no such file: allowed a .msh "
                                 "written by clce-fem mesh (or by gmsh with its physical "
                                 "group names)")
    else:
        mesh = default_mesh(kinematics) if mesh is None else mesh
        if mesh not in mesh_levels(kinematics):
            raise ParameterError(f"mesh = {mesh!r} is out of range for kinematics "
                                 f"{kinematics}: allowed " + " | ".join(mesh_levels(kinematics)))
    seeds = KINDS[kinematics].seeds
    if seed is None:
        seed = seeds[0] if seeds else "none"
    if seed not in SEEDS:
        raise ParameterError(f"seed = {seed!r} is out of range: allowed " + " | ".join(SEEDS))
    if seed != "none" and seed not in seeds:
        raise ParameterError(f"seed = {seed!r} needs kinematics 3d (a {kinematics} run has "
                             "nothing to seed): allowed seed none")
    return mesh, seed


def build_problem(case: Case, kinematics: str, mesh: str | None,
                  comm: MPI.Comm = MPI.COMM_WORLD, options: SolverOptions | None = None,
                  mesh_file: str | Path | None = None):
    """The mesh and problem of a case, at a level or on a mesh file.

    Parameters
    ----------
    case : Case
        The fibre to inflate.
    kinematics : {"axisymmetric", "3d"}
        The problem's kinematics.
    mesh : str or None
        The mesh level (None with ``mesh_file``).
    comm : MPI.Comm
        The communicator of the mesh.
    options : SolverOptions, optional
        Numerical options.
    mesh_file : path, optional
        A ``.msh`` (:func:`clce_fem.fem.meshfile.read_fibre_mesh`): its dimension must be
        that of ``kinematics``, its ``rin``, ``rout``, ``length`` (mm) the case's; the
        problem's case takes its clamp and cap lengths.

    Returns
    -------
    MixedProblem
        An :class:`~clce_fem.fem.axisymmetric.AxisymmetricProblem` or a
        :class:`~clce_fem.fem.fibre.FibreProblem`.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.solvers.runner import build_problem
    >>> problem = build_problem(make_case("twisted"), "axisymmetric", "coarse")  # doctest: +SKIP
    >>> problem.kinematics, problem.fibre.num_cells                   # doctest: +SKIP
    ('axisymmetric', 98)
    """
    if mesh_file is not None:
        from clce_fem.fem import meshfile

        fibre = meshfile.read_fibre_mesh(mesh_file, comm)
        meshfile.check_kinematics(fibre, kinematics)
        case = meshfile.case_on_mesh(case, fibre)
    else:
        fibre = KINDS[kinematics].load("mesh")(case.geometry, mesh, comm=comm)
    return KINDS[kinematics].load("problem")(case, fibre, options)


def axisymmetric_seed(case: Case, problem3d, output: Path | None, mesh: str,
                      control: StepControl, progress: Callable[[str], None]):
    """Run a case axisymmetrically and make the seed of a 3D run from it.

    Every rank runs the whole axisymmetric programme on its own communicator (seconds); rank 0
    writes ``output``.

    Parameters
    ----------
    case : Case
        The fibre (that of ``problem3d``).
    problem3d : FibreProblem
        The 3D problem to seed.
    output : Path or None
        The axisymmetric run's folder (``OUTPUT/axisymmetric``).
    mesh : str
        The axisymmetric mesh level.
    control : StepControl
        The stepping (every step must be stable).
    progress : callable
        Receives the progress lines.

    Returns
    -------
    Seeder

    Examples
    --------
    >>> from clce_fem.solvers.runner import axisymmetric_seed
    >>> seeder = axisymmetric_seed(case, problem3d, None, "fine", StepControl(), print)
    ...                                                               # doctest: +SKIP
    >>> seeder.predict(0.0, 10.0)[2]  # no snap below 10 kPa             # doctest: +SKIP
    False
    """
    from clce_fem.solvers.seed import AxisymmetricPath, Revolver, Seeder

    comm = problem3d.comm
    axi = build_problem(case, "axisymmetric", mesh, MPI.COMM_SELF)
    control = replace(control, stable_steps=True)
    path = AxisymmetricPath(axi)
    out = output if comm.rank == 0 else None
    t0 = time.perf_counter()
    run = Inflation(axi, out, control, progress=progress if comm.rank == 0 else None,
                    observers=(path,))
    result = run.run()
    run.write_record({"mesh_level": mesh})
    path.finish(result)
    progress(f"axisymmetric seed: {len(path.states)} states in {time.perf_counter() - t0:.1f} s"
             f" ({result.status}; {describe(stability_findings(result.rows))})")
    return Seeder(path, Revolver(axi, problem3d))


def inflate(case: Case, kinematics: str = "3d", mesh: str | None = None,
            output: str | Path | None = None, seed: str | None = None,
            seed_mesh: str | None = None, control: StepControl | None = None,
            options: SolverOptions | None = None, resume: bool = False,
            progress: Callable[[str], None] | None = print,
            comm: MPI.Comm = MPI.COMM_WORLD, extra: dict | None = None,
            mesh_file: str | Path | None = None) -> RunResult:
    """Inflate a case with the finite elements, writing the run folder as it goes.

    Parameters
    ----------
    case : Case
        The fibre, material, programme and loading.
    kinematics : {"3d", "axisymmetric"}
        The finite-element kinematics.
    mesh : str, optional
        The mesh level (default :func:`default_mesh`).
    output : path, optional
        The run folder (results.csv, fields.xdmf, fields.vtkhdf, run.json, checkpoint/).
    seed : {"axisymmetric", "none"}, optional
        "axisymmetric" (the default for 3D runs): every 3D pressure step starts from the
        axisymmetric run's state.
    seed_mesh : str, optional
        The axisymmetric level of the seed (default
        :data:`clce_fem.fem.meridian.DEFAULT_LEVEL`).
    control : StepControl, optional
        The stepping and the way past a branch's end.
    options : SolverOptions, optional
        Numerical options.
    resume : bool
        Continue from the checkpoint in ``output``; the run finds its mesh file in its
        run.json.
    progress : callable or None
        Receives the progress lines (rank 0).
    comm : MPI.Comm
        The communicator of the mesh.
    extra : dict, optional
        Further entries of run.json.
    mesh_file : path, optional
        A ``.msh`` (``clce-fem mesh``) to run on instead of a level; ``mesh`` is then None or
        the kinematics' default (what :func:`clce_fem.run.inflate` resolves None to),
        run.json records the file, and a seeded 3D run still seeds at ``seed_mesh``.

    Returns
    -------
    RunResult

    Raises
    ------
    ParameterError
        One line, for options that do not exist together or a mesh too large.

    Examples
    --------
    >>> from clce_fem import make_case                                   # doctest: +SKIP
    >>> result = inflate(make_case("twisted", pmax=40), "axisymmetric")  # doctest: +SKIP
    >>> result.status                                                    # doctest: +SKIP
    'completed'
    """
    if mesh_file is None and resume and output is not None:
        mesh_file = _recorded_mesh_file(Path(output))
        mesh = None if mesh_file is not None else mesh  # the record's level is the file's
    if mesh_file is not None and mesh == default_mesh(kinematics):
        mesh = None
    mesh, seed = check_options(kinematics, mesh, seed, mesh_file)
    say = progress or (lambda msg: None)
    control = control or StepControl()
    t0 = time.perf_counter()
    problem = build_problem(case, kinematics, mesh, comm, options, mesh_file)
    if kinematics == "axisymmetric":  # the inertia of every step is cheap in 2D
        control = replace(control, stable_steps=control.stability)
    out = Path(output) if output is not None else None
    seeder = None
    if seed == "axisymmetric" and not resume:
        seed_level = seed_mesh or default_mesh("axisymmetric")
        # the problem's case: a mesh file's clamp and cap lengths, the same fibre in 2D
        seeder = axisymmetric_seed(problem.case, problem,
                                   None if out is None else out / "axisymmetric",
                                   seed_level, control, say)
    label = f"file '{mesh_file}'" if mesh_file is not None else f"'{mesh}'"
    say(f"{kinematics} fibre: mesh {label} with {problem.fibre.num_cells} cells, "
        f"{problem.W.dofmap.index_map.size_global * problem.W.dofmap.index_map_bs} unknowns "
        f"on {comm.size} rank(s)" + (", each pressure step seeded" if seeder else ""))
    run = Inflation(problem, out, control, progress=progress, resume=resume, seeder=seeder)
    record = {"mesh_level": mesh if mesh_file is None else problem.fibre.level,
              "setup_s": time.perf_counter() - t0, "seed": seed, **(extra or {})}
    if mesh_file is not None:
        record["mesh_file"] = str(Path(mesh_file).resolve())
    run.write_record(record)  # status "running": the record exists from the start
    result = run.run()
    run.write_record(record)
    return result


def _recorded_mesh_file(output: Path) -> str | None:
    """The mesh file the run in ``output`` was made on (its run.json), or None."""
    try:
        return json.loads((output / "run.json").read_text()).get("mesh_file")
    except (OSError, ValueError, AttributeError):
        return None
