"""The simulated programming against the paper's assumed profiles (``validation/
programming.md``): for each protocol the programmed director field (bias angle, wobble, order
parameter), the released geometry and the predicted colour against the paper's assumptions and
measurements; the thick-wall inflation of the programmed fibre beside the prescribed-profile
fibre and the experiments; the ``relaxed = 0.8`` variants; the helix-sample convergence; a
decomposition of the difference into geometry and profile; and a coarse 3D run.

    python -m validation.v_programming                  # reduced models (~1 min) + the page
    python -m validation.v_programming --3d             # also the coarse 3D run (~4 min)
    python -m validation.v_programming --3d-from RUN    # import a `demos/program.py --3d` run

Writes ``figures/programming_<variant>.png``, ``figures/programming_table.csv`` (one row per
variant), ``figures/programming_ns.csv``, ``figures/programming_parts.csv``,
``figures/programming_3d.csv`` (+ ``.json``: the 3D run's command and timing; reused when no
3D option is given) and the page ``programming.md`` beside the figures' folder.
Units: mm, kPa, deg, rad, nm.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from clce_fem.model import presets  # (vlib put the checkout on sys.path)
from clce_fem.output.tables import atomic_write, read_csv, write_csv
from clce_fem.programming import compare as ps
from clce_fem.programming import inflations as pi
from clce_fem.programming.protocol import Protocol, prescribed_case, source_case
from clce_fem.programming.simulate import program
from clce_fem.reduced.paths import pressure_sweep
from clce_fem.reduced.thickwall import ThickWallModel
from validation import vlib
from validation.v_programming_page import page, plot_3d

RELAXED = presets.STRESS_RELAXED_MEASURED
#: variant -> Protocol keywords (right-handed twisted fibres; Ns = 8, the package default).
VARIANTS: dict[str, dict] = {
    "stretch": {"name": "stretch"},
    "stretch-twist": {"name": "stretch-twist"},
    "stretch-twist-9": {"name": "stretch-twist",
                        "twist_density": min(presets.BIAS_ANGLE_MEASURED)},  # 9 deg/mm
    "inflate": {"name": "inflate"},
    f"stretch-relaxed{RELAXED:g}": {"name": "stretch", "relaxed": RELAXED},
    f"stretch-twist-relaxed{RELAXED:g}": {"name": "stretch-twist", "relaxed": RELAXED},
}
NS_LEVELS: tuple[int, ...] = (8, 16, 32, 64)
#: The 3D run (coarse mesh, stretch protocol) made by --3d.
RUN_3D = ["--protocol", "stretch", "--3d", "--mesh", "coarse", "--pmax", "140", "--dp", "10"]


def first_jump(s: dict) -> tuple[float | None, float | None]:
    """(critical pressure kPa, length strain after) of a summary's first snap."""
    if not s["jumps_up"]:
        return None, None
    j = s["jumps_up"][0]
    return j["p_critical_kPa"], j["to"]["length_strain"]


def run_variant(key: str, kw: dict, ns: int = 8, figure: bool = True) -> dict:
    """Programme, compare and inflate one variant; the row of ``programming_table.csv``."""
    t0 = time.perf_counter()
    protocol = Protocol(**kw)
    prog = program(protocol, source_case(protocol, ns=ns))
    inf = pi.inflate_both(prog)
    rows = ps.comparison(prog, inf.case, inf.prescribed)
    if figure:
        pi.plot_inflations(vlib.FIG / f"programming_{key}.png", inf, protocol)
    s, rs, paper = prog.statistics(), ps.released_statistics(prog), ps.paper_values(protocol)
    g = inf.case.geometry
    out = {"variant": key, "ns": ns, "protocol": protocol.name, "target": protocol.target,
           "relaxed": protocol.relaxed, "twist_density": protocol.twist_density,
           "programming_pressure_kPa": prog.programming_pressure, **s,
           **{f"released_{k}": v for k, v in rs.items()},
           **{f"prescribed_{k}": v for k, v in ps.prescribed_statistics(inf.prescribed).items()},
           **{f"paper_{k}": v for k, v in paper.items()},
           "rin": g.rin, "rout": g.rout, "released_length": prog.released_geometry().length,
           "rout_programmed": prog.programmed_geometry().rout,
           "rin_programmed": prog.programmed_geometry().rin}
    for name, sm in inf.summaries.items():
        p_jump, after = first_jump(sm)
        out.update({f"{name}_p_jump_kPa": p_jump, f"{name}_length_after_jump": after,
                    f"{name}_ballooning_kPa": sm["ballooning_kPa"],
                    f"{name}_max_contraction": sm["max_contraction"],
                    f"{name}_max_diameter_strain": sm["max_diameter_strain"],
                    f"{name}_p_last_kPa": sm["final"]["pressure_kPa"],
                    f"{name}_twist_before_jump_deg": sm.get("twist_before_jump_deg"),
                    f"{name}_twist_after_jump_deg": sm.get("twist_after_jump_deg"),
                    f"{name}_twist_last_deg": sm["final"]["twist_deg"]})
    out["time_s"] = time.perf_counter() - t0
    out["_comparison"] = ps.comparison_table(rows, markdown=True)
    return out


def parts(key: str, kw: dict) -> list[dict]:
    """Where the difference comes from: the prescribed profile on the Table 1 geometry, the
    same profile on the programmed fibre's released geometry, that with ``delta`` set to the
    programmed ``delta_equivalent``, and the programmed fibre (thick wall, model 1)."""
    protocol = Protocol(**kw)
    prog = program(protocol)
    inf = pi.inflate_both(prog)
    g, delta = inf.case.geometry, prog.statistics()["delta_equivalent_rad"]
    extra = {}
    if protocol.target == "twisted":  # keep the paper's bias angle on the other geometry
        extra["theta0"] = inf.prescribed.programme.mean_angle(
            presets.GEOMETRY["twisted"]["rout"])[0]
    out = []
    for label, case in (
            ("prescribed profile, Table 1 geometry", inf.prescribed),
            ("prescribed profile, programmed geometry",
             prescribed_case(protocol, rin=g.rin, rout=g.rout, length=g.length, **extra)),
            (f"prescribed profile with delta = {delta:.3f}, programmed geometry",
             prescribed_case(protocol, rin=g.rin, rout=g.rout, length=g.length, delta=delta,
                             **extra)),
            ("programmed", None)):
        if case is None:
            sm = inf.summaries["programmed"]
        else:
            sw = pressure_sweep(ThickWallModel(case), [0.0, *case.loading.pressures()])
            sm = pi.study_of(case, sw).summary
        p_jump, after = first_jump(sm)
        out.append({"variant": key, "fibre": label, "p_jump_kPa": p_jump,
                    "length_after_jump": after, "ballooning_kPa": sm["ballooning_kPa"],
                    "max_contraction": sm["max_contraction"],
                    "max_diameter_strain": sm["max_diameter_strain"],
                    "p_last_kPa": sm["final"]["pressure_kPa"]})
    return out


def three_d(args: argparse.Namespace) -> None:
    """Run (``--3d``) or import (``--3d-from``) the 3D run; cache its rows and record."""
    run = vlib.ROOT / "runs" / "validation-program-3d"
    if args.three_d:
        cmd = [sys.executable, str(vlib.ROOT / "demos" / "program.py"), *RUN_3D,
               "--output", str(run), "--quiet"]
        print("$", " ".join(cmd), flush=True)
        subprocess.run(cmd, cwd=vlib.ROOT, check=False)
    else:
        run = Path(args.three_d_from)
    rec = json.loads((run / "3d" / "run.json").read_text())
    prog = json.loads((run / "programming.json").read_text())
    shutil.copyfile(run / "3d" / "results.csv", vlib.data_path("programming_3d.csv"))
    shutil.copyfile(run / "programmed.csv", vlib.data_path("programming_3d_thickwall.csv"))
    info = {"command": prog.get("command", ""), "status": rec["status"], "mesh": rec["mesh"],
            "mpi_ranks": rec["mpi_ranks"], "timings": rec["timings"],
            "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")}
    (vlib.data_path("programming_3d.json")).write_text(json.dumps(info, indent=1, default=str))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--3d", dest="three_d", action="store_true",
                    help="also run the coarse 3D inflation of the stretch protocol")
    ap.add_argument("--3d-from", dest="three_d_from", metavar="RUN",
                    help="import a finished `demos/program.py --3d` run folder instead")
    ap.add_argument("--output", default=None, help="the page (default programming.md)")
    args = ap.parse_args(argv)
    vlib.FIG.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    table = [run_variant(k, kw) for k, kw in VARIANTS.items()]
    ns_rows = [run_variant(k, VARIANTS[k], ns, figure=False)
               for k in ("stretch", "stretch-twist", "stretch-twist-9") for ns in NS_LEVELS]
    part_rows = [r for k in ("stretch", "stretch-twist", "inflate") for r in parts(k, VARIANTS[k])]
    strip = [{k: v for k, v in r.items() if not k.startswith("_")} for r in table]
    write_csv(vlib.data_path("programming_table.csv"), strip, columns=list(strip[0]))
    ns_strip = [{k: v for k, v in r.items() if not k.startswith("_")} for r in ns_rows]
    write_csv(vlib.data_path("programming_ns.csv"), ns_strip, columns=list(ns_strip[0]))
    write_csv(vlib.data_path("programming_parts.csv"), part_rows, columns=list(part_rows[0]))
    if args.three_d or args.three_d_from:
        three_d(args)
    fem = None
    if (vlib.data_path("programming_3d.csv")).exists():
        fem = (read_csv(vlib.data_path("programming_3d.csv")),
               read_csv(vlib.data_path("programming_3d_thickwall.csv")),
               json.loads((vlib.data_path("programming_3d.json")).read_text()))
        plot_3d(fem)
    path = Path(args.output) if args.output else vlib.FIG.parent / "programming.md"
    atomic_write(path, page(table, ns_rows, part_rows, fem, time.perf_counter() - t0))
    print(f"wrote {path} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

