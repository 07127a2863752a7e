"""Matplotlib figures of the reduced models: length, diameter, twist and wavelength against
pressure, with the equilibrium paths (stable solid, unstable dashed), the pressure-controlled
sweeps (markers), their jumps (arrows), the limit points (crosses) and the paper's observations
(black stars, :data:`clce_fem.model.presets.OBSERVATIONS`); :func:`plot_relaxation` draws the
damped flow of a snap. The panels are those of :mod:`clce_fem.pictures.panels`; several
labelled curves (e.g. a programmed fibre against the prescribed-profile one) are drawn by
:func:`clce_fem.pictures.curve_set.plot_curve_set`.

Examples
--------
>>> from clce_fem.pictures.curves import observation_points
>>> sorted({column for column, *_ in observation_points("longitudinal")})
['diameter_strain', 'length_strain', 'wavelength_nm']
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from clce_fem.model import presets  # noqa: E402
from clce_fem.pictures.panels import PANELS, finish_panel, jump_arrow, save_figure  # noqa: E402
from clce_fem.reduced.continuation import Branch  # noqa: E402
from clce_fem.reduced.paths import Sweep  # noqa: E402


def observation_points(alignment: str, hand: str = "right",
                       twist_density: float = presets.TWIST_DENSITY_DEG_PER_MM
                       ) -> list[tuple[str, float, float, str]]:
    """The paper's observations as points of the figures' panels.

    Twist signs are the paper's left-handed ones, mirrored for a right-handed fibre; for the
    9 deg/mm fibre (only magnitudes quoted) the 18 deg/mm signs are used.

    Parameters
    ----------
    alignment : str
        One of :data:`~clce_fem.model.presets.ALIGNMENTS`.
    hand : {"right", "left"}
        The fibre's hand (the sign of the twists).
    twist_density : float, default 18.0
        Twist density (deg/mm) of a twisted fibre: 9 selects the 9 deg/mm sample.

    Returns
    -------
    list of tuple
        ``(column, pressure (kPa), value, label)``; values in the column's unit (strains -,
        twist deg, wavelength nm).

    Examples
    --------
    >>> from clce_fem.pictures.curves import observation_points
    >>> observation_points("twisted")[:2]
    [('twist_deg', 80.0, -163.0, 'before jump'), ('twist_deg', 80.0, 167.0, 'after jump')]
    >>> observation_points("polydomain")[0]
    ('length_strain', 80.0, -0.17, 'max contraction')
    """
    o = presets.OBSERVATIONS
    pts: list[tuple[str, float, float, str]] = []
    if alignment == "polydomain":
        d = o["polydomain"]
        p = d["p_max_contraction_kPa"]
        pts += [("length_strain", p, -d["max_contraction"], "max contraction"),
                ("diameter_strain", p, d["diameter_strain_at_max_contraction"], ""),
                ("wavelength_nm", 0.0, d["wavelength0_nm"], ""),
                ("wavelength_nm", 100.0, d["wavelength_100kPa_nm"], "")]
    elif alignment == "longitudinal":
        d = o["longitudinal"]
        p = d["p_jump_kPa"]
        pts += [("length_strain", p, -d["contraction_after_jump"], "after jump"),
                ("diameter_strain", p, d["diameter_strain_after_jump"], ""),
                ("wavelength_nm", p, d["wavelength_before_jump_nm"], ""),
                ("wavelength_nm", p, d["wavelength_after_jump_nm"], "")]
    elif alignment == "circumferential":
        d = o["circumferential"]
        p = d["p_final_kPa"]
        pts += [("length_strain", p, d["length_strain_final"], ""),
                ("diameter_strain", p, d["diameter_strain_final"], ""),
                ("wavelength_nm", 0.0, d["wavelength0_nm"], ""),
                ("wavelength_nm", p, d["wavelength_final_nm"], "")]
    elif alignment == "twisted":
        d = o["twisted"]
        # The table holds the paper's left-handed values, whose sign convention the paper does
        # not define; they are drawn mirrored for right-handed fibres so that the first rotation
        # has the model's direction (twist_deg > 0: clockwise seen from the cap end).
        sign = -1.0 if hand == "right" else 1.0
        p = d["p_jump_kPa"]
        if abs(twist_density - 9.0) < 1e-9:
            d9 = o["twisted9"]
            before = -abs(d9["twist_before_jump_deg"])
            after = before + abs(d9["twist_reversal_deg"])
            pts += [("twist_deg", p, -sign * before, "before jump"),
                    ("twist_deg", p, -sign * after, "after jump"),
                    ("length_strain", p, -d9["max_contraction"], "")]
        else:
            pts += [("twist_deg", p, -sign * d["twist_before_jump_deg"], "before jump"),
                    ("twist_deg", p, -sign * d["twist_after_jump_deg"], "after jump"),
                    ("twist_deg", 140.0, -sign * d["twist_140kPa_deg"], ""),
                    ("length_strain", p, -d["max_contraction"], "")]
    return pts



def _segments(rows: list[dict], key: str):
    """Split a branch into runs of equal stability: yields ``(stable, P, values)``."""
    if not rows:
        return
    start = 0
    for i in range(1, len(rows) + 1):
        if i == len(rows) or rows[i]["stable"] != rows[start]["stable"]:
            stop = min(i + 1, len(rows))
            P = np.array([r["pressure_kPa"] for r in rows[start:stop]])
            v = np.array([r[key] for r in rows[start:stop]])
            yield rows[start]["stable"], P, v
            start = i


def _jump_ends(j: dict) -> tuple[float, float]:
    """From- and to-pressure (kPa) of a 3D run's jump record (either ``run.json`` format)."""
    return (j.get("from_pressure_kPa", j.get("pressure_kPa")),
            j.get("to_pressure_kPa", j.get("pressure_kPa")))


def _draw_fem(ax, rows: list[dict], jumps: list[dict], key: str) -> None:
    """A 3D run's rows: black line (broken at jumps), filled dots where stable, open red
    squares where unstable, open dots where stability was not checked; jumps as arrows."""
    P = np.array([r["pressure_kPa"] for r in rows])
    v = np.array([r[key] for r in rows])
    ends = {_jump_ends(j) for j in jumps}
    cut = [i for i in range(1, len(rows)) if (P[i - 1], P[i]) in ends and P[i] != P[i - 1]]
    for a, b in zip([0] + cut, cut + [len(rows)], strict=True):
        ax.plot(P[a:b], v[a:b], "-", color="k", lw=1.4)
    for test, style in ((lambda s: s in (True, 1.0), dict(mfc="k")),
                        (lambda s: s in (False, 0.0), dict(mfc="none", mec="C3", marker="s")),
                        (lambda s: s not in (True, False, 1.0, 0.0), dict(mfc="none"))):
        idx = [i for i, r in enumerate(rows) if test(r.get("stable"))]
        style = {"marker": "o", "mec": "k", **style}
        ax.plot(P[idx], v[idx], ls="", ms=5, **style)
    for j in jumps:
        p0, p1 = _jump_ends(j)
        ax.annotate("", xy=(p1, j["to"][key]), xytext=(p0, j["from"][key]),
                    arrowprops=dict(arrowstyle="->", color="k", lw=1.2))


def plot_curves(path: str | os.PathLike, sweeps: dict[str, Sweep],
                branches: list[Branch] = (),
                observations: list[tuple[str, float, float, str]] = (),
                title: str = "", pmax: float | None = None,
                fem: dict[str, Sweep] | None = None, fem_jumps: list[dict] = ()) -> None:
    """Four panels (length, diameter, twist, wavelength against pressure) written to a PNG.

    Parameters
    ----------
    path : str or path
        The PNG file (written atomically).
    sweeps : dict of str to Sweep
        Label -> pressure-controlled sweep (e.g. inflation, deflation): markers, jump arrows.
    branches : list of Branch
        Equilibrium paths (:func:`~clce_fem.reduced.continuation.equilibrium_paths`): stable solid,
        unstable dashed, limit points crossed.
    observations : list of tuple
        :func:`observation_points` (gold stars).
    title : str
        Figure title.
    pmax : float, optional
        Upper end (kPa) of the pressure axis.
    fem : dict of str to Sweep, optional
        Label -> the rows of a 3D run (``results.csv``) as a sweep, drawn in black.
    fem_jumps : list of dict
        That run's jumps (``run.json``).

    Examples
    --------
    >>> from clce_fem.pictures.curves import observation_points, plot_curves
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> from clce_fem.reduced.paths import pressure_sweep
    >>> sweep = pressure_sweep(MembraneModel(make_case("longitudinal")), [0.0, 40.0, 80.0])
    >>> plot_curves("longitudinal.png", {"inflation": sweep},
    ...             observations=observation_points("longitudinal"), pmax=80.0)  # doctest: +SKIP
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True)
    markers = ["o", "v", "s", "^"]
    for ax, (key, label) in zip(axes.flat, PANELS, strict=True):
        for b in branches:
            for stable, P, v in _segments(b.rows, key):
                ax.plot(P, v, "-" if stable else "--", color="C0" if stable else "C3",
                        lw=1.2 if stable else 1.0)
            for lp in b.limit_points:
                ax.plot(lp["pressure_kPa"], lp[key], "x", color="k", ms=7)
        for k, (name, sw) in enumerate(sweeps.items()):
            P = [r["pressure_kPa"] for r in sw.rows]
            ax.plot(P, [r[key] for r in sw.rows], markers[k % 4], color=f"C{k + 1}", ms=4,
                    mfc="none", label=name)
            for j in sw.jumps:
                jump_arrow(ax, j, key, f"C{k + 1}")
            if sw.ballooning is not None:
                bl = sw.ballooning
                ax.plot(bl["p_critical"], bl["from_state"][key], "*", color="C3", ms=10)
        for sw in (fem or {}).values():
            _draw_fem(ax, sw.rows, list(fem_jumps), key)
        finish_panel(ax, key, label, observations, pmax)
    for ax in axes[1]:
        ax.set_xlabel("pressure (kPa)")
    handles = [plt.Line2D([], [], color="C0", label="equilibrium path, stable"),
               plt.Line2D([], [], color="C3", ls="--", label="unstable"),
               plt.Line2D([], [], color="k", marker="x", ls="", label="limit point"),
               plt.Line2D([], [], color="C3", marker="*", ls="", label="ballooning"),
               plt.Line2D([], [], color="k", marker="*", mfc="gold", ls="",
                          label="experiment (paper)")]
    handles += [plt.Line2D([], [], color=f"C{k + 1}", marker=markers[k % 4], mfc="none",
                           ls="", label=f"pressure control: {n}")
                for k, n in enumerate(sweeps)]
    for name in fem or {}:
        handles += [plt.Line2D([], [], color="k", marker="o", mfc="k", label=f"{name}, stable"),
                    plt.Line2D([], [], color="k", marker="s", mfc="none", mec="C3",
                               label="unstable"),
                    plt.Line2D([], [], color="k", marker="o", mfc="none",
                               label="stability not checked")]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    save_figure(fig, path)



def plot_relaxation(path: str | os.PathLike, steps: list[dict], title: str = "") -> None:
    """The damped flow of a snap, written to a PNG.

    Length, diameter and twist against the pseudo-time ``sum 1/k`` (1/kPa), and the
    out-of-balance force against the pressure load (mN, log scale).

    Parameters
    ----------
    path : str or path
        The PNG file (written atomically).
    steps : list of dict
        :func:`clce_fem.solvers.relaxation.relax`'s rows: ``pseudo_time`` (1/kPa),
        ``length_strain``, ``diameter_strain``, ``twist_deg`` (deg), ``force_mN`` and
        ``load_mN`` (mN).
    title : str
        Figure title (default: "damped flow at fixed pressure").

    Examples
    --------
    >>> from clce_fem.pictures.curves import plot_relaxation
    >>> steps = [{"pseudo_time": 0.1 * k, "length_strain": -0.01 * k, "diameter_strain": 0.02 * k,
    ...           "twist_deg": 1.0 * k, "force_mN": 10.0**-k, "load_mN": 1.0} for k in range(5)]
    >>> plot_relaxation("flow.png", steps)  # doctest: +SKIP
    """
    t = np.array([s["pseudo_time"] for s in steps])
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    for ax, (key, label) in zip(axes.flat[:3], PANELS[:3], strict=True):
        ax.plot(t, [s[key] for s in steps], "o-", color="k", ms=3, lw=1.2)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    ax = axes.flat[3]
    ax.semilogy(t, [s["force_mN"] for s in steps], "o-", ms=3, color="C3",
                label="out-of-balance force")
    ax.semilogy(t, [s["load_mN"] for s in steps], "-", color="C0", label="pressure load |P dV/du|")
    ax.set_ylabel("force (mN)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    for ax in axes[1]:
        ax.set_xlabel("pseudo-time t / eta (1/kPa)")
    fig.suptitle(title or "damped flow at fixed pressure", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def plot_study(study, path) -> Path:
    """The curves of a reduced-model study beside the paper's observations, written to a PNG.

    Parameters
    ----------
    study : Study
        A :class:`~clce_fem.reduced.study.Study`: inflation, deflation, equilibrium paths.
    path : str or path
        The PNG file.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.pictures.curves import plot_study
    >>> from clce_fem.reduced.study import run
    >>> study = run(make_case("longitudinal", pmax=100.0, dp=20.0), paths=False)
    >>> plot_study(study, "longitudinal.png")  # doctest: +SKIP
    """
    pr = study.case.programme
    title = f"{pr.alignment} ({pr.hand}), {study.kinematics}, model {study.case.material.model}"
    plot_curves(path, {"inflation": study.inflation, "deflation": study.deflation},
                study.branches, observation_points(pr.alignment, pr.hand, pr.twist_density),
                title=title, pmax=study.case.loading.pmax)
    return Path(path)
