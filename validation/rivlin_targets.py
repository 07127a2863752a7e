"""Items 1 and 4's rows of the targets table (``v_rivlin.targets``): the default mesh's errors
against the exact solution, the convergence rates, max |J - 1| per run and the work of the
pressure against the stored energy."""

from __future__ import annotations

from validation.rivlin_tube import (
    QUANTITIES,
    TARGET_J,
    TARGET_REL_ERR,
    VARIANTS,
    compare,
    convergence,
    exact_tube,
    exact_work_check,
    load,
    work_check,
)


def targets(quick: bool = False) -> list[dict]:
    """The targets of items 1 (the exact tube) and 4 (conservation) with the measured values."""
    tables = load(quick)
    if not tables:
        return []
    tube = exact_tube()
    out = []
    if "default" in tables:
        c = [r for r in compare(tables["default"], tube) if r["p_fraction"] <= 0.9 + 1e-9]
        worst = max(max(r[f"err_{k}"] for r in c) for k, _ in QUANTITIES)
        out.append({"item": "1", "check": "Rivlin tube, default mesh: rel. error of b, lam, t "
                    "(P <= 0.9 P_max)", "target": "< 0.5%", "measured": f"{worst:.2e}",
                    "ok": worst < TARGET_REL_ERR})
    for geometry in ("straight", "curved"):
        for (key, frac), (rate, hs, _) in convergence(tables, tube, geometry).items():
            if key in dict(QUANTITIES):
                out.append({"item": "1", "check": f"convergence rate of {dict(QUANTITIES)[key]}"
                            f" at {frac:g} P_max ({len(hs)} levels"
                            + (", curved geometry" if geometry == "curved" else "") + ")",
                            "target": "expected 2", "measured": f"{rate:.2f}",
                            "ok": rate > 1.5})
    jmax = max(max(r["max_J_error"] for r in rows) for rows in tables.values())
    out.append({"item": "4", "check": "max abs(J - 1), whole fibre, all levels and pressures",
                "target": "<= 1e-3", "measured": f"{jmax:.2e}", "ok": jmax <= TARGET_J})
    for level, rows in tables.items():
        jm = max(r["J_err_mid_max"] for r in rows)
        out.append({"item": "4", "check": f"max abs(J - 1), middle third, {level} mesh",
                    "target": "<= 1e-3", "measured": f"{jm:.2e}", "ok": jm <= TARGET_J})
    for label, degree, bulk, _ in VARIANTS:
        for level, rows in load(quick, degree, bulk).items():
            if len(rows) < 2:
                continue
            jm = max(r["J_err_mid_max"] for r in rows)
            out.append({"item": "4", "check": f"max abs(J - 1), middle third, {level} mesh, "
                        f"{label}", "target": "<= 1e-3", "measured": f"{jm:.2e}",
                        "ok": jm <= TARGET_J})
    for level, rows in tables.items():
        wc = work_check(rows)
        ex = exact_work_check([r["pressure_kPa"] for r in rows], tube)
        d = abs(wc["mismatch_pchip"] - ex["mismatch_pchip"])
        out.append({"item": "4", "check": f"work of pressure = stored energy, {level} mesh "
                    "(PCHIP; minus the exact solution's quadrature error)",
                    "target": "quadrature accuracy (< 1e-3)",
                    "measured": f"{wc['mismatch_pchip']:+.2e} (exact {ex['mismatch_pchip']:+.1e})",
                    "ok": d < 1e-3})
    return out
