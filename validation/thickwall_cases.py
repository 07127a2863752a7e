"""Item 2's long tubes (``v_thickwall.py``): the cases and their pressure levels, the
thick-wall references (:func:`reference`, :func:`first_limit`: reduced-model sweeps with the 3D
solver's imperfection, cached in ``data/v_thickwall_<case>_ref.csv`` and ``_sweep.csv``),
the cached 3D tables (:func:`load`) and their comparison with the references
(:func:`compare`, :func:`pressure_at`, :func:`worst_errors`)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from clce_fem.fem.fibre import SolverOptions
from clce_fem.fem.mesh import level_names
from validation import vlib, vrun
from validation.vlib import pointwise_case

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
    "twisted_right": ({"alignment": "twisted18", "hand": "right"}, TWISTED_LEVELS),
    "twisted_left": ({"alignment": "twisted18", "hand": "left"}, TWISTED_LEVELS),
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
#: Twists below this over the whole length (rad; 5 deg) are not compared in relative terms:
#: the untwisted alignments' imperfection-driven twist is tiny and sensitive.
TWIST_FLOOR = math.radians(5.0)


def long_case(name: str, pressures: list[float] | None = None):
    """The long-tube case ``name`` with its pressure programme (levels ``dp`` apart)."""
    kw, levels = CASES[name]
    kw = dict(kw)
    levels = pressures or levels
    return pointwise_case(kw.pop("alignment"), length=vlib.long_length(CASES[name][0]["alignment"]),
                     tip_load=False, pmax=levels[-1], dp=levels[1] - levels[0] if len(levels) > 1
                     else levels[0], **kw)


def quick_pressures(name: str) -> list[float]:
    """The pressure levels (kPa) of case ``name`` in a ``--quick`` run: its first one."""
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
        rows = vrun.reduced_sweep(long_case(name, levels), "thickwall", pressures,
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
        rows = vrun.reduced_sweep(long_case(name), "thickwall", pressures,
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
    """The cached 3D tables by (case, mesh level), those with a level beyond the start."""
    out = {}
    for name in CASES:
        for level in level_names():
            rows = vlib.read_table(f"thickwall_{name}_{level}" + ("_quick" if quick else ""))
            if rows and any(r["pressure_kPa"] > 0 for r in rows):  # not just the start
                out[(name, level)] = rows
    return out


def worst_errors(name: str, level: str, rows: list[dict], quick: bool) -> dict[str, float]:
    """Largest relative error of ``b, t, lam, tau`` over the levels of one run."""
    case = long_case(name, quick_pressures(name) if quick else None)
    c = compare(rows, reference(name, quick), case)
    return {k: max((r[f"err_{k}"] for r in c if not math.isnan(r[f"err_{k}"])),
                   default=math.nan) for k in ("b", "t", "lam", "tau")}
