"""RESULTS.md's section on the axisymmetric solver (``bench_axisymmetric.py``) and the seeded
3D run of the entry point (``seeded`` in the same JSON, when present)."""

from __future__ import annotations


def _cell(run: dict) -> str:
    capped = " (capped)" if run.get("capped") else ""
    return f"{run['wall_s']:.0f} s{capped}"


def section_axisymmetric(r: dict) -> list[str]:
    """The axisymmetric runs against the 3D ones, per sample, and the seeded entry point."""
    L = _samples(r["axisymmetric"]) if "axisymmetric" in r else []
    if "seeded" in r:
        L += _seeded(r["seeded"])
    return L


def _samples(a: dict) -> list[str]:
    """The whole programmes and the unknowns/memory table."""
    L = ["## The axisymmetric solver with twist", "",
         f"`{a['command']}` on {a['date']}; load average {a['load_start'][0]:.1f} at the "
         f"start, {a['load_end'][0]:.1f} at the end. Each command in its own process (wall "
         "time and peak resident memory from `os.wait4`); the paper's presets with the tip "
         f"load. The 3D coarse runs (`--seed none`) get {a['cap_3d_s']:.0f} s each (SIGTERM, "
         "a clean stop): where one is capped, the ratio is a lower bound and the pressure it "
         "reached is given.", "",
         "### Whole programme (axisymmetric, meridian level `fine`, Fourier stability m <= 4 "
         "at every state) beside the 3D coarse run", "",
         "| sample | axi fine: end | states | Newton its | time | 3D coarse: reached | "
         "3D time | axi fine to the last common state | 3D / axi there |",
         "|---|---|---|---|---|---|---|---|---|"]
    for row in a["rows"]:
        f, d = row["axi_fine"], row["3d_coarse"]
        end = (f"ballooned at {f['limit_kPa']:.1f} kPa" if f["status"] == "ballooned"
               else f"{f['status']} at {f['last_kPa']:g} kPa")
        # the axisymmetric run's own time to the last pressure the 3D run recorded (its
        # states' wall times are counted from its own start; the process adds the set-up)
        P3 = _common(f, d)
        t_axi = _time_to(f, P3) if P3 is not None else None
        t_3d = _time_to(d, P3) if t_axi else None
        ratio = (f"{t_3d / t_axi:.0f} (at {P3:g} kPa)" if t_axi and t_3d else "-")
        L.append(f"| {row['sample']} | {end} | {f['states']} | {f['newton_its']} | "
                 f"{_cell(f)} | {d['max_kPa']:.1f} kPa ({d['status'][:24]}) | {_cell(d)} | "
                 f"{f'{t_axi:.0f} s' if t_axi else '-'} | {ratio} |")
    L += ["", "### Unknowns and peak memory at equal wall and axial resolution (coarse)", "",
          "| sample | axi unknowns | 3D unknowns | ratio | axi peak MB | 3D peak MB | "
          "axi fine unknowns | axi fine peak MB |", "|---|---|---|---|---|---|---|---|"]
    for row in a["rows"]:
        c, d, f = row["axi_coarse"], row["3d_coarse"], row["axi_fine"]
        L.append(f"| {row['sample']} | {c['unknowns']} | {d['unknowns']} | "
                 f"{d['unknowns'] / c['unknowns']:.0f} | {c['peak_rss_mb']:.0f} | "
                 f"{d['peak_rss_mb']:.0f} | {f['unknowns']} | {f['peak_rss_mb']:.0f} |")
    L.append("")
    worst = max(row["axi_fine"]["wall_s"] for row in a["rows"])
    mem = max(row["axi_fine"]["peak_rss_mb"] for row in a["rows"])
    L += [f"Targets: every whole programme under 60 s on the converged mesh: slowest "
          f"{worst:.0f} s, {'**met**' if worst < 60 else '**MISSED**'}; the converged 2D "
          f"mesh under 1 GB: {mem:.0f} MB, {'**met**' if mem < 1024 else '**MISSED**'}.", ""]
    return L


def _common(a: dict, b: dict) -> float | None:
    """The highest pressure (kPa) both runs recorded a state at (their paths), or None."""
    if not (a.get("path") and b.get("path")):
        return None
    both = {round(p, 4) for p, _ in a["path"]} & {round(p, 4) for p, _ in b["path"]}
    return max(both) if both else None


def _time_to(run: dict, pressure: float) -> float | None:
    """Wall time (s, its process: set-up included) at which ``run`` first recorded a state at
    ``pressure`` (kPa) on its path."""
    setup = run["wall_s"] - run["path"][-1][1]
    for p, t in run["path"]:
        if abs(round(p, 4) - pressure) < 1e-9:
            return setup + t
    return None


def _seeded(s: dict) -> list[str]:
    """The entry point's 3D run seeded by the axisymmetric one, and unseeded."""
    L = ["### `python demos/inflate.py --alignment twisted`: 3D default mesh, seeded", "",
         f"`python -m benchmarks.bench_axisymmetric --seeded {s['caps_s'][0]:g} "
         f"{s['caps_s'][1]:g}` on {s['date']} (each run within its cap, SIGTERM: a clean "
         "stop).", "",
         "| run | end | states | Newton its per state (median, max) | time |",
         "|---|---|---|---|---|"]
    for run in s["runs"]:
        L.append(f"| `{run['command']}` | {run['status'][:70]} at {run['max_kPa']:g} kPa | "
                 f"{run['states']} | {run['its_median']:g}, {run['its_max']} | "
                 f"{_cell(run)} |")
    runs = s["runs"]
    if len(runs) == 2 and all(r.get("path") for r in runs):
        common = _common(*runs)
        t = [_time_to(r, common) for r in runs]
        if all(t):
            L += ["", f"To {common:g} kPa, the highest level both reached: seeded {t[0]:.0f} s "
                  f"(the axisymmetric seed included), unseeded {t[1]:.0f} s: "
                  f"{t[1] / t[0]:.1f}x faster seeded."]
    if runs and runs[0]["status"] not in ("completed", "ballooned"):
        L += ["", "The seeded run did not reach the end of its programme within its cap: past "
              "the snap the axisymmetric landing state is unstable in 3D (validation/REPORT.md, "
              "the Fourier section), so the 3D run flows there on its own (its damped flow from "
              "the landing state), which the seed cannot shorten; the target (the whole "
              "programme in 10 minutes) is missed for that reason."]
    L.append("")
    return L
