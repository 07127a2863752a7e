"""``clce-fem sweep``: several cases one after another over one case option, one table.

``clce-fem sweep --over OPTION --values V1 V2 ... --kinematics K [case options]`` runs one case
per value into ``OUTPUT/<option>=<value>/``: for ``K`` = ``axisymmetric`` or ``3d``, ``clce-fem
inflate`` (results.csv, run.json, checkpoint/ ...); for ``membrane`` or ``thickwall``, the
reduced study of ``clce-fem membrane`` (summary.json, CSV tables). ``--model-kind`` is an old
name of ``--kinematics``. ``OPTION`` is any case option of that command (``twist-density``,
``rout``, ``pmax``, ``alignment``, ``mesh``, ``seed``, ``n-quad``, a flag such as
``no-tip-load`` with values true/false, ...); every other option (``--pmax 60``, ``--mesh
coarse``, ``--config case.toml``) is passed to each case.

Each case is the common options' :class:`~clce_fem.model.params.Case` with the swept field
replaced (``dataclasses.replace``: nothing else changes; the alignment, model and energy select
the paper's defaults again), run by the command's ``execute(case, options)``. The plan of
the cases and the inspection of their folders are :mod:`clce_fem.cli.sweep_plan`.

Every case is checked (options, parameter ranges, the kinematics' mesh levels and seed, the 3D
mesh size) before the first one runs. A case done (``run.json`` / ``summary.json`` of the same
case with status ``completed`` or ``ballooned``, a result of the model) is skipped; an
interrupted finite-element case with a checkpoint is continued with ``--resume``; one that
*stopped* (the solver could not go on) is kept unless ``--retry``; a case that fails (exit code,
exception) is recorded with a one-line reason (traceback in its ``traceback.txt``) and the sweep
goes on. Ctrl-C during a case ends the sweep after that case's clean shutdown (its checkpoint);
run it again to continue. ``OUTPUT/sweep.csv`` (per case: value, status, maximum contraction and
diameter strain, final pressure and twist, snap and ballooning pressures, wall time) and
``OUTPUT/sweep.json`` are rewritten after every case.

Parallel runs: ``mpiexec -n N clce-fem sweep --kinematics 3d ...`` runs each case, in turn, on
the same N MPI ranks (the solver's own parallelism; the sweep adds none, and independent sweeps
are independent ``mpiexec`` jobs with different ``--output``). The reduced models are serial
(seconds per case): run them without ``mpiexec``.

Units: lengths mm, moduli and pressures kPa, twist deg, times s. Exit codes: 0 every case done
(completed or ballooned), 3 some case not (failed, stopped, interrupted), 2 bad input.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import sys
import time
import traceback
from collections.abc import Callable

from clce_fem.cli.parsers import ALL_KINEMATICS
from clce_fem.cli.sweep_plan import DONE, _read_json, inspect, plan, results
from clce_fem.model.kinds import REDUCED
from clce_fem.model.params import Case
from clce_fem.output.tables import atomic_write, write_csv

#: Columns of ``sweep.csv`` after the swept option (units: -, -, -, kPa, deg, kPa, kPa, s).
COLUMNS: tuple[str, ...] = ("status", "action", "exit_code", "max_contraction",
                            "max_diameter_strain", "final_pressure_kPa", "final_twist_deg",
                            "snap_pressure_kPa", "ballooning_kPa", "wall_time_s", "folder",
                            "error")


def _membrane(case, args: argparse.Namespace) -> int:
    from clce_fem.cli.membrane import execute

    return execute(case, args)


def _inflate(case, args: argparse.Namespace) -> int:
    from clce_fem.cli.inflate import execute

    return execute(case, args)


#: The run of one case, by kinematics: ``runner(case, options) -> exit code`` (tests replace
#: them); ``options`` are the command's parsed options with the case's own output folder.
RUNNERS: dict[str, Callable[[Case, argparse.Namespace], int]] = {
    k: _membrane if k in REDUCED else _inflate for k in ALL_KINEMATICS}


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


class _LastLine:
    """A text stream forwarding to ``stream`` and keeping the last non-empty line written."""

    def __init__(self, stream) -> None:
        self.stream, self.last = stream, ""

    def write(self, text: str) -> int:
        lines = [line.strip() for line in text.splitlines() if line.strip()]
        if lines:
            self.last = lines[-1]
        return self.stream.write(text)

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


def run_case(case: dict, kind: str, args: argparse.Namespace) -> dict:
    """Run one case of :func:`~clce_fem.cli.sweep_plan.plan` with ``RUNNERS[kind]``.

    Exceptions are caught (one-line reason; traceback in ``traceback.txt``), in serial. Under
    MPI an exception is re-raised: it may have happened on one rank only, with the others
    blocked in a collective, so the run is aborted on all ranks with the message.

    Parameters
    ----------
    case : dict
        One planned case (its ``case``, ``folder``, ``label``, ...).
    kind : str
        The kinematics.
    args : argparse.Namespace
        The command's options for this case (its output folder, ``resume``).

    Returns
    -------
    dict
        ``exit_code``, ``error`` (one line or None), ``interrupted``, ``seconds``.

    Examples
    --------
    >>> import tempfile
    >>> from clce_fem.cli.sweep_plan import plan
    >>> _, cases = plan(["--over", "rout", "--values", "0.9", "--kinematics", "membrane",
    ...                  "--pmax", "10", "--no-paths", "--output", tempfile.mkdtemp()])
    >>> run_case(cases[0], "membrane", cases[0]["args"])["exit_code"]  # doctest: +SKIP
    0
    """
    tee, t0 = _LastLine(sys.stderr), time.perf_counter()
    out = {"exit_code": None, "error": None, "interrupted": False}
    try:
        with contextlib.redirect_stderr(tee):
            out["exit_code"] = int(RUNNERS[kind](case["case"], args) or 0)
    except SystemExit as err:
        out["exit_code"] = err.code if isinstance(err.code, int) else 1
    except KeyboardInterrupt:
        out.update(error="interrupted (Ctrl-C)", interrupted=True)
    except Exception as err:  # any failure of one case is recorded, not fatal...
        comm = _comm()
        if comm is not None and comm.size > 1:  # ...except under MPI: the other ranks may be
            raise  # waiting in a collective; clce_fem.fem.parallel aborts them all (no hang), and
        # a rerun of the sweep skips the cases already done
        first = (str(err).strip().splitlines() or [""])[0]
        out["error"] = f"{type(err).__name__}: {first}" if first else type(err).__name__
        case["folder"].mkdir(parents=True, exist_ok=True)
        (case["folder"] / "traceback.txt").write_text(traceback.format_exc())
    if out["exit_code"] not in (None, 0) and tee.last:
        out["error"] = tee.last.removeprefix("error: ")
    out["seconds"] = time.perf_counter() - t0
    gc.collect()  # the previous case's mesh and PETSc objects before the next one
    return out


def _status(ran: dict, found: dict) -> str:
    """The status of a case that just ran: the run's own (completed, ballooned, stopped: ...,
    interrupted ...) when it ended normally, else ``failed: <one-line reason>``."""
    status = str(found.get("status") or "")
    if ran["interrupted"] or status.startswith("interrupted"):
        return status if status.startswith("interrupted") else "interrupted (Ctrl-C)"
    if ran["error"] is None and ran["exit_code"] == 0:
        return status or "completed"
    if ran["exit_code"] == 3 and status.startswith("stopped"):
        return status  # the solver could not go on: a result, with every state computed
    return f"failed: {ran['error'] or 'exit code ' + str(ran['exit_code'])}"


def _comm():
    try:
        from mpi4py import MPI
    except ImportError:  # pragma: no cover - NumPy-only install: serial
        return None
    return MPI.COMM_WORLD


def _write_tables(sargs: argparse.Namespace, rows: list[dict], cases: list[dict],
                  state: str, t0: float) -> None:
    sargs.root.mkdir(parents=True, exist_ok=True)
    write_csv(sargs.root / "sweep.csv", rows, columns=[sargs.over, *COLUMNS])
    record = {"over": sargs.over, "option": sargs.option, "kinematics": sargs.kinematics,
              "values": [c["value"] for c in cases], "status": state,
              "wall_time_s": time.perf_counter() - t0,
              "cases": [{**row, "case": c["ident"]["case"]}
                        for row, c in zip(rows, cases, strict=True)]}
    atomic_write(sargs.root / "sweep.json", json.dumps(record, indent=1, default=str))


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``clce-fem sweep``.

    Parameters
    ----------
    argv : list of str, optional
        The options (default ``sys.argv[1:]``): ``--over``, ``--values``, ``--kinematics``,
        ``--output``, ``--retry`` and any option of the case command.

    Returns
    -------
    int
        0 every case done (completed or ballooned), 3 some case not, 2 bad input.

    Examples
    --------
    >>> main(["--over", "rout", "--values", "0.9", "1.0", "--kinematics", "thickwall",
    ...       "--pmax", "20", "--output", "runs/sweep-rout"])  # doctest: +SKIP
    0
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    sargs, cases = plan(argv)
    kind, comm = sargs.kinematics, _comm()
    size = comm.size if comm is not None else 1
    rank0 = comm is None or comm.rank == 0
    if kind in REDUCED and size > 1:
        return _fail(f"--kinematics {kind} runs serially (seconds per case): run the sweep "
                     f"without mpiexec (here {size} ranks)") if rank0 else 2

    def shared(fn: Callable[[], object]) -> object:  # rank 0 reads the files, all ranks agree
        value = fn() if rank0 else None
        return comm.bcast(value, root=0) if comm is not None and size > 1 else value

    todo = shared(lambda: [inspect(c, kind, sargs.retry) for c in cases])
    bad = [t["error"] for t in todo if "error" in t]
    if bad:
        return _fail(bad[0]) if rank0 else 2
    t0 = time.perf_counter()
    rows = [{sargs.over: c["value"], "status": "pending", "action": t["action"],
             "folder": c["label"]} for c, t in zip(cases, todo, strict=True)]
    say = print if rank0 else (lambda *a, **k: None)
    say(f"sweep: {len(cases)} case(s) of {sargs.over} ({kind}, {size} rank(s)) in {sargs.root}")
    state = "completed"
    try:
        for k, (case, what) in enumerate(zip(cases, todo, strict=True)):
            row, tag = rows[k], f"[{k + 1}/{len(cases)}] {case['label']}"
            if what["action"] == "skip":
                row.update(shared(lambda c=case: results(c["folder"], kind)), exit_code=None)
                say(f"{tag}: skipped ({row['status']})")
            else:
                resume = str(case["folder"]) if what["action"] == "resume" else None
                say(f"{tag}: {'resuming' if resume else 'running'} ...", flush=True)
                ran = run_case(case, kind, argparse.Namespace(**{**vars(case["args"]),
                                                                 "resume": resume}))
                if rank0 and kind in REDUCED and ran["exit_code"] == 0:
                    path = case["folder"] / "summary.json"  # the reduced study's 'done' mark
                    data = {**(_read_json(path) or {}), "status": "completed",
                            "wall_time_s": ran["seconds"]}
                    atomic_write(path, json.dumps(data, indent=1))
                found = shared(lambda c=case: results(c["folder"], kind))
                row.update(found, exit_code=ran["exit_code"], status=_status(ran, found))
                if row["status"].startswith("failed"):
                    row["error"] = ran["error"] or f"exit code {ran['exit_code']}"
                if row.get("wall_time_s") is None:
                    row["wall_time_s"] = ran["seconds"]
                say(f"{tag}: {row['status']} ({ran['seconds']:.1f} s)")
            if row["status"] not in DONE:
                state = "some cases did not complete"
            if rank0:
                _write_tables(sargs, rows, cases, "running", t0)
            if str(row["status"]).startswith("interrupted"):
                raise KeyboardInterrupt
    except KeyboardInterrupt:  # a case was interrupted, or Ctrl-C between two cases
        state = "interrupted"
        say("sweep interrupted: run the same command again to continue")
    if rank0:
        _write_tables(sargs, rows, cases, state, t0)
        done = sum(r["status"] in DONE for r in rows)
        say(f"sweep: {done}/{len(rows)} done; table {sargs.root / 'sweep.csv'}")
    return 0 if state == "completed" else 3
