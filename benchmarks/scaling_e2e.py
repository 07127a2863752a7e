"""End-to-end runs (``bench_scaling.py --part e2e``): ``demos/inflate.py`` on each mesh level in
its own process, its wall time, CPU time and peak memory (``os.wait4`` rusage)."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from benchmarks.bench_common import PY, ROOT, say


def run_e2e(levels: list[str], extra: list[str]) -> dict:
    """``demos/inflate.py --mesh LEVEL`` with ``extra`` arguments, one process per level:
    wall and CPU time, peak memory, its run record and Newton iterations per level, and the
    wall-time and memory ratios to the first level."""
    rows = []
    for level in levels:
        out_dir = tempfile.mkdtemp(prefix=f"clce-e2e-{level}-")
        cmd = [PY, str(ROOT / "demos" / "inflate.py"), "--mesh", level, "--output", out_dir,
               "--relaxation", "none", *extra]  # the energy these scalings were measured with
        load0 = os.getloadavg()
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)
        text = proc.stdout.read()
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        rc = os.waitstatus_to_exitcode(status)
        record, its = {}, []
        with contextlib.suppress(OSError, ValueError):
            with open(Path(out_dir) / "run.json") as fh:
                record = json.load(fh)
            with open(Path(out_dir) / "results.csv") as fh:
                its = [int(float(r["newton_its"])) for r in csv.DictReader(fh)]
        shutil.rmtree(out_dir, ignore_errors=True)
        row = {"level": level, "command": " ".join(cmd), "rc": rc, "wall_s": wall,
               "output_tail": text.strip().splitlines()[-3:],
               "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mb": usage.ru_maxrss / 1024,
               "dofs": record.get("mesh", {}).get("dofs"),
               "cells": record.get("mesh", {}).get("cells"),
               "status": record.get("status"), "newton_its": its,
               "setup_s": record.get("setup_s"), "load_avg_start": load0,
               "load_avg_end": os.getloadavg()}
        rows.append(row)
        say(f"[e2e] {level}: {row['dofs']} dofs, rc {rc}, {wall:.1f} s wall, {row['cpu_s']:.1f} s "
            f"CPU, peak RSS {row['peak_rss_mb']:.0f} MB, Newton per level {its}, "
            f"status {row['status']}")
    for row in rows:
        row["wall_ratio"] = row["wall_s"] / rows[0]["wall_s"]
        row["mem_ratio"] = row["peak_rss_mb"] / rows[0]["peak_rss_mb"]
    return {"args": extra, "rows": rows}
