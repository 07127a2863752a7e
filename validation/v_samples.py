"""The paper's four samples in 3D beside the membrane and thick-wall models and the
experimental observations (item 7 of the validation report, and the end-effect figure of
item 2).

Paper geometry (Table 1 lengths, clamp 1 mm, plug 0.5 mm), paper material (model 1), the 0.6 g
tip clamp, coarse mesh, 10 kPa levels. The polydomain and circumferential fibres are inflated
up to just below the thick-wall model's pressure maximum (100 and 60 kPa); the longitudinal and
the twisted (18 deg/mm, left-handed as in the paper) fibres go through their snaps
(``snap="relax"``: arc length to the pressure maximum, then the damped flow to the branch the
fibre jumps to), up to 60 and 80 kPa. Those two take hours on the coarse mesh, so they are
usually made with ``demos/inflate.py`` (resumable) and adopted here with ``--import
NAME=DIR`` (:func:`vimport.import_run` checks that the run is this sample's case, mesh and solver
options). The 3D columns are what the experiment measures (tip-based length strain and
rotation, mid-length outer diameter, outer-surface colour). The reduced models are run over the
experiment's whole range (10 kPa steps).

End effects: the 3D tip-based length strain and twist over the thick-wall values (an infinite
tube), and the axial profile of the outer radius and of the local axial stretch at the last
pressure (``data/v_samples_<sample>_profile.csv``, native runs only).

    python -m validation.v_samples [--quick] [--reuse] [--level coarse] [--samples A,B]
    python -m validation.v_samples --import longitudinal=DIR --import twisted18=DIR

Outputs ``data/v_samples_<sample>.csv``, ``figures/v_samples.png``,
``figures/v_end_effects.png``. Runtime ~2 min for the polydomain and circumferential samples;
hours for the other two (see above).
"""

from __future__ import annotations

import argparse
import functools
import math
import sys

import numpy as np

from clce_fem.model import presets
from clce_fem.pictures.curves import observation_points
from validation import vimport, vlib, vrun
from validation.vlib import pointwise_case

#: sample -> (make_case arguments, 3D pressure levels kPa, how the end of a branch is passed:
#: None stops there, "relax" goes through the snap)
SAMPLES: dict[str, tuple[dict, list[float], str | None]] = {
    "polydomain": ({"alignment": "polydomain"}, [20.0, 40.0, 60.0, 80.0, 100.0], None),
    "longitudinal": ({"alignment": "longitudinal"}, [10.0 * k for k in range(1, 7)], "relax"),
    "circumferential": ({"alignment": "circumferential"},
                        [10.0, 20.0, 30.0, 40.0, 50.0, 60.0], None),
    "twisted18": ({"alignment": "twisted18", "hand": "left"},
                  [10.0 * k for k in range(1, 9)], "relax"),
}
PANELS = (("length_strain", "length strain dL/L0"), ("diameter_strain", "diameter strain dD/D0"),
          ("twist_deg", "tip rotation (deg)"), ("wavelength_nm", "wavelength (nm)"))


#: the mesh level of the section's runs, and the one drawn beside it when a sample has a run
#: there (``--level default``): a mesh check
LEVEL, CHECK_LEVEL = "coarse", "default"


def table(name: str, quick: bool = False, level: str = LEVEL) -> str:
    """Cache name of a sample's 3D table: ``samples_<name>[_quick][_<level>]``."""
    return f"samples_{name}" + ("_quick" if quick else "") + ("" if level == LEVEL else
                                                              f"_{level}")


def sample_case(name: str, pmax: float | None = None, dp: float | None = None):
    kw = dict(SAMPLES[name][0])
    levels = SAMPLES[name][1]
    return pointwise_case(kw.pop("alignment"), pmax=pmax or levels[-1],
                     dp=dp or (levels[1] - levels[0]), **kw)


def run(names: list[str], level: str, quick: bool, reuse: bool) -> None:
    for name in names:
        levels = SAMPLES[name][1]
        case = sample_case(name, levels[0], levels[0]) if quick else sample_case(name)
        vrun.run_3d(table(name, quick, level), case, level,
                    reuse=reuse, extra={"level": level}, profile=True,
                    snap=None if quick else SAMPLES[name][2])


def references(name: str) -> dict[str, list[dict]]:
    """Membrane and thick-wall sweeps over the experiment's range in 10 kPa steps (cached)."""
    out = {}
    alignment = presets.SAMPLES[SAMPLES[name][0]["alignment"]]["alignment"]
    pmax = presets.PRESSURE_MAX_KPA[alignment]
    for kin in ("membrane", "thickwall"):
        tag = f"samples_{name}_{kin}"
        rows = vlib.read_table(tag)
        if rows is None:
            case = sample_case(name, pmax, presets.PRESSURE_STEP_KPA)
            rows = vrun.reduced_sweep(case, kin, case.loading.pressures())
            vlib.write_table(tag, rows)
        out[kin] = rows
    return out


def _observed_snaps() -> str:
    """The experiment's snaps (``presets.OBSERVATIONS``), for the lines above."""
    lo, tw = presets.OBSERVATIONS["longitudinal"], presets.OBSERVATIONS["twisted"]
    return (f"Experiment (docs/model.md section 1): the longitudinal fibre jumps at "
            f"~{lo['p_jump_kPa']:g} kPa to {lo['contraction_after_jump']:.0%} contraction and "
            f"{lo['diameter_strain_after_jump']:.0%} diameter strain; the 18 deg/mm twisted one "
            f"turns {abs(tw['twist_before_jump_deg']):g} deg by ~{tw['p_jump_kPa']:g} kPa, then "
            f"reverses by {tw['twist_reversal_deg']:g} deg and contracts by "
            f"{tw['max_contraction']:.0%}. The reduced models' snaps: "
            "`validation/reduced_models.md`.")


def _rel(a: float, b: float) -> str:
    """Relative difference of ``a`` from ``b`` as a percentage string."""
    return f"{100 * (a - b) / abs(b):+.1f}%" if b else "-"


@functools.cache
def _reference_at(name: str, kin: str, pressure: float) -> dict:
    """The reduced model ``kin``'s state at ``pressure`` (kPa) on its pressure-controlled path:
    the cached 10 kPa level if it is one, else the sweep through the levels below it and then
    ``pressure`` (a few seconds, once per process; snaps on the way are taken as in the
    experiment)."""
    rows = references(name)[kin]
    for r in rows:
        if math.isclose(r["pressure_kPa"], pressure, abs_tol=1e-6):
            return r
    levels = [r["pressure_kPa"] for r in rows if 0 < r["pressure_kPa"] < pressure]
    out = vrun.reduced_sweep(sample_case(name), kin, [*levels, pressure])
    last = out[-1] if out else {}
    return last if math.isclose(last.get("pressure_kPa", math.nan), pressure) else {}


def _split_at_jumps(rows: list[dict]):
    """Runs of rows between jumps (so lines are not drawn across a snap)."""
    seg: list[dict] = []
    for r in rows:
        if r.get("jumped_before") and seg:
            yield seg
            seg = []
        seg.append(r)
    if seg:
        yield seg


#: the experiment's features a sample's 3D run does not reach unless it passes its snap (their
#: pressures: presets.OBSERVATIONS)
BEYOND = {"polydomain": ("contraction maximum", "polydomain", "p_max_contraction_kPa"),
          "longitudinal": ("snap", "longitudinal", "p_jump_kPa"),
          "twisted18": ("snap-back", "twisted", "p_jump_kPa"),
          "circumferential": ("final state", "circumferential", "p_final_kPa")}


def _beyond(name: str) -> str:
    """What of the experiment lies beyond a sample's 3D run, and where the thick wall ends."""
    what, sample, key = BEYOND[name]
    last = references(name)["thickwall"][-1]["pressure_kPa"]
    return (f"{name} ({what} at {presets.OBSERVATIONS[sample][key]:g} kPa; the thick-wall "
            f"sweep's last state {last:g} kPa)")


def _jump_line(name: str, rows: list[dict]) -> str:
    """``- name: JUMP at P: length a -> b, ...`` for the snaps of a 3D table ('' if none)."""
    out = []
    landings = [i for i, r in enumerate(rows) if i and r.get("jumped_before")]
    for i in landings:
        r, a, res = rows[i], rows[i - 1], vlib.fmt(rows[i].get("residual_mN"), ".1g")
        out.append(f"- **{name}**: at {a['pressure_kPa']:.1f} kPa, length strain "
                   f"{a['length_strain']:+.3f} -> {r['length_strain']:+.3f}, diameter strain "
                   f"{a['diameter_strain']:+.3f} -> {r['diameter_strain']:+.3f}, twist "
                   f"{a['twist_deg']:+.0f} -> {r['twist_deg']:+.0f} deg, wavelength "
                   f"{a['wavelength_nm']:.0f} -> {r['wavelength_nm']:.0f} nm; "
                   f"out-of-balance force of the landing state {res} mN")
    if landings and abs(rows[-1]["twist_deg"]) > 1:
        top = max(rows[:landings[0]], key=lambda r: abs(r["twist_deg"]))
        out.append(f"- **{name}**: largest twist before the first snap {top['twist_deg']:+.0f} "
                   f"deg ({top['pressure_kPa']:.1f} kPa); reversal from it to the last state "
                   f"({rows[-1]['twist_deg']:+.0f} deg at {rows[-1]['pressure_kPa']:.1f} kPa): "
                   f"{abs(top['twist_deg'] - rows[-1]['twist_deg']):.0f} deg")
    return "\n".join(out)


def figures(tables: dict[str, list[dict]], quick: bool) -> None:
    plt = vlib.pyplot()
    checks = load(quick, CHECK_LEVEL)
    names = list(tables)
    fig, axes = plt.subplots(len(names), 4, figsize=(15, 3.1 * len(names)), squeeze=False)
    for i, name in enumerate(names):
        ref = references(name)
        pr = sample_case(name).programme
        obs = observation_points(pr.alignment, pr.hand, pr.twist_density)
        for j, (key, lab) in enumerate(PANELS):
            ax = axes[i, j]
            for kin, style in (("membrane", "--"), ("thickwall", "-")):
                for n, seg in enumerate(_split_at_jumps(ref[kin])):
                    ax.plot([r["pressure_kPa"] for r in seg], [r[key] for r in seg], style,
                            color="k" if kin == "thickwall" else "0.5", lw=1.1,
                            label=kin.replace("thickwall", "thick wall") if n == 0 else None)
            runs = [(tables[name], "C3", "o", f"3D ({LEVEL})")]
            if name in checks:
                runs.append((checks[name], "C0", "s", f"3D ({CHECK_LEVEL} mesh)"))
            for rows, colour, marker, label in runs:
                segs = list(_split_at_jumps(rows))
                for n, seg in enumerate(segs):
                    ax.plot([r["pressure_kPa"] for r in seg], [r[key] for r in seg],
                            f"{marker}-", color=colour, ms=4 if len(seg) < 20 else 2,
                            mfc="none", lw=0.8, label=label if n == 0 else None)
                    if n:  # the jump: from the last state before it to the one it lands on
                        a, b = segs[n - 1][-1], seg[0]
                        ax.annotate("", (b["pressure_kPa"], b[key]),
                                    (a["pressure_kPa"], a[key]),
                                    arrowprops={"arrowstyle": "->", "ls": ":", "color": colour})
            for col, p, v, _ in obs:
                if col == key:
                    ax.plot(p, v, "*", color="k", mfc="gold", ms=11,
                            label="experiment" if col == key else None)
            ax.set_title(f"{name}: {lab}", fontsize=8)
            ax.grid(alpha=0.3)
        axes[i, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("pressure (kPa)")
    fig.suptitle("paper's samples: 3D (dotted arrows: snaps) vs membrane, thick wall, experiment",
                 fontsize=10)
    fig.tight_layout()
    vlib.savefig(fig, "samples")

    # end effects
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    for k, name in enumerate(names):
        rows = [r for r in tables[name] if r["pressure_kPa"] > 0]
        tw = {round(r["pressure_kPa"], 6): r for r in references(name)["thickwall"]}
        P, rl, rt = [], [], []
        for r in rows:
            e = tw.get(round(r["pressure_kPa"], 6))
            if e is None:
                continue
            P.append(r["pressure_kPa"])
            rl.append(r["length_strain"] / e["length_strain"] if e["length_strain"] else math.nan)
            rt.append(r["twist_deg"] / e["twist_deg"] if abs(e["twist_deg"]) > 1 else math.nan)
        axes[0, 0].plot(P, rl, "o-", color=f"C{k}", label=name)
        axes[0, 1].plot(P, rt, "o-", color=f"C{k}", label=name)
        prof = vlib.read_table(table(name, quick) + "_profile")
        if prof:
            p_last = max(r["pressure_kPa"] for r in prof)
            pr = sorted((r for r in prof if r["pressure_kPa"] == p_last), key=lambda r: r["Z_mm"])
            Z = np.array([r["Z_mm"] for r in pr])
            L0 = sample_case(name).geometry.length
            e = _reference_at(name, "thickwall", p_last) or None
            g = sample_case(name).geometry
            b_tw = g.rout * (1 + e["diameter_strain"]) if e else math.nan
            axes[1, 0].plot(Z / L0, [r["r_out_mm"] / b_tw for r in pr], "-", color=f"C{k}",
                            label=f"{name} at {p_last:g} kPa")
            uz = np.array([r["uz_mm"] for r in pr])
            lam_loc = 1 + np.gradient(uz, Z)
            lam_tw = 1 + e["length_strain"] if e else math.nan
            axes[1, 1].plot(Z / L0, lam_loc - lam_tw, "-", color=f"C{k}",
                            label=f"{name} at {p_last:g} kPa")
    axes[0, 0].set_ylabel("3D tip length strain / thick wall")
    axes[0, 1].set_ylabel("3D tip rotation / thick wall")
    axes[1, 0].set_ylabel("outer radius r(Z) / thick-wall r")
    axes[1, 1].set_ylabel("local axial stretch - thick-wall lam")
    for ax in axes[0]:
        ax.set_xlabel("pressure (kPa)")
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
    for ax in axes[1]:
        ax.set_xlabel("Z / L0 (clamp at 0, cap at 1)")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[1, 1].axhline(0.0, color="k", lw=0.8, ls=":")
    fig.suptitle("end effects at the paper's lengths (clamp 1 mm, plug 0.5 mm, 0.6 g tip load; "
                 "3D coarse)", fontsize=10)
    fig.tight_layout()
    vlib.savefig(fig, "end_effects")


def load(quick: bool = False, level: str = LEVEL) -> dict[str, list[dict]]:
    """The cached 3D tables of the samples on mesh ``level`` that went past the start."""
    out = {}
    for name in SAMPLES:
        rows = vlib.read_table(table(name, quick, level))
        if rows and any(r["pressure_kPa"] > 0 for r in rows):  # not just the start
            out[name] = rows
    return out


def targets(quick: bool = False) -> list[dict]:
    """Item 7 has no numeric target: how far the 3D solver got per sample."""
    log = vlib.run_log()
    out = []
    for name, rows in load(quick).items():
        info = log.get(table(name, quick), {})
        out.append({"item": "7", "check": f"{name} (paper length, tip load, coarse): 3D reached",
                    "target": f"{SAMPLES[name][1][-1]:g} kPa",
                    "measured": f"{rows[-1]['pressure_kPa']:g} kPa ({info.get('status', '-')})",
                    "ok": None})
    return out


def report(quick: bool = False) -> str:
    tables = load(quick)
    head = "## 7. The paper's four samples (3D as far as it gets) and end effects"
    if not tables:
        return head + "\n\nNo cached results: run `validation/v_samples.py`.\n"
    figures(tables, quick)
    log = vlib.run_log()
    lines = [head, "", "Command: `python -m validation.v_samples` (cached: `--reuse`). Paper "
             "geometry, material and tip load, coarse mesh. 3D tip-based observables (as "
             "measured), reduced models over the experiment's range.", ""]
    dates = sorted({log.get(table(n, quick), {}).get("date", "?")
                    for n in tables})
    lines += [f"3D runs of {', '.join(dates)}: made after the fix of the colour observable "
              "(outer-band average with one quadrature rule; before it, the 3D wavelength at "
              "rest was 0.889x the initial one), so the 3D wavelengths below are current.", ""]
    body, far = [], []
    entries = [(name, rows, name, table(name, quick)) for name, rows in tables.items()]
    entries += [(name, rows, f"{name} ({CHECK_LEVEL} mesh)", table(name, quick, CHECK_LEVEL))
                for name, rows in load(quick, CHECK_LEVEL).items()]
    for name, rows, label, tag in entries:
        last = rows[-1]
        P = last["pressure_kPa"]
        m, t = (_reference_at(name, kin, P) for kin in ("membrane", "thickwall"))
        if isinstance(last.get("lam_ff"), float) and t:
            far.append(f"- **{label}** at {P:.1f} kPa: middle third length strain "
                       f"{last['lam_ff'] - 1:+.3f} (thick wall {t['length_strain']:+.3f}; tip "
                       f"{last['length_strain']:+.3f}), its twist density times L0 "
                       f"{last['twist_ff_deg']:+.0f} deg (thick wall {t['twist_deg']:+.0f} deg; "
                       f"tip {last['twist_deg']:+.0f} deg); middle third against thick wall: "
                       f"length strain {_rel(last['lam_ff'] - 1, t['length_strain'])}, twist "
                       f"{last['twist_ff_deg'] - t['twist_deg']:+.0f} deg")
        info = log.get(tag, {})
        body.append([label, f"{P:g}", info.get("status", "-")[:60],
                     *[f"{vlib.fmt(last[k], '.3f')} / {vlib.fmt(t.get(k), '.3f')} / "
                       f"{vlib.fmt(m.get(k), '.3f')}" for k in ("length_strain",
                                                               "diameter_strain")],
                     f"{vlib.fmt(last['twist_deg'], '.1f')} / {vlib.fmt(t.get('twist_deg'), '.1f')}"
                     f" / {vlib.fmt(m.get('twist_deg'), '.1f')}",
                     f"{vlib.fmt(last['wavelength_nm'], '.0f')} / "
                     f"{vlib.fmt(t.get('wavelength_nm'), '.0f')} / "
                     f"{vlib.fmt(m.get('wavelength_nm'), '.0f')}",
                     vlib.fmt(last["max_J_error"], ".2e"), info.get("run_s", "-")])
    jumps = [_jump_line(label, rows) for _, rows, label, _ in entries]
    lines += [vlib.md_table(["sample", "last P (kPa)", "3D status", "dL/L0 3D / thick / memb.",
                             "dD/D0 3D / thick / memb.", "twist deg 3D / thick / memb.",
                             "wavelength nm 3D / thick / memb.", "max abs(J-1)", "time (s)"],
                            body), "",
              *([ "Snaps in 3D (the damped flow at 1% above the pressure maximum; from / to):",
                  "", *[j for j in jumps if j], "", _observed_snaps(), ""]
                if any(jumps) else []),
              *(["Far field of the last state (its checkpoint, `vlib.FarField`: the sections "
                 "at L0/2 -+ L0/6) against the thick-wall tube, which has no ends:", "", *far,
                 "", "The tip-based values include the ends, where the clamp and the plug "
                 "hold the radius (axial profiles: the end-effects figure).", ""]
                if far else []),
              "Beyond the 3D runs: " + ", ".join(
                  _beyond(n) for n in tables
                  if not any(r.get("jumped_before") for r in tables[n]))
              + "; see the thick-wall and membrane curves for the full range (and "
              "`validation/reduced_models.md`).", "",
              vlib.figure_link("samples", "3D (circles) beside membrane (dashed), thick wall "
                               "(solid) and the paper's observations (stars)"), "",
              vlib.figure_link("end_effects", "end effects: tip-based 3D observables over the "
                               "infinite-tube (thick-wall) values, and axial profiles"), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--level", default="coarse")
    ap.add_argument("--samples", default=",".join(SAMPLES))
    ap.add_argument("--import", dest="imports", action="append", default=[],
                    metavar="NAME=DIR", help="adopt the demos/inflate.py run in DIR as the 3D "
                    "table of sample NAME (checked: same case, mesh level, solver options)")
    args = ap.parse_args(argv)
    if args.imports:
        for item in args.imports:
            name, _, path = item.partition("=")
            if name not in SAMPLES or not path:
                ap.error(f"--import {item!r}: expected NAME=DIR with NAME one of "
                         f"{', '.join(SAMPLES)}")
            vimport.import_run(table(name, level=args.level), path, sample_case(name),
                               args.level)
        print(report())
        return 0
    names = ["circumferential"] if args.quick else args.samples.split(",")
    run(names, args.level, args.quick, args.reuse)
    if vlib.is_root():
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
