"""Run every benchmark and regenerate ``benchmarks/RESULTS.md`` and ``benchmarks/figures/``.

Each benchmark prints ratios against a baseline timed in the same process (the machine is
shared, so bare seconds are only indicative). Modes:

    python -m benchmarks.run_all            # ~20-25 min on 2 shared cores (up to 8.7e4 dofs)
    python -m benchmarks.run_all --quick    # ~8 min: coarse meshes, one repeat
    python -m benchmarks.run_all --full     # + the fine mesh (2.4e5 dofs) in the size
                                            #   scaling, MPI and end-to-end runs, and the
                                            #   twisted fibre's iterations
    python -m benchmarks.run_all --only large --large-sizes fine   # whole load steps, MUMPS
                                            #   LU against GMRES + lagged LU, on those meshes
    python -m benchmarks.run_all --only twisted   # the twisted fibre's Newton iterations
                                            #   (and other SNES types on its steps; alone:
                                            #   --only snes)
    python -m benchmarks.run_all --only linesearch   # SNES line searches along whole paths
    python -m benchmarks.run_all --report-only benchmarks/data   # rewrite RESULTS.md and
                                            #   the figures from the kept JSON results in
                                            #   that directory (any --keep DIR), no solve

The raw results of a run are kept as JSON in a temporary directory (``--keep DIR`` to keep
them; a later run with the same ``--keep``, e.g. ``--full --only extras``, adds to them);
RESULTS.md is written from them. The results the committed RESULTS.md was written from are
committed in ``benchmarks/data`` (``tests/test_benchmarks.py`` renders them and compares).
To refresh them together with RESULTS.md, keep a run there: ``--keep benchmarks/data`` with
``--only PART`` replaces that part's JSON and adds the run to ``log.json``; for a whole new
set, empty the directory first (``rm benchmarks/data/*.json``), then e.g.
``python -m benchmarks.run_all --keep benchmarks/data`` and, with the same ``--keep``,
``--full --only extras``. A run kept elsewhere (or not kept) rewrites RESULTS.md only: copy
its JSON files to ``benchmarks/data`` before committing, or the test fails.

The report itself (no PETSc, DOLFINx or solve) is written by ``report_writer.py`` from the
summary (``report_summary.py``, ``report_recommendations.py``), the sections
(``report_newton.py``, ``report_scaling.py``, ``report_sections.py``) and the figures
(``report_plots.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

from benchmarks.report_writer import write_report

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FIG = HERE / "figures"
DATA = HERE / "data"
PY = sys.executable
MPIEXEC = str(Path(PY).parent / "mpiexec")


def mode_config(mode: str) -> dict:
    """The arguments of each benchmark script in ``mode`` (quick, default or full)."""
    quick = mode == "quick"
    full = mode == "full"
    return {
        "kernel": ["--n", "5000", "--repeat", "3"] if quick else [],
        "ratio": ["--part", "ratio", "--mesh", "coarse", "--repeat", "1" if quick else "3",
                  "--pressures", "10", "--check-baseline", "--update-costs"]
        + ([] if quick else ["--variants", "--linesearch"]),
        "iterations": ["--part", "iterations", "--iter-mesh", "coarse",
                       "--iter-alignments", "circumferential,twisted" if full
                       else "circumferential",
                       "--iter-pmax", "20" if quick else "40", "--iter-dp", "10",
                       "--frozen-pmax", "0" if quick else "10", "--frozen-max-it", "25"],
        "sizes": ["--part", "sizes", "--repeat", "1" if quick else "2",
                  "--sizes", "xcoarse,coarse" if quick else "xcoarse,coarse,medium,default"
                  + (",fine" if full else ""),
                  "--newton-iterative", "15000", "--fieldsplit-max-dofs",
                  "30000" if quick else "60000"],
        "mpi_size": "coarse" if quick else "fine" if full else "default",
        # whole load steps, MUMPS LU against GMRES + lagged LU, one process per mesh
        "large_sizes": "xcoarse,coarse" if quick else "xcoarse,coarse,medium,default"
        + (",fine" if full else ""),
        "large": ["--part", "sizes", "--repeat", "1", "--kinds", "mumps_lu,gmres_lagged_lu",
                  "--fieldsplit-max-dofs", "0", "--newton-iterative", "100000000",
                  "--step-pressures", "10,20"],
        "e2e": ["--part", "e2e", "--e2e-levels",
                "coarse" if quick else "coarse,default" + (",fine" if full else ""),
                "--e2e-args=--alignment circumferential --pmax 20 --dp 10 --no-stability "
                "--quiet"],
        # the twisted fibre (the entry point's default alignment), to 20 kPa (its default run
        # to 140 kPa is beyond the fibre's pressure maximum), mesh level one down and one up
        "e2e_twisted": ["--part", "e2e", "--e2e-levels",
                        "coarse" if quick else "coarse,default,fine",
                        "--e2e-args=--alignment twisted --pmax 20 --dp 10 --no-stability "
                        "--quiet"],
        "jit": ["--part", "jit", "--jit-repeat", "1" if quick else "2"],
        "profile": ["--part", "profile", "--profile-mesh", "coarse", "--profile-its", "3",
                    "--profile-rate", "100"],
    }


def run(cmd: list[str], log: list) -> int:
    """Run and echo a command; keep its exact command line, wall time and output."""
    text = " ".join(shlex.quote(c) for c in cmd)
    print(f"$ {text}", flush=True)
    t0 = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    out = "\n".join(line for line in proc.stdout.splitlines() if not line.startswith("[0]"))
    print(out, flush=True)
    if proc.returncode:
        print(proc.stderr[-3000:], file=sys.stderr, flush=True)
    log.append({"command": _display(cmd), "rc": proc.returncode,
                "wall_s": time.perf_counter() - t0, "stdout": out})
    return proc.returncode


def _display(cmd: list[str]) -> str:
    """The command as the reader types it (repository-relative, `python`, no --json)."""
    out, skip = [], False
    for c in cmd:
        if skip:
            skip = False
            continue
        if c == "--json":
            skip = True
            continue
        c = c.replace(PY, "python").replace(MPIEXEC, "mpiexec").replace(str(ROOT) + "/", "")
        out.append(shlex.quote(c))
    return " ".join(out)


def load_dir(d: Path) -> tuple[dict, list, list]:
    """The results (per JSON file's stem), the command log and the runs kept in ``d``."""
    results, log, runs = {}, [], []
    for f in sorted(d.glob("*.json")):
        with open(f) as fh:
            data = json.load(fh)
        if f.stem == "log":
            log, runs = data["log"], data.get("runs") or [data["meta"]]
        else:
            results[f.stem] = data
    return results, log, runs


def main() -> int:
    """Run the benchmarks of the mode and ``--only``, then write RESULTS.md; exit code: the
    scripts' return codes or-ed."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true")
    g.add_argument("--full", action="store_true")
    ap.add_argument("--keep", help="keep the JSON results in this directory (a later run with "
                                   "the same --keep adds to them)")
    ap.add_argument("--only", help="comma-separated subset: kernel,reduced,ratio,iterations,"
                                   "e2e_twisted,"
                                   "sizes,large,mpi,e2e,jit,profile,twisted,snes,linesearch,"
                                   "extras (extras: the --full additions, twisted, snes and "
                                   "linesearch included; twisted includes snes)")
    ap.add_argument("--large-sizes", help="the meshes of the `large` part (whole load steps, "
                                          "LU against lagged LU), comma separated")
    ap.add_argument("--large-steps", help="the load levels (kPa) of the `large` part's steps "
                                          "(default 10,20)")
    ap.add_argument("--mpi-size", help="the mesh of the `mpi` part (1 against 2 ranks; default "
                                       "the mode's: default, fine with --full, coarse with "
                                       "--quick)")
    ap.add_argument("--report-only", metavar="DIR",
                    help="only rewrite RESULTS.md from the JSON results kept in DIR (--keep; "
                         "those of the committed RESULTS.md: benchmarks/data)")
    args = ap.parse_args()
    if args.report_only:
        results, log, runs = load_dir(Path(args.report_only))
        write_report(results, log, runs, HERE / "RESULTS.md", FIG)
        print(f"wrote {HERE / 'RESULTS.md'} from {args.report_only}")
        return 0
    mode = "quick" if args.quick else "full" if args.full else "default"
    cfg = mode_config(mode)
    # absolute: the scripts run in the repository root, the directory is given from the cwd
    out_dir = Path(args.keep or tempfile.mkdtemp(prefix="clce-bench-")).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    only = set(args.only.split(",")) if args.only else None
    _, log, runs = load_dir(out_dir) if (out_dir / "log.json").exists() else ({}, [], [])
    rc = 0
    t_start = time.perf_counter()
    load_start = os.getloadavg()

    def want(name):
        return (only is None and (name not in ("extras", "twisted", "snes", "linesearch",
                                               "e2e_twisted")
                                  or mode == "full")) or (
            only is not None and name in only)

    def mpi_pair(size: str, suffix: str) -> int:
        code = 0
        for n in (2, 1):  # the 1-rank run right after the 2-rank one: a same-load pair
            code |= run([MPIEXEC, "-n", str(n), PY, bs, "--part", "sizes", "--sizes", size,
                         "--repeat", "1", "--fieldsplit-max-dofs", "0",
                         "--json", str(out_dir / f"mpi{n}{suffix}.json")], log)
        return code

    bn, bs = str(HERE / "bench_newton.py"), str(HERE / "bench_scaling.py")
    if want("kernel"):
        rc |= run([PY, str(HERE / "bench_kernel.py"), *cfg["kernel"]], log)
    if want("reduced"):
        rc |= run([PY, str(HERE / "bench_reduced.py")], log)
    for name, script in (("ratio", bn), ("iterations", bn), ("sizes", bs), ("e2e", bs),
                         ("e2e_twisted", bs), ("jit", bs), ("profile", bs)):
        if want(name):
            rc |= run([PY, script, *cfg[name], "--json", str(out_dir / f"{name}.json")], log)
        if name == "sizes" and want("mpi"):
            rc |= mpi_pair(args.mpi_size or cfg["mpi_size"], "")
        if name == "sizes" and want("large"):
            for size in (args.large_sizes or cfg["large_sizes"]).split(","):
                steps = ["--step-pressures", args.large_steps] if args.large_steps else []
                rc |= run([PY, bs, *cfg["large"], *steps, "--sizes", size,
                           "--json", str(out_dir / f"large_{size.replace(':', '-')}.json")], log)
    if want("extras") or want("twisted"):  # the twisted fibre's iterations (--full)
        rc |= run([PY, bn, "--part", "iterations", "--iter-mesh", "coarse",
                   "--iter-alignments", "twisted", "--iter-pmax", "40", "--iter-dp", "10",
                   "--iter-alpha", "paper,0.5", "--frozen-pmax", "-1",
                   "--json", str(out_dir / "iterations_extra.json")], log)
    if want("extras") or want("twisted") or want("snes"):  # other SNES types, twisted steps
        rc |= run([PY, str(HERE / "bench_snes.py"), "--json", str(out_dir / "snes.json")], log)
    if want("extras") or want("linesearch"):  # line searches along whole paths (--full)
        rc |= run([PY, str(HERE / "bench_linesearch.py"), "--alignments",
                   "circumferential,twisted", "--pmax", "40", "--dp", "10",
                   "--json", str(out_dir / "linesearch.json")], log)
    if want("extras"):  # the fine mesh (--full)
        rc |= run([PY, bs, "--part", "sizes", "--sizes", "fine", "--repeat", "1",
                   "--fieldsplit-max-dofs", "0", "--json", str(out_dir / "sizes_extra.json")],
                  log)
        rc |= mpi_pair("fine", "_extra")
        rc |= run([PY, bs, "--part", "e2e", "--e2e-levels", "fine",
                   "--e2e-args=--alignment circumferential --pmax 20 --dp 10 --no-stability "
                   "--quiet", "--json", str(out_dir / "e2e_extra.json")], log)
    total = time.perf_counter() - t_start
    runs.append({"mode": mode, "only": args.only, "total_s": total, "load_start": load_start,
                 "load_end": os.getloadavg(),
                 "date": datetime.now().isoformat(timespec="minutes"),
                 "command": "python -m benchmarks.run_all"
                 + {"quick": " --quick", "full": " --full", "default": ""}[mode]
                 + (f" --only {args.only}" if args.only else "")
                 + (f" --large-sizes {args.large_sizes}" if args.large_sizes else "")
                 + (f" --large-steps {args.large_steps}" if args.large_steps else "")
                 + (f" --mpi-size {args.mpi_size}" if args.mpi_size else "")})
    with open(out_dir / "log.json", "w") as fh:
        json.dump({"runs": runs, "log": log}, fh, indent=1)
    results, log, runs = load_dir(out_dir)
    write_report(results, log, runs, HERE / "RESULTS.md", FIG)
    print(f"wrote {HERE / 'RESULTS.md'} ({total / 60:.1f} min; raw results in {out_dir})")
    if out_dir != DATA:
        print(f"note: RESULTS.md now comes from {out_dir}, benchmarks/data from an earlier "
              "run; tests/test_benchmarks.py fails until they agree (copy the JSON files there "
              "if this run is the new set, or keep runs there: --keep benchmarks/data)")
    return rc


if __name__ == "__main__":
    sys.exit(main())
