"""The programmed fibre against the paper: its director statistics beside the profile the paper
assumes and the quantities it measured, and the thick-wall inflation of the programmed fibre
beside that of the prescribed-profile fibre. Used by ``demos/program.py`` and
``validation/v_programming.py``; the programming itself is :mod:`clce_fem.programming.simulate`.

Three columns for every quantity: **programmed** (simulated by :func:`clce_fem.programming.simulate.
program`), **prescribed** (the paper's profile ``theta0 + delta sin 2 pi s`` evaluated with the
same statistics, :func:`director_statistics`), and **paper** (the value the paper assumes or
measures, from :mod:`clce_fem.model.presets`, with its kind). Units: mm, kPa, deg, rad, nm.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from clce_fem.model import presets
from clce_fem.model.params import Case, Geometry
from clce_fem.programming.simulate import (
    Programmed,
    Protocol,
    director_statistics,
    prescribed_case,
)
from clce_fem.reduced.paths import Sweep, pressure_sweep
from clce_fem.reduced.study import Study, summarise, summary_text
from clce_fem.reduced.thickwall import ThickWallModel


def _key_of(density: float, table: dict[float, float]) -> float | None:
    return next((k for k in table if math.isclose(k, density)), None)


def paper_values(protocol: Protocol) -> dict[str, float | None]:
    """What the paper assumes or measures for the fibre ``protocol`` makes (``None``: not
    given): mean director angle ``theta0`` (deg, signed by the hand for twisted fibres; the
    measured bias angle where the paper has one), ``atan(Rout tau0)`` (deg) with the Table 1
    outer radius, wobble ``delta`` (rad, theory section), measured order parameter, measured
    initial wavelength (nm) and the Table 1 geometry (mm)."""
    t, g = protocol.target, presets.GEOMETRY[protocol.target]
    out: dict[str, float | None] = {"delta_rad": presets.DELTA[t],
                                    "wavelength0_nm": presets.WAVELENGTH0_NM[t],
                                    "rin": g["rin"], "rout": g["rout"], "length": g["length"]}
    if t == "twisted":
        sign = -1.0 if protocol.hand == "left" else 1.0
        td = protocol.twist_density
        key = _key_of(td, presets.BIAS_ANGLE_MEASURED)
        out["theta0_deg"] = None if key is None else sign * math.degrees(
            presets.BIAS_ANGLE_MEASURED[key])
        out["bias_atan_deg"] = sign * math.degrees(math.atan(g["rout"] * math.radians(td)))
        out["order_parameter"] = presets.ORDER_PARAMETER_MEASURED.get(f"twisted{td:g}")
    else:
        out["theta0_deg"] = math.degrees(presets.THETA0[t])
        out["bias_atan_deg"] = None
        out["order_parameter"] = presets.ORDER_PARAMETER_MEASURED.get(t)
    return out


def prescribed_statistics(case: Case) -> dict[str, float]:
    """:func:`director_statistics` of the prescribed profile of ``case`` (one point)."""
    return director_statistics(ThickWallModel(case).n0)


def released_statistics(prog: Programmed) -> dict[str, float]:
    """:func:`director_statistics` of the directors of the re-formed network in the released
    state (they differ from the programmed ``n0`` when ``relaxed < 1``: the tube springs
    back), at the thick-wall model's wall points."""
    model = prog.model()
    model.evaluate(model.q_ref, 0.0, 0)
    return director_statistics(model.directors, model.weights)


@dataclass
class Comparison:
    """One quantity: programmed, prescribed-profile and paper values, unit and the kind of the
    paper's value (``assumed``, ``measured``, ``Table 1``, ``formula``)."""

    quantity: str
    unit: str
    programmed: float | None
    prescribed: float | None = None
    paper: float | None = None
    kind: str = ""


def comparison(prog: Programmed, inflation_case: Case, prescribed: Case) -> list[Comparison]:
    """The programmed fibre's director field and geometry against the paper (module doc)."""
    s, pr = prog.statistics(), prescribed_statistics(prescribed)
    paper, p = paper_values(prog.protocol), prog.protocol
    g = inflation_case.geometry
    kind_theta = "measured" if p.target == "twisted" else "assumed"
    rows = [Comparison("mean director angle theta0", "deg", s["bias_deg"], pr["bias_deg"],
                       paper["theta0_deg"], kind_theta),
            Comparison("director angle, inner wall", "deg", s["bias_inner_deg"],
                       pr["bias_inner_deg"]),
            Comparison("director angle, outer wall", "deg", s["bias_outer_deg"],
                       pr["bias_outer_deg"], paper["bias_atan_deg"],
                       "atan(Rout tau0), Table 1 Rout" if p.target == "twisted" else ""),
            Comparison("wobble amplitude delta (sqrt 2 x rms)", "rad",
                       s["delta_equivalent_rad"], pr["delta_equivalent_rad"],
                       paper["delta_rad"], "assumed (theory section)"),
            Comparison("order parameter S", "-", s["order_parameter"], pr["order_parameter"],
                       paper["order_parameter"], "measured (molecular order)"),
            Comparison("largest radial director component", "-", s["max_radial_component"],
                       pr["max_radial_component"], 0.0, "assumed (n0 tangent)"),
            Comparison("initial reflection wavelength", "nm", s["wavelength_nm"], None,
                       paper["wavelength0_nm"], "measured")]
    if p.target == "twisted":
        tau = math.radians(p.twist_density)
        rout_p = prog.programmed_geometry().rout
        rows.insert(3, Comparison("atan(Rout tau0), programmed Rout", "deg",
                                  math.copysign(math.degrees(math.atan(rout_p * tau)),
                                                paper["bias_atan_deg"])))
    rows += [Comparison("inner radius Rin", "mm", g.rin, prescribed.geometry.rin,
                        paper["rin"], "Table 1"),
             Comparison("outer radius Rout", "mm", g.rout, prescribed.geometry.rout,
                        paper["rout"], "Table 1"),
             Comparison("wall Rout - Rin", "mm", g.rout - g.rin,
                        prescribed.geometry.rout - prescribed.geometry.rin,
                        paper["rout"] - paper["rin"], "Table 1")]
    if p.relaxed < 1:
        rs = released_statistics(prog)
        rows += [Comparison("after release: mean director angle", "deg", rs["bias_deg"],
                            pr["bias_deg"], paper["theta0_deg"], kind_theta),
                 Comparison("after release: director angle, outer wall", "deg",
                            rs["bias_outer_deg"], pr["bias_outer_deg"], paper["bias_atan_deg"]),
                 Comparison("after release: wobble delta", "rad", rs["delta_equivalent_rad"],
                            pr["delta_equivalent_rad"], paper["delta_rad"], "assumed"),
                 Comparison("after release: order parameter S", "-", rs["order_parameter"],
                            pr["order_parameter"], paper["order_parameter"], "measured")]
    if p.name == "inflate":
        rows.append(Comparison("programming pressure (length minimum)", "kPa",
                               prog.programming_pressure))
    return rows


def _cell(x: float | None, unit: str) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if unit == "nm":
        return f"{x:.0f}"
    return "0" if x == 0 else f"{x:.4g}" if abs(x) >= 1e-3 else f"{x:.1e}"


def comparison_table(rows: list[Comparison], markdown: bool = False) -> str:
    """The rows as a plain-text (terminal) or Markdown table."""
    head = ["quantity", "unit", "programmed", "prescribed", "paper", "paper's value"]
    body = [[r.quantity, r.unit, _cell(r.programmed, r.unit), _cell(r.prescribed, r.unit),
             _cell(r.paper, r.unit), r.kind or "-"] for r in rows]
    if markdown:
        return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                         + ["| " + " | ".join(b) + " |" for b in body])
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    return "\n".join("  " + "  ".join(c.ljust(wd) for c, wd in zip(x, widths, strict=True))
                     .rstrip() for x in [head, *body])


@dataclass
class Inflations:
    """Thick-wall inflation of the programmed fibre (``case``, ``sweep``) and of the
    prescribed-profile fibre (``prescribed``, ``sweep_prescribed``), same pressure levels."""

    case: Case
    sweep: Sweep
    prescribed: Case
    sweep_prescribed: Sweep
    wavelength0_predicted: float
    summaries: dict = field(default_factory=dict)


def inflate_both(prog: Programmed, pmax: float | None = None, dp: float | None = None,
                 length: float | None = None) -> Inflations:
    """Pressure-controlled thick-wall sweeps ``0 -> pmax`` in steps ``dp`` (kPa; defaults:
    the target alignment's programme) of the programmed fibre cut to ``length`` (mm, default
    the paper's sample length of the target) and of the prescribed-profile fibre of the same
    length. Raises :class:`~clce_fem.model.params.ParameterError` for bad values."""
    kw = {k: v for k, v in (("pmax", pmax), ("dp", dp)) if v is not None}
    prescribed = prescribed_case(prog.protocol, length=length, **kw)
    case = prog.case(length=length, **kw)
    levels = [0.0, *case.loading.pressures()]
    out = Inflations(case, pressure_sweep(prog.model(case), levels), prescribed,
                     pressure_sweep(ThickWallModel(prescribed), levels),
                     prog.statistics()["wavelength_nm"])
    for name, c, sw in (("programmed", case, out.sweep),
                        ("prescribed", prescribed, out.sweep_prescribed)):
        out.summaries[name] = study_of(c, sw).summary
    return out


def study_of(case: Case, sweep: Sweep) -> Study:
    """A :class:`~clce_fem.reduced.study.Study` of one inflation sweep (no deflation, no paths) with
    its :func:`~clce_fem.reduced.study.summarise` summary."""
    st = Study(case, "thickwall", sweep, Sweep(rows=sweep.rows[-1:], states=sweep.states[-1:]))
    st.summary = summarise(st)
    return st


def summary_lines(inf: Inflations) -> str:
    """:func:`clce_fem.reduced.study.summary_text` of both sweeps."""
    return "\n".join(f"{name}: " + summary_text(study_of(c, sw)) for name, c, sw in (
        ("programmed", inf.case, inf.sweep), ("prescribed", inf.prescribed,
                                              inf.sweep_prescribed)))


def programmed_rows(inf: Inflations) -> list[dict]:
    """Rows of the programmed fibre's sweep, with ``wavelength_predicted_nm``: the wavelength
    from the initial one the programming predicts (``wavelength_nm`` starts from the target's
    measured one, like the prescribed fibre, for comparison with the experiments)."""
    f = inf.wavelength0_predicted / inf.case.wavelength0
    return [{**r, "wavelength_predicted_nm": f * r["wavelength_nm"]} for r in inf.sweep.rows]


def plot_inflations(path, inf: Inflations, protocol: Protocol, fem: list[dict] | None = None,
                    fem_label: str = "programmed, 3D", title: str | None = None) -> None:
    """``curves.png`` of a programming run: the programmed fibre (thick wall, with its
    wavelength from the predicted initial one dashed), the prescribed-profile fibre, the 3D
    rows ``fem`` if given, and the paper's observations of the target alignment."""
    from clce_fem.pictures.curve_set import Curve, plot_curve_set
    from clce_fem.pictures.curves import observation_points

    rows = programmed_rows(inf)
    curves = [Curve.of_sweep("programmed (thick wall)", inf.sweep),
              Curve("programmed, predicted initial wavelength",
                    [{"pressure_kPa": r["pressure_kPa"],
                      "wavelength_nm": r["wavelength_predicted_nm"]} for r in rows],
                    {"color": "C0", "ls": "--", "marker": ""}),
              Curve.of_sweep("prescribed profile (thick wall)", inf.sweep_prescribed,
                             color="C1", marker="s")]
    if fem:
        curves.append(Curve(fem_label, fem, {"color": "k", "marker": "d", "ms": 4}))
    if title is None:
        twist = (f", {protocol.twist_density:g} deg/mm {protocol.hand}"
                 if protocol.name == "stretch-twist" else "")
        title = (f"{protocol.name} ({protocol.source} -> {protocol.target}{twist}), relaxed "
                 f"{protocol.relaxed:g}: programmed vs prescribed profile")
    plot_curve_set(path, curves, observation_points(protocol.target, protocol.hand,
                                                    protocol.twist_density),
                   title, inf.case.loading.pmax)


def geometry_record(g: Geometry) -> dict[str, float]:
    """Radii and length (mm) of a geometry."""
    return {"rin_mm": g.rin, "rout_mm": g.rout, "length_mm": g.length}


def record(prog: Programmed, inf: Inflations, rows: list[Comparison]) -> dict:
    """The JSON record of a programming run: protocol, statistics, comparison, geometries,
    programmed and released states, history, inflation summaries."""
    return {"protocol": asdict(prog.protocol), "source": prog.protocol.source,
            "target": prog.protocol.target, "statistics": prog.statistics(),
            "prescribed_statistics": prescribed_statistics(inf.prescribed),
            "released_statistics": released_statistics(prog),
            "paper": paper_values(prog.protocol), "comparison": [asdict(r) for r in rows],
            "geometry": {"source": geometry_record(prog.source.geometry),
                         "programmed": geometry_record(prog.programmed_geometry()),
                         "released": geometry_record(prog.released_geometry()),
                         "inflated_programmed": geometry_record(inf.case.geometry),
                         "prescribed": geometry_record(inf.prescribed.geometry)},
            "programming_pressure_kPa": prog.programming_pressure,
            "q_programmed": [float(v) for v in prog.q_prog],
            "q_released": [float(v) for v in prog.q_rel],
            "outer_radial_stretch": prog.outer_radial_stretch(),
            "history": prog.history, "inflation": inf.summaries,
            "wavelength0_nm": {"predicted": inf.wavelength0_predicted,
                               "used": inf.case.wavelength0},
            "case": inf.case.to_dict(), "prescribed_case": inf.prescribed.to_dict()}


__all__ = ["Comparison", "Inflations", "comparison", "comparison_table",
           "geometry_record", "inflate_both", "paper_values", "plot_inflations",
           "prescribed_statistics", "programmed_rows", "record", "released_statistics",
           "study_of", "summary_lines"]
