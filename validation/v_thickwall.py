"""Issue 5, item 2: the 3D solver against the thick-wall semi-inverse model for the LCE.

Each alignment (and both hands of the twisted fibre) as a **long tube** (``L0/Rout >= 20``: the
paper's length or ``20 Rout`` rounded up, :func:`vlib.long_length`), paper material (model 1,
``Ns = 8``), no tip load, inflated in 3D along the thick-wall model's pressure range up to its
first snap (polydomain: to 100 kPa, below its pressure maximum at 120 kPa; longitudinal: to 49,
snap at 49.0-49.2 without the tip load, the 3D pressure-controlled branch ends near 40 and the
arc length (``--snap arc-length``) goes on from there; circumferential: to 60,
pressure maximum at 69.6-69.8; twisted: to 52.8 kPa, the last thick-wall level before its
snap at 52.8-53.0; thick-wall values with the 3D solver's imperfection, 0.2 kPa steps,
:func:`first_limit`). Near such a limit point the pressure that reaches the 3D run's diameter
(:func:`pressure_at_diameter`) is compared as well.
At every level the mid- length outer radius ``b``, wall thickness ``t``, the far-field axial
stretch ``lam`` and twist density ``tau`` (two cross-sections, :class:`vlib.FarField`) are
compared with :func:`vlib.reduced_sweep` of :class:`clce_fem.thickwall.ThickWallModel` at the
same pressures. Target: relative error < 1% on the default mesh (for ``tau``: of the twist
density itself).

    python validation/v_thickwall.py [--quick] [--reuse] [--levels coarse,default]
                                     [--cases polydomain,longitudinal,...] [--pmax 40]
                                     [--snap arc-length] [--line-search cp]

``--levels`` takes any mesh level, curved ones too (``default-p2``); ``--pmax`` runs each
case's levels up to that pressure only (e.g. the fine mesh below the longitudinal tube's
twist onset).

Outputs ``figures/v_thickwall_<case>_<level>.csv`` and ``figures/v_thickwall.png``. Runtime on
the coarse mesh 1-5 min per case (twisted slowest); default ~5x.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

import numpy as np
import vlib

from clce_fem.geometry import CURVED_SUFFIX, level_names
from clce_fem.params import ParameterError, make_case
from clce_fem.presets import DEFAULT_LINE_SEARCH, LINE_SEARCHES, SNAP_METHODS
from clce_fem.solver import SolverOptions

#: The twisted tubes' levels (kPa): 10 kPa apart, then the last thick-wall level before its
#: first snap (52.8-53.0 kPa, :func:`first_limit`), the end of the range item 2 asks for.
TWISTED_LEVELS = [10.0, 20.0, 30.0, 40.0, 50.0, 52.8]
#: The longitudinal tube's: to 40 kPa, then its last thick-wall level before the snap at
#: 49.0-49.2 kPa (reached past the end of the pressure-controlled branch near 40 kPa by the
#: arc length: ``--snap arc-length``).
LONGITUDINAL_LEVELS = [10.0, 20.0, 30.0, 40.0, 49.0]
#: case name -> (make_case arguments, pressure levels kPa)
CASES: dict[str, tuple[dict, list[float]]] = {
    "polydomain": ({"alignment": "polydomain"}, [20.0, 40.0, 60.0, 80.0, 100.0]),
    "longitudinal": ({"alignment": "longitudinal"}, LONGITUDINAL_LEVELS),
    "circumferential": ({"alignment": "circumferential"},
                        [10.0, 20.0, 30.0, 40.0, 50.0, 60.0]),
    "twisted_right": ({"alignment": "twisted", "hand": "right"}, TWISTED_LEVELS),
    "twisted_left": ({"alignment": "twisted", "hand": "left"}, TWISTED_LEVELS),
}
#: Mesh levels run by default per case (default mesh where affordable).
DEFAULT_LEVELS: dict[str, tuple[str, ...]] = {
    "polydomain": ("coarse", "default"), "longitudinal": ("coarse", "default"),
    "circumferential": ("coarse", "default"), "twisted_right": ("coarse",),
    "twisted_left": ("coarse",)}
TARGET_REL_ERR = 1e-2
#: Item 2 at the thick-wall limit point (kPa): below ``limit - NEAR_LIMIT_KPA`` the 3D values
#: are compared at equal pressure; from there to the limit, where b(P) is steep, by the pressure
#: at equal outer radius. (At small strains it is the other way round: the pressure at equal b
#: is the relative error of a small strain, while b itself agrees to 1e-4.)
NEAR_LIMIT_KPA = 1.0
#: Where the runs with the default `basic` line search stopped, for the tubes whose tables were
#: then made with another one (``--line-search``): (case, mesh level) -> what happened.
BASIC_STOPPED: dict[tuple[str, str], str] = {
    ("twisted_left", "default"): "38.0 kPa (run of 2026-12-16; near 38 kPa every cut pressure "
                                 "step failed after 1-2 Newton iterations with an inverted "
                                 "element)",
    ("twisted_right", "default-p2"): "42.0 kPa (run of 2026-12-17; from 30 kPa on most of its "
                                     "steps failed after 2-6 Newton iterations with an "
                                     "inverted element, the last cut to 0.75 kPa after 15)"}
#: Twists below this over the whole length (rad; 5 deg) are not compared in relative terms:
#: the untwisted alignments' imperfection-driven twist is tiny and sensitive.
TWIST_FLOOR = math.radians(5.0)


def long_case(name: str, pressures: list[float] | None = None):
    """The long-tube case ``name`` with its pressure programme (levels ``dp`` apart)."""
    kw, levels = CASES[name]
    kw = dict(kw)
    levels = pressures or levels
    return make_case(kw.pop("alignment"), length=vlib.long_length(CASES[name][0]["alignment"]),
                     tip_load=False, pmax=levels[-1], dp=levels[1] - levels[0] if len(levels) > 1
                     else levels[0], **kw)


def quick_pressures(name: str) -> list[float]:
    return [CASES[name][1][0]]


def pressure_at(name: str, quantity: str = "diameter") -> Callable[[float], float]:
    """``P(x)`` (kPa) of the thick-wall branch of case ``name`` up to its first jump or
    pressure maximum (the 0.2 kPa sweep of :func:`first_limit`, linear interpolation; NaN
    beyond its end), ``x`` the outer diameter strain (``quantity`` "diameter") or the magnitude
    of the far-field twist density (rad/mm; "twist"), up to where it stops increasing. Near a
    limit point ``dD(P)`` is steep and a comparison at equal pressure ill-conditioned, while
    the pressure that reaches a given diameter is not; likewise for a twist that grows fast at
    the onset of a soft twist mode."""
    first_limit(name)  # makes sure the sweep is cached
    rows = [r for r in vlib.read_table(f"thickwall_{name}_sweep") if r["pressure_kPa"] > 0]
    end = next((i for i, r in enumerate(rows) if r.get("jumped_before")), len(rows))
    length = long_case(name).geometry.length
    x = [r["diameter_strain"] if quantity == "diameter"
         else abs(math.radians(r["twist_deg"])) / length for r in rows[:end]]
    D = np.array([0.0, *x])
    P = np.array([0.0] + [r["pressure_kPa"] for r in rows[:end]])
    end = int(np.argmax(np.diff(D) <= 0)) + 1 if np.any(np.diff(D) <= 0) else len(D)
    return lambda d: float(np.interp(d, D[:end], P[:end], right=math.nan))


def pressure_at_diameter(name: str) -> Callable[[float], float]:
    """:func:`pressure_at` of the outer diameter strain."""
    return pressure_at(name, "diameter")


def compare(rows: list[dict], ref: list[dict], case, p_of_d=None, p_of_tau=None
            ) -> list[dict]:
    """Relative errors of ``b, t, lam`` and of ``tau`` per common pressure; with ``p_of_d``
    (:func:`pressure_at_diameter`) also ``err_P_at_D``, the relative error of the pressure that
    reaches the 3D run's diameter, and with ``p_of_tau`` (:func:`pressure_at` "twist")
    ``err_P_at_tau``, that of the pressure that reaches its twist (where tau is compared)."""
    g = case.geometry
    by_p = {round(r["pressure_kPa"], 6): r for r in ref}
    out = []
    for r in rows:
        P = r["pressure_kPa"]
        e = by_p.get(round(P, 6))
        if P <= 0 or e is None:
            continue
        tau_ref = -math.radians(e["twist_deg"]) / g.length
        row = {"pressure_kPa": P,
               "err_b": (abs(r["diameter_strain"] - e["diameter_strain"])
                         / (1 + e["diameter_strain"])),
               "err_t": vlib.rel_err(r["thickness_ratio"], e["thickness_ratio"]),
               "err_lam": abs(r["lam_ff"] - 1 - e["length_strain"]) / (1 + e["length_strain"]),
               "err_tau": (vlib.rel_err(r["tau_ff"], tau_ref)
                           if abs(tau_ref) * g.length > TWIST_FLOOR else math.nan),
               "tau_3d": r["tau_ff"], "tau_tw": tau_ref,
               "dD_3d": r["diameter_strain"], "dD_tw": e["diameter_strain"],
               "dL_3d": r["lam_ff"] - 1, "dL_tw": e["length_strain"],
               "J_err_max": r["max_J_error"], "J_err_mid_max": r["J_err_mid_max"],
               "err_P_at_D": (vlib.rel_err(P, p_of_d(r["diameter_strain"])) if p_of_d
                              else math.nan)}
        row["err_P_at_tau"] = (vlib.rel_err(P, p_of_tau(abs(r["tau_ff"])))
                               if p_of_tau and not math.isnan(row["err_tau"]) else math.nan)
        out.append(row)
    return out


def run(cases: list[str], levels: list[str] | None, quick: bool, reuse: bool,
        line_search: str | None = None, snap: str | None = None,
        pmax: float | None = None) -> None:
    """The 3D runs; ``line_search``: the SNES line search instead of the default (recorded in
    each row's ``line_search`` column); ``snap``: how the end of a pressure-controlled branch is
    passed (:func:`vlib.run_3d`; None: the run stops there); ``pmax`` (kPa): only the case's
    levels up to it."""
    opts = SolverOptions(**({} if line_search is None else {"line_search": line_search}))
    for name in cases:
        pressures = quick_pressures(name) if quick else CASES[name][1]
        if pmax is not None:
            pressures = [p for p in pressures if p <= pmax]
            if not pressures:
                raise ParameterError(f"pmax = {pmax:g} kPa is out of range for {name}: allowed "
                                     f">= its first level, {CASES[name][1][0]:g} kPa")
        case = long_case(name, pressures)
        for level in (["coarse"] if quick else levels or DEFAULT_LEVELS[name]):
            vlib.run_3d(f"thickwall_{name}_{level}" + ("_quick" if quick else ""), case, level,
                        opts, reuse=reuse, snap=snap, stability=snap is not None,
                        extra={"level": level, "line_search": opts.line_search})


def reference(name: str, quick: bool = False) -> list[dict]:
    """The thick-wall sweep of case ``name`` (cached in ``v_thickwall_<name>_ref.csv``)."""
    tag = f"thickwall_{name}_ref" + ("_quick" if quick else "")
    rows = vlib.read_table(tag)
    levels = quick_pressures(name) if quick else CASES[name][1]
    # also every pressure a 3D run of this case stopped at (e.g. the end of its branch)
    want = {round(p, 6) for p in levels}
    for level in ("coarse", "default", "fine"):
        for r in vlib.read_table(f"thickwall_{name}_{level}" + ("_quick" if quick else "")) or []:
            if r["pressure_kPa"] > 0:
                want.add(round(r["pressure_kPa"], 6))
    if rows is None or not want <= {round(r["pressure_kPa"], 6) for r in rows}:
        pressures = sorted(want)
        rows = vlib.reduced_sweep(long_case(name, levels), "thickwall", pressures,
                                  imperfection=SolverOptions().imperfection)
        vlib.write_table(tag, rows)
    return rows


def first_limit(name: str) -> tuple[str, float, float] | None:
    """Where the thick-wall pressure-controlled branch of case ``name`` ends, from a sweep in
    0.2 kPa steps to 1.5x its last 3D level (cached in ``v_thickwall_<name>_sweep.csv``):
    ``("jump", last level before the first snap, first level after it)`` or ``("maximum",
    last level reached, next level)`` at a pressure maximum, ``None`` if neither is reached."""
    tag = f"thickwall_{name}_sweep"
    step = 0.2
    rows = vlib.read_table(tag)
    if rows is None:
        top = 1.5 * CASES[name][1][-1]
        pressures = [round(step * k, 6) for k in range(1, int(round(top / step)) + 1)]
        rows = vlib.reduced_sweep(long_case(name), "thickwall", pressures,
                                  imperfection=SolverOptions().imperfection)
        vlib.write_table(tag, rows)
    for a, b in zip(rows[:-1], rows[1:], strict=True):
        if b.get("jumped_before"):
            return "jump", a["pressure_kPa"], b["pressure_kPa"]
    last = rows[-1]["pressure_kPa"]
    if last < 1.5 * CASES[name][1][-1] - 1e-6:
        return "maximum", last, round(last + step, 6)
    return None


def load(quick: bool = False) -> dict[tuple[str, str], list[dict]]:
    out = {}
    for name in CASES:
        for level in level_names():
            rows = vlib.read_table(f"thickwall_{name}_{level}" + ("_quick" if quick else ""))
            if rows and any(r["pressure_kPa"] > 0 for r in rows):  # not just the start
                out[(name, level)] = rows
    return out


PANELS = (("diameter_strain", "diameter_strain", "outer diameter strain (mid-length)"),
          ("lam_ff", "length_strain", "far-field axial strain lam - 1"),
          ("twist_ff_deg", "twist_deg", "far-field twist x L0 (deg)"),
          ("thickness_ratio", "thickness_ratio", "thickness ratio (mid-length)"))


def figure(tables, quick: bool) -> None:
    plt = vlib.pyplot()
    names = sorted({n for n, _ in tables}, key=list(CASES).index)
    if not names:
        return
    fig, axes = plt.subplots(len(names), 4, figsize=(15, 3.0 * len(names)), squeeze=False)
    for i, name in enumerate(names):
        ref = reference(name, quick)
        P = [r["pressure_kPa"] for r in ref]
        for j, (k3, kt, lab) in enumerate(PANELS):
            ax = axes[i, j]
            ax.plot(P, [r[kt] for r in ref], "k-", lw=1.2, label="thick wall")
            for m, level in enumerate(level_names()):
                rows = tables.get((name, level))
                if not rows:
                    continue
                v = [r[k3] - (1 if k3 == "lam_ff" else 0) for r in rows]
                ax.plot([r["pressure_kPa"] for r in rows], v, "osd^v<"[m], ms=5, mfc="none",
                        color=f"C{m}", label=f"3D {level}")
            ax.set_title(f"{name}: {lab}", fontsize=8)
            ax.grid(alpha=0.3)
            if i == len(names) - 1:
                ax.set_xlabel("pressure (kPa)")
        axes[i, 0].legend(fontsize=7)
    fig.suptitle("long tubes (L0/Rout >= 20): 3D far field vs thick-wall model", fontsize=10)
    fig.tight_layout()
    vlib.savefig(fig, "thickwall")


def worst_errors(name: str, level: str, rows: list[dict], quick: bool) -> dict[str, float]:
    """Largest relative error of ``b, t, lam, tau`` over the levels of one run."""
    case = long_case(name, quick_pressures(name) if quick else None)
    c = compare(rows, reference(name, quick), case)
    return {k: max((r[f"err_{k}"] for r in c if not math.isnan(r[f"err_{k}"])),
                   default=math.nan) for k in ("b", "t", "lam", "tau")}


def targets(quick: bool = False) -> list[dict]:
    """Item 2: < 1% on the default mesh (coarse rows for information)."""
    out = []
    tables = load(quick)
    for (name, level), rows in tables.items():
        mx = worst_errors(name, level, rows, quick)
        vals = [v for v in mx.values() if not math.isnan(v)]
        if not vals:  # nothing beyond the reference state (a run stopped at once)
            continue
        worst = max(vals)
        pmax = max(r["pressure_kPa"] for r in rows)
        shape = max(mx[k] for k in ("b", "t", "lam"))
        tau = "" if math.isnan(mx["tau"]) else f"; tau {mx['tau']:.2e}"
        out.append({"item": "2", "check": f"thick wall vs 3D far field, {name}, {level} mesh, "
                    f"up to {pmax:g} kPa", "target": "< 1% (default mesh)",
                    "measured": f"worst of b, t, lam {shape:.2e}{tau}",
                    "ok": worst < TARGET_REL_ERR if level != "coarse" else None})
    if quick:
        return out
    for name in CASES:  # the target's range: up to the thick-wall model's first jump
        lim = first_limit(name)
        pmax = max((max(r["pressure_kPa"] for r in rows) for (n, level), rows
                    in tables.items() if n == name and level == "default"), default=None)
        if lim is None or lim[0] != "jump":
            continue
        out.append({"item": "2", "check": f"range of the default-mesh comparison, {name}: up "
                    f"to the thick-wall first jump ({lim[1]:g}-{lim[2]:g} kPa)",
                    "target": f"3D to {lim[1]:g} kPa",
                    "measured": ("not run on the default mesh" if pmax is None
                                 else f"{pmax:g} kPa"),
                    "ok": pmax is not None and pmax >= lim[1] - 1e-6})
        for level in ("default", "default" + CURVED_SUFFIX):  # reached the limit: at equal b
            rows = tables.get((name, level))
            if rows and max(r["pressure_kPa"] for r in rows) >= lim[1] - 1e-6:
                out += _limit_rows(name, level, rows, lim)
    for (name, level), rows in tables.items():  # an imperfection-driven twist
        if level != "default" or CASES[name][0]["alignment"] == "twisted":
            continue
        c = [r for r in compare(rows, reference(name), long_case(name), None,
                                pressure_at(name, "twist")) if not math.isnan(r["err_P_at_tau"])]
        if c:
            w = max(c, key=lambda r: r["err_P_at_tau"])
            out.append({"item": "2", "check": f"thick wall vs 3D, {name}, default mesh: the "
                        "pressure at equal twist density, where the twist is compared "
                        f"({c[0]['pressure_kPa']:g}-{c[-1]['pressure_kPa']:g} kPa)",
                        "target": "< 1%", "measured": f"{w['err_P_at_tau']:.2e} (at "
                        f"{w['pressure_kPa']:g} kPa; tau at equal pressure there: "
                        f"{w['err_tau']:.2e})", "ok": w["err_P_at_tau"] < TARGET_REL_ERR})
    return out


def _limit_rows(name: str, level: str, rows: list[dict], lim: tuple) -> list[dict]:
    """Item 2 for a run that reached the thick-wall limit point ``lim`` (:func:`first_limit`):
    at equal pressure up to ``NEAR_LIMIT_KPA`` below it, by the pressure at equal outer radius
    from there on."""
    c = compare(rows, reference(name), long_case(name), pressure_at_diameter(name))
    below = [r for r in c if r["pressure_kPa"] < lim[1] - NEAR_LIMIT_KPA]
    near = [r for r in c if r["pressure_kPa"] >= lim[1] - NEAR_LIMIT_KPA]
    shape = max(max(r[f"err_{k}"] for k in ("b", "t", "lam", "tau")) for r in below)
    eq = max(r["err_P_at_D"] for r in near)
    whole = max(c, key=lambda r: r["err_P_at_D"])
    pmax = max(r["pressure_kPa"] for r in c)
    return [{"item": "2", "check": f"thick wall vs 3D, {name}, {level} mesh, at equal "
             f"pressure up to {max(r['pressure_kPa'] for r in below):g} kPa (more than "
             f"{NEAR_LIMIT_KPA:g} kPa below the limit point)", "target": "< 1%",
             "measured": f"worst of b, t, lam, tau {shape:.2e}", "ok": shape < TARGET_REL_ERR},
            {"item": "2", "check": f"thick wall vs 3D, {name}, {level} mesh: the pressure at "
             f"equal outer radius from {lim[1] - NEAR_LIMIT_KPA:g} to {pmax:g} kPa (where the "
             "check at equal pressure stops)", "target": "< 1%",
             "measured": f"{eq:.2e} (whole range: {whole['err_P_at_D']:.2e}, at "
             f"{whole['pressure_kPa']:g} kPa)", "ok": eq < TARGET_REL_ERR}]


def report(quick: bool = False) -> str:
    import thickwall_notes as notes  # (it imports this module)

    tables = load(quick)
    head = "## 2. Thick-wall LCE model against 3D (long tubes)\n\n"
    if not tables:
        return head + "No cached results: run `validation/v_thickwall.py`.\n"
    figure(tables, quick)
    log = vlib.run_log()
    lines = [head.strip(), "",
             "Command: `python validation/v_thickwall.py` (cached: `--reuse`). Paper "
             "material (model 1, r = 5.5, alpha = 0.05, Ns = 8), long tubes (L0: polydomain "
             "22, longitudinal 18, circumferential 30, twisted 17 mm; L0/Rout >= 20), no tip "
             "load, helix angles biased by the 3D solver's imperfection (1e-3 rad) in both "
             "models (the twist of the untwisted alignments is imperfection-driven). Errors "
             "relative to the thick-wall values of b (outer radius), t (wall thickness), lam "
             "(far-field axial stretch) and tau (far-field twist density; only where "
             "|tau| L0 > 5 deg).", ""]
    body = []
    other_ls: list[tuple[str, str, str]] = []
    worst_default = 0.0
    for (name, level), rows in tables.items():
        case = long_case(name, quick_pressures(name) if quick else None)
        c = compare(rows, reference(name, quick), case,
                    None if quick else pressure_at_diameter(name))
        info = log.get(f"thickwall_{name}_{level}" + ("_quick" if quick else ""), {})
        mx = worst_errors(name, level, rows, quick)
        if level == "default":
            worst_default = max([worst_default, *[v for v in mx.values() if not math.isnan(v)]])
        pmax = max((r["pressure_kPa"] for r in rows), default=0)
        ls = rows[-1].get("line_search") or DEFAULT_LINE_SEARCH
        if ls != DEFAULT_LINE_SEARCH:
            other_ls.append((name, level, ls))
        body.append([name, level + ("" if ls == DEFAULT_LINE_SEARCH else f" (line search {ls})"),
                     f"{pmax:g}", info.get("status", "interrupted (no run log)")[:40],
                     *[vlib.fmt(mx[k], ".2e") for k in ("b", "t", "lam", "tau")],
                     vlib.fmt(max((r["J_err_max"] for r in c), default=math.nan), ".2e"),
                     vlib.fmt(max((r["J_err_mid_max"] for r in c), default=math.nan), ".2e"),
                     vlib.fmt(max((r["err_P_at_D"] for r in c), default=math.nan), ".2e"),
                     info.get("newton_its", "-"), info.get("run_s", "-")])
    lines += [vlib.md_table(["case", "mesh", "P reached (kPa)", "status", "max err b",
                             "max err t", "max err lam", "max err tau", "max abs(J-1)",
                             "mid-third abs(J-1)", "max err P at equal b", "Newton its",
                             "time (s)"], body), ""]
    lines.append("*err P at equal b*: the relative difference between the 3D pressure and the "
                 "thick-wall pressure that gives the same mid-length outer radius (its branch, "
                 "0.2 kPa steps, interpolated). Near a limit point b(P) is steep, so a small "
                 "difference in the limit pressure shows as a large error of b at equal P, "
                 "while the pressure at equal b stays well-conditioned. At small pressures it "
                 "is the other way round (the pressure at equal b is then the relative error "
                 "of a small strain), so the targets use it only from "
                 f"{NEAR_LIMIT_KPA:g} kPa below the limit point on; the column gives its "
                 "maximum over the whole range.")
    lines.append("")
    for name, level, ls in other_ls:
        why = BASIC_STOPPED.get((name, level))
        lines.append(f"{name} on the {level} mesh ran with the `{ls}` line search "
                     f"(`--line-search {ls}`)"
                     + (f": with the default `basic` it stopped at {why}." if why else "."))
    if other_ls:
        lines.append("")
    on_default = [name for name, level in tables if level == "default"]
    missing = [name for name in CASES if name not in on_default]
    if on_default:
        lines.append(f"**Target** < 1% on the default mesh ({', '.join(on_default)}): worst "
                     f"{worst_default:.2e}: {vlib.verdict(worst_default < TARGET_REL_ERR)}.")
    cut = [f"{n} ({lv} mesh, last complete level "
           f"{max(r['pressure_kPa'] for r in rows):g} kPa)" for (n, lv), rows in tables.items()
           if f"thickwall_{n}_{lv}" + ("_quick" if quick else "") not in log]
    if cut:
        lines.append("Interrupted before its last level (no run-log entry; stopped on "
                     "2026-12-16 when the machine was needed for other work): "
                     + ", ".join(cut) + "; its rows are the levels it completed.")
    if missing:
        lines.append(f"Not run on the default mesh (compute budget of this issue; coarse "
                     f"only): {', '.join(missing)}. Coarse-mesh errors above are upper "
                     "bounds of the default ones if the mesh convergence of section 1 holds.")
        if "twisted_right" in missing and ("longitudinal", "default") in tables:
            info = log.get("thickwall_longitudinal_default", {})
            lines.append("On 2026-12-16 twisted_right was not started on the default mesh: at "
                         f"the longitudinal default run's rate ({info.get('newton_its', '?')} "
                         f"Newton iterations in {info.get('run_s', '?')} s) its coarse run's "
                         f"{log.get('thickwall_twisted_right_coarse', {}).get('newton_its', '?')}"
                         " iterations would not have finished before the machine was needed "
                         "for other work.")
    lines += notes.twist(tables, quick) + notes.geometry(tables, quick)
    if not quick:
        reach, short = [], []
        for name in CASES:
            lim = first_limit(name)
            got = max((max(r["pressure_kPa"] for r in rows) for (n, lv), rows in tables.items()
                       if n == name and lv == "default"), default=None)
            if lim is not None and lim[0] == "jump" and (got is None or got < lim[1] - 1e-6):
                short.append(name)
            where = ("not run on the default mesh" if got is None
                     else f"default mesh to {got:g} kPa")
            what = ("no jump or maximum below 1.5x the last level" if lim is None else
                    f"first {'snap' if lim[0] == 'jump' else 'pressure maximum'} between "
                    f"{lim[1]:g} and {lim[2]:g} kPa")
            reach.append(f"{name}: {where}; thick wall {what}")
        lines += ["", "**Range.** The target asks for the whole pressure range up to the first "
                  "jump. Thick-wall branch (3D solver's imperfection, 0.2 kPa steps) against "
                  "the 3D range: " + "; ".join(reach) + ". At a pressure maximum the "
                  "pressure-controlled 3D branch must stop short of it. "
                  + (f"Not covered up to the thick-wall snap (MISSED in the targets table): "
                     f"{', '.join(short)}"
                     + ("; the longitudinal tube's 3D pressure-controlled branch ends near 40 "
                        "kPa (its twist instability, 'Findings'); on the coarse mesh the arc "
                        "length (`--snap arc-length`, every state checked stable) follows the "
                        "path from there to 49 kPa, on which the tube twists fast at slowly "
                        "rising pressure, as the thick-wall tube does; the default mesh has not "
                        "been run that way yet" if "longitudinal" in short
                        else "") + "." if short else "")]
    lines += notes.stability(tables)
    lines += ["", vlib.figure_link("thickwall", "3D far field (markers) against the thick-wall "
                                   "model (lines), long tubes"), "",
              "End effects at the paper's real lengths (clamp, plug, tip load): section 7, "
              "figure `v_end_effects.png`.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--levels", default=None, help="comma list (default: per case)")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--line-search", default=None, choices=LINE_SEARCHES,
                    help="SNES line search of the 3D runs (default: the package's)")
    ap.add_argument("--snap", default=None, choices=SNAP_METHODS,
                    help="pass the end of a pressure-controlled branch this way, with the "
                         "stability of every state checked (default: the run stops there)")
    ap.add_argument("--pmax", type=float, default=None,
                    help="run each case's levels up to this pressure only (kPa)")
    args = ap.parse_args(argv)
    cases = ["circumferential"] if args.quick else args.cases.split(",")
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        ap.error(f"--cases {','.join(unknown)}: unknown; allowed {', '.join(CASES)}")
    low = [c for c in cases if args.pmax is not None and args.pmax < CASES[c][1][0]]
    if low:
        ap.error(f"--pmax {args.pmax:g} is out of range: allowed >= the first level of "
                 + ", ".join(f"{c} ({CASES[c][1][0]:g} kPa)" for c in low))
    run(cases, args.levels.split(",") if args.levels else None, args.quick, args.reuse,
        args.line_search, args.snap, args.pmax)
    if vlib.is_root():
        for name in cases:
            reference(name, args.quick)
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
