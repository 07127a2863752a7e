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
"""

from __future__ import annotations

import shutil
import sys
import time
from typing import TextIO


class Progress:
    """``Progress(quiet=False)(message)``: one progress message (see the module docstring).

    ``stream`` defaults to ``sys.stdout``; ``tty`` overrides the terminal detection."""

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
        """End a pending transient line (call when the run is over)."""
        if self._transient and not self.quiet:
            self.stream.write("\n")
            self.stream.flush()
            self._transient = False


def progress_for(quiet: bool = False, comm=None) -> Progress:
    """The :class:`Progress` of this process: quiet when ``quiet`` or on an MPI rank other
    than 0 of ``comm``."""
    rank = comm.rank if comm is not None else 0
    return Progress(quiet=quiet or rank != 0)
