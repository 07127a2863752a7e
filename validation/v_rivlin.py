"""Issue 5, items 1 and 4: the 3D solver against Rivlin's exact solution, and conservation.

A long closed neo-Hookean tube (``r = 1``, ``alpha = 0``; the longitudinal sample's cross-section
``Rin = 0.5``, ``Rout = 0.85`` mm and length 18 mm, ``L0/Rout = 21``; ``mu = 350`` kPa; no tip
load) is inflated in 3D up to 95% of the pressure maximum (limit point) of the exact solution
:mod:`clce_fem.rivlin`, on the mesh levels coarse, default, fine and one finer level, each
also with curved (quadratic) geometry (``coarse-p2``, ...: ``--levels`` selects). At every
pressure the mid-length outer radius ``b``, the far-field axial stretch ``lam`` (two
cross-sections, :class:`vlib.FarField`) and the wall thickness ``b - a`` are compared with the
exact values; the error at fixed pressure against the through-wall element size ``h = wall /
n_wall`` gives the convergence rate (``n_circ`` and the axial size are refined with it). Near
the limit point the state is ill-conditioned in ``P`` (``da/dP -> inf``), so the table also has
the *pressure residual* ``P_exact(a_3D, lam_3D)/P - 1``, which stays well-conditioned.

Conservation (item 4): ``max |J - 1|`` at the quadrature points (everywhere, and in the middle
third of the tube), and the work of the pressure ``int P dV`` along the path against the stored
energy ``int W dX`` (fibre + plug) of the final state.

    python validation/v_rivlin.py [--quick] [--reuse] [--levels coarse,default,fine,finer]
    python validation/v_rivlin.py --levels coarse-p2,default-p2,fine-p2

Outputs: ``figures/v_rivlin_<level>.csv`` (one row per pressure), ``figures/v_rivlin.png``,
``figures/v_rivlin_convergence.png``. Runtime (2-core machine, shared): coarse ~1 min, default
~15 min, fine (4 pressures) ~25 min, finer (0.5 P_max only) ~30 min.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace

import vlib

from clce_fem.geometry import CURVED_SUFFIX, LEVELS, MeshSizes
from clce_fem.numerics import DEGREES, PENALTY_BULK_RATIO
from clce_fem.params import make_case
from clce_fem.rivlin import Tube

#: The tube (mm, kPa): the longitudinal sample's cross-section and length.
ALIGNMENT = "longitudinal"
MU = 350.0
#: Pressures as fractions of the limit-point pressure: the levels' spacing and the last one.
DP_FRACTION = {"coarse": 0.05, "default": 0.1, "fine": 0.25, "finer": 0.5}
PMAX_FRACTION = {"coarse": 0.95, "default": 0.95, "fine": 0.95, "finer": 0.5}
#: The levels run by default, straight-sided; ``<level>-p2`` (curved, quadratic geometry:
#: :data:`clce_fem.geometry.CURVED_SUFFIX`) takes its level's pressures.
LEVEL_NAMES = ("coarse", "default", "fine", "finer")
#: One level beyond fine: 1.5x the fine resolution through the wall and around.
FINER = MeshSizes(n_wall=6, n_circ=48, axial_size=0.35, end_axial_size=0.175)
#: The fractions of the limit pressure at which the convergence rate is fitted.
RATE_FRACTIONS = (0.5,)
QUANTITIES = (("b", "outer radius b"), ("lam", "axial stretch"), ("t", "wall thickness"))
TARGET_REL_ERR = 5e-3  # default mesh (issue 5)
TARGET_J = vlib.TARGET_J


def base_level(level: str) -> str:
    """``coarse`` for ``coarse`` and ``coarse-p2``."""
    return level.removesuffix(CURVED_SUFFIX)


def series(level: str) -> str:
    """The geometry of a level: ``straight`` (affine tetrahedra) or ``curved`` (quadratic)."""
    return "curved" if level.endswith(CURVED_SUFFIX) else "straight"


def sizes_of(level: str) -> MeshSizes:
    base = FINER if base_level(level) == "finer" else LEVELS[base_level(level)]
    return replace(base, order=2) if series(level) == "curved" else base


def tube_case(pmax: float, dp: float):
    """The neo-Hookean closed tube as a :class:`clce_fem.params.Case` (ns = 2: with ``r = 1``
    the directors carry no energy)."""
    return make_case(ALIGNMENT, r=1.0, alpha=0.0, mu=MU, ns=2, tip_load=False, pmax=pmax, dp=dp)


def exact_tube() -> Tube:
    g = tube_case(1.0, 1.0).geometry
    return Tube(g.rin, g.rout, MU)


def compare(rows: list[dict], tube: Tube) -> list[dict]:
    """Per pressure: 3D and exact ``b, lam, t`` and their relative errors, the pressure
    residual and the J errors."""
    g = tube_case(1.0, 1.0).geometry
    _, p_lim = tube.limit_point()
    out = []
    for r in rows:
        P = r["pressure_kPa"]
        if P <= 0:
            continue
        ex = tube.state(P)
        b = g.rout * (1 + r["diameter_strain"])
        a = g.rin * (1 + r["inner_diameter_strain"])
        lam = r["lam_ff"]
        got = {"b": b, "lam": lam, "t": b - a}
        ref = {"b": ex["b"], "lam": ex["lam"], "t": ex["thickness"]}
        row = {"pressure_kPa": P, "p_fraction": P / p_lim}
        for k in got:
            row[f"{k}_3d"], row[f"{k}_exact"] = got[k], ref[k]
            row[f"err_{k}"] = vlib.rel_err(got[k], ref[k])
        row["err_length_strain"] = vlib.rel_err(lam - 1, ex["lam"] - 1)
        row["err_diameter_strain"] = vlib.rel_err(b / g.rout - 1, ex["diameter_strain"])
        row["pressure_residual"] = tube.pressure(a, lam) / P - 1
        row["J_err_max"] = r["max_J_error"]
        row["J_err_mid_max"] = r["J_err_mid_max"]
        row["J_err_mid_rms"] = r["J_err_mid_rms"]
        out.append(row)
    return out


def work_check(rows: list[dict]) -> dict[str, float]:
    """``int P dV`` (trapezoid and PCHIP) against the stored energy at the last level (uJ)."""
    P = [r["pressure_kPa"] for r in rows]
    V = [r["volume_mm3"] for r in rows]
    trap, cubic = vlib.work_integral(P, V)
    E = rows[-1]["stored_energy_uJ"]
    return {"work_trapezoid_uJ": trap, "work_pchip_uJ": cubic, "stored_energy_uJ": E,
            "mismatch_trapezoid": trap / E - 1, "mismatch_pchip": cubic / E - 1}


def exact_work_check(pressures: list[float], tube: Tube) -> dict[str, float]:
    """The same quadrature of ``int P dV`` applied to the exact solution at the same pressure
    samples (per unit length): the quadrature error to expect."""
    P = [0.0] + [p for p in pressures if p > 0]
    st = [tube.state(p) for p in P]
    trap, cubic = vlib.work_integral(P, [s["volume_per_length"] for s in st])
    E = st[-1]["energy_per_length"]
    return {"mismatch_trapezoid": trap / E - 1, "mismatch_pchip": cubic / E - 1}


def table_name(level: str, quick: bool = False, degree: int = 2, bulk: float = 0.0) -> str:
    """``rivlin_<level>`` with :func:`vlib.variant_name`'s suffixes."""
    return vlib.variant_name(f"rivlin_{level}", quick, degree, bulk)


def run(levels: list[str], quick: bool, reuse: bool, degree: int = 2, bulk: float = 0.0
        ) -> None:
    """Run (or with ``reuse`` load) each level; ``degree``: the displacement's (P3-P2 for 3);
    ``bulk``: the volumetric penalty ``kappa / mu`` (``SolverOptions.bulk_ratio``)."""
    from clce_fem.solver import SolverOptions

    tube = exact_tube()
    _, p_lim = tube.limit_point()
    for level in levels:
        dpf, pmf = ((0.25, 0.5) if quick else (DP_FRACTION[base_level(level)],
                                                PMAX_FRACTION[base_level(level)]))
        case = tube_case(pmf * p_lim, dpf * p_lim)
        sizes = sizes_of(level)
        h = case.geometry.wall / sizes.n_wall
        vlib.run_3d(table_name(level, quick, degree, bulk), case, sizes,
                    SolverOptions(degree=degree, bulk_ratio=bulk), reuse=reuse,
                    extra={"h_mm": h, "level": level, "degree": degree, "bulk_ratio": bulk})


def load(quick: bool = False, degree: int = 2, bulk: float = 0.0) -> dict[str, list[dict]]:
    """Cached 3D tables by level (those present) of the displacement ``degree`` and the
    penalty ``bulk``."""
    out = {}
    for level in (*LEVEL_NAMES, *(name + CURVED_SUFFIX for name in LEVEL_NAMES)):
        rows = vlib.read_table(table_name(level, quick, degree, bulk))
        if rows:
            out[level] = rows
    return out


def figures(tables: dict[str, list[dict]], tube: Tube) -> dict:
    """Draw the pressure curve and the convergence plot; returns the fitted rates."""
    plt = vlib.pyplot()
    g = tube_case(1.0, 1.0).geometry
    a_lim, p_lim = tube.limit_point()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    a = [g.rin + (a_lim - g.rin) * k / 200 for k in range(1, 201)]
    axes[0].plot([x / g.rin for x in a], [tube.path_pressure(x) for x in a], "k-",
                 label="exact (Rivlin)")
    axes[0].plot(a_lim / g.rin, p_lim, "kx", ms=9, label="limit point")
    for k, (level, rows) in enumerate(tables.items()):
        c = compare(rows, tube)
        axes[0].plot([1 + r["inner_diameter_strain"] for r in rows],
                     [r["pressure_kPa"] for r in rows], "o", ms=4, mfc="none", color=f"C{k}",
                     label=f"3D {level}")
        for j, (key, _lab) in enumerate(QUANTITIES[:2]):
            axes[1 + j].semilogy([r["p_fraction"] for r in c], [r[f"err_{key}"] for r in c],
                                 "o-", ms=3, color=f"C{k}", label=level)
    axes[0].set_xlabel("a / Rin (inner radius ratio)")
    axes[0].set_ylabel("pressure (kPa)")
    axes[0].legend(fontsize=8)
    for j, (_, lab) in enumerate(QUANTITIES[:2]):
        axes[1 + j].axhline(TARGET_REL_ERR, color="k", ls=":", lw=1, label="target 0.5%")
        axes[1 + j].set_xlabel("P / P_limit")
        axes[1 + j].set_ylabel(f"relative error of {lab}")
        axes[1 + j].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("3D neo-Hookean closed tube vs Rivlin's exact solution (mid-length, far field)",
                 fontsize=10)
    fig.tight_layout()
    vlib.savefig(fig, "rivlin")

    by_geometry = {geometry: convergence(tables, tube, geometry)
                   for geometry in ("straight", "curved")}
    rates = by_geometry["straight"]
    fig, ax = plt.subplots(figsize=(10, 5))
    labels = dict((*QUANTITIES, ("pressure_residual", "pressure resid."),
                   ("J_err_mid_max", "max abs(J-1), mid-third")))
    for geometry, style in (("straight", "-"), ("curved", "--")):
        for j, ((key, frac), (rate, hs, es)) in enumerate(by_geometry[geometry].items()):
            ax.loglog(hs, es, "os^dv"[j % 5] + style, color=f"C{j}",
                      mfc="none" if geometry == "curved" else None,
                      label=f"{labels[key]} at {frac:g} P_lim, {geometry}: rate {rate:.2f}")
    if rates:
        h0 = max(rates[next(iter(rates))][1])
        e0 = max(max(v[2]) for v in rates.values())
        hh = [h0, h0 / 2]
        ax.loglog(hh, [e0 * (x / h0) ** 2 for x in hh], "k:", label="slope 2")
    ax.set_xlabel("h = wall / n_wall (mm)")
    ax.set_ylabel("relative error")
    ax.grid(alpha=0.3, which="both")
    if rates:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    ax.set_title("mesh convergence vs Rivlin (neo-Hookean tube); solid: straight-sided, "
                 "dashed: curved", fontsize=9)
    fig.tight_layout()
    vlib.savefig(fig, "rivlin_convergence")
    return by_geometry


def convergence(tables: dict[str, list[dict]], tube: Tube, geometry: str = "straight") -> dict:
    """``(quantity, P fraction) -> (rate, h list, error list)`` over the levels present of the
    series ``geometry`` (:func:`series`)."""
    rates: dict = {}
    tables = {k: v for k, v in tables.items() if series(k) == geometry}
    for frac in RATE_FRACTIONS:
        for key in (*[k for k, _ in QUANTITIES], "pressure_residual", "J_err_mid_max"):
            hs, es = [], []
            for rows in tables.values():
                for r, c in zip([r for r in rows if r["pressure_kPa"] > 0], compare(rows, tube),
                                strict=True):
                    if abs(c["p_fraction"] - frac) < 1e-6:
                        hs.append(r["h_mm"])
                        es.append(abs(c[f"err_{key}"] if key in dict(QUANTITIES) else c[key]))
            if len(hs) >= 2:
                rates[(key, frac)] = (vlib.fit_rate(hs, es), hs, es)
    return rates


def targets(quick: bool = False) -> list[dict]:
    """The issue's targets of items 1 and 4 with the measured values."""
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


#: Solver variants run beside the defaults: (label, degree, kappa/mu, command flags).
VARIANTS = (("P3-P2", 3, 0.0, "--degree 3"),
            (f"penalty kappa = {PENALTY_BULK_RATIO:g} mu", 2, PENALTY_BULK_RATIO,
             f"--bulk-ratio {PENALTY_BULK_RATIO:g}"))


def _variant_note(label: str, degree: int, bulk: float, flags: str, summary: dict,
                  tables: dict, tube: Tube, quick: bool) -> list[str]:
    """One solver variant's runs against the default runs of the same level."""
    parts = []
    for level, rows in load(quick, degree, bulk).items():
        c = compare(rows, tube)
        if not c:  # (a run in progress: its reference state only)
            continue
        low = [r for r in c if r["p_fraction"] <= 0.9 + 1e-9]
        worst = max(r[f"err_{k}"] for r in low for k, _ in QUANTITIES) if low else math.nan
        info = vlib.run_log().get(table_name(level, quick, degree, bulk), {})
        base = tables.get(level)
        p2 = max(summary[level].values()) if level in summary else math.nan
        j2 = max(r["J_err_mid_max"] for r in base) if base else math.nan
        a2 = max(r["max_J_error"] for r in base) if base else math.nan
        j3 = max(r["J_err_mid_max"] for r in c)
        a3 = max(r["J_err_max"] for r in c)
        its = (f", Newton {log_its(level, quick)} -> {info.get('newton_its', '?')}"
               if base else "")
        parts.append(f"{level} ({info.get('dofs', '?')} dofs): worst error of b, lam, t "
                     f"{p2:.2e} -> {worst:.2e}; max |J - 1| middle third {j2:.2e} -> {j3:.2e}, "
                     f"whole fibre {a2:.2e} -> {a3:.2e}{its}")
    if not parts:
        return []
    return [f"**{label}** (`python validation/v_rivlin.py --levels LEVEL {flags}`), the default "
            "P2-P1 without penalty -> the variant, same mesh and pressures: "
            + "; ".join(parts) + "."]


def log_its(level: str, quick: bool) -> str:
    """Newton iterations of the default run of ``level`` (from the run log)."""
    return str(vlib.run_log().get(table_name(level, quick), {}).get("newton_its", "?"))


def report(quick: bool = False) -> str:
    """Markdown section from the cached tables (draws the figures)."""
    tables = load(quick)
    if not tables:
        return "## 1. Rivlin's exact solution\n\nNo cached results: run `validation/v_rivlin.py`.\n"
    tube = exact_tube()
    a_lim, p_lim = tube.limit_point()
    by_geometry = figures(tables, tube)
    rates, curved = by_geometry["straight"], by_geometry["curved"]
    log = vlib.run_log()
    lines = ["## 1. Rivlin's exact solution (neo-Hookean closed tube) and conservation", "",
             "Command: `python validation/v_rivlin.py` (cached: `--reuse`). Tube: Rin 0.5, "
             "Rout 0.85, L0 18 mm (L0/Rout = 21), mu = 350 kPa, r = 1, alpha = 0, no tip "
             "load. Exact solution `clce_fem.rivlin` (closed-form equilibrium integrals, "
             f"independent of `thickwall`): limit point P_max = {p_lim:.3f} kPa at "
             f"a/Rin = {a_lim / 0.5:.4f}. `thickwall.equilibrium` with r = 1, alpha = 0 agrees "
             "with it to ~1e-10 (tests/test_validation.py). 3D values: mid-length outer/inner "
             "radii of the mesh nodes (Probe), axial stretch from the axial displacement of "
             "the sections at Z = L0/2 -+ L0/6.", ""]
    head = ["level", "cells", "dofs", "h (mm)", "levels", "max err b (P<=0.9Pl)",
            "max err lam", "max err t", "err b / lam / t at last P", "P residual max",
            "err strains dD/D0, dL/L0 at 0.5Pl", "max abs(J-1) all / mid-third", "Newton its",
            "time (s)"]
    body = []
    summary = {}
    for level, rows in tables.items():
        c = compare(rows, tube)
        low = [r for r in c if r["p_fraction"] <= 0.9 + 1e-9]
        last = c[-1]
        half = [r for r in c if abs(r["p_fraction"] - 0.5) < 1e-6]
        info = log.get(f"rivlin_{level}" + ("_quick" if quick else ""), {})
        mx = {k: max(r[f"err_{k}"] for r in low) if low else math.nan for k, _ in QUANTITIES}
        summary[level] = mx
        body.append([level, info.get("cells", "-"), info.get("dofs", "-"),
                     vlib.fmt(rows[-1]["h_mm"], ".4f"), len(c),
                     vlib.fmt(mx["b"], ".2e"), vlib.fmt(mx["lam"], ".2e"),
                     vlib.fmt(mx["t"], ".2e"),
                     f"{vlib.fmt(last['err_b'], '.1e')} / {vlib.fmt(last['err_lam'], '.1e')} / "
                     f"{vlib.fmt(last['err_t'], '.1e')} (P = {last['p_fraction']:.2f} Pl)",
                     vlib.fmt(max(abs(r["pressure_residual"]) for r in c), ".2e"),
                     (f"{vlib.fmt(half[0]['err_diameter_strain'], '.2e')}, "
                      f"{vlib.fmt(half[0]['err_length_strain'], '.2e')}") if half else "-",
                     f"{vlib.fmt(max(r['J_err_max'] for r in c), '.2e')} / "
                     f"{vlib.fmt(max(r['J_err_mid_max'] for r in c), '.2e')}",
                     info.get("newton_its", "-"), info.get("run_s", "-")])
    lines += [vlib.md_table(head, body), ""]
    if "default" in summary:
        worst = max(summary["default"].values())
        lines.append(f"**Target** relative error < 0.5% on the default mesh (b, lam, t, P <= "
                     f"0.9 P_max): worst {worst:.2e}: {vlib.verdict(worst < TARGET_REL_ERR)}.")
    rate_txt = ", ".join(f"{k} {v[0]:.2f}" for (k, _), v in rates.items())
    if rates:
        lines.append(f"Fitted convergence rates at 0.5 P_max (log-log least squares over the "
                     f"levels present): {rate_txt}. Expected: 2 (P2 displacements on a "
                     "polygonal, straight-sided boundary: the geometric error of the "
                     "inscribed polygon, O(h^2), dominates). Both radii come out too small "
                     "(b and a by -0.21% and -0.37% on the coarse mesh at 0.5 P_max, each "
                     "falling like h^2), so their errors largely cancel in t = b - a, whose "
                     "smaller remainder falls more slowly.")
    if curved:
        worst = {lv: max(v.values()) for lv, v in summary.items()}
        pairs = [f"{lv}: {worst[lv]:.2e} -> {worst[lv + CURVED_SUFFIX]:.2e}"
                 for lv in LEVEL_NAMES if lv in worst and lv + CURVED_SUFFIX in worst]
        lines.append("**Curved geometry** (levels `<level>-p2`: the same meshes with quadratic "
                     "tetrahedra whose edge midpoints lie on the cylinders, "
                     "`MeshSizes(order=2)`, `--mesh default-p2`): rates "
                     + ", ".join(f"{k} {v[0]:.2f}" for (k, _), v in curved.items())
                     + "; worst error of b, lam, t (P <= 0.9 P_max), straight -> curved: "
                     + "; ".join(pairs) + ". With the polygon's area defect gone, the errors "
                     "left are those of the P2 displacement field itself.")
    for variant in VARIANTS:
        lines += _variant_note(*variant, summary, tables, tube, quick)
    twist = {level: max(rows, key=lambda r: r["pressure_kPa"]) for level, rows in tables.items()}
    if twist:
        lines.append("Spurious twist (the exact tube has none): the tip turns by " + ", ".join(
            f"{abs(r['twist_deg']):.3g} deg ({level}, {r['pressure_kPa']:.0f} kPa)"
            for level, r in twist.items()) + ". The extruded tetrahedral mesh is not mirror "
            "symmetric (gmsh cuts each extruded prism into three tetrahedra, choosing the face "
            "diagonals by node order), so inflation couples to torsion at the level of the "
            "discretisation error; it falls with the mesh size. An anisotropic fibre can "
            "amplify it.")
    lines += ["", vlib.figure_link("rivlin", "3D vs exact: pressure against inner radius, "
                                   "relative errors of b and lam against P/P_max"), "",
              vlib.figure_link("rivlin_convergence", "relative error at 0.5 P_max against "
                               "the through-wall element size h (log-log) with fitted rates"),
              ""]
    # --- conservation
    lines += ["### Conservation (item 4)", "",
              "Work of the pressure `int P dV` (trapezoid and monotone cubic of P(V), over the "
              "recorded levels; V = the solver's enclosed-volume functional) against the stored "
              "energy `int W dX` (fibre + plug, the solver's quadrature rule, relative to the "
              "reference state) at the last level. The same two quadratures applied to the "
              "exact solution at the same pressures give the quadrature error to expect.", ""]
    body = []
    for level, rows in tables.items():
        wc = work_check(rows)
        ex = exact_work_check([r["pressure_kPa"] for r in rows], tube)
        body.append([level] + [vlib.fmt(wc[k], ".5g") for k in
                               ("stored_energy_uJ", "work_trapezoid_uJ", "work_pchip_uJ")]
                    + [vlib.fmt(d[k], ".2e") for d in (wc, ex)
                       for k in ("mismatch_trapezoid", "mismatch_pchip")])
    lines += [vlib.md_table(["level", "stored energy (uJ)", "work trapezoid", "work PCHIP",
                             "mismatch trap.", "mismatch PCHIP", "exact: trap. quadrature err",
                             "exact: PCHIP quadrature err"], body), ""]
    body = []
    for level, rows in tables.items():
        for r in rows:
            frac = r["pressure_kPa"] / p_lim
            if any(abs(frac - f) < 1e-6 for f in (0.5, 0.95)) or (
                    level == "finer" and r["pressure_kPa"] > 0):
                body.append([level, vlib.fmt(rows[-1]["h_mm"], ".4f"), f"{frac:.2f}",
                             vlib.fmt(r["max_J_error"], ".2e"), vlib.fmt(r["J_err_mid_max"], ".2e"),
                             vlib.fmt(r["J_err_mid_rms"], ".2e")])
    lines += ["Volume error |J - 1| at the quadrature points (degree 2) per mesh level:", "",
              vlib.md_table(["level", "h (mm)", "P / P_max", "max, whole fibre",
                             "max, middle third", "RMS, middle third"], body), ""]
    jmax = max(max(r["max_J_error"] for r in rows) for rows in tables.values())
    jmid = {lv: max(r["J_err_mid_max"] for r in rows) for lv, rows in tables.items()}
    lines += [f"**Incompressibility target** max |J - 1| <= {TARGET_J:g}: measured max over "
              f"the fibre up to {jmax:.2e} ({vlib.verdict(jmax <= TARGET_J)}); the maximum sits "
              "at the re-entrant corners (clamp edge, bond to the stiff plug). In the middle "
              "third: " + ", ".join(f"{lv} {v:.2e}" for lv, v in jmid.items()) + ". The "
              "constraint is weak (P1 multiplier): J - 1 is L2-orthogonal to P1 per element "
              "patch, not zero pointwise; its size at the quadrature points falls with h. The "
              "volumetric penalty (above) reduces it; its price: section 4b.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--levels", default="coarse,default,fine,finer")
    ap.add_argument("--degree", type=int, default=2, choices=DEGREES,
                    help="displacement degree: 2 (P2-P1, the package's) or 3 (P3-P2)")
    ap.add_argument("--bulk-ratio", type=float, default=0.0,
                    help="volumetric penalty kappa/mu on top of the multiplier (default 0)")
    args = ap.parse_args(argv)
    levels = ["coarse"] if args.quick else args.levels.split(",")
    run(levels, args.quick, args.reuse, args.degree, args.bulk_ratio)
    if vlib.is_root():
        print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
