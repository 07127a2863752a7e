"""Several labelled curves in the four pressure panels: e.g. a programmed fibre against the
prescribed-profile one, or a reduced model against a 3D run (:func:`plot_curve_set`).

Examples
--------
>>> from clce_fem.pictures.curve_set import Curve
>>> Curve("membrane", [{"pressure_kPa": 0.0, "length_strain": 0.0}]).style
{}
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from clce_fem.pictures.panels import PANELS, finish_panel, jump_arrow, save_figure  # noqa: E402
from clce_fem.reduced.paths import Jump, Sweep  # noqa: E402


@dataclass
class Curve:
    """One labelled curve of :func:`plot_curve_set`.

    Parameters
    ----------
    label : str
        Legend entry.
    rows : list of dict
        Rows with ``pressure_kPa`` (kPa) and any of the
        :data:`~clce_fem.pictures.panels.PANELS` columns; the curve is drawn only in the panels
        whose column its rows have.
    style : dict
        Matplotlib keywords.
    jumps : list of Jump
        Snaps of a pressure-controlled sweep (dotted arrows).
    ballooning : dict or None
        A sweep's ballooning record (a red star).

    Examples
    --------
    >>> from clce_fem.pictures.curve_set import Curve
    >>> curve = Curve("3D", [{"pressure_kPa": 0.0, "twist_deg": 0.0}], {"color": "k"})
    >>> curve.label, curve.jumps, curve.ballooning
    ('3D', [], None)
    """

    label: str
    rows: list[dict]
    style: dict = field(default_factory=dict)
    jumps: list[Jump] = field(default_factory=list)
    ballooning: dict | None = None

    @classmethod
    def of_sweep(cls, label: str, sweep: Sweep, **style) -> Curve:
        """A curve of a pressure-controlled sweep: its rows, jumps and ballooning.

        Parameters
        ----------
        label : str
            Legend entry.
        sweep : Sweep
            The sweep.
        **style
            Matplotlib keywords.

        Returns
        -------
        Curve
            The curve.

        Examples
        --------
        >>> from clce_fem.model.params import make_case
        >>> from clce_fem.pictures.curve_set import Curve
        >>> from clce_fem.reduced.membrane import MembraneModel
        >>> from clce_fem.reduced.paths import pressure_sweep
        >>> sweep = pressure_sweep(MembraneModel(make_case("longitudinal")), [0.0, 40.0, 80.0])
        >>> curve = Curve.of_sweep("membrane", sweep, ls="--")
        >>> len(curve.rows), len(curve.jumps), curve.style
        (3, 1, {'ls': '--'})
        """
        return cls(label, sweep.rows, style, list(sweep.jumps), sweep.ballooning)


def plot_curve_set(path: str | os.PathLike, curves: list[Curve],
                   observations: list[tuple[str, float, float, str]] = (),
                   title: str = "", pmax: float | None = None) -> None:
    """The four panels of :data:`~clce_fem.pictures.panels.PANELS` for several labelled curves.

    Each against pressure: e.g. a programmed fibre against the prescribed-profile one, or a 3D run.

    Parameters
    ----------
    path : str or path
        The PNG file (written atomically).
    curves : list of Curve
        The curves.
    observations : list of tuple
        :func:`~clce_fem.pictures.curves.observation_points` (gold stars).
    title : str
        Figure title.
    pmax : float, optional
        Upper end (kPa) of the pressure axis.

    Examples
    --------
    >>> from clce_fem.pictures.curve_set import Curve, plot_curve_set
    >>> from clce_fem.model.params import make_case
    >>> from clce_fem.reduced.membrane import MembraneModel
    >>> from clce_fem.reduced.paths import pressure_sweep
    >>> sweep = pressure_sweep(MembraneModel(make_case("longitudinal")), [0.0, 40.0, 80.0])
    >>> plot_curve_set("compare.png", [Curve.of_sweep("membrane", sweep)])  # doctest: +SKIP
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True)
    for ax, (key, label) in zip(axes.flat, PANELS, strict=True):
        for k, c in enumerate(curves):
            rows = [r for r in c.rows if r.get(key) is not None]
            if not rows:
                continue
            style = {"color": f"C{k}", "marker": "o", "ms": 3.5, "lw": 1.2, **c.style}
            ax.plot([r["pressure_kPa"] for r in rows], [r[key] for r in rows],
                    label=c.label, **style)
            for j in c.jumps:
                if key in j.from_state and key in j.to_state:
                    ends = [j.from_state[key], j.to_state[key]]
                    ax.plot([j.p_critical] * 2, ends, alpha=0)  # inside the axis limits
                    jump_arrow(ax, j, key, style["color"])
            if c.ballooning is not None and key in c.ballooning["from_state"]:
                ax.plot(c.ballooning["p_critical"], c.ballooning["from_state"][key], "*",
                        color=style["color"], mec="C3", ms=12)
        finish_panel(ax, key, label, observations, pmax)
    for ax in axes[1]:
        ax.set_xlabel("pressure (kPa)")
    handles, seen = [], set()
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in seen:
                seen.add(lab)
                handles.append(h)
    handles += [plt.Line2D([], [], color="w", mec="C3", marker="*", ms=10, ls="",
                           label="ballooning (last stable state)"),
                plt.Line2D([], [], color="k", ls=":", label="snap (jump)"),
                plt.Line2D([], [], color="k", marker="*", mfc="gold", ls="",
                           label="experiment (paper)")]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 0.97))
    save_figure(fig, path)
