"""The compiled material kernel: ``kernel.c`` and ``laminate.c`` built once per machine and
loaded with ctypes.

The NumPy kernels (:mod:`clce_fem.model.material`, ``energy``, ``tangent``) are the reference;
``kernel.c`` translates them line by line into C (stress, consistent tangent with the director
relaxation, the isochoric pull-back, and model 1's closed-form director), because in NumPy the
material update is a large share of the 3D solver's Newton iteration (benchmarks/RESULTS.md, the
material kernel); ``laminate.c`` is the relaxed energy's local solver
(:mod:`clce_fem.model.laminate_newton`). It needs only a C compiler, which the stack has anyway:
FFCx compiles every form with one.

The shared library is cached in ``$CLCE_FEM_CACHE_DIR`` (default ``$XDG_CACHE_HOME/clce_fem``,
i.e. ``~/.cache/clce_fem``), named by a hash of the source and the compile command, built under
a file lock so that MPI ranks started together compile it once. ``CLCE_FEM_KERNEL`` selects the
kernel: ``auto`` (default: C, or NumPy with a warning when it cannot be built), ``c`` (an error
if it cannot be built) or ``numpy``.

Examples
--------
>>> from clce_fem.model import ckernel
>>> ckernel.KERNELS
('auto', 'c', 'numpy')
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
#: Every file of the library (the header and the C files compiled together).
SOURCES = (SOURCE, SOURCE.with_name("kernel.h"), SOURCE.with_name("laminate.c"))
FLAGS = ["-O3", "-fPIC", "-shared", "-std=c99", "-D_DEFAULT_SOURCE"]
KERNELS = ("auto", "c", "numpy")

_state: dict[str, object] = {}


class KernelError(RuntimeError):
    """The C kernel was asked for (``CLCE_FEM_KERNEL=c``) but cannot be built or loaded.

    Parameters
    ----------
    message : str
        Why (the compiler's error, or an unknown ``CLCE_FEM_KERNEL``).

    Examples
    --------
    >>> import os
    >>> from unittest import mock
    >>> from clce_fem.model import ckernel
    >>> with mock.patch.dict(os.environ, {"CLCE_FEM_KERNEL": "fortran"}):
    ...     ckernel.reset()
    ...     try:
    ...         ckernel.available()
    ...     except ckernel.KernelError as err:
    ...         print(err)
    CLCE_FEM_KERNEL = 'fortran': allowed auto, c, numpy
    >>> ckernel.reset()
    """


def _compiler() -> list[str]:
    cc = os.environ.get("CC") or (sysconfig.get_config_var("CC") or "cc")
    return shlex.split(cc)[:1] or ["cc"]


def cache_dir() -> Path:
    """Where the compiled kernel is kept.

    Returns
    -------
    Path
        ``$CLCE_FEM_CACHE_DIR``, else ``$XDG_CACHE_HOME/clce_fem``, else
        ``~/.cache/clce_fem``.

    Examples
    --------
    >>> import os
    >>> from unittest import mock
    >>> from clce_fem.model.ckernel import cache_dir
    >>> with mock.patch.dict(os.environ, {"CLCE_FEM_CACHE_DIR": "/tmp/kernels"}):
    ...     print(cache_dir())
    /tmp/kernels
    """
    if os.environ.get("CLCE_FEM_CACHE_DIR"):
        return Path(os.environ["CLCE_FEM_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "clce_fem"


def _build() -> Path:
    """Compile the C files into the cache unless they are already there; the library's path."""
    cmd = _compiler() + FLAGS + ["-I", str(SOURCE.parent)]
    text = b"".join(f.read_bytes() for f in SOURCES)
    key = hashlib.sha256(text + " ".join(cmd).encode()).hexdigest()[:16]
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
                run = subprocess.run(cmd + [str(f) for f in SOURCES if f.suffix == ".c"]
                                     + ["-o", tmp, "-lm"], capture_output=True, text=True,
                                     timeout=120)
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
        lib.clce_acoustic.restype = ctypes.c_long
        lib.clce_acoustic.argtypes = [ctypes.c_long, dp, dp, ctypes.c_int, dp, vp, ctypes.c_int,
                                      ctypes.c_double, ctypes.c_double, dp, dp, dp]
        ip = np.ctypeslib.ndpointer(dtype=np.intc, flags="C_CONTIGUOUS")
        lib.clce_laminate.restype = ctypes.c_long
        lib.clce_laminate.argtypes = ([ctypes.c_long, ctypes.c_int, dp, dp, dp]
                                      + [ctypes.c_double] * 3 + [dp, dp, ip, dp, dp]
                                      + [ctypes.c_int, dp, ctypes.c_int, dp, ctypes.c_int, dp]
                                      + [ctypes.c_int] * 3 + [ctypes.c_double] * 2
                                      + [ctypes.c_int, dp, dp, dp, ip, dp, dp, vp])
    _state["lib"] = lib
    return lib


def available() -> bool:
    """Whether the material functions use the compiled kernel (builds it on first call).

    Returns
    -------
    bool
        False with ``CLCE_FEM_KERNEL=numpy``, inside :func:`numpy_only`, or when ``auto``
        found no working C compiler (with a ``RuntimeWarning``).

    Examples
    --------
    >>> from clce_fem.model.ckernel import available
    >>> isinstance(available(), bool)
    True
    """
    return _load() is not None


@contextlib.contextmanager
def numpy_only() -> Iterator[None]:
    """Inside this block the material functions use the NumPy reference kernel.

    For comparisons of the two kernels (tests, benchmarks); the previous state is restored on
    exit.

    Examples
    --------
    >>> from clce_fem.model.ckernel import available, numpy_only
    >>> with numpy_only():
    ...     print(available())
    False
    """
    saved = dict(_state)
    _state["lib"] = None
    try:
        yield
    finally:
        _state.clear()
        _state.update(saved)


def reset() -> None:
    """Forget the loaded kernel, so that ``CLCE_FEM_KERNEL`` is read again (tests, benchmarks).

    Examples
    --------
    >>> import os
    >>> from unittest import mock
    >>> from clce_fem.model import ckernel
    >>> with mock.patch.dict(os.environ, {"CLCE_FEM_KERNEL": "numpy"}):
    ...     ckernel.reset()
    ...     print(ckernel.available())
    False
    >>> ckernel.reset()  # read the environment again on next use
    """
    _state.clear()


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _ptr(a: np.ndarray | None) -> int | None:
    return None if a is None else a.ctypes.data


def response(F: np.ndarray, n0: np.ndarray, n: np.ndarray, mu: float, r: float, alpha: float,
             mu2: float, model2: bool, tangent: bool, relax: bool, iso: bool,
             into: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None
             ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The compiled twin of ``material.response`` / ``isochoric_response`` (needs the kernel).

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    n0, n : ndarray, shape (N, Ns, 3)
        Programmed and current (minimising) directors.
    mu, r, alpha, mu2 : float
        Moduli (kPa), anisotropy and non-ideality (-), model 2's modulus (kPa).
    model2, tangent, relax : bool
        Include model 2's term; compute the tangent; with the director relaxation.
    iso : bool
        Evaluate on ``J^(-1/3) F`` and pull back to ``F``.
    into : tuple (P_all, C_all, rows), optional
        Add point ``k``'s stress and tangent to row ``rows[k]`` of the C-contiguous
        ``P_all (M,3,3)`` and ``C_all (M,3,3,3,3)`` instead of returning them.

    Returns
    -------
    tuple
        ``(W (N,), P (N,3,3), C (N,9,9) or None)`` in kPa; ``P, C`` are ``None`` with
        ``into``.

    Raises
    ------
    FloatingPointError
        With ``iso``, where ``det F <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model import ckernel
    >>> F = np.array([[[1.1, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1 / 1.1]]])
    >>> n0 = np.array([[[1.0, 0.0, 0.0]]])
    >>> n = np.array([[[0.95421651, 0.29911677, 0.0]]])  # the minimiser (energy.py)
    >>> W, P, C = ckernel.response(F, n0, n, 350.0, 5.5, 0.05, 0.0, False, True, True, False)
    >>> round(float(W[0]), 3), C.shape
    (536.54, (1, 9, 9))
    """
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
    """The mixed form's volumetric part (needs the kernel).

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients.
    p : ndarray, shape (N,)
        Pressure-like multiplier (kPa).
    kappa : ndarray, shape (N,), or None
        Penalty modulus (kPa) of the ``cof (x) cof`` term; ``None``: no penalty.
    tangent : bool
        Compute ``C``.

    Returns
    -------
    tuple or None
        ``(J (N,), cof = J F^-T (N,3,3), S = p cof (N,3,3) (kPa), C = p d2J/dF2 + kappa
        cof (x) cof (N,3,3,3,3) (kPa) or None)``; ``None`` where any ``det F <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.ckernel import volumetric
    >>> J, cof, S, C = volumetric(1.1 * np.eye(3)[None], np.array([10.0]), None, True)
    >>> round(float(J[0]), 6), round(float(cof[0, 0, 0]), 6), round(float(S[0, 0, 0]), 6)
    (1.331, 1.21, 12.1)
    >>> volumetric(-np.eye(3)[None], np.array([10.0]), None, False) is None
    True
    """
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
    """Model 1's minimising directors: the compiled twin of ``material._directors`` for model 1.

    Parameters
    ----------
    F : ndarray, shape (N, 3, 3)
        Deformation gradients (``J^(-1/3) F`` is used with ``iso``).
    n0, ref : ndarray, shape (N, Ns, 3)
        Programmed directors; sign references.
    g1, gd : float
        ``M = g1 F F^T + gd (F n0)(F n0)^T`` (dimensionless; see ``energy._coefficients``).
    iso : bool
        Use the isochoric part of ``F``.
    rtol : float, default 1e-3
        Relative eigenvalue gap below which the Jacobi fallback is used.

    Returns
    -------
    ndarray, shape (N, Ns, 3)
        The smallest eigenvectors of ``M``, signs aligned with ``ref``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.model.ckernel import directors_model1
    >>> F = np.array([[[1.1, 0.0, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1 / 1.1]]])
    >>> n0 = np.array([[[1.0, 0.0, 0.0]]])
    >>> c = 1 - 1 / 5.5  # r = 5.5, alpha = 0.05
    >>> n = directors_model1(F, n0, n0, 0.05 - c, -0.05 - c * 4.5, iso=False)
    >>> np.round(n, 6)
    array([[[0.954217, 0.299117, 0.      ]]])
    """
    lib = _load()
    F, n0, ref = _c(F), _c(n0), _c(ref)
    out = np.empty(n0.shape)
    lib.clce_directors1(len(F), n0.shape[1], F, n0, ref, g1, gd, rtol, int(iso), out)
    return out
