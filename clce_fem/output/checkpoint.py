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

Examples
--------
>>> import tempfile, types
>>> import numpy as np
>>> from clce_fem.output.checkpoint import load, save
>>> comm = types.SimpleNamespace(rank=0, size=1, barrier=lambda: None)  # one rank, no MPI
>>> with tempfile.TemporaryDirectory() as tmp:
...     save(tmp, comm, {"w": np.arange(3.0)}, {"serial": 1, "pressure": 40.0})
...     arrays, meta = load(tmp, comm)
>>> arrays["w"], meta["pressure"]
(array([0., 1., 2.]), 40.0)
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from clce_fem.model import presets
from clce_fem.model.laminate import Laminate
from clce_fem.model.params import Case, Geometry, Loading, Material, ParameterError, Programme

STATE = "state.json"


def _rank_file(directory: Path, rank: int, size: int) -> Path:
    return directory / f"rank{rank}-of{size}.npz"


def save(directory: str | os.PathLike, comm, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Write one checkpoint (collective): this rank's ``arrays``, then rank 0's ``meta``.

    Parameters
    ----------
    directory : str or path
        The checkpoint folder (created).
    comm : MPI communicator
        Anything with ``rank``, ``size`` and ``barrier()``.
    arrays : dict of str to ndarray
        This rank's arrays (``rank<r>-of<n>.npz``).
    meta : dict
        Rank 0's JSON state (``state.json``); its ``serial`` marks both files.

    Examples
    --------
    >>> from pathlib import Path
    >>> from clce_fem.output.checkpoint import save
    >>> import tempfile, types
    >>> import numpy as np
    >>> comm = types.SimpleNamespace(rank=0, size=1, barrier=lambda: None)  # one rank, no MPI
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     save(tmp, comm, {"w": np.zeros(3)}, {"serial": 1})
    ...     print(sorted(p.name for p in Path(tmp).iterdir()))
    ['rank0-of1.npz', 'state.json']
    """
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
    """Read the checkpoint in ``directory`` for this rank.

    Parameters
    ----------
    directory : str or path
        The checkpoint folder.
    comm : MPI communicator
        Anything with ``rank`` and ``size``.

    Returns
    -------
    arrays : dict of str to ndarray
        This rank's arrays.
    meta : dict
        The JSON state.

    Raises
    ------
    ParameterError
        One line with the reason: no checkpoint, a torn one, or another rank count.

    Examples
    --------
    >>> from clce_fem.output.checkpoint import load
    >>> import tempfile, types
    >>> import numpy as np
    >>> comm = types.SimpleNamespace(rank=0, size=1, barrier=lambda: None)  # one rank, no MPI
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     load(tmp, comm)
    Traceback (most recent call last):
        ...
    clce_fem.model.params.ParameterError: resume: no checkpoint in ... (expected .../state.json)
    """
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
    """Put the checkpointed state in ``directory`` into ``problem``.

    The unknowns, the converged directors (and laminates), the pressure (kPa) and the tip
    traction are set and the material is updated at that state.

    Parameters
    ----------
    problem : FibreProblem
        A :class:`~clce_fem.fem.fibre.FibreProblem` on the run's mesh (or anything with its
        ``comm``, ``w``, ``pressure``, ``tip_traction``, ``restore_directors`` and
        ``update_material``).
    directory : str or path
        The checkpoint folder.

    Returns
    -------
    tuple
        The checkpoint's arrays and metadata (:func:`load`), for the driver's own state.

    Raises
    ------
    ParameterError
        As :func:`load`, or when the checkpoint is of another mesh.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> from clce_fem.output.checkpoint import restore, save
    >>> import tempfile, types
    >>> import numpy as np
    >>> comm = types.SimpleNamespace(rank=0, size=1, barrier=lambda: None)  # one rank, no MPI
    >>> class Problem:  # the parts of a FibreProblem that restore uses
    ...     comm, pressure, tip_traction = comm, NS(value=0.0), NS(value=0.0)
    ...     w = NS(x=NS(array=np.zeros(3), scatter_forward=lambda: None))
    ...     def restore_directors(self, n): self.n = n
    ...     def update_material(self, tangent): pass
    >>> problem = Problem()
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     save(tmp, comm, {"w": np.ones(3), "directors": np.zeros((2, 8, 3))},
    ...          {"serial": 3, "pressure": 40.0, "tip_traction": 0.1})
    ...     _ = restore(problem, tmp)
    >>> problem.w.x.array, problem.pressure.value
    (array([1., 1., 1.]), 40.0)
    """
    arrays, meta = load(directory, problem.comm)
    if arrays["w"].shape != problem.w.x.array.shape:
        raise ParameterError("resume: the checkpoint was written for another mesh or degree "
                             f"({arrays['w'].size} local unknowns, this mesh has "
                             f"{problem.w.x.array.size}); use the same --mesh and geometry")
    problem.w.x.array[:] = arrays["w"]
    problem.w.x.scatter_forward()
    laminate = Laminate.from_arrays(arrays)
    if laminate is None:
        problem.restore_directors(arrays["directors"])
    else:  # the relaxed energy's internal variable too
        problem.restore_directors(arrays["directors"], laminate)
    problem.pressure.value = meta["pressure"]
    problem.tip_traction.value = meta["tip_traction"]
    problem.update_material(tangent=False)
    return arrays, meta


def case_from_record(record: dict, legacy: bool = False) -> Case:
    """The case of a run record's ``case`` entry.

    Parameters
    ----------
    record : dict
        :meth:`Case.to_dict <clce_fem.model.params.Case.to_dict>` output (e.g. read back from
        JSON).
    legacy : bool, default False
        The record predates the ``derived`` entry of ``run.json`` (and the paper's samples):
        a twisted fibre without ``theta0`` then had the bias angle of
        :func:`~clce_fem.model.presets.legacy_bias_angle`, which becomes explicit.

    Returns
    -------
    Case
        The checked case.

    Examples
    --------
    >>> import json
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.output.checkpoint import case_from_record
    >>> case = make_case("twisted", energy="gent", jm=20.0)
    >>> case_from_record(json.loads(json.dumps(case.to_dict()))) == case
    True
    >>> case_from_record(make_case("twisted").to_dict()).material.jm  # null: no limit
    inf
    """
    programme = dict(record["programme"])
    if legacy and programme["alignment"] == "twisted" and programme.get("theta0") is None:
        programme["theta0"] = presets.legacy_bias_angle(programme["twist_density"],
                                                        record["geometry"]["rout"])
    material = {"relaxation": "none", **record["material"]}  # older records: the pointwise one
    if material.get("jm") is None:  # no Gent limit (older records wrote Infinity)
        material["jm"] = math.inf
    return Case(Geometry(**record["geometry"]), Material(**material),
                Programme(**programme), Loading(**record["loading"]), record["wavelength0"])


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
