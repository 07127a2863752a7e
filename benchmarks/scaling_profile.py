"""The py-spy profile of Newton iterations (``bench_scaling.py --part profile``): the child
process profiled, and the summary of its samples inside those iterations (own time, named hot
spots, parts of an iteration)."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import time
from collections import Counter
from pathlib import Path

from benchmarks.bench_common import PY, ROOT, say

#: The profiled child: setup and one warm-up iteration, then ``its`` Newton iterations inside
#: ``profiled_newton_iterations`` (the marker :func:`summarise_profile` keeps samples by).
PROFILE_CHILD = r"""
import sys
from mpi4py import MPI
from dolfinx.fem import petsc as fem_petsc
from clce_fem.fem import gmshmesh as geo
from validation.vlib import pointwise_case
from clce_fem.fem.fibre import FibreProblem
case = pointwise_case("circumferential", pmax=10.0)
pb = FibreProblem(case, geo.build_mesh(case.geometry, {mesh!r}))
pb.snes.setTolerances(max_it=1)
pb.solve(10.0)  # warm-up iteration (first-use compilation, symbolic factorisation)

def profiled_newton_iterations():  # SNES itself: no state backup or restore
    pb.snes.setTolerances(max_it={its})
    fem_petsc.assign(pb.w, pb.x)
    pb.snes.solve(None, pb.x)

profiled_newton_iterations()
"""


def classify(frames: list[str]) -> str:
    """The hot spot a py-spy stack (root first) belongs to: a native region we can name (FFCx
    kernels, MUMPS, PETSc matrix insertion), else the innermost Python function (no line)."""
    leaf, stack = frames[-1], ";".join(frames)
    if "tabulate_tensor" in leaf:
        kind = "facet (triangle)" if "triangle" in leaf else "cell (tetrahedron)"
        return f"FFCx {kind} integral kernels"
    for key, name in (("FactorNumeric", "MUMPS numeric factorisation"),
                      ("FactorSymbolic", "MUMPS symbolic factorisation"),
                      ("MatSolve", "MUMPS triangular solves"),
                      ("MatSetValues", "PETSc MatSetValues (insertion)"),
                      ("MatAssembly", "PETSc MatAssembly")):
        if key in stack:
            return name
    py = ([f for f in frames if "clce_fem/" in f or "bench_" in f]
          or [f for f in frames if ".py:" in f])
    if not py:
        return _short(leaf)
    m = re.match(r"(.*?) \((.*?):\d+\)", _short(py[-1]))
    return f"{m.group(1)} ({m.group(2)})" if m else _short(py[-1])


def phase(stack: str) -> str:
    """Which part of a Newton iteration a sample belongs to."""
    if "update_material" in stack:
        return "material update (update_material)"
    if "PCSetUp" in stack or "KSPSolve" in stack:
        return "linear solve (MUMPS)"
    if "_residual" in stack or "_jacobian" in stack:
        return "assembly (residual + Jacobian, without the update)"
    return "other (SNES, line search, vectors)"


def summarise_profile(raw: Path, marker: str = "profiled_newton_iterations") -> dict:
    """The samples of a raw py-spy file whose stack holds ``marker``: the top functions by own
    time, the hot spots (:func:`classify`) and the parts of an iteration (:func:`phase`), as
    percentages of those samples."""
    own, spots, phases = Counter(), Counter(), Counter()
    total = 0
    for line in raw.read_text().splitlines():
        stack, _, n = line.rpartition(" ")
        if marker not in stack:
            continue
        n = int(n)
        total += n
        frames = stack.split(";")
        own[_short(frames[-1])] += n
        spots[classify(frames)] += n
        phases[phase(stack)] += n

    def top(c, k=12):
        return [(f, round(100 * v / max(total, 1), 1)) for f, v in c.most_common(k)]

    return {"samples": total, "own": top(own), "hot_spots": top(spots, 15),
            "phases": top(phases, 4)}


def _short(frame: str) -> str:
    """A py-spy frame without install paths and hashes of the compiled forms."""
    frame = re.sub(r"\(/.*?site-packages/", "(", frame)
    frame = re.sub(r"\(/work/main/", "(", frame)
    frame = re.sub(r"\(lib\w+forms_[0-9a-f]+\S*\)", "(ffcx form)", frame)
    frame = re.sub(r"integral_[0-9a-f]{10,}", "integral", frame)
    frame = re.sub(r"^0x[0-9a-f]+ \((lib[\w.]+)\)", r"<\1>", frame)
    return frame


def run_profile(mesh: str, its: int, rate: int) -> dict:
    """``py-spy record --native`` at ``rate`` Hz of :data:`PROFILE_CHILD` on ``mesh`` with
    ``its`` profiled iterations, summarised (:func:`summarise_profile`); skipped without
    py-spy."""
    pyspy = shutil.which("py-spy") or str(Path(PY).parent / "py-spy")
    if not Path(pyspy).exists():
        say("[profile] skipped: py-spy not found (`pip install py-spy` into this environment)")
        return {"skipped": "py-spy not installed"}
    tmp = Path(tempfile.mkdtemp(prefix="clce-prof-"))
    script = tmp / "profile_child.py"
    script.write_text(PROFILE_CHILD.format(mesh=mesh, its=its))
    raw = tmp / "profile.txt"
    cmd = [pyspy, "record", "--native", "-r", str(rate), "-f", "raw", "-o", str(raw), "--",
           PY, str(script)]
    t0 = time.perf_counter()
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if "Error" in res.stderr or not raw.exists():
        raise RuntimeError(f"profiled process failed: {res.stderr[-2000:]}")
    out = summarise_profile(raw)
    out.update({"mesh": mesh, "iterations": its, "rate_hz": rate,
                "command": f"py-spy record --native -r {rate} -f raw -o profile.txt -- python "
                           f"<child: setup, 1 warm-up iteration, then {its} profiled Newton "
                           f"iterations at 10 kPa on {mesh}>",
                "wall_s": time.perf_counter() - t0})
    shutil.rmtree(tmp, ignore_errors=True)
    say(f"[profile] {out['samples']} samples in the profiled iterations; phases: "
        + ", ".join(f"{f} {p:.1f} %" for f, p in out["phases"]))
    say("  own time:")
    for f, pct in out["own"][:8]:
        say(f"   {pct:5.1f} %  {f}")
    say("  hot spots (named native region, else innermost Python function):")
    for f, pct in out["hot_spots"][:8]:
        say(f"   {pct:5.1f} %  {f}")
    return out
