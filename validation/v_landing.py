"""Snaps that land: the path in volume through the Gent tube's loop and through thin walls' snaps.

Three checks of :mod:`clce_fem.solvers.landing` (the default ``--snap path``):

* **The neo-Hookean Gent tube** (``r = 1``, ``alpha = 0``, ``mu`` 350 kPa, Gent ``Jm`` 20, 30,
  60, no tip load, to 250 kPa; the longitudinal geometry) on the meridian levels
  :data:`LEVELS`: how each run ends, its jumps and the method that found each landing state,
  and the landing's mid-length outer diameter against the thick-wall model's stable state at
  the same pressure (target within :data:`FAR_FIELD_TARGET`).
* **The bulge's propagation pressure** of the volume-controlled tube (``--control volume``): the
  plateau of its pressure-volume path against the Maxwell (equal-area) pressure of the
  thick-wall model's uniform curve (:func:`clce_fem.reduced.maxwell.maxwell_pressure`; target
  within :data:`MAXWELL_TARGET`).
* **Thin walls through the snap**: the longitudinal and twisted fibres with ``h/R = 1/4 ...
  1/80`` (as :mod:`validation.v_thin_walls`) to past their first snap on the ``coarse`` level:
  the pressure of the first jump (the first pressure maximum) against the membrane and
  thick-wall models' first pressure maxima (their snap or ballooning; target at
  ``h/R = 1/80``: within :data:`SNAP_TARGET` of the membrane model's).

    python -m validation.v_landing [--quick] [--reuse]

Outputs ``data/v_landing.csv`` (the Gent runs), ``data/v_landing_maxwell.csv``,
``data/v_landing_path_<Jm>.csv`` (the volume-controlled paths), ``data/v_landing_thin.csv`` and
``figures/v_landing_paths.png``. Runtime: ~20 min (``--quick``: the coarse level and the thinnest
wall only).
"""

from __future__ import annotations

import sys

from clce_fem import inflate
from validation import vlib
from validation.v_thin_walls import first_maximum
from validation.vlib import pointwise_case

GENT = dict(r=1.0, alpha=0.0, mu=350.0, energy="gent", tip_load=False, pmax=250.0)
JMS = (20.0, 30.0, 60.0)
LEVELS = ("coarse", "default", "fine")
RATIOS = (4, 10, 20, 40, 80)
ROUT = 0.85
FAR_FIELD_TARGET = 5e-3
MAXWELL_TARGET = 0.01
SNAP_TARGET = 0.03
#: The thin walls' last pressure over the thick-wall model's first jump pressure.
PAST_SNAP = 1.3
COMMAND = "python -m validation.v_landing"


def _gent_case(jm: float, **kw):
    return pointwise_case("longitudinal", jm=jm, **{**GENT, **kw})


def _first_jump(run) -> dict | None:
    snaps = [j for j in run.jumps if j.get("snap", True)]
    return snaps[0] if snaps else None


def far_branch(case, pressure: float) -> dict:
    """The thick-wall model's state at ``pressure`` on the rising branch past its loop (the
    stable state a snap lands in), from its equilibrium path, interpolated linearly."""
    from clce_fem.reduced.continuation import continuation
    from clce_fem.reduced.thickwall import ThickWallModel

    rows = continuation(ThickWallModel(case), 1.2 * pressure, volume_stop=1e3,
                        ds_max=0.01).rows
    P = [r["pressure_kPa"] for r in rows]
    peak = next(k for k in range(1, len(P)) if P[k] < P[k - 1]) - 1  # the loop's maximum
    low = min(range(peak, len(P)), key=P.__getitem__)  # and its minimum
    for a, b in zip(rows[low:-1], rows[low + 1:], strict=True):
        if a["pressure_kPa"] <= pressure <= b["pressure_kPa"]:
            t = (pressure - a["pressure_kPa"]) / (b["pressure_kPa"] - a["pressure_kPa"])
            return {k: a[k] + t * (b[k] - a[k]) for k in ("diameter_strain",
                                                          "inner_diameter_strain")}
    return {"diameter_strain": float("nan"), "inner_diameter_strain": float("nan")}


def gent_rows(quick: bool) -> list[dict]:
    """The Gent tubes on every level: the end, the jumps, the landing against the thick wall."""
    rows = []
    for jm in JMS:
        case = _gent_case(jm)
        for level in LEVELS[:1] if quick else LEVELS:
            run = inflate(case, "axisymmetric", level, progress=None)
            row = {"jm": jm, "level": level, "status": run.status[:60],
                   "last_kPa": run.rows[-1]["pressure_kPa"], "jumps": len(run.jumps),
                   "methods": " ".join(j.get("method", "") for j in run.jumps),
                   "wall_s": run.timings.get("total_s")}
            jump = _first_jump(run)
            if jump is not None:
                to, P = jump["to"], jump["to_pressure_kPa"]
                ref = far_branch(case, P)
                row.update(jump_kPa=jump["pressure_kPa"], to_kPa=P,
                           newton_its=jump.get("newton_its"),
                           valley_kPa=jump.get("valley_kPa"), dD=to["diameter_strain"],
                           dD_tw=ref["diameter_strain"],
                           err_dD=vlib.rel_err(1 + to["diameter_strain"],
                                               1 + ref["diameter_strain"]))
            rows.append(row)
            print(row, flush=True)
    return rows


def maxwell_rows(quick: bool) -> list[dict]:
    """The volume-controlled tube's plateau against the thick wall's Maxwell pressure."""
    from clce_fem.reduced.maxwell import maxwell_pressure

    rows = []
    for jm in JMS[1:2] if quick else JMS[1:]:
        case = _gent_case(jm)
        maxwell = maxwell_pressure(case)
        from clce_fem.solvers.control import StepControl

        run = inflate(case, "axisymmetric", "default", progress=None,
                      control=StepControl(control="volume"))
        path = [r for r in run.rows if r["path"] == "volume-control"]
        v_rest = run.rows[0]["volume_mm3"]
        vlib.write_table(f"landing_path_{jm:g}", [
            {"pressure_kPa": r["pressure_kPa"], "volume_ratio": r["volume_mm3"] / v_rest,
             "diameter_strain": r["diameter_strain"]} for r in run.rows])
        k_max = next(k for k in range(1, len(path))
                     if path[k]["pressure_kPa"] < path[k - 1]["pressure_kPa"]) - 1
        plateau = min(r["pressure_kPa"] for r in path[k_max:])
        v0 = run.rows[0]["volume_mm3"]
        rows.append({"jm": jm, "status": run.status[:60], "p_max_kPa":
                     path[k_max]["pressure_kPa"], "plateau_kPa": plateau,
                     "v_last": path[-1]["volume_mm3"] / v0,
                     "maxwell_kPa": maxwell["pressure_kPa"], "v1": maxwell["v1"],
                     "v3": maxwell["v3"],
                     "err": vlib.rel_err(plateau, maxwell["pressure_kPa"])})
        print(rows[-1], flush=True)
    return rows


def thin_rows(quick: bool) -> list[dict]:
    """Thin walls to past their first snap: the jump pressures of the three models."""
    rows = []
    for alignment in ("longitudinal", "twisted"):
        for ratio in RATIOS[-1:] if quick else RATIOS:
            geo = dict(rin=ROUT * (1 - 1 / ratio), rout=ROUT)
            p_tw = first_maximum(pointwise_case(alignment, **geo), "thickwall")
            p_memb = first_maximum(pointwise_case(alignment, **geo), "membrane")
            pmax = round(PAST_SNAP * p_tw, 2)
            case = pointwise_case(alignment, pmax=pmax, dp=pmax / 10, **geo)
            run = inflate(case, "axisymmetric", "coarse", progress=None)
            jump = _first_jump(run)
            row = {"alignment": alignment, "R_over_h": ratio, "status": run.status[:60],
                   "p_tw": p_tw, "p_memb": p_memb,
                   "p_axi": jump["pressure_kPa"] if jump else run.limit_kPa,
                   "method": jump.get("method", "") if jump else "",
                   "limit_kPa": run.limit_kPa}
            row["err_memb"] = vlib.rel_err(row["p_axi"], p_memb) if row["p_axi"] else None
            row["err_tw"] = vlib.rel_err(row["p_axi"], p_tw) if row["p_axi"] else None
            rows.append(row)
            print(row, flush=True)
    return rows


def compute(quick: bool = False, reuse: bool = False) -> None:
    for name, fn in (("landing", gent_rows), ("landing_maxwell", maxwell_rows),
                     ("landing_thin", thin_rows)):
        if reuse and vlib.read_table(name):
            continue
        vlib.write_table(name, fn(quick))


def figure() -> str:
    """The volume-controlled tubes' paths against the thick-wall uniform curve and its Maxwell
    pressure (``figures/v_landing_paths.png``); "" without the cached paths."""
    from clce_fem.reduced.continuation import continuation
    from clce_fem.reduced.thickwall import ThickWallModel

    maxw = {r["jm"]: r for r in vlib.read_table("landing_maxwell") or []}
    paths = {jm: vlib.read_table(f"landing_path_{jm:g}") for jm in maxw}
    paths = {jm: rows for jm, rows in paths.items() if rows}
    if not paths:
        return ""
    plt = vlib.pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for k, (jm, rows) in enumerate(sorted(paths.items())):
        colour = f"C{k}"
        ax.plot([r["volume_ratio"] for r in rows], [r["pressure_kPa"] for r in rows], ".-",
                color=colour, ms=3, lw=1, label=f"axisymmetric, volume control, Jm {jm:g}")
        branch = continuation(ThickWallModel(_gent_case(jm)), 1.05 * maxw[jm]["p_max_kPa"],
                              volume_stop=1.2 * max(r["volume_ratio"] for r in rows), ds_max=0.01)
        ax.plot([r["volume_ratio"] for r in branch.rows],
                [r["pressure_kPa"] for r in branch.rows], "x--", color=colour, lw=0.8, ms=3,
                label=f"thick wall, uniform tube, Jm {jm:g} (its traced points)")
        ax.axhline(maxw[jm]["maxwell_kPa"], color=colour, ls=":", lw=1,
                   label=f"Maxwell pressure {maxw[jm]['maxwell_kPa']:.1f} kPa")
    ax.set_xlabel("enclosed volume / unloaded volume")
    ax.set_ylabel("pressure (kPa)")
    ax.set_xscale("log")
    ax.legend(fontsize=7)
    ax.set_title("Gent tubes inflated by volume: the bulge travels at the Maxwell pressure",
                 fontsize=9)
    vlib.savefig(fig, "landing_paths")
    return vlib.figure_link("landing_paths", "The volume-controlled Gent tubes (axisymmetric, "
                            "level default): the pressure falls past its maximum as a bulge "
                            "forms and stays at the thick-wall model's Maxwell pressure while "
                            "the bulge travels (`python -m validation.v_landing`).")


def targets(quick: bool = False) -> list[dict]:
    """The section's targets, from the cached tables."""
    out = []
    gent = vlib.read_table("landing") or []
    if gent:
        ended = [r for r in gent if str(r["status"]) in ("completed", "ballooned")]
        out.append({"item": "land", "check": "the Gent tubes (Jm 20, 30, 60) end with exit 0 "
                    "on every meridian level", "target": f"{len(gent)} of {len(gent)}",
                    "measured": f"{len(ended)} of {len(gent)}",
                    "ok": len(ended) == len(gent)})
        errs = [abs(r["err_dD"]) for r in gent if r.get("err_dD") not in (None, "")]
        if errs:
            out.append({"item": "land", "check": "landing state's far field (mid-length "
                        "outer diameter) against the thick-wall model at the same pressure",
                        "target": f"< {FAR_FIELD_TARGET:g}", "measured": f"{max(errs):.1e}",
                        "ok": max(errs) < FAR_FIELD_TARGET})
    maxw = vlib.read_table("landing_maxwell") or []
    if maxw:
        worst = max(abs(r["err"]) for r in maxw)
        out.append({"item": "land", "check": "volume-controlled Gent tube: propagation "
                    "pressure against the thick-wall Maxwell pressure",
                    "target": f"< {MAXWELL_TARGET:g}", "measured": f"{worst:.1e}",
                    "ok": worst < MAXWELL_TARGET})
    thin = vlib.read_table("landing_thin") or []
    if thin:
        k = max(r["R_over_h"] for r in thin)
        errs = [abs(r["err_memb"]) for r in thin
                if r["R_over_h"] == k and r.get("err_memb") not in (None, "")]
        worst = max(errs) if errs else float("nan")
        out.append({"item": "land", "check": f"snap pressure at h/R = 1/{k:g} against the "
                    "membrane model", "target": f"< {SNAP_TARGET:g}", "measured":
                    f"{worst:.1e}", "ok": bool(errs) and worst < SNAP_TARGET})
    return out


def report(quick: bool = False) -> str:
    """The section from the cached tables."""
    head = "## Snaps that land: the path in volume"
    gent = vlib.read_table("landing")
    if not gent:
        return head + f"\n\nNo cached results: run `{COMMAND}`.\n"
    lines = [head, "",
             f"Command: `{COMMAND}` (cached: `--reuse`). Past a pressure maximum the run "
             "follows the equilibrium path in volume until the pressure is back at the "
             "maximum on a stable branch (`--snap path`, the default; the damped flow where "
             "the path cannot be followed): [the model](../docs/model.md).", "",
             "**The neo-Hookean Gent tube** (longitudinal geometry, r = 1, alpha = 0, "
             "mu = 350 kPa, no tip load, to 250 kPa) on each meridian level: how the run ends, "
             "its first snap, the method that found its landing state, and the landing's "
             "mid-length outer diameter strain against the thick-wall model's stable state at "
             "the same pressure.", "",
             vlib.md_table(["Jm", "level", "status", "last (kPa)", "jumps (method)",
                            "snap (kPa)", "Newton its", "valley (kPa)", "dD axi", "dD thick",
                            "rel. error", "time (s)"],
                           [[vlib.fmt(r["jm"], "g"), r["level"], r["status"],
                             vlib.fmt(r["last_kPa"], ".1f"),
                             f"{int(r['jumps'])} ({r.get('methods') or '-'})",
                             vlib.fmt(r.get("jump_kPa"), ".2f"), vlib.fmt(r.get("newton_its")),
                             vlib.fmt(r.get("valley_kPa"), ".2f"), vlib.fmt(r.get("dD"), ".4f"),
                             vlib.fmt(r.get("dD_tw"), ".4f"), vlib.fmt(r.get("err_dD"), ".1e"),
                             vlib.fmt(r.get("wall_s"), ".0f")] for r in gent]), ""]
    maxw = vlib.read_table("landing_maxwell") or []
    if maxw:
        lines += ["**The bulge's propagation pressure**: the volume-controlled tube (`--control "
                  "volume`, level `default`): its pressure maximum, the lowest pressure of its "
                  "path after it (the plateau along which the bulge travels), the volume "
                  "reached (over the unloaded bore's), against the thick-wall model's Maxwell "
                  "pressure and its two coexisting phases' volumes.", "",
                  vlib.md_table(["Jm", "status", "P max (kPa)", "plateau (kPa)",
                                 "volume reached", "Maxwell (kPa)", "phases v1 / v3",
                                 "rel. error"],
                                [[vlib.fmt(r["jm"], "g"), r["status"],
                                  vlib.fmt(r["p_max_kPa"], ".2f"),
                                  vlib.fmt(r["plateau_kPa"], ".2f"), vlib.fmt(r["v_last"], ".1f"),
                                  vlib.fmt(r["maxwell_kPa"], ".2f"),
                                  f"{r['v1']:.2f} / {r['v3']:.1f}", vlib.fmt(r["err"], ".1e")]
                                 for r in maxw]), "", figure(), ""]
    thin = vlib.read_table("landing_thin") or []
    if thin:
        lines += ["**Thin walls through the snap** (paper material, tip load, Rout = "
                  f"{ROUT:g} mm, level `coarse`, to {PAST_SNAP:g} times the thick-wall model's "
                  "first pressure maximum): the first pressure maximum of each model (where "
                  "the fibre snaps, or balloons), how the axisymmetric run passed it (`path`, "
                  "`flow`; none where it ballooned), and the relative differences.", "",
                  vlib.md_table(["fibre", "h/R", "status", "axi (kPa)", "landed by",
                                 "membrane (kPa)", "thick wall (kPa)", "vs membrane",
                                 "vs thick wall"],
                                [[r["alignment"], f"1/{r['R_over_h']:g}", r["status"],
                                  vlib.fmt(r["p_axi"], ".3f"), r.get("method") or "-",
                                  vlib.fmt(r["p_memb"], ".3f"), vlib.fmt(r["p_tw"], ".3f"),
                                  vlib.fmt(r.get("err_memb"), ".1e"),
                                  vlib.fmt(r.get("err_tw"), ".1e")] for r in thin]), ""]
    lines += vlib.target_lines(targets(quick))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = vlib.cli(__doc__.splitlines()[0], argv)
    compute(args.quick, args.reuse)
    print(report(args.quick))
    return 0


if __name__ == "__main__":
    sys.exit(main())
