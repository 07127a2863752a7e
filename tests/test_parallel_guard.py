"""The MPI failure guard (clce_fem.fem.parallel): under ``mpiexec -n 2`` an exception on one rank
stops both ranks with a message naming the rank, instead of leaving the other rank waiting in a
collective; in serial the guard changes nothing (exit codes, exceptions, no mpi4py import)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from clce_fem.fem import parallel
from clce_fem.fem.parallel import abort_message, run_collectively

ROOT = Path(__file__).resolve().parents[1]
#: A run that has not ended after this many seconds hangs (an abort takes a few seconds).
HANG_S = 60.0


def _mpiexec() -> str | None:
    here = Path(sys.executable).parent / "mpiexec"
    return str(here) if here.exists() else shutil.which("mpiexec")


def _env() -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if hasattr(os, "geteuid") and os.geteuid() == 0:  # OpenMPI refuses root without these
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return env


def _run(cmd: list[str], cwd: Path, timeout: float = HANG_S) -> tuple[int, str, str, float]:
    """Run ``cmd`` in its own session; on timeout kill the whole session (launcher and ranks)
    and fail. Returns (exit code, stdout, stderr, seconds)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"{' '.join(cmd)} still running after {timeout:g} s (hang); stderr:\n"
                    f"{err[-2000:]}")
    return proc.returncode, out, err, time.perf_counter() - t0


def _script(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "script.py"
    path.write_text(textwrap.dedent(body))
    return path


# ------------------------------------------------------------------------------ serial


def test_returns_main_exit_code_and_passes_argv():
    seen: list[object] = []

    def main(argv: list[str] | None) -> int:
        seen.append(argv)
        return 3

    assert run_collectively(main, ["--x"]) == 3 and seen == [["--x"]]
    assert run_collectively(lambda argv: None) == 0
    assert run_collectively(lambda argv: 2, []) == 2


@pytest.mark.parametrize("exc", [ValueError("bad"), OSError("disk full"),
                                 SystemExit(2), KeyboardInterrupt()])
def test_serial_exceptions_propagate_unchanged(exc):
    def main(argv: list[str] | None) -> int:
        raise exc

    with pytest.raises(type(exc)) as info:
        run_collectively(main)
    assert info.value is exc


def test_without_mpi4py_imported_the_guard_is_serial(monkeypatch):
    """No ``mpi4py.MPI`` in the program (NumPy-only install): no MPI, the exception propagates."""
    monkeypatch.delitem(sys.modules, "mpi4py.MPI", raising=False)
    assert parallel._mpi() is None
    assert parallel.abort_all(RuntimeError("x")) is False
    with pytest.raises(RuntimeError, match="numpy only"):
        run_collectively(lambda argv: (_ for _ in ()).throw(RuntimeError("numpy only")))


def test_serial_failure_is_the_usual_traceback(tmp_path):
    """Without mpiexec: Python's own traceback and exit code 1, no abort message."""
    script = _script(tmp_path, """
        import sys
        from clce_fem.fem.parallel import run_collectively

        def main(argv):
            raise RuntimeError("serial failure")

        sys.exit(run_collectively(main))
    """)
    code, _, err, _ = _run([sys.executable, str(script)], tmp_path)
    assert code == 1
    assert "Traceback" in err and "RuntimeError: serial failure" in err
    assert "aborting" not in err


def test_abort_message_names_rank_exception_and_frames():
    def inner() -> None:
        raise OSError("cannot write results.csv")

    try:
        inner()
    except OSError as exc:
        text = abort_message(exc, 1, 4)
    lines = text.splitlines()
    assert lines[0] == "error: rank 1 of 4 failed: OSError: cannot write results.csv"
    assert "in inner" in text and "Traceback" in text
    assert lines[-1].startswith("error: rank 1 of 4 failed; aborting all 4 MPI ranks")
    assert f"exit code {parallel.ABORT_EXIT_CODE}" in lines[-1]


# ------------------------------------------------------------------------------ mpiexec

_RANK1_FAILS = """
    import sys

    from mpi4py import MPI

    from clce_fem.cli import main as cli
    from clce_fem.fem.parallel import run_collectively


    def main(argv):
        comm = MPI.COMM_WORLD
        if comm.rank == 1:
            raise RuntimeError("deliberate failure on rank 1")
        print("rank 0 waiting in allreduce", flush=True)
        comm.allreduce(1)  # rank 1 never joins: without the guard rank 0 waits forever
        return 0


    if sys.argv[1] == "guard":
        sys.exit(run_collectively(main, sys.argv[2:]))
    cli.HANDLERS["sweep"] = main  # the dispatch of `clce-fem COMMAND`
    sys.exit(cli.main(["sweep"]))
"""


def _need_mpi() -> str:
    pytest.importorskip("mpi4py")
    mpiexec = _mpiexec()
    if mpiexec is None:
        pytest.skip("no mpiexec")
    return mpiexec


@pytest.mark.mpi
@pytest.mark.parametrize("route", ["guard", "cli"])
def test_one_failing_rank_stops_both(tmp_path, route):
    mpiexec = _need_mpi()
    script = _script(tmp_path, _RANK1_FAILS)
    code, out, err, seconds = _run([mpiexec, "-n", "2", sys.executable, str(script), route],
                                   tmp_path)
    text = out + err
    assert code != 0, text[-2000:]
    assert seconds < HANG_S
    assert "error: rank 1 of 2 failed: RuntimeError: deliberate failure on rank 1" in err, \
        text[-2000:]
    assert "in main" in err  # the traceback's frame
    assert "rank 0 of 2 failed" not in text


@pytest.mark.mpi
@pytest.mark.parametrize("code", [0, 3])
def test_collective_exit_codes_are_unchanged(tmp_path, code):
    mpiexec = _need_mpi()
    script = _script(tmp_path, f"""
        import sys

        from mpi4py import MPI

        from clce_fem.fem.parallel import run_collectively

        sys.exit(run_collectively(lambda argv: MPI.COMM_WORLD.allreduce({code}) // 2))
    """)
    got, out, err, _ = _run([mpiexec, "-n", "2", sys.executable, str(script)], tmp_path)
    assert got == code, (out + err)[-2000:]
    assert "failed" not in err


@pytest.mark.mpi
@pytest.mark.dolfinx
@pytest.mark.parametrize("route", ["demo", "cli"])
def test_inflate_rank0_write_error_stops_both(tmp_path, route):
    """``--output`` below a regular file: rank 0 fails writing run.toml while rank 1 goes on
    to build the mesh (a collective). Both must stop, with rank 0's error."""
    pytest.importorskip("dolfinx")
    mpiexec = _need_mpi()
    (tmp_path / "afile").write_text("not a folder\n")
    cmd = ([sys.executable, str(ROOT / "demos" / "inflate.py")] if route == "demo"
           else [sys.executable, "-m", "clce_fem.cli.main", "inflate"])
    code, out, err, seconds = _run(
        [mpiexec, "-n", "2", *cmd, "--alignment", "circumferential", "--mesh", "coarse",
         "--pmax", "4", "--dp", "4", "--no-stability", "--quiet", "--output", "afile/out"],
        tmp_path, timeout=HANG_S + 60)  # + the import of DOLFINx on a busy machine
    assert code != 0, (out + err)[-2000:]
    assert seconds < HANG_S + 60
    assert "error: rank 0 of 2 failed: NotADirectoryError" in err, err[-2000:]
    assert "afile/out" in err
