"""One inflation study with a reduced model: the experiment's pressure programme up and back
down (pressure control, jumps, hysteresis), the equilibrium paths that explain it, a summary,
and the files (CSV tables, figure). Used by ``demos/membrane.py`` and the validation page.

Examples
--------
>>> from clce_fem.model.params import make_case
>>> from clce_fem.reduced.study import run
>>> study = run(make_case("longitudinal", pmax=100.0, dp=20.0), paths=False)
>>> [round(float(j["p_critical_kPa"]), 1) for j in study.summary["jumps_up"]]  # the snap
[77.2]
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from clce_fem.model.kinds import KINDS, REDUCED
from clce_fem.model.params import Case
from clce_fem.reduced.continuation import Branch, equilibrium_paths
from clce_fem.reduced.core import ReducedModel
from clce_fem.reduced.paths import Sweep, pressure_sweep
from clce_fem.reduced.thickwall import N_QUAD, ThickWallModel


def make_model(case: Case, kinematics: str = "membrane", n_quad: int = N_QUAD) -> ReducedModel:
    """The reduced model of a case.

    Parameters
    ----------
    case : Case
        The fibre, material, programme and loading.
    kinematics : {"membrane", "thickwall"}
        Which model.
    n_quad : int, default :data:`~clce_fem.reduced.thickwall.N_QUAD`
        Gauss-Legendre points through the wall (thick wall only).

    Returns
    -------
    ReducedModel
        A :class:`~clce_fem.reduced.membrane.MembraneModel` or
        :class:`~clce_fem.reduced.thickwall.ThickWallModel`.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.study import make_model
    >>> type(make_model(make_case("twisted"), "thickwall")).__name__
    'ThickWallModel'
    >>> make_model(make_case("twisted"), "3d")
    Traceback (most recent call last):
        ...
    ValueError: kinematics = '3d': allowed membrane | thickwall
    """
    if kinematics not in REDUCED:
        raise ValueError(f"kinematics = {kinematics!r}: allowed " + " | ".join(REDUCED))
    model = KINDS[kinematics].load("model")
    return model(case, n_quad=n_quad) if model is ThickWallModel else model(case)


@dataclass
class Study:
    """Result of :func:`run`.

    Parameters
    ----------
    case : Case
        What was inflated.
    kinematics : str
        ``"membrane"`` or ``"thickwall"``.
    inflation, deflation : Sweep
        The pressure programme up, and back down from the last state reached.
    branches : list of Branch
        The equilibrium paths (empty without ``paths``).
    summary : dict
        :func:`summarise`'s record.
    timings : dict
        Wall-clock seconds of ``inflation_s``, ``deflation_s``, ``paths_s``.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.study import run
    >>> study = run(make_case("longitudinal", pmax=100.0, dp=20.0), paths=False)
    >>> study.kinematics, len(study.inflation.rows), len(study.deflation.rows)
    ('membrane', 6, 6)
    """

    case: Case
    kinematics: str
    inflation: Sweep
    deflation: Sweep
    branches: list[Branch] = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)


def run(case: Case, kinematics: str = "membrane", n_quad: int = N_QUAD,
        paths: bool = True) -> Study:
    """Inflate ``0 -> pmax`` in steps ``dp``, deflate back, and trace the equilibrium paths.

    Parameters
    ----------
    case : Case
        The fibre; its loading gives ``pmax`` and ``dp`` (kPa).
    kinematics : {"membrane", "thickwall"}
        Which model.
    n_quad : int, default :data:`~clce_fem.reduced.thickwall.N_QUAD`
        Gauss-Legendre points through the wall (thick wall only).
    paths : bool, default True
        Trace the equilibrium paths up to 1.1 pmax (the slowest part).

    Returns
    -------
    Study
        The sweeps, paths, summary and timings.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.study import run
    >>> study = run(make_case("longitudinal", pmax=100.0, dp=20.0), paths=False)
    >>> round(study.summary["max_contraction"], 4), study.summary["ballooning_kPa"]
    (0.5355, None)
    """
    model = make_model(case, kinematics, n_quad)
    levels = [0.0] + case.loading.pressures()
    t0 = time.perf_counter()
    up = pressure_sweep(model, levels)
    t1 = time.perf_counter()
    p_last = up.rows[-1]["pressure_kPa"]
    back = [p for p in levels[::-1] if p < p_last - 1e-12]
    down = pressure_sweep(model, [p_last] + back, q0=up.states[-1]) if back else Sweep(
        rows=[up.rows[-1]], states=[up.states[-1]])
    t2 = time.perf_counter()
    branches = equilibrium_paths(model, 1.1 * case.loading.pmax, [up, down]) if paths else []
    t3 = time.perf_counter()
    study = Study(case, kinematics, up, down, branches,
                  timings={"inflation_s": t1 - t0, "deflation_s": t2 - t1, "paths_s": t3 - t2})
    study.summary = summarise(study)
    return study


def _state(d: dict) -> dict:
    keys = ("length_strain", "diameter_strain", "twist_deg", "thickness_ratio", "wavelength_nm")
    return {k: round(float(d[k]), 4) for k in keys}


def summarise(study: Study) -> dict:
    """The study's numbers: critical pressures, jumps, contraction, twist reversal, limit points.

    Parameters
    ----------
    study : Study
        A study (its summary is not needed).

    Returns
    -------
    dict
        ``max_contraction``, ``max_diameter_strain`` (-), ``jumps_up``/``jumps_down`` (kPa and
        the two states), the twist across the first jump (deg), ``ballooning_kPa``,
        ``limit_points_kPa`` and the ``final`` state, rounded.

    Examples
    --------
    >>> from clce_fem.reduced.study import summarise
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.study import run
    >>> study = run(make_case("longitudinal", pmax=100.0, dp=20.0), paths=False)
    >>> summary = summarise(study)
    >>> round(summary["max_diameter_strain"], 4), summary["jumps_up"][0]["to"]["length_strain"]
    (1.5945, -0.5362)
    """
    up, down = study.inflation, study.deflation
    rows = up.rows + [j.from_state for j in up.jumps]
    s: dict = {"kinematics": study.kinematics, "alignment": study.case.programme.alignment,
               "model": study.case.material.model, "hand": study.case.programme.hand}
    s["max_contraction"] = round(-min(0.0, min(r["length_strain"] for r in rows)), 4)
    s["max_diameter_strain"] = round(max(r["diameter_strain"] for r in rows), 4)
    s["jumps_up"] = [{"p_critical_kPa": round(j.p_critical, 2), "p_step_kPa": j.p_step,
                      "from": _state(j.from_state), "to": _state(j.to_state)} for j in up.jumps]
    s["jumps_down"] = [{"p_critical_kPa": round(j.p_critical, 2), "p_step_kPa": j.p_step,
                        "from": _state(j.from_state), "to": _state(j.to_state)}
                       for j in down.jumps]
    if up.jumps:
        j = up.jumps[0]
        s["thickness_change_across_jump"] = round(
            j.to_state["thickness_ratio"] / j.from_state["thickness_ratio"] - 1, 4)
        before = [r["twist_deg"] for r in up.rows if r["pressure_kPa"] <= j.p_critical]
        before.append(j.from_state["twist_deg"])
        extreme = max(before, key=abs)
        s["twist_before_jump_deg"] = round(extreme, 2)
        s["twist_after_jump_deg"] = round(j.to_state["twist_deg"], 2)
        s["twist_reversal_deg"] = round(j.to_state["twist_deg"] - extreme, 2)
    s["ballooning_kPa"] = (round(up.ballooning["p_critical"], 2)
                           if up.ballooning is not None else None)
    lps: list[tuple[str, float]] = []
    for kind, p in sorted(((lp["kind"], lp["pressure_kPa"]) for b in study.branches
                           for lp in b.limit_points), key=lambda t: t[1]):
        if not any(k == kind and abs(p - q) < 0.5 for k, q in lps):  # same fold, two paths
            lps.append((kind, round(p, 2)))
    s["limit_points_kPa"] = lps
    s["final"] = {"pressure_kPa": up.rows[-1]["pressure_kPa"], **_state(up.rows[-1])}
    return s


def summary_text(study: Study) -> str:
    """A few human-readable lines of :attr:`Study.summary`.

    Parameters
    ----------
    study : Study
        A study with its summary.

    Returns
    -------
    str
        Lines: the case, the snaps, the extremes, the twist reversal, ballooning and the limit
        points.

    Examples
    --------
    >>> from clce_fem.reduced.study import summary_text
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.study import run
    >>> study = run(make_case("longitudinal", pmax=100.0, dp=20.0), paths=False)
    >>> print(summary_text(study).splitlines()[2])
      snap back on deflation at 27.01 kPa (hysteresis)
    """
    s = study.summary
    out = [f"{s['alignment']} ({s['hand']}), {s['kinematics']}, model {s['model']}"]
    for j in s["jumps_up"]:
        out.append(f"  snap on inflation at {j['p_critical_kPa']} kPa (seen at "
                   f"{j['p_step_kPa']:g}): length {j['from']['length_strain']:+.3f} -> "
                   f"{j['to']['length_strain']:+.3f}, diameter {j['from']['diameter_strain']:+.3f}"
                   f" -> {j['to']['diameter_strain']:+.3f}, twist {j['from']['twist_deg']:+.1f}"
                   f" -> {j['to']['twist_deg']:+.1f} deg")
    for j in s["jumps_down"]:
        out.append(f"  snap back on deflation at {j['p_critical_kPa']} kPa (hysteresis)")
    if not s["jumps_up"]:
        out.append("  no snap under pressure control")
    out.append(f"  maximum contraction {100 * s['max_contraction']:.1f}%, maximum diameter "
               f"strain {100 * s['max_diameter_strain']:.1f}%")
    if "twist_reversal_deg" in s:
        out.append(f"  twist {s['twist_before_jump_deg']:+.1f} deg before the snap, "
                   f"{s['twist_after_jump_deg']:+.1f} after: reversal "
                   f"{s['twist_reversal_deg']:+.1f} deg; thickness ratio changes "
                   f"{100 * s['thickness_change_across_jump']:+.1f}% across it")
    if s["ballooning_kPa"] is not None:
        out.append(f"  BALLOONING: no equilibrium above {s['ballooning_kPa']} kPa (pressure "
                   "maximum of the path); the sweep stops there")
    if s["limit_points_kPa"]:
        lps = ", ".join(f"{k} {p:g}" for k, p in s["limit_points_kPa"])
        out.append(f"  pressure limit points on the equilibrium paths (kPa): {lps}")
    return "\n".join(out)
