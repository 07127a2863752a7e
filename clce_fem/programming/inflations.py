"""The thick-wall inflation of a programmed fibre beside that of the prescribed-profile fibre:
the two pressure sweeps, their summaries and rows, and the curve figure of a programming run
(``demos/program.py``, ``clce-fem program``). The comparison of the director fields is
:mod:`clce_fem.programming.compare`. Units: mm, kPa, deg, nm.

Examples
--------
>>> from clce_fem.programming.inflations import inflate_both
>>> from clce_fem.programming.protocol import Protocol
>>> from clce_fem.programming.simulate import program
>>> inf = inflate_both(program(Protocol("stretch")), pmax=20, dp=10)
>>> [r["pressure_kPa"] for r in inf.sweep.rows]
[0.0, 10.0, 20.0]
"""

from __future__ import annotations

from dataclasses import dataclass, field

from clce_fem.model.params import Case
from clce_fem.programming.programmed import Programmed
from clce_fem.programming.protocol import Protocol, prescribed_case
from clce_fem.reduced.paths import Sweep, pressure_sweep
from clce_fem.reduced.study import Study, summarise, summary_text
from clce_fem.reduced.thickwall import ThickWallModel


@dataclass
class Inflations:
    """The thick-wall inflations of a programmed and of the prescribed-profile fibre, at the
    same pressure levels.

    Parameters
    ----------
    case : Case
        The programmed fibre's inflation.
    sweep : Sweep
        Its pressure sweep.
    prescribed : Case
        The prescribed-profile fibre.
    sweep_prescribed : Sweep
        Its pressure sweep.
    wavelength0_predicted : float
        The initial wavelength the programming predicts (nm).
    summaries : dict
        ``{"programmed": ..., "prescribed": ...}``: the sweeps' study summaries.

    Examples
    --------
    >>> from clce_fem.programming.inflations import inflate_both
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> inf = inflate_both(program(Protocol("stretch-twist", twist_density=18.0)), pmax=20, dp=10)
    >>> sorted(inf.summaries), round(inf.wavelength0_predicted, 1)
    (['prescribed', 'programmed'], 473.7)
    """

    case: Case
    sweep: Sweep
    prescribed: Case
    sweep_prescribed: Sweep
    wavelength0_predicted: float
    summaries: dict = field(default_factory=dict)


def inflate_both(prog: Programmed, pmax: float | None = None, dp: float | None = None,
                 length: float | None = None) -> Inflations:
    """The pressure-controlled thick-wall sweeps of a programmed fibre and of the
    prescribed-profile fibre of the same length.

    Parameters
    ----------
    prog : Programmed
        The programmed fibre.
    pmax, dp : float, optional
        The sweeps ``0 -> pmax`` in steps ``dp`` (kPa; default the target alignment's
        programme).
    length : float, optional
        The length both fibres are cut to (mm, default the paper's sample length of the
        target).

    Returns
    -------
    Inflations

    Raises
    ------
    ParameterError
        For bad values (one line).

    Examples
    --------
    >>> from clce_fem.programming.inflations import inflate_both
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> inf = inflate_both(program(Protocol("stretch-twist", twist_density=18.0)), pmax=20, dp=10)
    >>> [r["pressure_kPa"] for r in inf.sweep_prescribed.rows]
    [0.0, 10.0, 20.0]
    """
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
    """A :class:`~clce_fem.reduced.study.Study` of one inflation sweep (no deflation, no
    paths) with its :func:`~clce_fem.reduced.study.summarise` summary.

    Parameters
    ----------
    case : Case
        The inflated fibre.
    sweep : Sweep
        Its thick-wall pressure sweep.

    Returns
    -------
    Study

    Examples
    --------
    >>> from clce_fem.programming.inflations import study_of
    >>> from clce_fem.programming.inflations import inflate_both
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> inf = inflate_both(program(Protocol("stretch-twist", twist_density=18.0)), pmax=20, dp=10)
    >>> study_of(inf.case, inf.sweep).summary["alignment"]
    'twisted'
    """
    st = Study(case, "thickwall", sweep, Sweep(rows=sweep.rows[-1:], states=sweep.states[-1:]))
    st.summary = summarise(st)
    return st


def summary_lines(inf: Inflations) -> str:
    """:func:`clce_fem.reduced.study.summary_text` of both sweeps.

    Examples
    --------
    >>> from clce_fem.programming.inflations import summary_lines
    >>> from clce_fem.programming.inflations import inflate_both
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> inf = inflate_both(program(Protocol("stretch-twist", twist_density=18.0)), pmax=20, dp=10)
    >>> print(summary_lines(inf))
    programmed: twisted (right), thickwall, model 1
      no snap under pressure control
      maximum contraction -0.0%, maximum diameter strain 0.7%
    prescribed: twisted (right), thickwall, model 1
      no snap under pressure control
      maximum contraction 1.4%, maximum diameter strain 2.8%
    """
    return "\n".join(f"{name}: " + summary_text(study_of(c, sw)) for name, c, sw in (
        ("programmed", inf.case, inf.sweep), ("prescribed", inf.prescribed,
                                              inf.sweep_prescribed)))


def programmed_rows(inf: Inflations) -> list[dict]:
    """The rows of the programmed fibre's sweep, with ``wavelength_predicted_nm``.

    That is the wavelength from the initial one the programming predicts; ``wavelength_nm``
    starts from the target's measured one, like the prescribed fibre, for comparison with the
    experiments.

    Examples
    --------
    >>> from clce_fem.programming.inflations import programmed_rows
    >>> from clce_fem.programming.inflations import inflate_both
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> inf = inflate_both(program(Protocol("stretch-twist", twist_density=18.0)), pmax=20, dp=10)
    >>> [round(r["wavelength_predicted_nm"], 1) for r in programmed_rows(inf)]
    [472.4, 470.7, 469.0]
    """
    f = inf.wavelength0_predicted / inf.case.wavelength0
    return [{**r, "wavelength_predicted_nm": f * r["wavelength_nm"]} for r in inf.sweep.rows]


def plot_inflations(path, inf: Inflations, protocol: Protocol, fem: list[dict] | None = None,
                    fem_label: str = "programmed, 3D", title: str | None = None) -> None:
    """The curve figure ``curves.png`` of a programming run.

    The programmed fibre (thick wall, with its wavelength from the predicted initial one
    dashed), the prescribed-profile fibre, the 3D rows ``fem`` if given, and the paper's
    observations of the target alignment.

    Parameters
    ----------
    path : path
        The PNG.
    inf : Inflations
        The two sweeps.
    protocol : Protocol
        The protocol (the title, the observations).
    fem : list of dict, optional
        The 3D run's rows.
    fem_label : str
        Their legend.
    title : str, optional
        Default: the protocol and its parameters.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from clce_fem.programming.inflations import plot_inflations
    >>> from clce_fem.programming.inflations import inflate_both
    >>> from clce_fem.programming.protocol import Protocol
    >>> from clce_fem.programming.simulate import program
    >>> inf = inflate_both(program(Protocol("stretch-twist", twist_density=18.0)), pmax=20, dp=10)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     plot_inflations(Path(tmp) / "curves.png", inf, Protocol("stretch-twist"))
    ...     (Path(tmp) / "curves.png").exists()
    True
    """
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


__all__ = ["Inflations", "inflate_both", "plot_inflations", "programmed_rows", "study_of",
           "summary_lines"]
