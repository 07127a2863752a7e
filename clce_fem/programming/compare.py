"""The programmed fibre against the paper: its director statistics beside the profile the paper
assumes and the quantities it measured, and the JSON record of a programming run. Used by
``demos/program.py`` and ``validation/v_programming.py``; the programming itself is
:mod:`clce_fem.programming.simulate`, the inflations beside the prescribed-profile fibre
:mod:`clce_fem.programming.inflations`.

Three columns for every quantity: **programmed** (simulated by
:func:`clce_fem.programming.simulate.program`), **prescribed** (the paper's profile
``theta0 + delta sin 2 pi s`` evaluated with the same statistics,
:func:`~clce_fem.programming.statistics.director_statistics`), and **paper** (the value the
paper assumes or measures, from :mod:`clce_fem.model.presets`, with its kind). Units: mm, kPa,
deg, rad, nm.

Examples
--------
>>> from clce_fem.programming.compare import comparison, comparison_table
>>> from clce_fem.programming.protocol import Protocol, prescribed_case
>>> from clce_fem.programming.simulate import program
>>> prog = program(Protocol("stretch-twist", twist_density=18.0))
>>> rows = comparison(prog, prog.case(), prescribed_case(prog.protocol))
>>> print(comparison_table(rows[:2]))
  quantity                    unit  programmed  prescribed  paper  paper's value
  mean director angle theta0  deg   9.71        14.76       14.75  measured
  director angle, inner wall  deg   6.065       14.76       -      -
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from clce_fem.model import presets
from clce_fem.model.params import Case, Geometry
from clce_fem.programming.programmed import Programmed
from clce_fem.programming.protocol import Protocol
from clce_fem.programming.statistics import director_statistics
from clce_fem.reduced.thickwall import ThickWallModel

if TYPE_CHECKING:
    from clce_fem.programming.inflations import Inflations


def _key_of(density: float, table: dict[float, float]) -> float | None:
    return next((k for k in table if math.isclose(k, density)), None)


def paper_values(protocol: Protocol) -> dict[str, float | None]:
    """What the paper assumes or measures for the fibre a protocol makes.

    Parameters
    ----------
    protocol : Protocol
        The protocol (its target alignment, hand and twist density).

    Returns
    -------
    dict of str to float or None
        ``theta0_deg``: the mean director angle (deg, signed by the hand for twisted fibres;
        the measured bias angle where the paper has one); ``bias_atan_deg``:
        ``atan(Rout tau0)`` (deg) with the Table 1 outer radius; ``delta_rad``: the wobble
        (theory section); ``order_parameter`` (measured); ``wavelength0_nm`` (measured);
        ``rin``, ``rout``, ``length``: the Table 1 geometry (mm). ``None``: not given.

    Examples
    --------
    >>> from clce_fem.programming.compare import paper_values
    >>> from clce_fem.programming.protocol import Protocol
    >>> paper = paper_values(Protocol("stretch-twist", twist_density=18.0))
    >>> round(paper["theta0_deg"], 2), paper["order_parameter"], paper["wavelength0_nm"]
    (14.75, 0.58, 650.0)
    """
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
    """:func:`~clce_fem.programming.statistics.director_statistics` of the prescribed profile
    of ``case`` (one point).

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.programming.compare import prescribed_statistics
    >>> stats = prescribed_statistics(make_case("twisted"))
    >>> round(stats["bias_deg"], 2), round(stats["delta_equivalent_rad"], 3)
    (14.96, 0.2)
    """
    return director_statistics(ThickWallModel(case).n0)


def released_statistics(prog: Programmed) -> dict[str, float]:
    """The director statistics of the re-formed network in the released state.

    They differ from the programmed ``n0`` when ``relaxed < 1``: the tube springs back.
    Evaluated at the thick-wall model's wall points.

    Parameters
    ----------
    prog : Programmed
        The programmed fibre.

    Returns
    -------
    dict of str to float
        :func:`~clce_fem.programming.statistics.director_statistics`.

    Examples
    --------
    >>> from clce_fem.programming.compare import released_statistics
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> round(released_statistics(program(Protocol(relaxed=0.8)))["order_parameter"], 3)
    0.833
    """
    model = prog.model()
    model.evaluate(model.q_ref, 0.0, 0)
    return director_statistics(model.directors, model.weights)


@dataclass
class Comparison:
    """One quantity of the comparison.

    Parameters
    ----------
    quantity : str
        What is compared.
    unit : str
        Its unit.
    programmed : float or None
        The programmed fibre's value.
    prescribed : float, optional
        The prescribed-profile fibre's.
    paper : float, optional
        The paper's.
    kind : str
        The kind of the paper's value (``assumed``, ``measured``, ``Table 1``, ``formula``).

    Examples
    --------
    >>> from clce_fem.programming.compare import Comparison
    >>> Comparison("order parameter S", "-", 0.915, 0.97, 0.58, "measured").paper
    0.58
    """

    quantity: str
    unit: str
    programmed: float | None
    prescribed: float | None = None
    paper: float | None = None
    kind: str = ""


def comparison(prog: Programmed, inflation_case: Case, prescribed: Case) -> list[Comparison]:
    """The programmed fibre's director field and geometry against the paper (module doc).

    Parameters
    ----------
    prog : Programmed
        The programmed fibre.
    inflation_case : Case
        The case of its inflation (the cut, released fibre).
    prescribed : Case
        The prescribed-profile fibre.

    Returns
    -------
    list of Comparison

    Examples
    --------
    >>> from clce_fem.programming.compare import comparison
    >>> from clce_fem.programming.protocol import Protocol, prescribed_case
    >>> from clce_fem.programming.simulate import program
    >>> prog = program(Protocol("stretch-twist", twist_density=18.0))
    >>> rows = comparison(prog, prog.case(), prescribed_case(prog.protocol))
    >>> rows[0].quantity, round(rows[0].programmed, 2), rows[0].kind
    ('mean director angle theta0', 9.71, 'measured')
    """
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
    """The comparison as a plain-text (terminal) or Markdown table.

    Parameters
    ----------
    rows : list of Comparison
        The rows.
    markdown : bool
        A Markdown table instead of aligned columns.

    Returns
    -------
    str

    Examples
    --------
    >>> from clce_fem.programming.compare import Comparison, comparison_table
    >>> print(comparison_table([Comparison("order parameter S", "-", 0.915, 0.97, 0.58,
    ...                                    "measured")], markdown=True))
    | quantity | unit | programmed | prescribed | paper | paper's value |
    |---|---|---|---|---|---|
    | order parameter S | - | 0.915 | 0.97 | 0.58 | measured |
    """
    head = ["quantity", "unit", "programmed", "prescribed", "paper", "paper's value"]
    body = [[r.quantity, r.unit, _cell(r.programmed, r.unit), _cell(r.prescribed, r.unit),
             _cell(r.paper, r.unit), r.kind or "-"] for r in rows]
    if markdown:
        return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                         + ["| " + " | ".join(b) + " |" for b in body])
    widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
    return "\n".join("  " + "  ".join(c.ljust(wd) for c, wd in zip(x, widths, strict=True))
                     .rstrip() for x in [head, *body])


def geometry_record(g: Geometry) -> dict[str, float]:
    """Radii and length (mm) of a geometry, as a programming run's record has them.

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.programming.compare import geometry_record
    >>> geometry_record(make_case("twisted").geometry)
    {'rin_mm': 0.5, 'rout_mm': 0.85, 'length_mm': 15.0}
    """
    return {"rin_mm": g.rin, "rout_mm": g.rout, "length_mm": g.length}


def record(prog: Programmed, inf: Inflations, rows: list[Comparison]) -> dict:
    """The JSON record of a programming run (``programming.json``).

    Parameters
    ----------
    prog : Programmed
        The programmed fibre.
    inf : Inflations
        Its inflations (:func:`clce_fem.programming.inflations.inflate_both`).
    rows : list of Comparison
        The comparison.

    Returns
    -------
    dict
        Protocol, statistics, comparison, paper values, geometries, programmed and released
        states, history, inflation summaries, the initial wavelengths and the cases.

    Examples
    --------
    >>> from clce_fem.programming.compare import comparison, record
    >>> from clce_fem.programming.inflations import inflate_both
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> prog = program(Protocol("stretch"))
    >>> inf = inflate_both(prog, pmax=20, dp=10)
    >>> rec = record(prog, inf, comparison(prog, inf.case, inf.prescribed))
    >>> rec["source"], rec["target"], sorted(rec["inflation"])
    ('polydomain', 'longitudinal', ['prescribed', 'programmed'])
    """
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


__all__ = ["Comparison", "comparison", "comparison_table", "geometry_record", "paper_values",
           "prescribed_statistics", "record", "released_statistics"]
