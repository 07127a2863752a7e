"""The pressure panels shared by the curve figures: their columns, the snap arrows, the paper's
observations (gold stars) and the atomic writing of a PNG.

:mod:`clce_fem.pictures.curves` (the reduced models' paths and sweeps, the relaxation flow) and
:mod:`clce_fem.pictures.curve_set` (several labelled curves) draw with them.

Examples
--------
>>> from clce_fem.pictures.panels import PANELS
>>> [key for key, _ in PANELS]
['length_strain', 'diameter_strain', 'twist_deg', 'wavelength_nm']
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

#: The four panels of the curve figures: table column and axis label.
PANELS: tuple[tuple[str, str], ...] = (
    ("length_strain", "length strain dL/L0"),
    ("diameter_strain", "outer diameter strain dD/D0"),
    ("twist_deg", "tip rotation (deg)"),
    ("wavelength_nm", "reflection wavelength (nm)"),
)


def save_figure(fig, path: str | os.PathLike) -> None:
    """Write ``fig`` to ``path`` atomically (a temporary file, then a rename) and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or path
        The PNG file.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import matplotlib.pyplot as plt
    >>> from clce_fem.pictures.panels import save_figure
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     save_figure(plt.figure(figsize=(1, 1)), Path(tmp) / "empty.png")
    ...     [p.name for p in Path(tmp).iterdir()]
    ['empty.png']
    """
    tmp = f"{os.fspath(path)}.tmp-{os.getpid()}.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def jump_arrow(ax, jump, key: str, color: str) -> None:
    """A dotted arrow for a snap: from the limit state to where it lands, at its pressure.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel.
    jump : Jump
        A :class:`~clce_fem.reduced.paths.Jump` (``p_critical``, ``from_state``, ``to_state``).
    key : str
        The panel's column.
    color : str
        Matplotlib colour.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from clce_fem.pictures.panels import jump_arrow
    >>> from clce_fem.reduced.paths import Jump
    >>> jump = Jump(77.2, 80.0, {"length_strain": 0.0}, {"length_strain": -0.5}, None, None)
    >>> fig, ax = plt.subplots()
    >>> jump_arrow(ax, jump, "length_strain", "C1")
    >>> ax.texts[0].xy
    (77.2, -0.5)
    >>> plt.close(fig)
    """
    ax.annotate("", xy=(jump.p_critical, jump.to_state[key]),
                xytext=(jump.p_critical, jump.from_state[key]),
                arrowprops=dict(arrowstyle="->", color=color, lw=1.0, ls=":"))


def finish_panel(ax, key: str, label: str, observations, pmax: float | None) -> None:
    """The experiments' points of column ``key`` (gold stars), the label, grid and range.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel.
    key, label : str
        Its column and axis label (one of :data:`PANELS`).
    observations : list of tuple
        :func:`~clce_fem.pictures.curves.observation_points`: those of column ``key`` are drawn.
    pmax : float or None
        Upper end (kPa) of the pressure axis; ``None`` leaves the range to Matplotlib.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from clce_fem.pictures.panels import finish_panel
    >>> fig, ax = plt.subplots()
    >>> finish_panel(ax, "twist_deg", "tip rotation (deg)",
    ...              [("twist_deg", 80.0, -163.0, "before jump")], 100.0)
    >>> ax.get_ylabel(), [float(x) for x in ax.get_xlim()], len(ax.lines)
    ('tip rotation (deg)', [-2.0, 105.0], 1)
    >>> plt.close(fig)
    """
    for col, p, v, _lab in observations:
        if col == key:
            ax.plot(p, v, "*", color="k", ms=11, mfc="gold")
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
    if pmax is not None:
        ax.set_xlim(-0.02 * pmax, 1.05 * pmax)
