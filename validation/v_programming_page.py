"""The Markdown page ``validation/programming.md`` and the 3D figure, from the rows computed by
``validation/v_programming.py`` (nothing is computed here). Units: mm, kPa, deg, rad, nm.
"""

from __future__ import annotations

import math
import platform
from datetime import UTC, datetime

from clce_fem.model import presets
from clce_fem.pictures.curve_set import Curve, plot_curve_set
from validation import vlib

F = vlib.fmt


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x + 0.0:+.0f}%"


def _pos(x: float) -> str:
    """A fraction as a percentage without a sign (``-0`` shown as 0)."""
    return f"{abs(100 * x):.0f}%"


def _snap(r: dict, name: str) -> str:
    p = r[f"{name}_p_jump_kPa"]
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "none"
    return f"{p:.1f} kPa ({_pct(r[f'{name}_length_after_jump'])} after)"


def _balloon(r: dict, name: str) -> str:
    p = r[f"{name}_ballooning_kPa"]
    return f"{p:.1f}" if p is not None else f"none to {r[f'{name}_p_last_kPa']:g}"


def experiment(target: str, twist_density: float | None = None) -> str:
    """The paper's observations of ``target`` in words (presets.OBSERVATIONS)."""
    o = presets.OBSERVATIONS[target]
    low = min(presets.BIAS_ANGLE_MEASURED)  # the paper's second twist density (deg/mm)
    if target == "twisted" and twist_density is not None and math.isclose(twist_density, low):
        o = presets.OBSERVATIONS["twisted9"]
        return (f"{low:g} deg/mm: {o['twist_before_jump_deg']:g} deg before the snap, reverses by "
                f"{o['twist_reversal_deg']:g} deg, contraction ~{_pos(o['max_contraction'])}")
    if target == "longitudinal":
        return (f"snap at ~{o['p_jump_kPa']:g} kPa, {_pct(-o['contraction_after_jump'])} length,"
                f" {_pct(o['diameter_strain_after_jump'])} diameter after it")
    if target == "twisted":
        return (f"snap at ~{o['p_jump_kPa']:g} kPa, contraction up to "
                f"{100 * o['max_contraction']:.0f}%, twist reverses by "
                f"{o['twist_reversal_deg']:g} deg ({presets.TWIST_DENSITY_DEG_PER_MM:g} deg/mm)")
    return (f"smooth to {o['p_final_kPa']:g} kPa: {_pct(o['length_strain_final'])} length, "
            f"{_pct(o['diameter_strain_final'])} diameter")


def _order_measured(r: dict) -> str:
    return F(r["paper_order_parameter"], ".2f")


def statistics_table(table: list[dict]) -> str:
    head = ["variant", "mean angle (deg): programmed [inner, outer] / paper",
            "delta (rad): programmed / assumed", "S: programmed / prescribed / measured",
            "initial wavelength (nm): predicted / measured",
            "released Rin, Rout, L (mm) / Table 1 Rin, Rout"]
    body = [[f"`{r['variant']}`",
             f"{F(r['bias_deg'], '.2f')} [{F(r['bias_inner_deg'], '.2f')}, "
             f"{F(r['bias_outer_deg'], '.2f')}] / {F(r['paper_theta0_deg'], '.2f')}",
             f"{F(r['delta_equivalent_rad'], '.3f')} / {F(r['paper_delta_rad'], '.2f')}",
             f"{F(r['order_parameter'], '.3f')} / {F(r['prescribed_order_parameter'], '.3f')}"
             f" / {_order_measured(r)}",
             f"{F(r['wavelength_nm'], '.0f')} / {F(r['paper_wavelength0_nm'], '.0f')}",
             f"{F(r['rin'], '.3f')}, {F(r['rout'], '.3f')}, {F(r['released_length'], '.1f')} / "
             f"{F(r['paper_rin'], '.2f')}, {F(r['paper_rout'], '.2f')}"] for r in table]
    return vlib.md_table(head, body)


def inflation_table(table: list[dict]) -> str:
    head = ["variant", "programmed: snap / ballooning (kPa) / max contraction / max dD/D0",
            "prescribed: snap / ballooning (kPa) / max contraction / max dD/D0", "experiment"]
    body = []
    for r in table:
        cells = [f"`{r['variant']}`"]
        for name in ("programmed", "prescribed"):
            cells.append(f"{_snap(r, name)} / {_balloon(r, name)} / "
                         f"{_pos(r[f'{name}_max_contraction'])} / "
                         f"{_pos(r[f'{name}_max_diameter_strain'])}")
        cells.append(experiment(r["target"], r["twist_density"]))
        body.append(cells)
    return vlib.md_table(head, body)


def ns_table(rows: list[dict]) -> str:
    head = ["variant", "Ns", "mean angle (deg)", "outer angle (deg)", "delta (rad)", "S",
            "wavelength (nm)", "programmed snap", "programmed ballooning (kPa)"]
    body = [[f"`{r['variant']}`", int(r["ns"]), F(r["bias_deg"], ".2f"),
             F(r["bias_outer_deg"], ".2f"), F(r["delta_equivalent_rad"], ".3f"),
             F(r["order_parameter"], ".3f"), F(r["wavelength_nm"], ".0f"),
             _snap(r, "programmed"), _balloon(r, "programmed")] for r in rows]
    return vlib.md_table(head, body)


def parts_table(rows: list[dict]) -> str:
    head = ["variant", "fibre", "snap (kPa)", "length after snap", "ballooning (kPa)",
            "max contraction", "max dD/D0"]
    body = [[f"`{r['variant']}`", r["fibre"], F(r["p_jump_kPa"], ".1f"),
             _pct(r["length_after_jump"]),
             F(r["ballooning_kPa"], ".1f") if r["ballooning_kPa"] is not None
             else f"none to {r['p_last_kPa']:g}",
             _pos(r["max_contraction"]), _pos(r["max_diameter_strain"])]
            for r in rows]
    return vlib.md_table(head, body)


def plot_3d(fem: tuple[list[dict], list[dict], dict]) -> None:
    """``figures/programming_3d.png``: the 3D rows against the thick-wall programmed rows."""
    rows3d, tw, _info = fem
    pmax = max(r["pressure_kPa"] for r in rows3d)
    tw = [r for r in tw if r["pressure_kPa"] <= pmax + 1e-9]
    plot_curve_set(vlib.FIG / "programming_3d.png",
                   [Curve("programmed, thick wall", tw),
                    Curve("programmed, 3D (coarse mesh)", rows3d, {"color": "k", "marker": "d"})],
                   title="stretch protocol: the programmed longitudinal fibre in 3D and in the "
                         "thick-wall model", pmax=pmax)


def three_d_section(fem: tuple[list[dict], list[dict], dict] | None) -> str:
    cmd = "python -m validation.v_programming --3d"
    if fem is None:
        return f"## 3D inflation of the programmed fibre\n\nNot run: `{cmd}` makes it.\n"
    rows3d, tw, info = fem
    by_p = {round(r["pressure_kPa"], 6): r for r in tw}
    body = []
    for r in rows3d:
        t = by_p.get(round(r["pressure_kPa"], 6))
        if t is None:
            continue
        stable = {1.0: "yes", 0.0: "no"}.get(r.get("stable"), "not checked")
        body.append([F(r["pressure_kPa"], "g"), F(r["length_strain"], ".5f"),
                     F(t["length_strain"], ".5f"), F(r["diameter_strain"], ".5f"),
                     F(t["diameter_strain"], ".5f"), F(r["twist_deg"], ".2f"),
                     F(t["twist_deg"], ".2f"), F(r["wavelength_nm"], ".1f"),
                     F(t["wavelength_nm"], ".1f"), stable])
    last = rows3d[-1]
    t = by_p.get(round(last["pressure_kPa"], 6))
    diff = ""
    if t is not None and t["diameter_strain"] != 0:
        diff = (f" At {last['pressure_kPa']:g} kPa the 3D mid-length diameter strain is "
                f"{100 * (last['diameter_strain'] / t['diameter_strain'] - 1):+.1f}% off the "
                f"thick-wall value and the wavelength "
                f"{last['wavelength_nm'] - t['wavelength_nm']:+.1f} nm; the tip rotation grows "
                f"to {last['twist_deg']:+.2f} deg in 3D ({t['twist_deg']:+.2f} in the thick-wall "
                "model; not investigated: the start of the soft twist mode, or the mesh's lack "
                "of symmetry). The length strains differ by the clamp, the cap and the end "
                "zones, which the thick-wall model does not have.")
    return "\n".join([
        "## 3D inflation of the programmed fibre", "",
        f"The released stretch-programmed fibre on the coarse mesh "
        f"({info['mesh'].get('cells')} cells, {info['mesh'].get('dofs')} unknowns, "
        f"{info['mpi_ranks']} rank), `FibreProblem(case, fibre, networks=prog.networks_3d)`, "
        f"with clamp, cap and the 0.6 g tip load: status {info['status']}, "
        f"{info['timings'].get('total_s', math.nan):.0f} s (shared machine). Command: "
        f"`python {info['command']}` (imported by `{cmd}` or `--3d-from RUN`). "
        "`length_strain` is the tip's (clamp and cap included), `diameter_strain` and the "
        "wavelength are those of the outer surface near mid-length, where the thick-wall model "
        "(an infinitely long tube) applies." + diff, "",
        vlib.md_table(["P (kPa)", "length 3D", "length thick wall", "dD/D0 3D (mid)",
                       "dD/D0 thick wall", "twist 3D (deg)", "twist thick wall (deg)",
                       "wavelength 3D (nm)", "thick wall (nm)", "3D stable"], body), "",
        "![3D against thick wall](figures/programming_3d.png)", ""])


def _r(table: list[dict], key: str) -> dict:
    return next(r for r in table if r["variant"] == key)


def disagreements(table: list[dict], ns_rows: list[dict], parts: list[dict]) -> str:
    """Plain statements of where the simulated programme departs from the paper."""
    st, tw, tw9, inf = (_r(table, k) for k in ("stretch", "stretch-twist", "stretch-twist-9",
                                                "inflate"))
    rel = _r(table, f"stretch-relaxed{presets.STRESS_RELAXED_MEASURED:g}")
    ns_hi = max(r["ns"] for r in ns_rows)
    st64 = next(r for r in ns_rows if r["variant"] == "stretch" and r["ns"] == ns_hi)
    tw64 = next(r for r in ns_rows if r["variant"] == "stretch-twist" and r["ns"] == ns_hi)
    tau = math.radians(tw["twist_density"])
    kin_in = math.degrees(math.atan(tw["rin_programmed"] * tau))
    kin_out = math.degrees(math.atan(tw["rout_programmed"] * tau))
    p_st = [p for p in parts if p["variant"] == "stretch"]
    p_in = [p for p in parts if p["variant"] == "inflate"]
    return "\n".join([
        "## Where the simulated programme disagrees with the paper", "",
        f"- **Wobble.** Stretching the polydomain fibre to {presets.PROGRAMMING_STRETCH:g}x "
        f"leaves the helix samples spread by delta_eq = {st['delta_equivalent_rad']:.3f} rad "
        f"(Ns = 8; {st64['delta_equivalent_rad']:.3f} at Ns = {ns_hi}) about the axis, against "
        f"the assumed {st['paper_delta_rad']:g} (theory section; the main text's 0.05 is "
        f"further off). Stretch-twist: {tw['delta_equivalent_rad']:.3f} against "
        f"{tw['paper_delta_rad']:g}. The inflate protocol keeps the wobble of the longitudinal "
        f"fibre it starts from (delta_eq = {inf['delta_equivalent_rad']:.3f} against the "
        f"assumed {inf['paper_delta_rad']:g}).",
        f"- **Order parameter.** The samples' order parameter is {st['order_parameter']:.2f} "
        f"(stretch), {tw['order_parameter']:.2f} (stretch-twist), {inf['order_parameter']:.2f} "
        f"(inflate) against the measured {_order_measured(st)}, {_order_measured(tw)}, "
        f"{_order_measured(inf)}. These are not the same quantity: the paper measures the "
        "molecular order of the mesogens, which the model does not contain; the model's S only "
        "describes how the network director varies over one helix pitch.",
        f"- **Bias angle of the twisted fibre.** {tw['twist_density']:g} deg/mm: "
        f"{tw['bias_inner_deg']:.2f} deg at "
        f"the bore to {tw['bias_outer_deg']:.2f} deg at the outer surface (mean "
        f"{tw['bias_deg']:.2f}; {tw64['bias_outer_deg']:.2f} outer, {tw64['bias_deg']:.2f} mean "
        f"at Ns = {ns_hi}) against the measured {tw['paper_theta0_deg']:.2f} and atan(Rout tau0) "
        f"= {tw['paper_bias_atan_deg']:.2f} deg with the Table 1 Rout. The simulated angle is "
        f"kinematic: the axial material line of the stretched tube becomes a helix of angle "
        f"atan(r tau0), {kin_in:.1f} deg at the programmed bore and {kin_out:.1f} deg at its "
        f"outer radius {tw['rout_programmed']:.3f} mm, smaller than the Table 1 Rout because "
        f"stretching thins the tube. {tw9['twist_density']:g} deg/mm: outer "
        f"{tw9['bias_outer_deg']:.2f} deg (mean "
        f"{tw9['bias_deg']:.2f}) against the measured {tw9['paper_theta0_deg']:.2f}.",
        f"- **Geometry.** The stretched fibre's released radii are Rin {st['rin']:.3f}, Rout "
        f"{st['rout']:.3f} mm against the longitudinal fibre's Table 1 {st['paper_rin']:g}, "
        f"{st['paper_rout']:g} mm (wall {st['rout'] - st['rin']:.3f} mm against "
        f"{st['paper_rout'] - st['paper_rin']:.2f}); the inflate protocol gives Rin "
        f"{inf['rin']:.3f}, Rout {inf['rout']:.3f} mm at {inf['programming_pressure_kPa']:g} "
        f"kPa against the circumferential fibre's {inf['paper_rin']:g}, {inf['paper_rout']:g} "
        "mm (the inflate protocol starts from the Table 1 longitudinal fibre, not from the "
        f"stretched one, and shortens it to {inf['released_length']:.1f} mm of "
        f"{presets.GEOMETRY['longitudinal']['length']:g}, less than the circumferential "
        f"sample's {presets.GEOMETRY['circumferential']['length']:g} mm it is cut to here: the "
        "thick-wall strains do not depend on the length). The model's programmed radii "
        "therefore do not reproduce Table 1: either the programmed samples were not made from "
        "the Table 1 polydomain tube, or the programming is not the free long-tube "
        "deformation modelled here (the paper does not say which).",
        f"- **Colour.** Thinning the wall predicts {st['wavelength_nm']:.0f} nm after "
        f"stretching (polydomain {presets.WAVELENGTH0_NM['polydomain']:g} nm) against the "
        f"longitudinal fibre's measured {st['paper_wavelength0_nm']:g} nm; "
        f"{tw['wavelength_nm']:.0f} against {tw['paper_wavelength0_nm']:g} (twisted); "
        f"{inf['wavelength_nm']:.0f} against {inf['paper_wavelength0_nm']:g} "
        f"(circumferential). With {presets.STRESS_RELAXED_MEASURED:g} of the stress relaxed the "
        f"stretched fibre springs back to {rel['released_length']:.1f} mm of "
        f"{2 * presets.GEOMETRY['polydomain']['length']:g} and {rel['wavelength_nm']:.0f} nm. "
        "The model's rule that the pitch follows the radial stretch (docs/model.md section 10) "
        "thus does not carry the colour through the programming (a possible reason, not "
        "tested here: the helix pitch re-forms during bond exchange).",
        f"- **Inflation.** The programmed longitudinal fibre does not snap (thick wall, model "
        f"1, to {st['programmed_p_last_kPa']:g} kPa); the prescribed one snaps at "
        f"{_snap(st, 'prescribed')}, the experiment at ~"
        f"{presets.OBSERVATIONS['longitudinal']['p_jump_kPa']:g} kPa. The decomposition: the "
        f"paper's profile on the programmed geometry snaps at {_snap_p(p_st[1])} (the thicker "
        f"wall relative to the bore raises the pressure scale); with delta = delta_eq it "
        f"{'does not snap' if p_st[2]['p_jump_kPa'] is None else 'snaps at ' + _snap_p(p_st[2])}"
        ": the large wobble removes the snap. The programmed twisted fibre "
        f"({tw['twist_density']:g} deg/mm) does "
        f"not snap either: it turns one way, to {tw['programmed_twist_last_deg']:+.0f} deg at "
        f"{tw['programmed_p_last_kPa']:g} kPa (ballooning at {_balloon(tw, 'programmed')} kPa),"
        " where the experiment reverses by "
        f"{presets.OBSERVATIONS['twisted']['twist_reversal_deg']:g} deg at ~"
        f"{presets.OBSERVATIONS['twisted']['p_jump_kPa']:g} kPa and the prescribed fibre snaps "
        f"at {_snap(tw, 'prescribed')}. The programmed circumferential fibre balloons at "
        f"{_balloon(inf, 'programmed')} kPa (prescribed {_balloon(inf, 'prescribed')}; the "
        f"paper's profile on the programmed geometry {F(p_in[1]['ballooning_kPa'], '.1f')}), "
        f"while the experiment is smooth to "
        f"{presets.OBSERVATIONS['circumferential']['p_final_kPa']:g} kPa: its wide, thin "
        "tube is the cause here.", ""])


def _snap_p(p: dict) -> str:
    return "none" if p["p_jump_kPa"] is None else f"{p['p_jump_kPa']:.1f} kPa"


def page(table: list[dict], ns_rows: list[dict], parts: list[dict],
         fem: tuple | None, seconds: float) -> str:
    """The whole page."""
    import numpy
    import scipy

    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    parts_md = ["# Simulated programming against the paper's prescribed profiles", "",
                f"Generated {now} by `python -m validation.v_programming` ({seconds:.0f} s; "
                f"Python {platform.python_version()}, NumPy {numpy.__version__}, SciPy "
                f"{scipy.__version__}). Every number below comes from that run (the 3D section "
                "from the cached run it names). Units: mm, kPa, deg, rad, nm.", "",
                "The programming is simulated by `clce_fem.programming.simulate` (thick-wall "
                "kinematics of a long free tube: impose the protocol, re-reference the network, "
                "release) and compared with `clce_fem.programming.compare`; the same as "
                "`clce-fem program --protocol P` (`demos/program.py`). Paper's parameters "
                "(model 1, r = 5.5, alpha = 0.05), Ns = 8 helix samples unless stated, "
                "right-handed twist, 0.6 g tip load during inflation; the programmed fibres "
                "are cut to the paper's sample length of their alignment.", "",
                disagreements(table, ns_rows, parts),
                "## The programmed director field against the paper", "",
                "`prescribed`: the paper's profile `theta0 + delta sin 2 pi s` evaluated with "
                "the same statistics. `S`: order parameter of the samples' order tensor "
                "`<n n>`; `delta = sqrt(2) x rms` wobble about the bias. The paper's bias angle "
                "of the twisted fibres is the measured one.", "", statistics_table(table), "",
                "## Inflation after programming (thick wall, model 1)", "",
                "Pressure control from 0 to the target's pressure range in 10 kPa levels; a "
                "snap is recorded at its critical pressure, ballooning (a pressure maximum) "
                "ends the sweep.", "", inflation_table(table), ""]
    for r in table:
        key = r["variant"]
        parts_md += [f"### `{key}`", "", f"![{key}](figures/programming_{key}.png)", "",
                     r["_comparison"], ""]
    parts_md += ["## Helix samples", "",
                 "The polydomain fibre's directors are sampled at Ns points of the pitch; the "
                 "programmed statistics converge with Ns:", "", ns_table(ns_rows), "",
                 "## Geometry or profile?", "",
                 "The prescribed profile moved onto the programmed fibre's released geometry, "
                 "then given the programmed wobble, against the programmed fibre:", "",
                 parts_table(parts), "", three_d_section(fem)]
    return "\n".join(parts_md)
