"""Stop every MPI rank when one rank fails, instead of leaving the others waiting.

Under ``mpiexec -n N`` an exception raised on one rank only (an ``OSError`` writing a file on
rank 0, a bug) ends that rank, while the other ranks wait forever in the next collective
operation (mesh distribution, a reduction, a PETSc solve). :func:`run_collectively` runs a
command-line ``main`` and, if an uncaught exception escapes it on any rank of a parallel run,
prints one message naming the rank and the exception (with the last frames of the traceback)
to stderr and calls ``MPI.COMM_WORLD.Abort``, which stops all ranks: the launcher then exits
with a non-zero code instead of hanging.

The abort is called at once, in the ``except`` block, rather than at interpreter exit (as
``python -m mpi4py`` does): exit handlers such as PETSc's finalisation may themselves wait for
the other ranks.

Normal exits are not touched: a return value, ``SystemExit`` (argparse's exit code 2) and
``KeyboardInterrupt`` (Ctrl-C, which the launcher forwards to every rank) pass through as
before. In serial, or when the program has not initialised MPI (this module does not import
:mod:`mpi4py` itself; without it there are no collectives to hang in), an exception propagates
unchanged and Python prints its usual traceback (exit code 1).

Examples
--------
>>> from clce_fem.fem.parallel import run_collectively
>>> run_collectively(lambda argv: 2, ["--alpha", "-1"])  # a command's exit code
2
"""

from __future__ import annotations

import sys
import time
import traceback
from collections.abc import Callable
from types import ModuleType

#: Seconds between writing the message and ``MPI_Abort``: without the pause the launcher
#: (MPICH's hydra) may kill the rank before it has forwarded the rank's stderr.
ABORT_GRACE_S: float = 0.5

#: Exit code passed to ``MPI_Abort`` (that of an uncaught exception in serial Python; distinct
#: from the project's 2 = bad input and 3 = run stopped).
ABORT_EXIT_CODE = 1

#: Traceback frames shown in the abort message (the innermost ones).
TRACEBACK_FRAMES = 8


def _mpi() -> ModuleType | None:
    """``mpi4py.MPI`` if the program has imported it and MPI is running, else ``None``."""
    mpi = sys.modules.get("mpi4py.MPI")
    if mpi is None:
        return None
    try:
        if not mpi.Is_initialized() or mpi.Is_finalized():
            return None
    except Exception:  # pragma: no cover - a broken MPI: behave as in serial
        return None
    return mpi


def abort_message(exc: BaseException, rank: int, size: int,
                  exit_code: int = ABORT_EXIT_CODE) -> str:
    """The text printed by the failing rank before the abort.

    Parameters
    ----------
    exc : BaseException
        The exception that escaped.
    rank, size : int
        The failing rank and the number of ranks.
    exit_code : int
        The code passed to ``MPI_Abort``.

    Returns
    -------
    str
        A header naming the rank and the exception, the last :data:`TRACEBACK_FRAMES` frames
        of its traceback, and a closing line.

    Examples
    --------
    >>> from clce_fem.fem.parallel import abort_message
    >>> try:
    ...     raise OSError("disk full")
    ... except OSError as err:
    ...     print(abort_message(err, rank=1, size=4))
    error: rank 1 of 4 failed: OSError: disk full
    Traceback (most recent call last):
    ...
    OSError: disk full
    error: rank 1 of 4 failed; aborting all 4 MPI ranks (MPI_Abort, exit code 1)
    """
    what = "".join(traceback.format_exception_only(exc)).strip()
    frames = "".join(traceback.format_exception(exc, limit=-TRACEBACK_FRAMES)).rstrip()
    return (f"error: rank {rank} of {size} failed: {what}\n{frames}\n"
            f"error: rank {rank} of {size} failed; aborting all {size} MPI ranks "
            f"(MPI_Abort, exit code {exit_code})\n")


def abort_all(exc: BaseException, exit_code: int = ABORT_EXIT_CODE) -> bool:
    """Report ``exc`` on stderr and abort every rank, if MPI runs on more than one.

    Parameters
    ----------
    exc : BaseException
        The exception that escaped on this rank.
    exit_code : int
        The code passed to ``MPI_Abort``.

    Returns
    -------
    bool
        ``False`` (nothing done) in serial or without MPI; in parallel it does not return.

    Examples
    --------
    >>> from clce_fem.fem.parallel import abort_all
    >>> abort_all(RuntimeError("a bug"))  # serial: nothing to abort
    False
    """
    mpi = _mpi()
    if mpi is None:
        return False
    comm = mpi.COMM_WORLD
    if comm.size <= 1:
        return False
    text = abort_message(exc, comm.rank, comm.size, exit_code)
    try:  # what this rank printed before, then the message, before the processes are killed
        sys.stdout.flush()
    except Exception:  # pragma: no cover - a closed stream must not prevent the abort
        pass
    try:
        sys.stderr.write(text)
        sys.stderr.flush()
    except Exception:  # pragma: no cover
        pass
    time.sleep(ABORT_GRACE_S)  # let the launcher forward the message before it kills us
    comm.Abort(exit_code)
    return True  # pragma: no cover - Abort does not return


def run_collectively(main: Callable[[list[str] | None], int | None],
                     argv: list[str] | None = None) -> int:
    """Run a command's ``main`` so that one rank's failure stops every rank.

    An exception (an :class:`Exception`) escaping ``main`` on any rank of a parallel MPI run
    stops all ranks via ``MPI.COMM_WORLD.Abort(ABORT_EXIT_CODE)`` after one message on stderr
    naming the rank. In serial, without MPI, and for ``SystemExit`` / ``KeyboardInterrupt``,
    the exception propagates unchanged.

    Parameters
    ----------
    main : callable
        ``main(argv)``, returning the exit code or ``None``.
    argv : list of str, optional
        Its arguments.

    Returns
    -------
    int
        The exit code (``None`` counts as 0).

    Examples
    --------
    >>> from clce_fem.fem.parallel import run_collectively
    >>> run_collectively(lambda argv: None), run_collectively(lambda argv: 3, [])
    (0, 3)
    """
    try:
        code = main(argv)
    except Exception as exc:
        abort_all(exc)
        raise
    return 0 if code is None else int(code)
