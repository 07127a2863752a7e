"""Runs: one result type for every model kind, and the function that makes one.

:func:`inflate` inflates a :class:`~clce_fem.model.params.Case` with any of the four model
kinds (``membrane``, ``thickwall``: the reduced models, seconds; ``axisymmetric``, ``3d``: the
finite elements, needing DOLFINx) and returns a :class:`Run`: the observables as arrays, the
jumps, the status, and ``write``, ``plot``, ``render``, ``resume``. :meth:`Run.open` reads a run
folder back, whoever wrote it (the API, ``clce-fem inflate`` or ``clce-fem membrane``).

Units: mm, kPa, mN; twist in degrees (positive clockwise seen from the cap end), wavelengths nm.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from clce_fem.model.kinds import KINDS, REDUCED, kind
from clce_fem.model.params import Case, ParameterError
from clce_fem.output.findings import stability_findings
from clce_fem.output.runtoml import write_run_toml
from clce_fem.output.tables import atomic_write, read_csv, write_csv


@dataclass
class Run:
    """The result of an inflation, of any model kind.

    Attributes
    ----------
    case : Case
        What was inflated.
    kinematics : str
        One of :data:`KINDS`.
    rows : list of dict
        One row per recorded state (``pressure_kPa``, ``length_strain``, ``diameter_strain``,
        ``twist_deg``, ``wavelength_nm``, ``stable``, ...); ``run["twist_deg"]`` is a column.
    jumps : list of dict
        The snaps: ``pressure_kPa`` (where the branch ends), ``to_pressure_kPa``, ``from``,
        ``to`` (the two states' rows).
    status : str
        "completed", "ballooned" (a result of the model: no equilibrium above ``limit_kPa``),
        "stopped: ..." or "interrupted ...".
    folder : Path or None
        The run folder (finite elements: ``results.csv``, ``fields.xdmf``, ``run.json``,
        ``checkpoint/``; reduced: ``inflation.csv``, ``summary.json``, ...).

    Examples
    --------
    >>> import clce_fem
    >>> run = clce_fem.inflate(clce_fem.make_case("twisted", pmax=20), "thickwall")
    >>> run.status, len(run), round(float(run["pressure_kPa"][-1]), 1)
    ('completed', 3, 20.0)
    >>> bool(run["twist_deg"][-1] < 0)  # the right-handed fibre untwists (clockwise > 0)
    True
    """

    case: Case
    kinematics: str
    rows: list[dict]
    jumps: list[dict] = field(default_factory=list)
    status: str = "completed"
    stop_reason: str = ""
    limit_kPa: float | None = None
    timings: dict = field(default_factory=dict)
    folder: Path | None = None
    mesh: str | None = None
    study: object | None = field(default=None, repr=False)  # reduced: the Study

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, column: str) -> np.ndarray:
        """The column ``column`` as a float array (NaN where a row lacks it)."""
        if column not in self.columns:
            raise KeyError(f"{column!r}: no such column (have {', '.join(self.columns)})")
        return np.array([_number(r.get(column)) for r in self.rows], dtype=float)

    @property
    def columns(self) -> list[str]:
        """The column names, in the order of the first row that has each.

        Examples
        --------
        >>> import clce_fem
        >>> run = clce_fem.inflate(clce_fem.make_case("longitudinal", pmax=10), "membrane")
        >>> run.columns[:4]
        ['pressure_kPa', 'length_strain', 'diameter_strain', 'twist_deg']
        """
        return list(dict.fromkeys(k for r in self.rows for k in r))

    def __repr__(self) -> str:
        last = f", up to {self.rows[-1]['pressure_kPa']:g} kPa" if self.rows else ""
        return (f"Run({self.case.programme.alignment}, {self.kinematics}: {self.status}, "
                f"{len(self.rows)} states{last}, {len(self.jumps)} jump(s))")

    # --- files -------------------------------------------------------------------------
    def write(self, folder: str | Path) -> list[Path]:
        """Write the run's tables and record into ``folder`` (made if missing); returns the
        files: reduced runs ``inflation.csv``, ``deflation.csv``, ``path_<k>.csv``,
        ``summary.json``; finite-element runs ``results.csv`` (the fields stay where the run
        wrote them); both ``run.json`` and ``run.toml`` (``clce-fem inflate --config`` repeats
        the case; a command's own run.toml is kept).

        Examples
        --------
        >>> import tempfile
        >>> import clce_fem
        >>> run = clce_fem.inflate(clce_fem.make_case("longitudinal", pmax=10), "membrane")
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     [f.name for f in run.write(tmp)]
        ['inflation.csv', 'deflation.csv', 'path_0.csv', 'summary.json', 'run.json', 'run.toml']
        """
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        if self.study is not None:
            files = _write_study(self.study, out)
        else:
            files = [out / "results.csv"]
            write_csv(files[0], self.rows)
        record = {"case": self.case.to_dict(), "derived": self.case.derived(),
                  "kinematics": self.kinematics,
                  "status": self.status, "stop_reason": self.stop_reason,
                  "limit_pressure_kPa": self.limit_kPa, **stability_findings(self.rows),
                  "jumps": self.jumps, "timings": self.timings, "mesh_level": self.mesh}
        old = out / "run.json"
        if old.exists() and self.study is None:  # keep what the solver recorded
            record = {**json.loads(old.read_text()), **record}
        atomic_write(old, json.dumps(record, indent=2, default=str))
        self.folder = self.folder or out
        toml = out / "run.toml"  # a command's own (with its solver options) is kept
        if self.study is not None or not toml.exists():
            write_run_toml(toml, self.case, self.kinematics, self.mesh)
        return [*files, old, toml]

    @classmethod
    def open(cls, folder: str | Path) -> Run:
        """Read a run folder back (any kind).

        Raises
        ------
        ParameterError
            Without a readable ``run.json`` in ``folder``.

        Examples
        --------
        >>> import clce_fem, tempfile
        >>> out = tempfile.mkdtemp()
        >>> _ = clce_fem.inflate(clce_fem.make_case("longitudinal", pmax=10), "membrane",
        ...                      output=out)
        >>> clce_fem.Run.open(out).kinematics
        'membrane'
        """
        from clce_fem.output.checkpoint import case_from_record

        out = Path(folder)
        try:
            record = json.loads((out / "run.json").read_text())
            case = case_from_record(record["case"], legacy="derived" not in record)
        except (OSError, KeyError, ValueError) as err:
            raise ParameterError(f"run folder = {out}: not a run folder with a run.json "
                                 f"({err})") from None
        name = record.get("kinematics", "3d")
        table = out / KINDS[name].table
        rows = read_csv(table) if table.exists() else []
        return cls(case, name, rows, record.get("jumps", []), record.get("status", "unknown"),
                   record.get("stop_reason", ""), record.get("limit_pressure_kPa"),
                   record.get("timings", {}), out, record.get("mesh_level"))

    # --- pictures ----------------------------------------------------------------------
    def plot(self, path: str | Path | None = None) -> Path:
        """The curves (length, diameter, twist, wavelength against pressure) beside the
        reduced models and the paper's observations, as a PNG (default
        ``<folder>/curves.png``); returns its path.

        Examples
        --------
        >>> import tempfile
        >>> from pathlib import Path
        >>> import clce_fem
        >>> run = clce_fem.inflate(clce_fem.make_case("longitudinal", pmax=10), "membrane")
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     run.plot(Path(tmp) / "curves.png").name
        'curves.png'
        """
        if self.study is not None or self.kinematics in REDUCED:
            from clce_fem.pictures.curves import plot_study
            from clce_fem.reduced.study import run as study_run

            study = self.study or study_run(self.case, self.kinematics)
            target = Path(path) if path else self._folder() / "curves.png"
            return plot_study(study, target)
        from clce_fem.pictures.render import curve_figure

        return curve_figure(self._folder(), path)

    def render(self, pressures: list[float] | None = None, **options) -> list[Path]:
        """Pictures of the fibre in its predicted colour (finite-element runs; pyvista): a PNG
        per pressure, a montage and an animation. A reduced run has no fields.

        Parameters
        ----------
        pressures : list of float, optional
            Stored pressures to draw (kPa); ``options``: those of
            :func:`~clce_fem.pictures.render.render_run`.

        Examples
        --------
        >>> import clce_fem
        >>> run = clce_fem.inflate(clce_fem.make_case("longitudinal", pmax=10), "membrane")
        >>> run.render()
        Traceback (most recent call last):
        ...
        clce_fem.model.params.ParameterError: render: a membrane run has no fields; allowed
        kinematics axisymmetric | 3d
        """
        if self.kinematics in REDUCED:
            raise ParameterError(f"render: a {self.kinematics} run has no fields; allowed "
                                 "kinematics axisymmetric | 3d")
        from clce_fem.pictures.render import render_run

        return render_run(self._folder(), pressures, **options)

    # --- more pressure -----------------------------------------------------------------
    def resume(self, pmax: float | None = None,
               progress: Callable[[str], None] | None = print) -> Run:
        """Continue a finite-element run from its checkpoint; returns the new :class:`Run`. A
        reduced run has no checkpoint.

        Parameters
        ----------
        pmax : float, optional
            The last pressure (kPa; default the run's own), >= the pressure reached: the
            programme is extended in the same steps.

        Examples
        --------
        >>> import clce_fem
        >>> run = clce_fem.inflate(clce_fem.make_case("longitudinal", pmax=10), "membrane")
        >>> run.resume()
        Traceback (most recent call last):
        ...
        clce_fem.model.params.ParameterError: resume: a membrane run has no checkpoint (it takes
        seconds: run it again); allowed kinematics axisymmetric | 3d
        """
        if self.kinematics in REDUCED:
            raise ParameterError(f"resume: a {self.kinematics} run has no checkpoint (it "
                                 "takes seconds: run it again); allowed kinematics "
                                 "axisymmetric | 3d")
        case = self.case
        if pmax is not None:
            reached = max((r["pressure_kPa"] for r in self.rows), default=0.0)
            if pmax < reached:
                raise ParameterError(f"pmax = {pmax:g} is out of range for this resumed run: "
                                     f"allowed >= {reached:g} kPa (the pressure it reached)")
            case = replace(case, loading=replace(case.loading, pmax=pmax))
        from_file = self.mesh is not None and self.mesh.endswith(".msh")
        return inflate(case, self.kinematics, None if from_file else self.mesh, self._folder(),
                       seed="none", resume=True, progress=progress,
                       **({"mesh_file": self.mesh} if from_file else {}))

    def _folder(self) -> Path:
        if self.folder is None:
            raise ParameterError("this run has no folder: run it with output=... or "
                                 "run.write(folder) first")
        return self.folder


def inflate(case: Case, kinematics: str = "3d", mesh: str | None = None,
            output: str | Path | None = None, **options) -> Run:
    """Inflate ``case`` through its pressure programme with the model ``kinematics``.

    Parameters
    ----------
    case : Case
        The fibre, material, programme and loading (:func:`clce_fem.make_case`).
    kinematics : {"membrane", "thickwall", "axisymmetric", "3d"}
        The model: the two reduced models (seconds, NumPy only), the axisymmetric finite
        elements with twist (seconds to minutes) or the 3D ones (seeded by an axisymmetric
        run unless ``seed="none"``; minutes to hours). The last two need DOLFINx.
    mesh : str, optional
        The finite elements' mesh level (default: ``default`` in 3D, ``fine`` axisymmetric).
    output : path, optional
        The run folder; written as the run goes (finite elements) or at the end (reduced).
    **options
        Reduced: ``n_quad`` (thick-wall Gauss points), ``paths`` (trace the equilibrium
        paths). Finite elements: those of :func:`clce_fem.solvers.runner.inflate`
        (``seed``, ``seed_mesh``, ``control``, ``options``, ``resume``, ``progress``).

    Returns
    -------
    Run

    Examples
    --------
    >>> import clce_fem
    >>> run = clce_fem.inflate(clce_fem.make_case("circumferential", pmax=30), "membrane")
    >>> run.kinematics, run.status
    ('membrane', 'completed')
    """
    if kind(kinematics).reduced:
        from clce_fem.reduced.study import run as study_run

        allowed = {"n_quad", "paths"}
        if set(options) - allowed:
            raise ParameterError(f"{sorted(set(options) - allowed)[0]} is not an option of "
                                 f"the reduced models: allowed {', '.join(sorted(allowed))}")
        study = study_run(case, kinematics, **options)
        sweep = study.inflation
        limit = (max(r["pressure_kPa"] for r in sweep.rows) if sweep.ballooning is not None
                 else None)
        run = Run(case, kinematics, sweep.rows, [_jump_dict(j) for j in sweep.jumps],
                  "ballooned" if limit is not None else "completed",
                  "" if limit is None else f"the fibre balloons above {limit:g} kPa", limit,
                  study.timings, study=study)
        if output is not None:
            run.write(output)
        return run
    from clce_fem.solvers.runner import check_options
    from clce_fem.solvers.runner import inflate as fe_inflate

    mesh, _ = check_options(kinematics, mesh, options.get("seed"))
    result = fe_inflate(case, kinematics, mesh, output, **options)
    if output is not None and not (Path(output) / "run.toml").exists():
        write_run_toml(Path(output) / "run.toml", case, kinematics, mesh)
    return Run(case, kinematics, result.rows, result.jumps, result.status, result.stop_reason,
               result.limit_kPa, result.timings, Path(output) if output is not None else None,
               str(options["mesh_file"]) if options.get("mesh_file") else mesh)


def _jump_dict(jump) -> dict:
    """A reduced model's :class:`~clce_fem.reduced.paths.Jump` as a finite-element run's jump."""
    at = {"pressure_kPa": jump.p_critical}  # the landing is found just above it
    return {"pressure_kPa": jump.p_critical, "to_pressure_kPa": jump.p_critical,
            "snap": True, "via": "energy descent", "from": {**jump.from_state, **at},
            "to": {**jump.to_state, **at}}


def _number(value) -> float:
    if isinstance(value, bool):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _write_study(study, out: Path) -> list[Path]:
    """A reduced study's tables: ``inflation.csv``, ``deflation.csv``, ``path_<k>.csv`` and
    ``summary.json``."""
    files = [out / "inflation.csv", out / "deflation.csv"]
    write_csv(files[0], study.inflation.rows)
    write_csv(files[1], study.deflation.rows)
    for k, b in enumerate(study.branches):
        files.append(out / f"path_{k}.csv")
        write_csv(files[-1], b.rows)
    files.append(out / "summary.json")
    atomic_write(files[-1], json.dumps({"summary": study.summary, "timings": study.timings,
                                        "case": study.case.to_dict()}, indent=1,
                                       default=_json))
    return files


def _json(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, float) and math.isnan(o):
        return None
    raise TypeError(type(o))


def write_study(study, outdir: str | Path, plot: bool = True) -> list[Path]:
    """The files of a reduced-model study (:func:`clce_fem.reduced.study.run`) in ``outdir``:
    the tables, ``summary.json`` and (``plot``) ``curves.png``; returns the paths.

    Examples
    --------
    >>> import tempfile
    >>> import clce_fem
    >>> from clce_fem.run import write_study
    >>> run = clce_fem.inflate(clce_fem.make_case("longitudinal", pmax=10), "membrane")
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     [f.name for f in write_study(run.study, tmp, plot=False)]
    ['inflation.csv', 'deflation.csv', 'path_0.csv', 'summary.json']
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = _write_study(study, out)
    if plot:
        from clce_fem.pictures.curves import plot_study

        files.append(plot_study(study, out / "curves.png"))
    return files
