"""The Gent-type finite-extensibility variant against model 1, model 2 and the experiments,
for the paper's four samples, pressure-controlled to 200 kPa.

For every sample and both reduced models (thick wall, membrane) it runs the pressure programme
0 -> 200 kPa in 10 kPa steps for model 1, model 2 and the Gent variant (per helix sample) of
model 1 at :data:`JM_FIGURE` (figures ``figures/gent_<sample>_<kinematics>.png``) and, for the
tables, at :data:`JM_SCAN` (model 1 and model 2 based); traces the equilibrium path from rest to
200 kPa for its pressure limit points; measures in the thick-wall model how far the
helix-averaged shortcut (``energy = "gent-averaged"``) is from the per-sample Gent energy; and
bisects the largest Jm for which the circumferential fibre has no limit point below 200 kPa
(model 1; model 2 with ``--threshold-m2``).
Everything goes to ``data/gent_summary.json``; the tables of ``validation/gent.md`` are
printed (markdown). Paper parameters, 0.6 g tip clamp, Ns = 8, right-handed twisted 18 deg/mm.

    PYTHONPATH=. python -m validation.gent [--quick] [--threshold-m2]

Runtime ~10 min (model 2 is ~20x slower than model 1; its ballooning paths dominate);
``--quick``: model 1 only, ~1.5 min.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from clce_fem.pictures.curves import observation_points  # noqa: E402
from clce_fem.pictures.panels import PANELS  # noqa: E402
from clce_fem.reduced.continuation import continuation  # noqa: E402
from clce_fem.reduced.paths import Sweep, pressure_sweep  # noqa: E402
from clce_fem.reduced.study import make_model  # noqa: E402
from validation.vlib import pointwise_case  # noqa: E402

FIG = Path(__file__).resolve().parent / "figures"
P_MAX = 200.0  # kPa: the top of the range the real fibres survive
SAMPLES: dict[str, dict] = {"polydomain": {}, "longitudinal": {}, "circumferential": {},
                            "twisted18": {"alignment": "twisted18"}}
KINEMATICS = ("thickwall", "membrane")
#: Jm values drawn in the figures (Gent variant of model 1) and scanned for the tables.
JM_FIGURE: tuple[float, ...] = (1.0, 2.0, 5.0, 20.0)
JM_SCAN: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0)
JM_SCAN_MODEL2: tuple[float, ...] = (0.5, 1.0, 2.0, 5.0, 20.0, 100.0, 1000.0)
#: The Gent variant of model 2 drawn in the figures too.
JM_FIGURE_MODEL2: float = 1.0


def variant(label: str, model: int = 1, energy: str = "neoclassical",
            jm: float | None = None) -> dict:
    """A named set of :func:`~clce_fem.model.params.make_case` material arguments."""
    kw: dict = {"model": model}
    if energy != "neoclassical":
        kw.update(energy=energy, jm=jm)
    return {"label": label, "kw": kw}


def case_of(sample: str, kw: dict):
    kw = dict(SAMPLES[sample], **kw)
    return pointwise_case(kw.pop("alignment", sample), pmax=P_MAX, **kw)


def run_sweep(sample: str, kw: dict, kinematics: str, paths: bool = True) -> dict:
    """Pressure-controlled sweep to :data:`P_MAX` (kPa) and (``paths``) the pressure limit
    points of the equilibrium path from rest; returns a JSON-able summary with the rows."""
    case = case_of(sample, kw)
    model = make_model(case, kinematics)
    t0 = time.perf_counter()
    sweep = pressure_sweep(model, [0.0] + case.loading.pressures())
    out = summarise(sweep)
    if paths:
        branch = continuation(model, P_MAX, volume_stop=1e3)
        out["limit_points"] = [(lp["kind"], round(lp["pressure_kPa"], 2))
                               for lp in branch.limit_points]
        maxima: list[float] = []  # the path may revisit a fold (bifurcation hops): dedupe
        for p in sorted(p for k, p in out["limit_points"] if k == "max"):
            if not maxima or p - maxima[-1] > 0.5:
                maxima.append(p)
        out["pressure_maxima_kPa"] = maxima
        out["path_end"] = branch.message
    out["seconds"] = round(time.perf_counter() - t0, 2)
    return out


def _cols(d: dict) -> dict:
    keys = ("pressure_kPa", "length_strain", "diameter_strain", "twist_deg", "wavelength_nm")
    return {k: round(float(d[k]), 4) for k in keys if k in d}


def summarise(sweep: Sweep) -> dict:
    """Ballooning, jumps, extremes and the rows (observables only) of a sweep."""
    rows = sweep.rows + [j.from_state for j in sweep.jumps]
    return {
        "ballooning_kPa": (None if sweep.ballooning is None
                           else round(sweep.ballooning["p_critical"], 2)),
        "jumps": [{"p_critical_kPa": round(j.p_critical, 2), "from": _cols(j.from_state),
                   "to": _cols(j.to_state)} for j in sweep.jumps],
        "max_contraction": round(-min(0.0, min(r["length_strain"] for r in rows)), 4),
        "max_diameter_strain": round(max(r["diameter_strain"] for r in rows), 4),
        "p_reached_kPa": sweep.rows[-1]["pressure_kPa"],
        "all_stable": all(r["stable"] for r in sweep.rows),
        "rows": [_cols(r) for r in sweep.rows],
        "jump_points": [[_cols(dict(j.from_state, pressure_kPa=j.p_critical)),
                         _cols(dict(j.to_state, pressure_kPa=j.p_critical))]
                        for j in sweep.jumps],
        "balloon_point": (None if sweep.ballooning is None else _cols(
            dict(sweep.ballooning["from_state"],
                 pressure_kPa=sweep.ballooning["p_critical"]))),
    }


def shortcut_difference(sample: str, jm: float, model: int = 1) -> dict:
    """Thick wall: per-sample Gent against the helix-averaged shortcut at the same ``jm``:
    largest differences over the common pressure levels (strains, twist deg, wavelength nm) and
    of the first snap pressure (kPa)."""
    a, b = (run_sweep(sample, {"model": model, "energy": e, "jm": jm}, "thickwall", paths=False)
            for e in ("gent", "gent-averaged"))
    common = min(len(a["rows"]), len(b["rows"]))
    d = {k: max(abs(x[k] - y[k]) for x, y in zip(a["rows"][:common], b["rows"][:common],
                                                     strict=True))
         for k in ("length_strain", "diameter_strain", "twist_deg", "wavelength_nm")}
    ja, jb = a["jumps"], b["jumps"]
    d["snap_kPa"] = (None if not (ja and jb) or len(ja) != len(jb)
                     else max(abs(x["p_critical_kPa"] - y["p_critical_kPa"])
                              for x, y in zip(ja, jb, strict=True)))
    d["same_jumps"] = len(ja) == len(jb)
    d["levels"] = common
    if common == len(a["rows"]) == len(b["rows"]):  # both reached P_MAX
        x, y = a["rows"][-1], b["rows"][-1]
        d["final"] = {k: round(abs(x[k] - y[k]), 5)
                      for k in ("length_strain", "diameter_strain", "twist_deg", "wavelength_nm")}
    return {k: (round(v, 5) if isinstance(v, float) else v) for k, v in d.items()}


def has_limit_point(kinematics: str, model: int, jm: float) -> bool:
    """Whether the circumferential fibre's stable path from rest ends at a pressure maximum
    below :data:`P_MAX` with the Gent variant of ``model`` at ``jm``: the pressure-controlled
    sweep snaps or balloons (the same fold the continuation finds, much faster)."""
    case = case_of("circumferential", {"model": model, "energy": "gent", "jm": jm})
    sweep = pressure_sweep(make_model(case, kinematics), [0.0] + case.loading.pressures())
    return bool(sweep.jumps) or sweep.ballooning is not None


def jm_threshold(kinematics: str, model: int, lo: float = 1.0, rtol: float = 0.01) -> float:
    """Largest Jm (to ``rtol``) without a circumferential limit point below 200 kPa
    (bisection in log Jm; ``lo`` must have none; the upper bracket grows tenfold until one)."""
    assert not has_limit_point(kinematics, model, lo)
    hi = 10 * lo
    while not has_limit_point(kinematics, model, hi):
        lo, hi = hi, 10 * hi
        assert hi < 1e7, "no limit point even for a huge Jm"
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if has_limit_point(kinematics, model, mid) else (mid, hi)
    return round(lo, 2)


def plot_sample(path: Path, sample: str, kinematics: str, results: dict[str, dict]) -> None:
    """Four panels (length, diameter, twist, wavelength vs pressure): one line per variant
    (pressure control, snaps drawn as vertical segments at the critical pressure, ballooning as
    a red star where the sweep ends), the experiment as gold stars."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True)
    pr = case_of(sample, {}).programme
    obs = observation_points(pr.alignment, pr.hand, pr.twist_density)
    styles = {"model 1": ("k", "-"), "model 2": ("0.5", "--"),
              f"Gent m2 Jm={JM_FIGURE_MODEL2:g}": ("C1", "--")}
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(JM_FIGURE)))
    styles.update({f"Gent Jm={jm:g}": (c, "-") for jm, c in zip(JM_FIGURE, colours, strict=True)})
    for ax, (key, label) in zip(axes.flat, PANELS, strict=True):
        for name, res in results.items():
            colour, ls = styles[name]
            pts = [(r["pressure_kPa"], r[key]) for r in res["rows"]]
            for a, b in res["jump_points"]:
                pts += [(a["pressure_kPa"] - 1e-9, a[key]), (b["pressure_kPa"], b[key])]
            pts.sort(key=lambda t: t[0])
            ax.plot(*zip(*pts, strict=True), ls, color=colour, lw=1.3, marker="o", ms=2.5,
                    label=name)
            if res["balloon_point"] is not None:
                bp = res["balloon_point"]
                ax.plot(bp["pressure_kPa"], bp[key], "*", color="C3", ms=11)
        for col, p, v, _lab in obs:
            if col == key:
                ax.plot(p, v, "*", color="k", ms=12, mfc="gold")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.set_xlim(-4, 1.03 * P_MAX)
    for ax in axes[1]:
        ax.set_xlabel("pressure (kPa)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    handles += [plt.Line2D([], [], color="C3", marker="*", ls="", ms=10,
                           label="ballooning (no equilibrium above)"),
                plt.Line2D([], [], color="k", marker="*", mfc="gold", ls="", ms=10,
                           label="experiment (paper)")]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(f"{sample} ({pr.hand}), {kinematics}: model 1, model 2 and their Gent variants "
                 "(per helix sample), pressure control", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)


def _fmt_jumps(res: dict) -> str:
    return ", ".join(f"{j['p_critical_kPa']:.1f}" for j in res["jumps"]) or "-"


def _state(r: dict) -> str:
    return (f"{100 * r['length_strain']:+.0f}% / {100 * r['diameter_strain']:+.0f}% / "
            f"{r['twist_deg']:+.0f} / {r['wavelength_nm']:.0f}")


def _at(res: dict, p: float) -> str:
    for r in res["rows"]:
        if abs(r["pressure_kPa"] - p) < 1e-9:
            return _state(r)
    return "-"


def _snap(res: dict) -> str:
    if not res["jumps"]:
        return "-"
    j = res["jumps"][0]
    return (f"{j['p_critical_kPa']:.1f}: {_state(j['from'])} -> {_state(j['to'])}"
            + (f" (+{len(res['jumps']) - 1} more)" if len(res["jumps"]) > 1 else ""))


def table(results: dict, kinematics: str) -> str:
    """Markdown table of one kinematics: per sample and variant (states as dL/L0 / dD/D0 /
    twist deg / wavelength nm)."""
    lines = ["| sample | variant | balloons (kPa) | pressure maxima (kPa) | first snap (kPa): "
             "before -> after | max contraction | max dD/D0 | at 80 kPa | at 140 kPa | "
             "at 200 kPa |", "|" + "---|" * 10]
    for sample, per_kin in results.items():
        for name, res in per_kin[kinematics].items():
            lps = ", ".join(f"{p:g}" for p in res.get("pressure_maxima_kPa", [])) or "none"
            lines.append(f"| {sample} | {name} | {res['ballooning_kPa'] or '-'} | {lps} | "
                         f"{_snap(res)} | {100 * res['max_contraction']:.0f}% | "
                         f"{100 * res['max_diameter_strain']:.0f}% | {_at(res, 80.0)} | "
                         f"{_at(res, 140.0)} | {_at(res, 200.0)} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="model 1 based variants only")
    ap.add_argument("--threshold-m2", action="store_true",
                    help="also bisect the model-2 Jm threshold (slow: ~15 min per kinematics)")
    args = ap.parse_args()
    FIG.mkdir(parents=True, exist_ok=True)
    figure_variants = [variant("model 1"), variant("model 2", model=2)]
    figure_variants += [variant(f"Gent Jm={jm:g}", energy="gent", jm=jm) for jm in JM_FIGURE]
    figure_variants.append(variant(f"Gent m2 Jm={JM_FIGURE_MODEL2:g}", model=2, energy="gent",
                                   jm=JM_FIGURE_MODEL2))
    scan = [variant(f"Gent Jm={jm:g}", energy="gent", jm=jm) for jm in JM_SCAN
            if jm not in JM_FIGURE]
    if not args.quick:
        scan += [variant(f"Gent m2 Jm={jm:g}", model=2, energy="gent", jm=jm)
                 for jm in JM_SCAN_MODEL2 if jm != JM_FIGURE_MODEL2]
    results: dict = {}
    for sample in SAMPLES:
        results[sample] = {}
        for kin in KINEMATICS:
            res = {}
            for v in figure_variants + scan:
                if args.quick and v["kw"]["model"] == 2:
                    continue
                res[v["label"]] = run_sweep(sample, v["kw"], kin)
                r = res[v["label"]]
                print(f"{sample:15s} {kin:9s} {v['label']:16s} balloon {r['ballooning_kPa']} "
                      f"snaps {_fmt_jumps(r)} lps {r.get('limit_points')} ({r['seconds']} s)",
                      flush=True)
            results[sample][kin] = res
            plot_sample(FIG / f"gent_{sample}_{kin}.png", sample, kin,
                        {v["label"]: res[v["label"]] for v in figure_variants
                         if v["label"] in res})
    shortcut = {sample: {f"{jm:g}": shortcut_difference(sample, jm) for jm in JM_SCAN}
                for sample in SAMPLES}
    thresholds = {f"{kin}_m{m}": jm_threshold(kin, m) for kin in KINEMATICS
                  for m in ((1, 2) if args.threshold_m2 else (1,))}
    record = {"results": results, "shortcut_thickwall": shortcut,
              "jm_max_without_limit_point_circumferential": thresholds}
    out = FIG.parent / "data" / "gent_summary.json"
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=1, default=str))
    tmp.replace(out)
    for kin in KINEMATICS:
        print(f"\n### {kin}\n\n{table(results, kin)}")
    print("\n### per-sample vs averaged (thick wall, model 1): max |diff| over the levels")
    print("| sample | Jm | dL/L0 | dD/D0 | twist (deg) | wavelength (nm) | snap (kPa) | at 200 kPa:"
          " dL/L0, dD/D0, twist, nm |")
    print("|---|---|---|---|---|---|---|---|")
    for sample, per_jm in shortcut.items():
        for jm, d in per_jm.items():
            snap = d["snap_kPa"] if d["same_jumps"] else "different snaps"
            fin = ", ".join(f"{v:.2g}" for v in d["final"].values()) if "final" in d else "-"
            print(f"| {sample} | {jm} | {d['length_strain']:.2g} | {d['diameter_strain']:.2g} "
                  f"| {d['twist_deg']:.2g} | {d['wavelength_nm']:.2g} | {snap} | {fin} |")
    print("\nlargest Jm without a circumferential limit point below 200 kPa:", thresholds)


if __name__ == "__main__":
    main()
