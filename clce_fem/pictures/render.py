"""Pictures of a 3D run: the inflated fibre in its reflection colour, as in the paper's photos.

:func:`render_run` reads a run folder of ``demos/inflate.py`` (``fields.vtkhdf``, or
``fields.xdmf`` + ``.h5`` of older runs; ``results.csv``) and writes into ``<run>/render/``:
``fibre_<k>_<P>kPa.png`` per chosen state ``k`` at pressure ``P`` (kPa) -- the deformed fibre
hanging from the clamp (top), seen from the side in parallel projection, its outer surface lit and
coloured by the predicted Bragg wavelength (:mod:`clce_fem.pictures.colour`), with a scale bar in
mm, the pressure and the mid-length wavelength, optionally white director glyphs; ``montage.png``,
those frames side by side like the paper's photo sequences; ``inflation.gif`` of every stored state
(and ``.mp4`` when ``ffmpeg`` is on the PATH). :func:`curve_figure` draws ``results.csv`` against
the thick-wall and membrane models of the same case and the paper's observations.

Reading: :class:`clce_fem.pictures.revolve.FieldSeries` (the steps of either file as pyvista
grids; an XDMF file through a flat copy, which VTK's XDMF reader can follow). Drawing, off
screen: :mod:`clce_fem.pictures.frames`.

Examples
--------
>>> from clce_fem.pictures.render import can_render, render_run
>>> if can_render():  # off-screen OpenGL works here                # doctest: +SKIP
...     files = render_run("runs/twisted", pressures=[0, 20, 40])
>>> [f.name for f in files][:2]                                     # doctest: +SKIP
['fibre_00_0kPa.png', 'fibre_02_20kPa.png']
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from clce_fem.output.tables import OFF_PATH
from clce_fem.pictures.frames import FRAME_HEIGHT, Framer, _save_png, montage, write_animation
from clce_fem.pictures.revolve import (
    FieldSeries,
    RevolvedSeries,
    is_axisymmetric,
    reads_vtkhdf,
)


def _deformed_bounds(series) -> list[float]:
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for k in range(len(series.times)):
        g = series.grid(k)
        pts = g.points + np.asarray(g.point_data.get("displacement", 0.0))
        lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
    return [lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]]


class States:
    """The stored states of a run: field-file time, pressure (kPa), ``results.csv`` row (or
    None).

    Both time conventions are read: time = row number of ``results.csv`` (needed when an
    arc-length path visits a pressure more than once), and time = pressure (older XDMF files).

    Parameters
    ----------
    times : sequence of float
        The field file's time values.
    rows : sequence of dict
        The rows of ``results.csv``.
    pressures : sequence of float, optional
        The pressures the field file stores (kPa), used when the rows do not match the times
        (default: the times).

    Examples
    --------
    >>> from clce_fem.pictures.render import States
    >>> states = States([0.0, 10.0], [{"pressure_kPa": 0.0}])  # time = pressure (older files)
    >>> states.pressures, states.rows[1]
    ([0.0, 10.0], None)
    """

    def __init__(self, times: Sequence[float], rows: Sequence[dict],
                 pressures: Sequence[float] | None = None) -> None:
        self.times = list(times)
        by_row = len(rows) == len(times) and all(abs(t - k) < 1e-9 for k, t in enumerate(times))
        if by_row:
            self.rows: list[dict | None] = list(rows)
            self.pressures = [r["pressure_kPa"] for r in rows]
        else:  # the first row at each step's pressure
            self.pressures = list(times if pressures is None else pressures)
            self.rows = [next((r for r in rows if abs(r["pressure_kPa"] - p) < 1e-9), None)
                         for p in self.pressures]

    def label(self, k: int) -> str:
        """Frame text of state ``k``: pressure, mid-length wavelength, path and stability.

        Examples
        --------
        >>> from clce_fem.pictures.render import States
        >>> rows = [{"pressure_kPa": p, "wavelength_nm": lam, "path": path, "stable": stable}
        ...         for p, lam, path, stable in ((0.0, 650.0, "pressure", 1.0),
        ...                                      (10.0, 640.0, "arc-length", 0.0),
        ...                                      (20.0, 630.0, "pressure", 1.0))]
        >>> states = States([0.0, 1.0, 2.0], rows)  # time = row of results.csv
        >>> print(states.label(1))
        P = 10 kPa
        640 nm
        arc-length path
        unstable
        """
        row = self.rows[k] or {}
        text = f"P = {self.pressures[k]:.3g} kPa"
        lam = row.get("wavelength_nm")
        if isinstance(lam, float) and math.isfinite(lam):
            text += f"\n{lam:.0f} nm"
        if row.get("path") in OFF_PATH:
            text += f"\n{row['path']} path"
        if row.get("stable") == 0.0:
            text += "\nunstable"
        return text

    def pick(self, pressures: Sequence[float] | None, most: int = 7) -> list[int]:
        """The states to draw.

        Parameters
        ----------
        pressures : sequence of float or None
            Pressures (kPa): for each the stored state nearest to it (a state of the pressure
            programme preferred to an arc-length path point at the same pressure); ``None``:
            ``most`` states spread over the programme.
        most : int
            The number of states without ``pressures``.

        Returns
        -------
        list of int

        Examples
        --------
        >>> from clce_fem.pictures.render import States
        >>> rows = [{"pressure_kPa": p, "wavelength_nm": lam, "path": path, "stable": stable}
        ...         for p, lam, path, stable in ((0.0, 650.0, "pressure", 1.0),
        ...                                      (10.0, 640.0, "arc-length", 0.0),
        ...                                      (20.0, 630.0, "pressure", 1.0))]
        >>> states = States([0.0, 1.0, 2.0], rows)  # time = row of results.csv
        >>> states.pick(None), states.pick([10.0]), states.pick([17.5])
        ([0, 2], [1], [2])
        """
        onpath = [k for k, r in enumerate(self.rows) if (r or {}).get("path") not in OFF_PATH]
        if pressures is None:
            pool = onpath or list(range(len(self.times)))
            idx = np.unique(np.round(np.linspace(0, len(pool) - 1, min(most, len(pool)))))
            return [pool[int(i)] for i in idx]
        chosen = []
        for p in pressures:
            gap = np.abs(np.asarray(self.pressures, dtype=float) - p)
            hits = np.flatnonzero(gap <= gap.min() + 1e-6 * max(1.0, abs(p)))
            chosen.append(next((int(k) for k in hits if k in onpath), int(hits[0])))
        return chosen


def render_run(run_dir: str | os.PathLike, pressures: Sequence[float] | None = None,
               montage_image: bool = True, animation: bool = True, glyphs: bool = False,
               output: str | os.PathLike | None = None, height: int = FRAME_HEIGHT
               ) -> list[Path]:
    """Render the run in ``run_dir`` (3D, or axisymmetric revolved; the module docstring).

    Parameters
    ----------
    run_dir : path
        The run folder.
    pressures : sequence of float, optional
        The stored states to draw as PNGs ``fibre_<state>_<P>kPa.png`` and in the montage
        (kPa; default: up to seven spread over the pressure programme).
    montage_image, animation, glyphs : bool
        Also ``montage.png``; also ``inflation.gif`` (and ``.mp4``) of every stored state;
        director glyphs on the frames.
    output : path, optional
        The folder (default ``<run_dir>/render``).
    height : int
        Frame height (px).

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ValueError
        Without pyvista (:func:`missing_pyvista`).

    Examples
    --------
    >>> from clce_fem.pictures.render import render_run
    >>> files = render_run("runs/twisted", [0, 40], animation=False)  # doctest: +SKIP
    >>> [f.name for f in files]                                       # doctest: +SKIP
    ['fibre_00_0kPa.png', 'fibre_04_40kPa.png', 'montage.png']
    """
    from clce_fem.output.tables import read_csv

    run_dir = Path(run_dir)
    why = missing_pyvista()
    if why is not None:
        raise ValueError(why)
    out = Path(output) if output is not None else run_dir / "render"
    out.mkdir(parents=True, exist_ok=True)
    csv = run_dir / "results.csv"
    rows = read_csv(csv) if csv.exists() else []
    files: list[Path] = []
    path = run_dir / "fields.vtkhdf"
    usable = path.exists() and reads_vtkhdf()  # an older VTK reads the XDMF only
    fields = FieldSeries(path if usable else run_dir / "fields.xdmf", rows or None)
    with RevolvedSeries(fields) if is_axisymmetric(run_dir) else fields as series:
        states = States(series.times, rows, series.pressures)
        chosen = states.pick(pressures)
        for p, k in zip(pressures or [], chosen, strict=False):
            if abs(states.pressures[k] - p) > 1e-6 * max(1.0, abs(p)):
                print(f"  {p:g} kPa is not a stored state: drawing the nearest, "
                      f"{states.pressures[k]:g} kPa")
        framer = Framer(_deformed_bounds(series), height)
        try:
            images: dict[int, np.ndarray] = {}
            for k in range(len(series.times)) if animation else chosen:
                images[k] = framer.frame(series.grid(k), states.label(k), glyphs)
        finally:
            framer.close()
    for k in chosen:
        name = f"fibre_{k:02d}_{states.pressures[k]:g}kPa.png"
        files.append(_save_png(images[k], out / name))
    if montage_image and len(chosen) > 1:
        files.append(_save_png(montage([images[k] for k in chosen]), out / "montage.png"))
    if animation:
        files += write_animation([images[k] for k in sorted(images)], out / "inflation.gif")
    return files


def curve_figure(run_dir: str | os.PathLike, path: str | os.PathLike | None = None,
                 paths: bool = True) -> Path:
    """The curves of a finite-element run against the reduced models of the same case.

    ``results.csv`` against the thick-wall (equilibrium paths and sweep) and membrane (sweep)
    models and the paper's observations: four panels vs pressure (kPa), titled and labelled
    with the run's kinematics (3D or axisymmetric, from ``run.json``) and its sample
    (:func:`sample_name`).

    Parameters
    ----------
    run_dir : path
        The run folder (``results.csv``, ``run.json``).
    path : path, optional
        The PNG (default ``<run_dir>/curves.png``).
    paths : bool
        Also the thick-wall model's equilibrium paths.

    Returns
    -------
    Path

    Examples
    --------
    >>> from clce_fem.pictures.render import curve_figure
    >>> curve_figure("runs/twisted").name                             # doctest: +SKIP
    'curves.png'
    """
    from dataclasses import replace

    from clce_fem.model.params import Loading
    from clce_fem.output.checkpoint import case_from_record
    from clce_fem.output.tables import read_csv
    from clce_fem.pictures.curves import observation_points, plot_curves
    from clce_fem.reduced.paths import Sweep
    from clce_fem.reduced.study import run

    run_dir = Path(run_dir)
    rows = read_csv(run_dir / "results.csv")
    record = json.loads((run_dir / "run.json").read_text())
    stored = case_from_record(record["case"])  # Case.to_dict() of the run
    pr, lo = record["case"]["programme"], stored.loading
    pmax = max(lo.pmax, max(r["pressure_kPa"] for r in rows))
    case = replace(stored, loading=Loading(pmax, min(lo.dp, pmax / 10), lo.tip_load))
    thick = run(case, "thickwall", paths=paths)
    memb = run(case, "membrane", paths=False)
    path = Path(path) if path is not None else run_dir / "curves.png"
    mesh = record.get("mesh", {}).get("cells")
    kind = {"3d": "3D"}.get(record.get("kinematics", "3d"), record.get("kinematics"))
    sample = sample_name(pr)
    label = f"{kind} FE, {sample}" + (f" ({mesh} cells)" if mesh else "")
    seen = [o for o in observation_points(pr["alignment"], pr["hand"], pr["twist_density"])
            if o[1] <= 1.05 * pmax]  # (the others would only stretch the axes)
    plot_curves(path, {"thick wall": thick.inflation, "membrane": memb.inflation},
                thick.branches, seen,
                title=f"{sample} ({pr['hand']}), model {case.material.model}: {kind} run "
                      f"{run_dir.name} vs reduced models",
                pmax=pmax, fem={label: Sweep(rows=rows)}, fem_jumps=record.get("jumps", []))
    return path


def sample_name(programme: dict) -> str:
    """The name of the sample a run's programme (run.json's ``case["programme"]``) is.

    One of the paper's samples (:data:`~clce_fem.model.presets.SAMPLES`) where its twist
    density and bias angle are the sample's, else the alignment (with the twist density of a
    twisted fibre that is not the alignment's own).

    Examples
    --------
    >>> from clce_fem import make_case
    >>> from clce_fem.pictures.render import sample_name
    >>> sample_name(make_case("twisted9").to_dict()["programme"])
    'twisted9'
    >>> sample_name(make_case("twisted", twist_density=12.0).to_dict()["programme"])
    'twisted, 12 deg/mm'
    >>> sample_name(make_case("twisted").to_dict()["programme"])
    'twisted'
    """
    from clce_fem.model.presets import SAMPLES, TWIST_DENSITY_DEG_PER_MM

    def same(a, b) -> bool:
        return (a is None) == (b is None) and (a is None or math.isclose(a, b, rel_tol=1e-9))

    align, density = programme["alignment"], programme.get("twist_density")
    for name, values in SAMPLES.items():
        if (len(values) > 1 and values["alignment"] == align
                and same(values.get("twist_density"), density)
                and same(values.get("theta0"), programme.get("theta0"))):
            return name
    own = same(density, TWIST_DENSITY_DEG_PER_MM) and programme.get("theta0") is None
    return align if align != "twisted" or own else f"{align}, {density:g} deg/mm"


def render_after_run(run_dir: str | os.PathLike,
                     progress: Callable[[str], None] = print) -> list[Path]:
    """The hook for the end of a run (``--render``): :func:`render_run` and
    :func:`curve_figure` into ``<run_dir>/render``.

    A failure is reported through ``progress`` in one line and returns no files: the run's own
    results are already saved.

    Examples
    --------
    >>> import tempfile
    >>> from clce_fem.pictures.render import render_after_run
    >>> with tempfile.TemporaryDirectory() as empty:
    ...     render_after_run(empty)
    render: failed (FileNotFoundError: ...fields.xdmf'); the run's files are kept
    []
    """
    out = Path(run_dir) / "render"
    try:
        files = render_run(run_dir)
        files.append(curve_figure(run_dir, out / "curves.png"))
    except Exception as err:  # noqa: BLE001 - pictures must never fail a finished run
        progress(f"render: failed ({type(err).__name__}: {err}); the run's files are kept")
        return []
    progress(f"render: {len(files)} files in {out}")
    return files


def missing_pyvista() -> str | None:
    """Why the pictures cannot be drawn here (pyvista or its VTK is not installed), in one line,
    or None.

    Examples
    --------
    >>> from clce_fem.pictures.render import missing_pyvista
    >>> missing_pyvista() is None or "render" in missing_pyvista()
    True
    """
    try:
        import pyvista  # noqa: F401
    except ImportError as err:
        return (f"the pictures need pyvista, which is not installed here ({err}): install "
                "the render extra, pip install -e '.[render]' (make venv does)")
    return None


def can_render(timeout: float = 60.0) -> bool:
    """Whether off-screen rendering works here (tried in a subprocess, which a crashing
    OpenGL driver cannot take down with it).

    Parameters
    ----------
    timeout : float
        Seconds the try may take.

    Examples
    --------
    >>> from clce_fem.pictures.render import can_render
    >>> can_render() in (True, False)                                 # doctest: +SKIP
    True
    """
    code = ("from clce_fem.pictures.frames import _offscreen; _offscreen(); import pyvista as pv; "
            "p = pv.Plotter(off_screen=True, window_size=(64, 64)); p.add_mesh(pv.Sphere()); "
            "import sys; sys.exit(0 if p.screenshot(return_img=True).std() > 0 else 1)")
    here = str(Path(__file__).resolve().parents[2])  # clce_fem importable in the child
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (here, os.environ.get("PYTHONPATH")) if p)}
    try:
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, env=env,
                             timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return res.returncode == 0
