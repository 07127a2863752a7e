"""First-run form compilation (``bench_scaling.py --part jit``): a fresh process builds the
problem and the neo-Hookean baseline and does one residual + Jacobian, with an empty FFCx /
DOLFINx cache and then with that cache warm."""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from benchmarks.bench_common import PY, ROOT, say

#: The child process: imports, the problem's forms, its first residual and Jacobian, the
#: baseline's forms (``bench_newton.NeoHookeanBaseline``), timed; printed as JSON.
JIT_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from mpi4py import MPI
from benchmarks.bench_newton import NeoHookeanBaseline  # (run with cwd = the checkout)
from clce_fem.fem import gmshmesh as geo
from validation.vlib import pointwise_case
from clce_fem.fem.fibre import FibreProblem
t_import = time.perf_counter() - t0
case = pointwise_case("circumferential", pmax=10.0)
fibre = geo.build_mesh(case.geometry, "coarse")
t1 = time.perf_counter()
pb = FibreProblem(case, fibre)
t2 = time.perf_counter()
pb._residual(None, pb.x, pb.b)  # the quadrature Expressions compile on first use
pb._jacobian(None, pb.x, pb.A, pb.A)
t3 = time.perf_counter()
base = NeoHookeanBaseline(pb)
t4 = time.perf_counter()
print(json.dumps({{"import_s": t_import, "lce_forms_s": t2 - t1, "lce_first_eval_s": t3 - t2,
                  "lce_total_s": t3 - t1, "neo_hookean_forms_s": t4 - t3}}))
"""


def run_jit(repeat: int) -> dict:
    """:data:`JIT_CHILD` once with an empty cache (``XDG_CACHE_HOME`` a new temporary
    directory), then ``repeat`` times with it warm: the runs, the cold/warm ratios and the
    number of compiled modules."""
    cache = tempfile.mkdtemp(prefix="clce-jit-")
    env = {**os.environ, "XDG_CACHE_HOME": cache}
    code = JIT_CHILD.format()
    runs = []
    try:
        for label in ["cold"] + ["warm"] * repeat:
            t0 = time.perf_counter()
            res = subprocess.run([PY, "-c", code], cwd=ROOT, env=env, capture_output=True,
                                 text=True, check=True)
            data = json.loads(res.stdout.strip().splitlines()[-1])
            data["process_s"] = time.perf_counter() - t0
            data["label"] = label
            runs.append(data)
            say(f"[jit] {label}: LCE forms {data['lce_forms_s']:.1f} s + first residual/Jacobian"
                f" {data['lce_first_eval_s']:.1f} s; neo-Hookean baseline forms "
                f"{data['neo_hookean_forms_s']:.1f} s; process {data['process_s']:.1f} s")
        n_files = sum(1 for _ in Path(cache).rglob("*.so"))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    cold = runs[0]
    warm = {k: statistics.median(r[k] for r in runs[1:]) for k in cold if k != "label"}
    ratio = {k: cold[k] / warm[k] for k in warm if warm[k] > 0}
    say(f"[jit] cold/warm: LCE {ratio['lce_total_s']:.1f}x, baseline "
        f"{ratio['neo_hookean_forms_s']:.1f}x, process {ratio['process_s']:.1f}x; "
        f"{n_files} compiled modules")
    return {"runs": runs, "cold": cold, "warm_median": warm, "cold_over_warm": ratio,
            "compiled_modules": n_files, "cache": "XDG_CACHE_HOME=<new temporary directory>"}
