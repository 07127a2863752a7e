"""Progress lines of a long run (the load stepping of
:class:`clce_fem.solvers.inflation.Inflation`).

:class:`Progress` is the callable that ``Inflation(progress=...)`` takes: it receives one
message string per event (a converged pressure with its step, Newton iterations, observables,
time and time left; a step cut; a jump) and

* prints nothing under ``quiet`` (``--quiet``, or MPI ranks other than 0);
* prints plain lines, flushed at once, when the stream is not a terminal (a log file, CI);
* on a terminal, shows the indented sub-step messages (step cuts, arc-length steps) on one
  line that the next message overwrites, and keeps every other message; it adds the elapsed
  time to the transient line.

Examples
--------
>>> import io
>>> from clce_fem.cli.progress import Progress
>>> log = io.StringIO()  # not a terminal: plain lines
>>> say = Progress(stream=log)
>>> say("P =  10.00 kPa [1/4]")
>>> say("    step cut to 5 (DIVERGED_MAX_IT after 15 its)")
>>> print(log.getvalue())
P =  10.00 kPa [1/4]
    step cut to 5 (DIVERGED_MAX_IT after 15 its)
<BLANKLINE>
"""

from __future__ import annotations

import shutil
import sys
import time
from typing import TextIO


class Progress:
    """``Progress(quiet=False)(message)``: one progress message (see the module docstring).

    Parameters
    ----------
    quiet : bool
        Print nothing.
    stream : file, optional
        Where to print (default ``sys.stdout``).
    tty : bool, optional
        Overrides the terminal detection.

    Examples
    --------
    >>> import io
    >>> from clce_fem.cli.progress import Progress
    >>> screen = io.StringIO()
    >>> say = Progress(stream=screen, tty=True)  # a terminal: sub-steps are transient
    >>> say("    step cut to 5")
    >>> say("P =  10.00 kPa [1/4]")
    >>> screen.getvalue().split("\\r\\x1b[K")[-1]  # the sub-step was overwritten
    'P =  10.00 kPa [1/4]\\n'
    """

    def __init__(self, quiet: bool = False, stream: TextIO | None = None,
                 tty: bool | None = None) -> None:
        self.quiet = quiet
        self.stream = stream if stream is not None else sys.stdout
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty()) if tty is None else tty
        self.t0 = time.perf_counter()
        self._transient = False

    def __call__(self, message: str) -> None:
        if self.quiet:
            return
        if not self.tty:
            print(message, file=self.stream, flush=True)
            return
        transient = message.startswith("    ")
        width = shutil.get_terminal_size((100, 24)).columns
        if transient:
            text = f"{message.strip()} ({time.perf_counter() - self.t0:.0f} s)"
            self.stream.write("\r\x1b[K" + text[: max(10, width - 1)])
        else:
            self.stream.write(("\r\x1b[K" if self._transient else "") + message + "\n")
        self.stream.flush()
        self._transient = transient

    def close(self) -> None:
        """End a pending transient line (call when the run is over).

        Examples
        --------
        >>> import io
        >>> from clce_fem.cli.progress import Progress
        >>> screen = io.StringIO()
        >>> say = Progress(stream=screen, tty=True)
        >>> say("    arc-length step cut to 0.05")
        >>> say.close()
        >>> screen.getvalue().endswith("\\n")
        True
        """
        if self._transient and not self.quiet:
            self.stream.write("\n")
            self.stream.flush()
            self._transient = False


def progress_for(quiet: bool = False, comm=None) -> Progress:
    """The :class:`Progress` of this process: quiet when ``quiet`` or on an MPI rank other
    than 0 of ``comm``.

    Examples
    --------
    >>> from mpi4py import MPI
    >>> from clce_fem.cli.progress import progress_for
    >>> progress_for(quiet=False, comm=MPI.COMM_SELF).quiet, progress_for(quiet=True).quiet
    (False, True)
    """
    rank = comm.rank if comm is not None else 0
    return Progress(quiet=quiet or rank != 0)
