"""Timing of the material kernel (the 3D solver's hot loop): compiled C against NumPy.

For ``N`` points with ``Ns`` helix samples each (per-point programmed directors, as in the
solver), times :func:`~clce_fem.model.material.response` and
:func:`~clce_fem.model.material.isochoric_response` for model 1 and model 2, stress only
(``tangent=False``, the line-search residuals) and stress + consistent tangent (Jacobians),
without and with previous directors ``n_prev``, once with the NumPy reference kernel and once
with the compiled one (:mod:`clce_fem.model.ckernel`), in the same process on the same ``F``. Each
line: the best of ``--repeat`` runs (ms), the ratio to a neo-Hookean baseline measured in the
same process (``P = mu F``, ``C = mu I (x) I`` materialised as ``(N,3,3,3,3)``) and the C
kernel's speed-up over NumPy, so that no figure depends on the machine's speed.

    PYTHONPATH=. python -m benchmarks.bench_kernel [--n 20000] [--ns 8] [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from clce_fem.model import ckernel
from clce_fem.model.director import cylindrical_basis, helix_angles, programmed_directors
from clce_fem.model.material import isochoric_response, response
from clce_fem.model.params import Material, Programme


def best_ms(fn, repeat: int) -> float:
    """Best wall time of ``fn()`` over ``repeat`` runs (ms)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return 1e3 * best


def neo_hookean(F: np.ndarray, mu: float):
    """The baseline: ``P = mu F`` (kPa) and ``C = mu I (x) I`` (kPa) as ``(N,3,3,3,3)``."""
    P = mu * F
    C = np.zeros((len(F), 3, 3, 3, 3))
    for i in range(3):
        for j in range(3):
            C[:, i, j, i, j] = mu
    return P, C


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="points")
    ap.add_argument("--ns", type=int, default=8, help="helix samples per point")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    F = np.eye(3) + 0.15 * rng.standard_normal((args.n, 3, 3))
    F[np.linalg.det(F) < 0, :, 0] *= -1
    x = rng.standard_normal((args.n, 3))  # reference points: the cylindrical frames vary
    e_z, e_theta, _ = cylindrical_basis(x)
    n0 = programmed_directors(helix_angles(Programme("twisted", ns=args.ns), 0.85), e_z, e_theta)
    t_base = best_ms(lambda: neo_hookean(F, 350.0), args.repeat)
    print(f"N = {args.n}, Ns = {args.ns}; baseline (neo-Hookean P, C): {t_base:.2f} ms")
    print(f"{'kernel':20s} {'model':>5s} {'tangent':>7s} {'n_prev':>6s} {'NumPy ms':>9s} "
          f"{'x base':>7s} {'C ms':>8s} {'x base':>7s} {'C speed-up':>10s}")
    for mat in (Material(mu=350.0), Material(mu=350.0, model=2, mu2=122.5)):
        for kernel in (response, isochoric_response):
            n_prev = kernel(F, n0, mat, tangent=False).n  # converged directors of a last step
            for tangent in (False, True):
                for prev in (None, n_prev):
                    t = {}
                    for impl in ("numpy", "c"):
                        use_kernel(impl)
                        t[impl] = best_ms(lambda k=kernel, m=mat, tg=tangent, p=prev: k(
                            F, n0, m, n_prev=p, tangent=tg), args.repeat)
                    print(f"{kernel.__name__:20s} {mat.model:5d} {tangent!s:>7s} "
                          f"{prev is not None!s:>6s} {t['numpy']:9.1f} "
                          f"{t['numpy'] / t_base:7.1f} {t['c']:8.1f} {t['c'] / t_base:7.1f} "
                          f"{t['numpy'] / t['c']:10.1f}")
    use_kernel("auto")


def use_kernel(impl: str) -> None:
    """Select the material kernel (``numpy``, ``c`` or ``auto``) for the following calls."""
    os.environ["CLCE_FEM_KERNEL"] = impl
    ckernel.reset()
    if impl == "c" and not ckernel.available():
        raise SystemExit("the C kernel cannot be built here (see clce_fem/model/ckernel.py)")

if __name__ == "__main__":
    main()
