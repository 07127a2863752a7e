"""What a run keeps: where the driver is on the path (:class:`PathState`) and the recorder that
writes every converged state to the table, the field file and the checkpoint
(:class:`Recorder`).

The load stepping (:class:`clce_fem.solvers.inflation.Inflation`) and the solvers past a branch's
end (:class:`clce_fem.solvers.snap.BranchEnds`) share these two objects, and nothing else: the
state is what a checkpoint holds, the recorder is the only writer of a run folder. Units: kPa, mm,
mN.

Examples
--------
>>> from clce_fem.solvers.recorder import PathState, Recorder
>>> rec = Recorder(problem, PathState(step=10.0), "runs/twisted")   # doctest: +SKIP
>>> rec.open_fields(append=False)                                   # doctest: +SKIP
>>> row = rec.record(0.0, its=0)  # results.csv, fields, checkpoint  # doctest: +SKIP
>>> rec.close()                                                     # doctest: +SKIP
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from clce_fem.fem.ellipticity import ellipticity_columns, onset_message
from clce_fem.fem.problem import MixedProblem
from clce_fem.output import checkpoint
from clce_fem.output import tables as table_io
from clce_fem.output.findings import stability_findings
from clce_fem.solvers.control import RunResult


@dataclass
class PathState:
    """The driver's position on the pressure path.

    Attributes
    ----------
    P : float
        Pressure reached (kPa): the last recorded level or branch point.
    step : float
        The next pressure step (kPa).
    history : tuple or None
        ``(parameter, value, state)`` of the last converged step, for the secant predictor.
    arc : dict or None
        The arc-length continuation in progress (target, tangent, length, direction, limit).
    stalled_at : float
        Pressure (kPa) where the last step failed: where a damped flow would run.
    relaxing : dict or None
        The damped flow in progress (its pressure, damping, steps, pseudo-time, kind).
    volume : dict or None
        The path followed in volume in progress (:class:`clce_fem.solvers.landing.VolumePath`:
        its mode, target, step, the row of the pressure maximum, the previous path point).
    pending_jump : dict or None
        A seeded step crossed a snap from this row; the next recorded row is its landing.
    stop_reason, stop_kind : str
        Why the run ended early; ``stop_kind`` "ballooned" marks a result of the model.

    Examples
    --------
    >>> s = PathState(step=10.0)
    >>> s.P, s.arc is None
    (0.0, True)
    """

    step: float
    P: float = 0.0
    history: tuple | None = None
    arc: dict | None = None
    stalled_at: float = 0.0
    relaxing: dict | None = None
    volume: dict | None = None
    pending_jump: dict | None = None
    stop_reason: str = ""
    stop_kind: str = ""


class Recorder:
    """Records converged states of ``problem`` into ``result`` and the run folder.

    Parameters
    ----------
    problem : MixedProblem
        The 3D or axisymmetric problem whose states are recorded.
    state : PathState
        The driver's position, saved with every checkpoint.
    output : path or None
        The run folder (``results.csv``, ``fields.xdmf``, ``run.json``, ``checkpoint/``);
        None keeps the rows in memory only.
    progress : callable
        Receives the progress lines (rank 0 only).
    observers : tuple of callables
        Called with every recorded row before it is written (they may add columns).
    stability : bool
        Whether every recorded state gets the tangent's inertia.

    Attributes
    ----------
    result : RunResult
        The rows and jumps recorded so far.
    probe
        The problem's observer (:meth:`~clce_fem.fem.problem.MixedProblem.probe`).

    Examples
    --------
    >>> from clce_fem.solvers.recorder import PathState, Recorder
    >>> rec = Recorder(problem, PathState(step=10.0), "runs/twisted")   # doctest: +SKIP
    >>> rec.record(0.0, its=0)["pressure_kPa"]                         # doctest: +SKIP
    0.0
    """

    def __init__(self, problem: MixedProblem, state: PathState, output: str | Path | None,
                 progress: Callable[[str], None] | None = print,
                 observers: tuple[Callable[[dict], None], ...] = (), stability: bool = True):
        self.problem, self.state, self.stability = problem, state, stability
        self._lost_ellipticity = False  # the onset line is said once per run
        self.probe = problem.probe()
        self.rank0 = problem.comm.rank == 0
        self.progress = progress if self.rank0 and progress else (lambda msg: None)
        self.output = Path(output) if output is not None else None
        self.observers = tuple(observers)
        self.result = RunResult()
        self.fields = None
        self.t0 = time.perf_counter()
        self._serial = 0
        if self.output is not None:
            if self.rank0:
                self.output.mkdir(parents=True, exist_ok=True)
            problem.comm.barrier()

    def open_fields(self, append: bool) -> None:
        """Open the run's field files (appending when resumed); nothing without a folder.

        Examples
        --------
        >>> rec.open_fields(append=False)  # fields.xdmf, fields.vtkhdf   # doctest: +SKIP
        """
        if self.output is not None:
            self.fields = self.problem.field_writer(self.probe, self.output / "fields.xdmf",
                                                    append=append)

    def close(self) -> None:
        """Close the field file; the run's total time goes into the timings.

        Examples
        --------
        >>> import types
        >>> from clce_fem.solvers.recorder import PathState, Recorder
        >>> comm = types.SimpleNamespace(rank=0, barrier=lambda: None)  # one rank, no MPI
        >>> problem = types.SimpleNamespace(probe=lambda: None, comm=comm)  # no fields
        >>> rec = Recorder(problem, PathState(step=10.0), None, progress=print)
        >>> rec.close()
        >>> "total_s" in rec.result.timings
        True
        """
        if self.fields is not None:
            self.fields.close()
        self.result.timings["total_s"] = self.elapsed()

    def elapsed(self) -> float:
        """Seconds since the run started (including the time before a resume).

        Examples
        --------
        >>> import types
        >>> from clce_fem.solvers.recorder import PathState, Recorder
        >>> comm = types.SimpleNamespace(rank=0, barrier=lambda: None)  # one rank, no MPI
        >>> problem = types.SimpleNamespace(probe=lambda: None, comm=comm)  # no fields
        >>> rec = Recorder(problem, PathState(step=10.0), None, progress=print)
        >>> rec.elapsed() >= 0.0
        True
        """
        return time.perf_counter() - self.t0

    def record(self, pressure: float, its: int, path: str = "pressure",
               extra: dict | None = None) -> dict:
        """Record the current state: its row, results.csv, the fields and the checkpoint.

        Parameters
        ----------
        pressure : float
            The state's pressure (kPa).
        its : int
            The Newton iterations that reached it.
        path : str
            How: "pressure", "arc-length" or "relaxation".
        extra : dict, optional
            Further columns (e.g. a flow's ``residual_mN``).

        Returns
        -------
        dict
            The row: ``pressure_kPa``, the observables, ``path``, the stability columns,
            ``newton_its``, ``wall_time_s``.

        Examples
        --------
        >>> row = rec.record(10.0, its=4)                                 # doctest: +SKIP
        >>> row["path"], row["newton_its"]                                # doctest: +SKIP
        ('pressure', 4)
        """
        row = {"pressure_kPa": pressure, **self.probe.observables(), "path": path,
               **(extra or {})}
        if self.stability:
            row.update(self.problem.stability())
        else:
            row["stable"], row["negative_modes"] = "", ""
        row.update(ellipticity_columns(self.problem, update=not self.stability))
        row["newton_its"] = its
        row["wall_time_s"] = self.elapsed()
        self.result.rows.append(row)
        if self.state.pending_jump is not None:  # a seeded step landed past a snap
            self.note_jump(self.state.pending_jump, row, "seed", snap=True)
            self.state.pending_jump = None
        for observe in self.observers:
            observe(row)
        if self.rank0 and self.output is not None:
            table_io.write_csv(self.output / "results.csv", self.result.rows)
        if self.fields is not None:
            self.fields.write(len(self.result.rows) - 1, pressure)  # time = row of results.csv
        if self.output is not None:
            self.checkpoint()
        return row

    def report(self, row: dict, where: str) -> None:
        """One progress line of a recorded row.

        Pressure, position in the programme (``where``), Newton iterations, the observables,
        stability and the time so far (no time left: past a limit point the rest of a run
        cannot be foreseen).

        Parameters
        ----------
        row : dict
            A recorded row.
        where : str
            Its place, e.g. ``"3/8"`` or ``"arc"``.

        Examples
        --------
        >>> import types
        >>> from clce_fem.solvers.recorder import PathState, Recorder
        >>> comm = types.SimpleNamespace(rank=0, barrier=lambda: None)  # one rank, no MPI
        >>> problem = types.SimpleNamespace(probe=lambda: None, comm=comm)  # no fields
        >>> rec = Recorder(problem, PathState(step=10.0), None, progress=print)
        >>> rec.report({"pressure_kPa": 10.0, "newton_its": 4, "length_strain": -0.0002,
        ...             "diameter_strain": 0.0097, "twist_deg": -16.02, "wavelength_nm": 644.8,
        ...             "stable": True}, "1/4")
        P =  10.00 kPa [1/4] Newton   4 | length -0.000 diameter +0.010 twist   -16.0 deg
        645 nm stable | ... s
        """
        stable = {True: "stable", False: "UNSTABLE"}.get(row["stable"], "")
        self.progress(
            f"P = {row['pressure_kPa']:6.2f} kPa [{where}] Newton {row['newton_its']:3d} | "
            f"length {row['length_strain']:+.3f} diameter {row['diameter_strain']:+.3f} "
            f"twist {row['twist_deg']:+7.1f} deg  {row['wavelength_nm']:5.0f} nm {stable}"
            f" | {self.elapsed():6.1f} s")
        onset = None if self._lost_ellipticity else onset_message(row)
        if onset:
            self._lost_ellipticity = True
            self.progress(onset)

    def note_jump(self, limit: dict, to: dict, via: str, snap: bool,
                  info: dict | None = None) -> None:
        """Record the passage from the end of a branch to another state, and say it.

        Parameters
        ----------
        limit : dict
            The row of the branch's end.
        to : dict
            The row it passed to.
        via : str
            How (``"relaxation-1"``, ``"arc-length"``, ``"seed"``).
        snap : bool
            A snap, else a sharp turn of the branch.
        info : dict, optional
            How the state was found: ``method`` ("path", "flow", "arc-length", "seed"), its
            ``residual_mN``, ...

        Examples
        --------
        >>> import types
        >>> from clce_fem.solvers.recorder import PathState, Recorder
        >>> comm = types.SimpleNamespace(rank=0, barrier=lambda: None)  # one rank, no MPI
        >>> problem = types.SimpleNamespace(probe=lambda: None, comm=comm)  # no fields
        >>> rec = Recorder(problem, PathState(step=10.0), None, progress=print)
        >>> end = {"pressure_kPa": 40.0, "length_strain": -0.05, "diameter_strain": 0.1,
        ...        "twist_deg": -30.0}
        >>> rec.note_jump(end, {**end, "diameter_strain": 0.4, "twist_deg": -90.0}, "seed", True)
          JUMP at 40 kPa (seed): length -0.050 -> -0.050, diameter +0.100 -> +0.400,
          twist -30.0 -> -90.0 deg
        >>> rec.result.jumps[0]["snap"]
        True
        """
        self.result.jumps.append({"pressure_kPa": limit["pressure_kPa"],
                                  "to_pressure_kPa": to["pressure_kPa"], "snap": snap,
                                  "via": via, **(info or {}), "from": limit, "to": to})
        self.progress(f"  {'JUMP' if snap else 'turn'} at {limit['pressure_kPa']:g} kPa "
                      f"({via}): length {limit['length_strain']:+.3f} -> "
                      f"{to['length_strain']:+.3f}, diameter {limit['diameter_strain']:+.3f} -> "
                      f"{to['diameter_strain']:+.3f}, twist {limit['twist_deg']:+.1f} -> "
                      f"{to['twist_deg']:+.1f} deg")

    # --- checkpoint and resume ---------------------------------------------------------
    def checkpoint(self, relax: dict | None = None) -> None:
        """Save the current state and the path state (:func:`clce_fem.output.checkpoint.save`).

        Parameters
        ----------
        relax : dict, optional
            The damped flow's state, in the middle of one.

        Examples
        --------
        >>> rec.checkpoint()  # OUTPUT/checkpoint                         # doctest: +SKIP
        """
        p, s = self.problem, self.state
        self._serial += 1
        arrays = {"w": p.w.x.array, "directors": p.directors_converged}
        if getattr(p, "laminate_converged", None) is not None:
            arrays.update(p.laminate_converged.to_arrays())
        meta = {"serial": self._serial, "pressure": float(p.pressure.value), "P": s.P,
                "step": s.step, "tip_traction": float(p.tip_traction.value),
                "phi_ref": self.probe.tip_rotation, "rows": self.result.rows,
                "jumps": self.result.jumps, "elapsed_s": self.elapsed()}
        if relax is not None:
            meta["relax"] = relax
        if s.history is not None:
            meta["history"] = list(s.history[:2])
            arrays["history_state"] = s.history[2]
        if s.arc is not None:
            meta["arc"] = {k: v for k, v in s.arc.items() if k != "tangent"}
            if s.arc["tangent"] is not None:
                arrays["arc_tangent"] = s.arc["tangent"]
        if s.volume is not None:
            prev = s.volume["prev"]
            meta["volume"] = {**s.volume, "prev": None if prev is None else
                              {"P": prev["P"], "V": prev["V"]}, "peak_w": None}
            if prev is not None:
                arrays["volume_prev"] = prev["w"]
            arrays["volume_peak"] = s.volume["peak_w"]
        checkpoint.save(self.output / "checkpoint", p.comm, arrays, meta)

    def restore(self) -> None:
        """Load the problem's state, the path state and the rows from the checkpoint.

        Raises
        ------
        ValueError
            Without a run folder.

        Examples
        --------
        >>> rec = Recorder(problem, PathState(step=10.0), "runs/twisted")   # doctest: +SKIP
        >>> rec.restore()                                                  # doctest: +SKIP
        resumed from the checkpoint at 40 kPa (6 states recorded)
        """
        if self.output is None:
            raise ValueError("resume needs the run folder (output)")
        arrays, meta = checkpoint.restore(self.problem, self.output / "checkpoint")
        s = self.state
        self.probe.tip_rotation = meta["phi_ref"]
        self.result.rows, self.result.jumps = meta["rows"], meta["jumps"]
        s.P, s.step, self._serial = meta["P"], meta["step"], meta["serial"]
        if "history" in meta:
            s.history = (*meta["history"], arrays["history_state"])
        if "arc" in meta:
            s.arc = {**meta["arc"], "tangent": arrays.get("arc_tangent")}
        s.relaxing = meta.get("relax")
        s.volume = meta.get("volume")
        if s.volume is not None:
            s.volume["peak_w"] = arrays["volume_peak"]
            if s.volume["prev"] is not None:
                s.volume["prev"]["w"] = arrays["volume_prev"]
        self.t0 -= meta["elapsed_s"]
        self.progress(f"resumed from the checkpoint at {meta['pressure']:g} kPa "
                      f"({len(self.result.rows)} states recorded)")

    def write_record(self, extra: dict | None = None) -> None:
        """Write the run's JSON record ``run.json`` (rank 0, with a folder), the stability of
        the recorded states included (:func:`clce_fem.output.findings.stability_findings`).

        Parameters
        ----------
        extra : dict, optional
            Further entries (the mesh level, the seed, ...).

        Examples
        --------
        >>> rec.write_record({"mesh_level": "coarse"})                    # doctest: +SKIP
        """
        if not self.rank0 or self.output is None:
            return
        import dolfinx
        import numpy
        from petsc4py import PETSc

        p = self.problem
        record = {
            "case": p.case.to_dict(),
            "derived": p.case.derived(),  # the values the case does not state
            "solver": vars(p.opts),
            "mesh": {"cells": p.fibre.num_cells, "level": str(p.fibre.sizes),
                     "dofs": p.W.dofmap.index_map.size_global * p.W.dofmap.index_map_bs},
            "mpi_ranks": p.comm.size,
            "versions": {"dolfinx": dolfinx.__version__, "numpy": numpy.__version__,
                         "petsc": ".".join(map(str, PETSc.Sys.getVersion()))},
            "kinematics": p.kinematics,
            "status": self.result.status,
            "stop_reason": self.result.stop_reason,
            "limit_pressure_kPa": self.result.limit_kPa,
            **stability_findings(self.result.rows),  # the status does not say it
            "jumps": self.result.jumps,
            "timings": self.result.timings,
            **(extra or {}),
        }
        table_io.atomic_write(self.output / "run.json",
                              json.dumps(record, indent=2, default=str))
