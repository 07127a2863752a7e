"""The report section of :mod:`validation.v_relaxation` (one answer past the snap), from its
cached tables: the runs, the level differences, the laminates within laminates, the model kinds
beside the experiment, what they show and the section's targets.

    python -m validation.report        # the whole report, this section included
"""

from __future__ import annotations

import math

from validation import v_relaxation_3d, vlib
from validation.v_relaxation import (
    COMMAND,
    CURVE_TARGET,
    JUMP_TARGET_KPA,
    LEVELS,
    RELAXATIONS,
    SAMPLES,
    figure,
    level_differences,
    run_name,
    snap_of,
    summaries,
)


def _finest_pair(sample: str, relaxation: str) -> dict | None:
    diffs = level_differences(sample, relaxation)
    return diffs[-1] if diffs else None


def targets(quick: bool = False) -> list[dict]:
    """The section's targets: with the relaxed energy the two finest levels agree."""
    out = []
    for sample in SAMPLES:
        pair = _finest_pair(sample, "laminate")
        if pair is None:
            continue
        worst = max(pair["d_length_strain"], pair["d_diameter_strain"]) / 100
        jump = pair["d_jump_kPa"]
        ok_jump = math.isnan(jump) or jump <= JUMP_TARGET_KPA
        out.append({"item": "relax", "check": f"{sample}, relaxed: the two finest levels "
                    f"({pair['levels']}): main snap pressure, curves (strains)",
                    "target": f"<= {JUMP_TARGET_KPA:g} kPa, <= {100 * CURVE_TARGET:g}%",
                    "measured": f"{vlib.fmt(jump, '.2f')} kPa, {100 * worst:.2f}%",
                    "ok": ok_jump and worst <= CURVE_TARGET})
    return out


def report(quick: bool = False) -> str:
    """The section from the cached tables."""
    head = "## One answer past the snap: the relaxed (laminate) energy"
    rows = summaries()
    if not rows:
        return head + f"\n\nNo cached results: run `{COMMAND}`.\n"
    lines = [head, "",
             f"Command: `{COMMAND}` (cached: `--reuse`). The paper's four samples, "
             "axisymmetric with twist, whole programme (paper's geometry, material, tip load, "
             "pressure range, 10 kPa levels, snaps landed by the path in volume, Fourier "
             "stability m <= 4 at every state), on four meridian levels, with the pointwise "
             "energy (`--relaxation none`, the paper's) and the relaxed one (`--relaxation "
             "laminate`: first-order laminates where the energy is not rank-one convex; "
             "[the model](../docs/model.md), section 13). `ell. min` is the smallest q/mu of "
             "the pointwise energy over the whole programme and `non-ell.` the largest "
             "fraction of the wall where it is negative; `laminated` the largest laminated "
             "fraction; `unstable m` the Fourier wavenumbers with a negative mode at some "
             "pressure-controlled state.", "",
             vlib.md_table(["sample", "energy", "level", "status", "highest (kPa)", "jumps (kPa)",
                            "landed by",
                            "main snap: its pressure, landing length / diameter / twist",
                            "ell. min", "non-ell.", "laminated", "unstable m", "Newton its",
                            "time (s)"],
                           [_summary_cells(r) for r in rows]), ""]
    diffs = [d for s in SAMPLES for e in RELAXATIONS for d in level_differences(s, e)]
    if diffs:
        lines += ["**Convergence in the mesh.** Between successive levels: the change of the "
                  "main snap's pressure (the branch's end before the largest jump in "
                  "diameter; known to within the smallest pressure step, 0.16 kPa) and of its "
                  "landing diameter, and the largest change of the curves over the "
                  "programme's 10 kPa levels both runs reach on their pressure-controlled "
                  "branches, stable or not (length and diameter strain in percentage "
                  "points of the undeformed length and diameter, twist in degrees).", "",
                  vlib.md_table(["sample", "energy", "levels", "pressures", "main snap (kPa)",
                                 "landing diameter (%)", "length (%)", "diameter (%)",
                                 "twist (deg)"],
                                [[d["sample"], d["relaxation"], d["levels"], d["pressures"],
                                  vlib.fmt(d["d_jump_kPa"], ".2f"),
                                  vlib.fmt(d["d_landing_diameter"], ".2f"),
                                  vlib.fmt(d["d_length_strain"], ".2f"),
                                  vlib.fmt(d["d_diameter_strain"], ".2f"),
                                  vlib.fmt(d["d_twist_deg"], ".1f")] for d in diffs]), ""]
    fig = figure()
    if fig:
        lines += [fig, ""]
    second = vlib.read_table("relaxation_second") or []
    if second:
        lines += ["**Laminates within laminates.** Random homogeneous wall states over the "
                  "range the fibres visit (hoop stretch 1 to 2.4, axial 0.55 to 1.1, twist "
                  "shear -0.3 to 0.3): how many lose ellipticity, the largest energy drop of "
                  "the first-order laminate (over mu), how many of those first-order "
                  "relaxations are still not rank-one convex (min q/mu < -1e-6; the smallest "
                  "q/mu), and what the second level gains there (W1 - W2, over mu; "
                  "`second_level_rows` in the script).", "",
                  vlib.md_table(["sample", "states", "not elliptic", "drop W - W1 (max)",
                                 "first order not enough", "q1/mu min",
                                 "gain W1 - W2 max", "mean"],
                                [[r["sample"], vlib.fmt(r["states"], "g"),
                                  vlib.fmt(r["nonelliptic"], "g"),
                                  vlib.fmt(r["drop_first_max"], ".3f"),
                                  vlib.fmt(r["first_order_not_enough"], "g"),
                                  vlib.fmt(r["q1_min"], ".2g"), vlib.fmt(r["gain_max"], ".1e"),
                                  vlib.fmt(r["gain_mean"], ".1e")] for r in second]), ""]
    kinds = vlib.read_table("relaxation_kinds") or []
    if kinds:
        lines += ["**The model kinds with both energies beside the experiment** (the membrane "
                  "and thick-wall models over the whole programme; the axisymmetric runs of "
                  "this study on their finest cached level; the experiment's values from the "
                  "paper, `clce_fem.model.presets.OBSERVATIONS`; its twisted fibre is "
                  "left-handed, the model's right-handed, so the reversal is compared in "
                  "magnitude): first jump pressure, largest contraction and diameter strain, "
                  "twist reversal in the main snap. The 3D runs with the relaxed energy are "
                  "not in this table: they have their own, below.", "",
                  vlib.md_table(["sample", "model", "energy", "jump (kPa)", "contraction",
                                 "max diameter strain", "twist reversal (deg)"],
                                [[r["sample"], r["kind"], r["relaxation"] or "-",
                                  vlib.fmt(r["jump_kPa"], ".1f"),
                                  vlib.fmt(r["contraction"], ".2f"),
                                  vlib.fmt(r["diameter"], ".2f"),
                                  vlib.fmt(abs(r["reversal_deg"]) if isinstance(
                                      r["reversal_deg"], float) else r["reversal_deg"], ".0f")]
                                 for r in kinds]), ""]
    lines += three_d_lines()
    lines += findings()
    lines += vlib.target_lines(targets(quick))
    return "\n".join(lines)


def three_d_lines() -> list[str]:
    """The 3D runs of :mod:`validation.v_relaxation_3d`, if cached."""
    rows = v_relaxation_3d.summaries()
    if not rows:
        return []
    return ["**In 3D, past the snap.** The twisted fibre (the card's, right-handed) with the "
            "relaxed energy, 3D, seeded by its axisymmetric run (on the `default` meridian "
            "level for the coarse mesh, as `make demo` does; on `fine`, the command's default, "
            f"for the default mesh), through its whole programme: `{v_relaxation_3d.COMMAND}`. "
            "Over the stable states past the snap (from the first state not reached by a "
            "pressure step): the largest sideways offset of the tip (a bend) and ovality of "
            "the mid-length section (the largest minus the smallest radius about its centre "
            "over the mean); the states with a negative mode of the 3D tangent (on the path "
            "through the snap or past the ballooning peak); the wavenumbers the seeding "
            "axisymmetric run finds unstable at the pressure-controlled states inside its "
            "branches (the Fourier prediction; the last state before a snap is unstable by "
            "construction).", "",
            vlib.md_table(["3D mesh", "status", "states", "highest (kPa)", "jumps (kPa)",
                           "tip offset (mm)", "ovality", "unstable states",
                           "Fourier: unstable m", "time (s)"],
                          [[r["level"], r["status"], vlib.fmt(r["states"], "g"),
                            vlib.fmt(r["last_kPa"], ".1f"), _words(r.get("jump_kPa")),
                            vlib.fmt(r["max_tip_offset_mm"], ".4f"),
                            vlib.fmt(r["max_ovality"], ".4f"),
                            vlib.fmt(r["unstable_states"], "g"),
                            _words(r.get("seed_unstable_m")), vlib.fmt(r["wall_s"], ".0f")]
                           for r in rows]), ""]


def findings() -> list[str]:
    """What the tables say, from the tables: the main snaps on every level, the post-snap
    twist's change between the two finest levels of each energy, and the decision on the
    default energy."""
    rows = summaries()
    if not rows:
        return []
    out = ["**What it shows.**", ""]
    for sample in ("twisted18", "longitudinal"):
        for e in RELAXATIONS:
            runs = [r for r in rows if r["sample"] == sample and r["relaxation"] == e]
            snaps = []
            for r in runs:
                m = snap_of(sample, r["level"], e)
                snaps.append(f"{r['level']} {m['pressure_kPa']:.2f}" if m else
                             f"{r['level']} -")
            jumps = ", ".join(f"{r['level']} {int(r['jumps'])}" for r in runs)
            unstable = ", ".join(f"{r['level']} {_words(r.get('unstable_m'))}" for r in runs)
            diffs = level_differences(sample, e)
            last = diffs[-1] if diffs else None
            tail = (f"; between {last['levels']} the twist on the 10 kPa levels changes by up to "
                    f"{last['d_twist_deg']:.1f} deg and the strains by "
                    f"{max(last['d_length_strain'], last['d_diameter_strain']):.2f} percentage "
                    "points" if last else "")
            out.append(f"- {sample}, `{e}`: main snap (kPa) {'; '.join(snaps)}; jumps per run "
                       f"{jumps}; wavenumbers unstable at some pressure-controlled state "
                       f"{unstable}{tail}.")
    out += ["", _interpretation(rows), "", _history(), ""]
    missing = [f"{s} `{e}` {lv}" for s in SAMPLES for e in RELAXATIONS for lv in LEVELS
               if not any(r["sample"] == s and r["relaxation"] == e and r["level"] == lv
                          for r in rows)]
    if missing:
        out += ["**Not measured here:** " + ", ".join(missing) + ".", ""]
    return out


def interior_unstable(sample: str, level: str, relaxation: str) -> list[float]:
    """Pressures of the unstable pressure-controlled states that do not end a branch (the
    last state before a snap or before the ballooning peak is unstable by construction)."""
    states = vlib.read_table(run_name(sample, level, relaxation)) or []
    out = []
    for k, r in enumerate(states[:-1]):
        nxt = states[k + 1]
        if (r.get("path") == "pressure" and nxt.get("path") == "pressure"
                and any((r.get(f"negative_modes_m{m}") or 0) > 0 for m in range(5))):
            out.append(r["pressure_kPa"])
    return out


def _interpretation(rows: list[dict]) -> str:
    """What the level differences say, and the default energy they decide."""
    from clce_fem.model.presets import DEFAULT_RELAXATION

    ok = [t["ok"] for t in targets()]
    pair = {s: _finest_pair(s, "laminate") for s in ("twisted18", "longitudinal")}
    inside = {(s, e): [round(p, 1) for r in rows if r["sample"] == s and r["relaxation"] == e
                       for p in interior_unstable(s, r["level"], e)]
              for s in ("twisted18", "longitudinal") for e in RELAXATIONS}
    said = [f"{s}: main snap {vlib.fmt(p['d_jump_kPa'], '.2f')} kPa, strains "
            f"{max(p['d_length_strain'], p['d_diameter_strain']):.2f} percentage points, "
            f"twist {p['d_twist_deg']:.1f} deg ({p['levels']})"
            for s, p in pair.items() if p]

    def where(e: str) -> str:
        return "; ".join(f"{s} {len(inside[(s, e)])}" + (
            f" (at {', '.join(f'{p:g}' for p in inside[(s, e)][:6])} kPa)"
            if inside[(s, e)] and e == "laminate" else "")
            for s in ("twisted18", "longitudinal"))

    text = ("The pointwise energy goes through jumps whose number changes with the level (the "
            "jumps per run above), and has unstable pressure-controlled states inside its "
            f"branches, over its levels: {where('none')}: the mesh's microstructure. With the "
            "relaxed energy the two finest levels agree (" + "; ".join(said) + "), and inside "
            f"its branches: {where('laminate')}; its other unstable states are on the path "
            "through the snap, past the ballooning peak, or the last state before either. ")
    if ok and all(ok):
        return text + (f"The relaxed answer converges with the mesh, so the default energy "
                       f"of `make_case` and of every command is `{DEFAULT_RELAXATION}`; "
                       "`--relaxation none` is the paper's pointwise energy, which the "
                       "sections before this one keep measuring.")
    return text + (f"Not every target below is met, and the default energy is "
                   f"`{DEFAULT_RELAXATION}`.")


def _history() -> str:
    """What the relaxed answer was seen to depend on, measured with earlier versions."""
    return ("**What the relaxed answer depends on.** The local problems have several minima "
            "and are warm-started, so a relaxed run's laminates depend on the order in which "
            "they form. This section's previous version let new laminates form in every "
            "Newton iteration (commit 0696dc8): its twisted fibre snapped at 51.56, 52.28 and "
            "54.01 kPa on the `default` level and at 51.88 kPa on `fine` (those tables are in "
            "its history); with the laminated set held after three iterations and the "
            "converged state checked again (this version), one snap, at the pressures above. "
            "In 3D the old rule stalled Newton past the snap (new laminates at every "
            "iteration, 4 to 15 of 18 432 points); the new one converges there.")


def _summary_cells(r: dict) -> list[str]:
    states = vlib.read_table(run_name(r["sample"], r["level"], r["relaxation"])) or []

    def extreme(key, fn):
        vals = [s[key] for s in states if isinstance(s.get(key), float)]
        return vlib.fmt(fn(vals), ".2f") if vals else "-"

    land, main = "-", snap_of(r["sample"], r["level"], r["relaxation"])
    if main:
        land = (f"{main['pressure_kPa']:.2f} kPa: {100 * main['length_strain']:+.1f}% / "
                f"{100 * main['diameter_strain']:+.1f}% / {main['twist_deg']:+.0f} deg")
    top = max((s["pressure_kPa"] for s in states), default=r["last_kPa"])
    return [r["sample"], r["relaxation"], r["level"], r["status"], vlib.fmt(top, ".1f"),
            _words(r.get("jump_kPa")), _words(r.get("methods")), land,
            extreme("ellipticity_min", min), extreme("nonelliptic_fraction", max),
            extreme("laminate_fraction", max), _words(r.get("unstable_m")),
            vlib.fmt(r["newton_its"], "g"), vlib.fmt(r["wall_s"], ".0f")]


def _words(value) -> str:
    """A cached cell that holds a space-separated list (read back as a number when single)."""
    if value in (None, ""):
        return "-"
    return f"{value:g}" if isinstance(value, float) else str(value)
