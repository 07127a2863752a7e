"""The compiled material kernel: ``kernel.c`` built once per machine and loaded with ctypes.

The NumPy kernels of :mod:`clce_fem.model.material` are the reference; ``kernel.c`` translates them
line by line into C (stress, consistent tangent with the director relaxation, the isochoric
pull-back, and model 1's closed-form director), which makes the 3D solver's material update
several times faster (``benchmarks/bench_kernel.py``). It needs only a C compiler, which the
stack has anyway: FFCx compiles every form with one.

The shared library is cached in ``$CLCE_FEM_CACHE_DIR`` (default ``$XDG_CACHE_HOME/clce_fem``,
i.e. ``~/.cache/clce_fem``), named by a hash of the source and the compile command, built under
a file lock so that MPI ranks started together compile it once. ``CLCE_FEM_KERNEL`` selects the
kernel: ``auto`` (default: C, or NumPy with a warning when it cannot be built), ``c`` (an error
if it cannot be built) or ``numpy``.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import hashlib
import os
import shlex
import subprocess
import sysconfig
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).with_name("kernel.c")
FLAGS = ["-O3", "-fPIC", "-shared", "-std=c99", "-D_DEFAULT_SOURCE"]
KERNELS = ("auto", "c", "numpy")

_state: dict[str, object] = {}


class KernelError(RuntimeError):
    """The C kernel was asked for (``CLCE_FEM_KERNEL=c``) but cannot be built or loaded."""


def _compiler() -> list[str]:
    cc = os.environ.get("CC") or (sysconfig.get_config_var("CC") or "cc")
    return shlex.split(cc)[:1] or ["cc"]


def cache_dir() -> Path:
    """Where the compiled kernel is kept (see the module docstring)."""
    if os.environ.get("CLCE_FEM_CACHE_DIR"):
        return Path(os.environ["CLCE_FEM_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "clce_fem"


def _build() -> Path:
    """Compile ``kernel.c`` into the cache unless it is already there; the library's path."""
    cmd = _compiler() + FLAGS
    key = hashlib.sha256(SOURCE.read_bytes() + " ".join(cmd).encode()).hexdigest()[:16]
    out = cache_dir() / f"libclce_kernel_{key}.so"
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.parent / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process may be compiling the same source
        if not out.exists():
            fd, tmp = tempfile.mkstemp(suffix=".so", dir=out.parent)
            os.close(fd)
            try:
                run = subprocess.run(cmd + [str(SOURCE), "-o", tmp, "-lm"], capture_output=True,
                                     text=True, timeout=120)
                if run.returncode != 0:
                    raise KernelError(f"compiling {SOURCE.name} failed ({' '.join(cmd)}):\n"
                                      f"{run.stderr.strip()}")
                os.replace(tmp, out)
            finally:
                if os.path.exists(tmp):
                    os.unlink(tmp)
    return out


def _load():
    """The loaded library with its argument types (``None`` when the NumPy kernel is used)."""
    if "lib" in _state:
        return _state["lib"]
    choice = os.environ.get("CLCE_FEM_KERNEL", "auto").strip().lower()
    if choice not in KERNELS:
        raise KernelError(f"CLCE_FEM_KERNEL = {choice!r}: allowed {', '.join(KERNELS)}")
    lib = None
    if choice != "numpy":
        try:
            lib = ctypes.CDLL(str(_build()))
        except (OSError, subprocess.SubprocessError, KernelError) as exc:
            if choice == "c":
                raise KernelError(f"the C material kernel is not available: {exc}") from exc
            warnings.warn(f"clce_fem: the C material kernel is not available, using the slower "
                          f"NumPy one ({exc})", RuntimeWarning, stacklevel=3)
    if lib is not None:
        dp = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
        lib.clce_response.restype = ctypes.c_long
        vp = ctypes.c_void_p
        lib.clce_response.argtypes = ([ctypes.c_long, ctypes.c_int, dp, dp, dp]
                                      + [ctypes.c_double] * 4 + [ctypes.c_int] * 4
                                      + [vp, dp, dp, vp])
        lib.clce_volumetric.restype = ctypes.c_long
        lib.clce_volumetric.argtypes = [ctypes.c_long, dp, dp, vp, ctypes.c_int, dp, dp, dp, vp]
        lib.clce_directors1.restype = ctypes.c_long
        lib.clce_directors1.argtypes = ([ctypes.c_long, ctypes.c_int, dp, dp, dp]
                                        + [ctypes.c_double] * 3 + [ctypes.c_int, dp])
    _state["lib"] = lib
    return lib


def available() -> bool:
    """Whether the material functions use the compiled kernel (builds it on first call)."""
    return _load() is not None


@contextlib.contextmanager
def numpy_only() -> Iterator[None]:
    """Inside this block the material functions use the NumPy reference kernel (benchmarks)."""
    saved = dict(_state)
    _state["lib"] = None
    try:
        yield
    finally:
        _state.clear()
        _state.update(saved)


def reset() -> None:
    """Forget the loaded kernel, so that ``CLCE_FEM_KERNEL`` is read again (tests, benchmarks)."""
    _state.clear()


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _ptr(a: np.ndarray | None) -> int | None:
    return None if a is None else a.ctypes.data


def response(F: np.ndarray, n0: np.ndarray, n: np.ndarray, mu: float, r: float, alpha: float,
             mu2: float, model2: bool, tangent: bool, relax: bool, iso: bool,
             into: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None
             ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Helix-averaged energy ``W (N,)``, stress ``P (N,3,3)`` and tangent ``C (N,9,9)`` (kPa) at
    ``F (N,3,3)`` with programmed and current directors ``n0, n (N,Ns,3)``; moduli ``mu, mu2``
    kPa. ``iso``: on ``J^(-1/3) F``, pulled back to ``F`` (raises FloatingPointError for
    ``det F <= 0``). The compiled twin of ``material.response`` / ``isochoric_response``.
    ``into = (P_all, C_all, rows)``: add point ``k``'s stress and tangent to row ``rows[k]`` of
    the C-contiguous ``P_all (M,3,3)`` and ``C_all (M,3,3,3,3)`` instead (then ``P, C`` are
    returned as ``None``)."""
    lib = _load()
    F, n0, n = _c(F), _c(n0), _c(n)
    N, ns = n.shape[:2]
    W = np.empty(N)
    if into is None:
        P, C, rows = np.empty((N, 3, 3)), np.empty((N, 9, 9)) if tangent else None, None
    else:
        P, C, rows = into
        rows = np.ascontiguousarray(rows, dtype=np.int64)
        for a in (P, C) if tangent else (P,):
            if not (a.flags.c_contiguous and a.dtype == np.float64):
                raise ValueError("into: P_all and C_all must be C-contiguous float64 arrays")
    bad = lib.clce_response(N, ns, F, n0, n, mu, r, alpha, mu2, int(model2), int(tangent),
                            int(relax), int(iso), _ptr(rows), W, P, _ptr(C) if tangent else None)
    if bad >= 0:
        raise FloatingPointError(f"inverted element: det F = {np.linalg.det(F[bad]):.3g} <= 0")
    return (W, P, C) if into is None else (W, None, None)


def volumetric(F: np.ndarray, p: np.ndarray, kappa: np.ndarray | None, tangent: bool):
    """The mixed form's volumetric part at ``F (N,3,3)`` with pressure-like ``p (N,)`` (kPa):
    ``(J (N,), cof = J F^-T, S = p cof (N,3,3), C = p d2J/dF2 + kappa cof (x) cof
    (N,3,3,3,3) or None)``; ``None`` instead of the whole tuple where ``det F <= 0``."""
    lib = _load()
    F, p = _c(F), _c(p)
    N = len(F)
    J, cof, S = np.empty(N), np.empty((N, 3, 3)), np.empty((N, 3, 3))
    C = np.empty((N, 3, 3, 3, 3)) if tangent else None
    kappa = None if kappa is None else _c(kappa)
    if lib.clce_volumetric(N, F, p, _ptr(kappa), int(tangent), J, cof, S, _ptr(C)) >= 0:
        return None
    return J, cof, S, C


def directors_model1(F: np.ndarray, n0: np.ndarray, ref: np.ndarray, g1: float, gd: float,
                     iso: bool, rtol: float = 1e-3) -> np.ndarray:
    """Model 1's minimising directors ``(N,Ns,3)``: the smallest eigenvector of
    ``M = g1 F F^T + gd (F n0)(F n0)^T`` per sample (``F -> J^(-1/3) F`` with ``iso``), signs
    aligned with ``ref (N,Ns,3)``; ``rtol``: relative eigenvalue gap below which the Jacobi
    fallback is used. The compiled twin of ``material._directors`` for model 1."""
    lib = _load()
    F, n0, ref = _c(F), _c(n0), _c(ref)
    out = np.empty(n0.shape)
    lib.clce_directors1(len(F), n0.shape[1], F, n0, ref, g1, gd, rtol, int(iso), out)
    return out
