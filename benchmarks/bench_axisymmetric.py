"""The axisymmetric solver against the 3D one: each sample's whole programme, unknowns, memory.

    python -m benchmarks.bench_axisymmetric [--samples a,b] [--cap-3d S] [--out FILE]

Per sample (the paper's preset, tip load on), each command in its own process (wall time and
peak resident memory from ``os.wait4``):

* ``demos/inflate.py --kinematics axisymmetric --mesh fine``: the whole programme, to its last
  pressure or its ballooning limit, with the Fourier stability of every state;
* ``demos/inflate.py --kinematics axisymmetric --mesh coarse`` and ``demos/inflate.py --mesh
  coarse --seed none``: the same wall and axial resolution in 2D and 3D. The 3D run gets
  ``--cap-3d`` seconds (SIGTERM, a clean stop that keeps its states): its programme takes
  hours past a snap, so the ratio is then a lower bound, stated with the pressure it reached.

``--seeded CAP CAP_NONE``: the entry point ``python demos/inflate.py --alignment twisted`` (3D
default mesh, seeded) and the same with ``--seed none``, each within its cap.

Results in ``benchmarks/data/axisymmetric.json`` (rendered into RESULTS.md by run_all.py).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "demos" / "inflate.py"
SAMPLES = ("polydomain", "longitudinal", "circumferential", "twisted")


def child(args: list[str], cap: float | None = None) -> dict:
    """Run ``demos/inflate.py args`` (the pointwise energy, as these numbers were first
    measured; bench_relaxation.py times the relaxed one); wall time (s), peak RSS (MB), exit
    code, capped."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, str(DEMO), *args, "--relaxation", "none", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    capped = False
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if cap is not None and time.perf_counter() - t0 > cap and not capped:
            proc.send_signal(signal.SIGTERM)  # a clean stop: the states so far are kept
            capped = True
        time.sleep(0.2)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return {"wall_s": round(time.perf_counter() - t0, 2),
            "peak_rss_mb": round(usage.ru_maxrss / 1024, 1),
            "exit_code": proc.returncode, "capped": capped,
            "stderr": proc.stderr.read().decode()[-300:]}


def summary(folder: Path) -> dict:
    """Status, states, Newton iterations, last pressure and unknowns of a run folder."""
    record = json.loads((folder / "run.json").read_text())
    with open(folder / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {"status": record["status"][:80], "limit_kPa": record.get("limit_pressure_kPa"),
            "path": [[round(float(r["pressure_kPa"]), 4), round(float(r["wall_time_s"]), 2)]
                     for r in rows],
            "states": len(rows), "newton_its": sum(int(r["newton_its"]) for r in rows),
            "last_kPa": float(rows[-1]["pressure_kPa"]) if rows else 0.0,
            "max_kPa": max((float(r["pressure_kPa"]) for r in rows), default=0.0),
            "unknowns": record["mesh"]["dofs"], "cells": record["mesh"]["cells"]}


def seeded(out: Path, caps: tuple[float, float]) -> dict:
    """The entry point's run (3D default mesh, seeded) and the same with ``--seed none``, each
    within its cap (s); Newton iterations per recorded state."""
    runs = []
    with tempfile.TemporaryDirectory(prefix="clce-bench-seeded-") as tmp:
        for extra, cap in (([], caps[0]), (["--seed", "none"], caps[1])):
            folder = Path(tmp) / ("seeded" if not extra else "unseeded")
            run = child(["--alignment", "twisted", *extra, "--output", str(folder)], cap)
            run.update(summary(folder))
            with open(folder / "results.csv", newline="") as fh:
                its = sorted(int(r["newton_its"]) for r in csv.DictReader(fh))
            run["its_median"] = its[len(its) // 2] if its else 0
            run["its_max"] = its[-1] if its else 0
            run["command"] = "python demos/inflate.py --alignment twisted " + " ".join(extra)
            runs.append(run)
            print(run["command"], {k: run[k] for k in ("wall_s", "status", "max_kPa")},
                  flush=True)
    data = json.loads(out.read_text()) if out.exists() else {}
    data["seeded"] = {"runs": runs, "caps_s": list(caps), "date": time.strftime("%Y-%m-%d")}
    out.write_text(json.dumps(data, indent=1))
    return data


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", default=",".join(SAMPLES))
    ap.add_argument("--cap-3d", type=float, default=900.0,
                    help="seconds given to each 3D coarse run (default 900)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "data" / "axisymmetric.json"))
    ap.add_argument("--seeded", nargs=2, type=float, metavar=("CAP", "CAP_NONE"),
                    help="instead: the entry point's default-mesh run seeded and unseeded, "
                         "with these caps (s)")
    args = ap.parse_args(argv)
    if args.seeded:
        seeded(Path(args.out), tuple(args.seeded))
        return 0
    rows = []
    load_start = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="clce-bench-axi-") as tmp:
        for name in args.samples.split(","):
            row = {"sample": name}
            for key, extra, cap in (
                    ("axi_fine", ["--kinematics", "axisymmetric", "--mesh", "fine"], None),
                    ("axi_coarse", ["--kinematics", "axisymmetric", "--mesh", "coarse"], None),
                    ("3d_coarse", ["--mesh", "coarse", "--seed", "none"], args.cap_3d)):
                out = Path(tmp) / f"{name}-{key}"
                run = child(["--alignment", name, *extra, "--output", str(out)], cap)
                run.update(summary(out))
                run["command"] = f"python demos/inflate.py --alignment {name} {' '.join(extra)}"
                row[key] = run
                print(name, key, {k: run[k] for k in ("wall_s", "peak_rss_mb", "status",
                                                       "last_kPa", "newton_its")}, flush=True)
            rows.append(row)
    from platform import node

    data = {"axisymmetric": {"rows": rows, "cap_3d_s": args.cap_3d,
                             "load_start": load_start, "load_end": os.getloadavg(),
                             "host": node(), "date": time.strftime("%Y-%m-%d"),
                             "command": "python -m benchmarks.bench_axisymmetric"
                                        + (f" --cap-3d {args.cap_3d:g}" if args.cap_3d != 900
                                           else "")}}
    old = json.loads(Path(args.out).read_text()) if Path(args.out).exists() else {}
    if "seeded" in old:  # measured by --seeded: kept
        data["seeded"] = old["seeded"]
    Path(args.out).write_text(json.dumps(data, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
