"""Checkpoints: everything needed to continue an interrupted inflation exactly where it stopped.

After every converged state :class:`clce_fem.solvers.inflation.Inflation` saves

* ``checkpoint/rank<r>-of<n>.npz`` per MPI rank: the local unknowns (displacement and pressure
  multiplier, ghosts included), the converged directors at the quadrature points, and the
  vectors the step predictors need;
* ``checkpoint/state.json`` (rank 0): the load (pressure, step sizes, arc-length state), the
  rows and jumps recorded so far, the tip-rotation reference of the twist measurement.

Both are written to a temporary name and renamed, the arrays first; each carries the same
serial number, so a checkpoint torn by a kill between the two renames is detected, not used.
A run resumes on the same number of ranks and the same mesh (the partition must match).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from clce_fem.model.params import Case, Geometry, Loading, Material, ParameterError, Programme

STATE = "state.json"


def _rank_file(directory: Path, rank: int, size: int) -> Path:
    return directory / f"rank{rank}-of{size}.npz"


def save(directory: str | os.PathLike, comm, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Write one checkpoint (collective): this rank's ``arrays``, then rank 0's ``meta``."""
    directory = Path(directory)
    if comm.rank == 0:
        directory.mkdir(parents=True, exist_ok=True)
    comm.barrier()
    serial = int(meta.get("serial", 0))
    target = _rank_file(directory, comm.rank, comm.size)
    tmp = target.with_suffix(".tmp.npz")
    np.savez(tmp, serial=np.array(serial), **arrays)
    os.replace(tmp, target)
    comm.barrier()
    if comm.rank == 0:
        tmp = directory / (STATE + ".tmp")
        tmp.write_text(json.dumps(meta, default=_plain))
        os.replace(tmp, directory / STATE)
    comm.barrier()


def load(directory: str | os.PathLike, comm) -> tuple[dict[str, np.ndarray], dict]:
    """Read the checkpoint in ``directory`` for this rank; raises :class:`ParameterError`
    (one line, the reason) when there is none, it is torn, or the rank count differs."""
    directory = Path(directory)
    state = directory / STATE
    if not state.exists():
        raise ParameterError(f"resume: no checkpoint in {directory} (expected {state})")
    meta = json.loads(state.read_text())
    path = _rank_file(directory, comm.rank, comm.size)
    if not path.exists():
        made = sorted(p.name for p in directory.glob("rank*-of*.npz"))
        raise ParameterError(f"resume: the checkpoint was written by another number of MPI "
                             f"ranks ({', '.join(made) or 'none'}); run with the same -n")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    if int(arrays.pop("serial")) != int(meta.get("serial", 0)):
        raise ParameterError(f"resume: the checkpoint in {directory} is torn (the run was "
                             f"killed while writing it)")
    return arrays, meta


def restore(problem, directory: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict]:
    """Put the checkpointed state in ``directory`` into ``problem`` (a
    :class:`~clce_fem.fem.fibre.FibreProblem` on the run's mesh): the unknowns, the converged
    directors, the pressure (kPa) and the tip traction; the material is updated at that state.
    Returns the checkpoint's arrays and metadata (:func:`load`), for the driver's own state."""
    arrays, meta = load(directory, problem.comm)
    if arrays["w"].shape != problem.w.x.array.shape:
        raise ParameterError("resume: the checkpoint was written for another mesh or degree "
                             f"({arrays['w'].size} local unknowns, this mesh has "
                             f"{problem.w.x.array.size}); use the same --mesh and geometry")
    problem.w.x.array[:] = arrays["w"]
    problem.w.x.scatter_forward()
    problem.restore_directors(arrays["directors"])
    problem.pressure.value = meta["pressure"]
    problem.tip_traction.value = meta["tip_traction"]
    problem.update_material(tangent=False)
    return arrays, meta


def case_from_record(record: dict) -> Case:
    """The :class:`Case` of a run record's ``case`` entry (``Case.to_dict`` output)."""
    return Case(Geometry(**record["geometry"]), Material(**record["material"]),
                Programme(**record["programme"]), Loading(**record["loading"]),
                record["wavelength0"])


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
