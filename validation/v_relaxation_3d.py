"""The relaxed fibre past its snap in 3D: does it stay axisymmetric, or does it bend?

The twisted fibre (the card's: right-handed, 18 deg/mm) with the relaxed energy, 3D finite
elements seeded by an axisymmetric run (:data:`SEEDS`), through its whole programme on the 3D
mesh levels :data:`LEVELS`: the runs

    python demos/inflate.py --alignment twisted --mesh coarse --seed-mesh default \\
        --output runs/relaxed-3d-coarse       # make demo's 3D run, to the end
    python demos/inflate.py --alignment twisted --output runs/relaxed-3d-default  # the card's

Per state the columns that say whether the fibre left the axisymmetric states: the tip's
sideways offset (a bend, ``m = 1``), the mid-length section's ovality (``m = 2``), the 3D
tangent's negative modes; beside them the Fourier stability of the seeding axisymmetric run
(which wavenumbers it finds unstable, and where).

    python -m validation.v_relaxation_3d [--levels coarse,default] [--runs DIR]

A finished run already in ``DIR/relaxed-3d-LEVEL`` (default ``runs/``) is read, not run again;
an interrupted one is resumed, or with ``--as-is`` read as far as it went. Outputs
``data/v_relax3d_<level>.csv`` (the states) and ``data/v_relax3d.csv`` (one row per level).
Runtime: about 15 minutes on ``coarse``, longer on ``default`` (one process).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from validation import vlib

LEVELS = ("coarse", "default")
#: The meridian level of each 3D level's seeding run (the default one's: the command's default).
SEEDS = {"coarse": "default", "default": "fine"}
#: A jump of the diameter strain by more than this is the snap.
SNAP_DIAMETER = 0.5
COMMAND = "python -m validation.v_relaxation_3d"
KEEP = ("pressure_kPa", "path", "length_strain", "diameter_strain", "twist_deg",
        "tip_offset_mm", "ovality", "negative_modes", "laminate_fraction", "newton_its",
        "wall_time_s", "max_J_error_middle")


def run_folder(runs: Path, level: str) -> Path:
    """Where the run of ``level`` is (or goes)."""
    return runs / f"relaxed-3d-{level}"


def one_level(level: str, runs: Path, as_is: bool = False) -> dict:
    """The 3D relaxed run of ``level``: read where finished (or ``as_is``), else run (or
    resumed)."""
    from clce_fem import Run, inflate, make_case
    from clce_fem.output.tables import read_csv

    folder = run_folder(runs, level)
    record = folder / "run.json"
    done = record.exists() and (as_is or not json.loads(record.read_text()).get(
        "status", "interrupted").startswith("interrupted"))
    if done:
        run = Run.open(folder)
    else:
        run = inflate(make_case("twisted", relaxation="laminate"), "3d", level, folder,
                      seed_mesh=SEEDS[level], resume=(folder / "checkpoint").exists())
    rows = [{k: r.get(k, "") for k in KEEP} for r in run.rows]
    vlib.write_table(f"relax3d_{level}", rows)
    seed_table = folder / "axisymmetric" / "results.csv"
    seed = read_csv(seed_table) if seed_table.exists() else []
    # the pressure-controlled states inside the branches (the last one before a snap or the
    # ballooning peak is unstable by construction)
    off_path = [r for r, nxt in zip(seed, seed[1:], strict=False)
                if r.get("path") == "pressure" and nxt.get("path") == "pressure"]
    unstable_m = sorted({k.removeprefix("negative_modes_m") for r in off_path
                         for k, v in r.items() if k.startswith("negative_modes_m")
                         and isinstance(v, float) and v > 0})
    first = next((k for k, r in enumerate(rows) if r["path"] != "pressure"), len(rows))
    after = [r for r in rows[first:] if isinstance(r["tip_offset_mm"], float)
             and not (r["negative_modes"] or 0) > 0]  # the stable states past the snap
    # the snap: a jump of the diameter by more than SNAP_DIAMETER (a flow that settles on the
    # same branch after a failed seeded step is recorded as a jump too)
    snaps = [j["pressure_kPa"] for j in run.jumps if j.get("snap", True)
             and j["to"]["diameter_strain"] - j["from"]["diameter_strain"] > SNAP_DIAMETER]
    if (not run.jumps and 0 < first < len(rows)  # stopped before it recorded its jumps
            and rows[first]["diameter_strain"] - rows[first - 1]["diameter_strain"]
            > SNAP_DIAMETER):
        snaps = [rows[first - 1]["pressure_kPa"]]
    if not snaps:
        after = []  # nothing past a snap
    status = run.status if run.status != "running" else (
        f"stopped by hand at {rows[-1]['pressure_kPa']:.1f} kPa"
        + ("" if snaps else ", before its snap"))
    summary = {"level": level, "status": status[:60], "states": len(rows),
               "last_kPa": max(r["pressure_kPa"] for r in rows),
               "jump_kPa": " ".join(f"{p:.2f}" for p in snaps),
               "max_tip_offset_mm": max((r["tip_offset_mm"] for r in after), default=""),
               "max_ovality": max((r["ovality"] for r in after), default=""),
               "unstable_states": sum(1 for r in rows if (r["negative_modes"] or 0) > 0),
               "seed_unstable_m": " ".join(unstable_m),
               "wall_s": rows[-1]["wall_time_s"]}
    return summary


def summaries() -> list[dict]:
    """The cached rows of :data:`LEVELS` that exist."""
    return vlib.read_table("relax3d") or []


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default=",".join(LEVELS))
    ap.add_argument("--runs", default="runs", help="folder of the run folders (default runs)")
    ap.add_argument("--as-is", action="store_true",
                    help="read an interrupted run as far as it went instead of resuming it")
    args = ap.parse_args(argv)
    cached = {r["level"]: r for r in summaries()}
    for level in args.levels.split(","):
        cached[level] = one_level(level, Path(args.runs), args.as_is)
        print(cached[level], flush=True)
    vlib.write_table("relax3d", [cached[k] for k in LEVELS if k in cached])
    return 0


if __name__ == "__main__":
    sys.exit(main())
