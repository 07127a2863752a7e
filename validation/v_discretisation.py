"""Discretisation studies (item 5 of the validation report), and the justification of the
default mesh level.

The circumferential fibre at 30 kPa and the twisted fibre (18 deg/mm, right-handed) at 20 kPa,
paper geometry, material and tip load, 10 kPa levels. How much the measured observables
(tip-based length strain, mid-length diameter strain, tip rotation, outer-surface colour)
change with

* the mesh level: coarse, default, fine (and, circumferential only, one finer level,
  ``n_wall = 6, n_circ = 48``, axial 0.25/0.125 mm);
* the geometry's degree: the same levels with curved (quadratic) tetrahedra, ``coarse-p2``,
  ``default-p2`` (and, circumferential only, ``fine-p2``), against the straight-sided ones;
* the quadrature degree of the volume integrals (``SolverOptions.quad_degree`` 2 vs 3; coarse);
* the number of helix samples per point, ``Ns`` = 4, 8, 16 (coarse).

The target: the default level's strains within 2% of the fine level's.

    python -m validation.v_discretisation [--quick] [--reuse] [--cases circumferential,twisted]
                                          [--variants mesh_coarse,...]

Outputs ``data/v_disc_<case>_<variant>.csv``, ``figures/v_discretisation.png``. Runtime:
circumferential ~45 min in all (finer ~26 of them, 18 GB), twisted ~50 min (fine ~25, curved default
~10), measured with two jobs on two cores.
"""

from __future__ import annotations

import argparse
import math
import sys

from clce_fem.fem.fibre import SolverOptions
from clce_fem.fem.mesh import LEVELS, MeshSizes, polygon_area_defect
from validation import vlib, vrun
from validation.vlib import pointwise_case

CASES: dict[str, tuple[dict, float]] = {
    "circumferential": ({"alignment": "circumferential"}, 30.0),
    "twisted": ({"alignment": "twisted18"}, 20.0),
}
FINER = MeshSizes(n_wall=6, n_circ=48, axial_size=0.25, end_axial_size=0.125)
#: variant -> (mesh, quadrature degree, Ns)
VARIANTS: dict[str, tuple[str | MeshSizes, int, int]] = {
    "mesh_coarse": ("coarse", 2, 8), "mesh_default": ("default", 2, 8),
    "mesh_fine": ("fine", 2, 8), "mesh_finer": (FINER, 2, 8),
    "quad3": ("coarse", 3, 8), "ns4": ("coarse", 2, 4), "ns16": ("coarse", 2, 16),
    "curved_coarse": ("coarse-p2", 2, 8), "curved_default": ("default-p2", 2, 8),
    "curved_fine": ("fine-p2", 2, 8),
}
#: variants run by default per case
DEFAULT_VARIANTS: dict[str, tuple[str, ...]] = {
    "circumferential": ("mesh_coarse", "quad3", "ns4", "ns16", "mesh_default", "mesh_fine",
                        "mesh_finer", "curved_coarse", "curved_default", "curved_fine"),
    "twisted": ("mesh_coarse", "quad3", "ns4", "ns16", "mesh_default", "mesh_fine",
                "curved_coarse", "curved_default"),
}
KEYS = (("length_strain", "dL/L0"), ("diameter_strain", "dD/D0"), ("twist_deg", "twist (deg)"),
        ("wavelength_nm", "wavelength (nm)"))
TARGET_DEFAULT_VS_FINE = 0.02


def disc_case(name: str, ns: int, pmax: float | None = None):
    kw = dict(CASES[name][0])
    P = pmax or CASES[name][1]
    return pointwise_case(kw.pop("alignment"), ns=ns, pmax=P, dp=min(10.0, P), **kw)


def tag(name: str, variant: str, quick: bool) -> str:
    return f"disc_{name}_{variant}" + ("_quick" if quick else "")


def run(names: list[str], variants: list[str] | None, quick: bool, reuse: bool) -> None:
    for name in names:
        for variant in (["mesh_coarse"] if quick else variants or DEFAULT_VARIANTS[name]):
            mesh, qd, ns = VARIANTS[variant]
            case = disc_case(name, ns, pmax=10.0 if quick else None)
            vrun.run_3d(tag(name, variant, quick), case, mesh,
                        options=SolverOptions(quad_degree=qd), reuse=reuse,
                        extra={"variant": variant})


def load(quick: bool = False) -> dict[str, dict[str, dict]]:
    """case -> variant -> last row (only runs that reached the target pressure)."""
    out: dict[str, dict[str, dict]] = {}
    for name in CASES:
        target = 10.0 if quick else CASES[name][1]
        for variant in VARIANTS:
            rows = vlib.read_table(tag(name, variant, quick))
            if rows and rows[-1]["pressure_kPa"] >= target - 1e-9:
                out.setdefault(name, {})[variant] = rows[-1]
    return out


def _change(a: float, b: float) -> float:
    return abs(a - b) / abs(b) if b else math.nan


def comparisons(last: dict[str, dict]) -> list[tuple[str, str, str]]:
    """(what, variant, reference variant) pairs present in ``last``."""
    mesh_ref = "mesh_finer" if "mesh_finer" in last else "mesh_fine"
    pairs = [("mesh", v, mesh_ref) for v in ("mesh_coarse", "mesh_default", "mesh_fine")
             if v != mesh_ref]
    curved_ref = "curved_fine" if "curved_fine" in last else "curved_default"
    pairs += [("mesh, curved", v, curved_ref) for v in ("curved_coarse", "curved_default")
              if v != curved_ref]
    pairs += [("curved vs straight", f"curved_{lv}", f"mesh_{lv}")
              for lv in ("coarse", "default", "fine")]
    pairs += [("quadrature 2 vs 3", "mesh_coarse", "quad3"),
              ("Ns 4 vs 16", "ns4", "ns16"), ("Ns 8 vs 16", "mesh_coarse", "ns16")]
    return [(w, v, r) for w, v, r in pairs if v in last and r in last]


def figure(tables) -> None:
    plt = vlib.pyplot()
    if not tables:
        return
    fig, axes = plt.subplots(len(tables), 4, figsize=(15, 3.2 * len(tables)), squeeze=False)
    for i, (name, last) in enumerate(tables.items()):
        variants = [v for v in VARIANTS if v in last]
        for j, (key, lab) in enumerate(KEYS):
            ax = axes[i, j]
            ax.bar(range(len(variants)), [last[v][key] for v in variants],
                   color=[f"C{k}" for k in range(len(variants))])
            ax.set_xticks(range(len(variants)), [v.replace("mesh_", "") for v in variants],
                          rotation=30, fontsize=7)
            vals = [last[v][key] for v in variants]
            lo, hi = min(vals), max(vals)
            pad = 0.2 * (hi - lo) + 1e-9 * max(abs(hi), 1)
            ax.set_ylim(lo - 3 * pad, hi + pad)
            ax.set_title(f"{name} at {CASES[name][1]:g} kPa: {lab}", fontsize=8)
            ax.grid(alpha=0.3, axis="y")
    fig.suptitle("discretisation studies: mesh level, curved geometry, quadrature degree, "
                 "helix samples Ns",
                 fontsize=10)
    fig.tight_layout()
    vlib.savefig(fig, "discretisation")


def default_vs_fine(last: dict[str, dict]) -> tuple[list[str], float] | None:
    """The compared keys and the worst relative default-vs-fine difference."""
    if "mesh_default" not in last or "mesh_fine" not in last:
        return None
    d, f = last["mesh_default"], last["mesh_fine"]
    keys = ["length_strain", "diameter_strain"] + (["twist_deg"] if abs(f["twist_deg"]) > 1
                                                   else [])
    return keys, max(_change(d[k], f[k]) for k in keys)


def targets(quick: bool = False) -> list[dict]:
    """Item 5: the default level's strains within 2% of the fine level's."""
    out = []
    for name, last in load(quick).items():
        res = default_vs_fine(last)
        if res is None:
            continue
        keys, worst = res
        out.append({"item": "5", "check": f"{name}: default vs fine mesh ({', '.join(keys)})",
                    "target": "< 2%", "measured": f"{worst:.2e}",
                    "ok": worst < TARGET_DEFAULT_VS_FINE})
    return out


def _curved_note(last: dict[str, dict], log: dict, name: str, quick: bool) -> list[str]:
    """The curved geometry against the straight-sided one: the diameter strain per level, its
    change at the default level, and what it costs Newton there."""
    straight = [lv for lv in ("coarse", "default", "fine") if f"mesh_{lv}" in last]
    curved = [lv for lv in ("coarse", "default", "fine") if f"curved_{lv}" in last]
    if "default" not in straight or "default" not in curved:
        return []
    d = "diameter_strain"

    def row(prefix: str, levels: list[str]) -> str:
        return " / ".join(f"{last[f'{prefix}_{lv}'][d]:.5f}" for lv in levels) + \
            f" ({' / '.join(levels)})"

    both = [lv for lv in straight if lv in curved]
    deficit = " / ".join(f"{1 - last[f'mesh_{lv}'][d] / last[f'curved_{lv}'][d]:.2%}"
                         for lv in both)
    defect = " / ".join(f"{polygon_area_defect(LEVELS[lv].n_circ):.2%}" for lv in both)
    its = [log.get(tag(name, f"{kind}_default", quick), {}).get("newton_its", "-")
           for kind in ("mesh", "curved")]
    return [f"Curved geometry: dD/D0 on straight-sided meshes {row('mesh', straight)}, on "
            f"curved ones {row('curved', curved)}. The straight-sided value is {deficit} below "
            f"the curved one ({' / '.join(both)}), against the polygonal cross-section's area "
            f"defect {defect}; at the default level the curved mesh took {its[1]} Newton "
            f"iterations against {its[0]}. The default level stays straight-sided "
            "(`--mesh default-p2` for the curved one; README, Validation)."]


def report(quick: bool = False) -> str:
    tables = load(quick)
    head = "## 5. Discretisation studies (mesh, quadrature degree, Ns)"
    if not tables:
        return head + "\n\nNo cached results: run `validation/v_discretisation.py`.\n"
    figure(tables)
    log = vlib.run_log()
    lines = [head, "", "Command: `python -m validation.v_discretisation` (cached: `--reuse`). "
             "Paper geometry, material and 0.6 g tip load; circumferential at 30 kPa, twisted "
             "18 deg/mm (right) at 20 kPa; observables as measured (tip-based length strain "
             "and rotation, mid-length outer diameter, outer-surface wavelength).", ""]
    for name, last in tables.items():
        lines.append(f"**{name}**")
        lines.append("")
        body = []
        for v in VARIANTS:
            if v not in last:
                continue
            info = log.get(tag(name, v, quick), {})
            r = last[v]
            body.append([v, info.get("mesh", "-"), info.get("cells", "-"), info.get("dofs", "-"),
                         f"{r['pressure_kPa']:g}", *[vlib.fmt(r[k], ".5g") for k, _ in KEYS],
                         vlib.fmt(r["max_J_error"], ".2e"), info.get("newton_its", "-"),
                         info.get("run_s", "-")])
        lines += [vlib.md_table(["variant", "mesh", "cells", "dofs", "P (kPa)",
                                 *[lab for _, lab in KEYS], "max abs(J-1)", "Newton its",
                                 "time (s)"], body), ""]
        body = []
        for what, v, ref in comparisons(last):
            a, b = last[v], last[ref]
            body.append([what, f"{v} vs {ref}",
                         *[vlib.fmt(_change(a[k], b[k]), ".2e") for k, _ in KEYS[:3]],
                         vlib.fmt(a["wavelength_nm"] - b["wavelength_nm"], "+.2f")])
        lines += [vlib.md_table(["study", "pair", "rel. change dL/L0", "rel. change dD/D0",
                                 "rel. change twist", "wavelength change (nm)"], body), ""]
        res = default_vs_fine(last)
        if res is not None:
            keys, worst = res
            lines.append(f"Default vs fine ({', '.join(keys)}): worst relative difference "
                         f"{worst:.2e}; target < 2%: "
                         f"{vlib.verdict(worst < TARGET_DEFAULT_VS_FINE)}.")
            lines.append("")
    for name, last in tables.items():
        notes = []
        if "mesh_coarse" in last and "ns16" in last:
            d = max(_change(last["mesh_coarse"][k], last["ns16"][k]) for k, _ in KEYS[:2])
            notes.append(f"Ns: the helix average is a periodic integral in s, which the "
                         f"equally spaced samples integrate with spectral accuracy (Ns = 8 vs "
                         f"16: largest relative strain change {d:.1e}).")
        if "mesh_coarse" in last and "quad3" in last:
            d = max(_change(last["mesh_coarse"][k], last["quad3"][k]) for k, _ in KEYS[:2])
            notes.append(f"Quadrature degree 3 changes the strains by {d:.1e} (relative).")
        levels = [v for v in ("mesh_coarse", "mesh_default", "mesh_fine", "mesh_finer")
                  if v in last]
        if len(levels) > 1:
            wl = [last[v]["wavelength_nm"] for v in levels]
            dates = sorted({log.get(tag(name, v, quick), {}).get("date", "?")[:10]
                            for v in levels})
            notes.append("Outer-surface wavelength per mesh level ("
                         + " / ".join(v.replace("mesh_", "") for v in levels) + "): "
                         + " / ".join(f"{w:.1f}" for w in wl) + f" nm (spread "
                         f"{max(wl) - min(wl):.1f} nm); runs of {', '.join(dates)}, made after "
                         "the fix of the colour observable (outer-band average with one "
                         "quadrature rule), which had made the wavelength change by ~20 nm "
                         "between levels, non-monotonically.")
        notes += _curved_note(last, log, name, quick)
        if notes:
            lines += [f"{name}: " + " ".join(notes), ""]
    lines += [vlib.figure_link("discretisation", "the observables per discretisation variant"),
              ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--variants", default=None)
    args = ap.parse_args(argv)
    names = ["circumferential"] if args.quick else args.cases.split(",")
    run(names, args.variants.split(",") if args.variants else None, args.quick, args.reuse)
    if vlib.is_root():
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
