"""Item 2's rows of the targets table (``v_thickwall.targets``): the far-field errors per
run, the range up to the thick-wall model's first jump, the check at a limit point by the
pressure at equal outer radius, and the pressure at equal twist density."""

from __future__ import annotations

import math

from clce_fem.fem.mesh import CURVED_SUFFIX
from validation.thickwall_cases import (
    CASES,
    NEAR_LIMIT_KPA,
    TARGET_REL_ERR,
    compare,
    first_limit,
    load,
    long_case,
    pressure_at,
    pressure_at_diameter,
    reference,
    worst_errors,
)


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
        if level != "default" or CASES[name][0]["alignment"].startswith("twisted"):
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
