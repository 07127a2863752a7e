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
grids; an XDMF file through a flat copy, which VTK's XDMF reader can follow).
Rendering is off-screen; without ``DISPLAY`` the VTK wheel's EGL window (Mesa) is used
(``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``), or ``Xvfb`` when VTK has no EGL.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from clce_fem.pictures import colour
from clce_fem.pictures.revolve import FieldSeries, RevolvedSeries, is_axisymmetric

#: Frame height (px) of the fibre images; widths follow the fibre's aspect ratio.
FRAME_HEIGHT: int = 720
BACKGROUND: str = "#161616"
#: Colour of the faces that are not the outer surface (end faces, the plug, the bore).
OTHER_FACES: str = "#7a7a7a"


def _offscreen() -> None:
    """Select an off-screen OpenGL window that works on a machine without a display."""
    import pyvista

    pyvista.OFF_SCREEN = True
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        if "VTK_DEFAULT_OPENGL_WINDOW" not in os.environ:
            from vtkmodules import vtkRenderingOpenGL2 as gl

            if hasattr(gl, "vtkEGLRenderWindow"):
                os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = "vtkEGLRenderWindow"
            elif shutil.which("Xvfb"):  # pragma: no cover - system VTK without EGL
                pyvista.start_xvfb()


def _surface(ds):
    """``ds.extract_surface()`` without pyvista >= 0.47's deprecation warning."""
    try:
        return ds.extract_surface(algorithm=None)
    except TypeError:  # pyvista < 0.47 has no ``algorithm``
        return ds.extract_surface()


def fibre_surfaces(grid):
    """``(outer, others)`` deformed surfaces of a tube along z: the outer surface (faces whose
    nodes are all at the largest reference radius) with point colours ``rgb`` from the
    wavelength, and the remaining faces (None when there are none)."""
    surf = _surface(grid)
    rho = np.hypot(surf.points[:, 0], surf.points[:, 1])
    if "displacement" in surf.point_data:
        surf.points = surf.points + np.asarray(surf.point_data["displacement"])
    is_outer = np.all(rho[surf.regular_faces] >= (1 - 1e-3) * rho.max(), axis=1)
    if not is_outer.any():
        is_outer[:] = True
    outer = _surface(surf.extract_cells(np.flatnonzero(is_outer)))
    lam = outer.cell_data_to_point_data()["wavelength_nm"]
    outer.point_data["rgb"] = colour.wavelength_to_rgb8(lam)
    others = None if is_outer.all() else _surface(surf.extract_cells(np.flatnonzero(~is_outer)))
    return outer, others


def _nice_bar(length_mm: float) -> float:
    """A round scale-bar length (mm) of about a quarter of ``length_mm``."""
    target = max(length_mm / 4, 1e-9)
    base = 10.0 ** math.floor(math.log10(target))
    return max(m * base for m in (1, 2, 5) if m * base <= target)


class Framer:
    """One off-screen plotter and a fixed view for all frames of a run: the fibre along z
    hanging from the clamp (z = 0 at the top), seen from +y in parallel projection, framed
    to the bounds (mm) of all states."""

    def __init__(self, bounds: Sequence[float], height: int = FRAME_HEIGHT) -> None:
        import pyvista

        _offscreen()
        x0, x1, _, _, z0, z1 = bounds
        self.bounds = bounds
        self.bar = _nice_bar(z1 - z0)
        pad = 0.12 * (z1 - z0)  # above: the label; below: the scale bar
        self.view_h = (z1 - z0) + 2 * pad
        view_w = max(x1 - x0 + pad, 2.2 * self.bar)
        width = int(max(240, round(height * view_w / self.view_h))) // 2 * 2
        self.centre = (0.5 * (x0 + x1), 0.5 * (bounds[2] + bounds[3]), 0.5 * (z0 + z1))
        self.plotter = pyvista.Plotter(off_screen=True, window_size=(width, height // 2 * 2))
        self.plotter.set_background(BACKGROUND)

    def frame(self, grid, label: str = "", glyphs: bool = False) -> np.ndarray:
        """The image (``(h, w, 3)`` uint8) of one state, ``label`` written top left."""
        import pyvista

        pl = self.plotter
        pl.clear_actors()  # (``clear`` would also remove the lights)
        outer, others = fibre_surfaces(grid)
        pl.add_mesh(outer, scalars="rgb", rgb=True, smooth_shading=True, ambient=0.2,
                    diffuse=0.8, specular=0.3, specular_power=15.0)
        if others is not None:
            pl.add_mesh(others, color=OTHER_FACES, smooth_shading=False)
        if glyphs and "mean_director" in outer.cell_data:
            step = max(1, outer.n_cells // 250)
            pts = pyvista.PolyData(outer.cell_centers().points[::step])
            pts["n"] = np.asarray(outer.cell_data["mean_director"])[::step]
            size = 0.12 * (self.bounds[1] - self.bounds[0])
            rod = pyvista.Cylinder(radius=0.06 * size, height=size, resolution=8)
            pl.add_mesh(pts.glyph(orient="n", scale=False, factor=1.0, geom=rod),
                        color="white")
        x0, x1, _, _, z0, z1 = self.bounds
        ybar, zbar = self.bounds[3], z1 + 0.06 * (z1 - z0)
        xa = self.centre[0] - 0.5 * self.bar
        pl.add_mesh(pyvista.Line((xa, ybar, zbar), (xa + self.bar, ybar, zbar)),
                    color="white", line_width=4)
        pl.add_point_labels(np.array([[self.centre[0], ybar, zbar + 0.015 * (z1 - z0)]]),
                            [f"{self.bar:g} mm"], shape=None, show_points=False,
                            text_color="white", font_size=13, always_visible=True,
                            justification_horizontal="center", justification_vertical="top")
        pl.add_text(label, position="upper_left", font_size=11, color="white")
        dist = 10 * (z1 - z0)
        c = self.centre
        pl.camera_position = [(c[0], c[1] + dist, c[2]), c, (0.0, 0.0, -1.0)]
        pl.enable_parallel_projection()
        pl.camera.parallel_scale = 0.5 * self.view_h
        pl.render()
        return np.asarray(pl.screenshot(return_img=True))[..., :3].copy()

    def close(self) -> None:
        self.plotter.close()


def _deformed_bounds(series) -> list[float]:
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for k in range(len(series.times)):
        g = series.grid(k)
        pts = g.points + np.asarray(g.point_data.get("displacement", 0.0))
        lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
    return [lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]]


def _save_png(img: np.ndarray, path: Path) -> Path:
    from PIL import Image

    Image.fromarray(img).save(path)
    return path


def montage(images: Sequence[np.ndarray], gap: int = 6) -> np.ndarray:
    """Frames of equal height side by side, ``gap`` px of background between them."""
    h = max(i.shape[0] for i in images)
    bg = np.array([int(BACKGROUND[k:k + 2], 16) for k in (1, 3, 5)], dtype=np.uint8)
    cols = []
    for k, img in enumerate(images):
        if k:
            cols.append(np.broadcast_to(bg, (h, gap, 3)))
        pad = np.broadcast_to(bg, (h - img.shape[0], img.shape[1], 3))
        cols.append(np.concatenate([img, pad]))
    return np.concatenate(cols, axis=1)


def write_animation(images: Sequence[np.ndarray], path: Path, seconds_per_frame: float = 0.5,
                    mp4: bool = True) -> list[Path]:
    """A looping GIF of ``images`` at ``path`` (Pillow), and ``path.with_suffix('.mp4')`` when
    ``mp4`` and ``ffmpeg`` is on the PATH. Returns the files written."""
    from PIL import Image

    frames = [Image.fromarray(i) for i in images]
    frames[0].save(path, save_all=True, append_images=frames[1:],
                   duration=int(1000 * seconds_per_frame), loop=0)
    out = [path]
    ffmpeg = shutil.which("ffmpeg")
    if mp4 and ffmpeg:
        h, w = images[0].shape[:2]
        movie = path.with_suffix(".mp4")
        cmd = [ffmpeg, "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
               "-s", f"{w}x{h}", "-r", f"{1 / seconds_per_frame:g}", "-i", "-",
               "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", "-r", "25",
               str(movie)]
        data = b"".join(np.ascontiguousarray(i).tobytes() for i in images)
        if subprocess.run(cmd, input=data, check=False).returncode == 0:
            out.append(movie)
    return out


class States:
    """The stored states of a run: field-file time, pressure (kPa), ``results.csv`` row (or
    None).

    Both time conventions are read: time = row number of ``results.csv`` (needed when an
    arc-length path visits a pressure more than once), and time = pressure (older XDMF files).
    ``pressures`` (kPa), the ones the field file stores, are used when the rows do not match
    the times (default: the times)."""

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
        """Frame text of state ``k``: pressure, mid-length wavelength, path and stability."""
        row = self.rows[k] or {}
        text = f"P = {self.pressures[k]:.3g} kPa"
        lam = row.get("wavelength_nm")
        if isinstance(lam, float) and math.isfinite(lam):
            text += f"\n{lam:.0f} nm"
        if row.get("path") == "arc-length":
            text += "\narc-length path"
        if row.get("stable") == 0.0:
            text += "\nunstable"
        return text

    def pick(self, pressures: Sequence[float] | None, most: int = 7) -> list[int]:
        """State indices matching ``pressures`` (kPa; a state of the pressure programme is
        preferred to an arc-length path point), or ``most`` spread over the programme."""
        onpath = [k for k, r in enumerate(self.rows) if (r or {}).get("path") != "arc-length"]
        if pressures is None:
            pool = onpath or list(range(len(self.times)))
            idx = np.unique(np.round(np.linspace(0, len(pool) - 1, min(most, len(pool)))))
            return [pool[int(i)] for i in idx]
        chosen = []
        for p in pressures:
            hits = [k for k, q in enumerate(self.pressures)
                    if abs(q - p) <= 1e-6 * max(1.0, abs(p))]
            if not hits:
                stored = ", ".join(f"{q:g}" for q in self.pressures)
                raise ValueError(f"pressure {p:g} kPa is not a stored state; stored: {stored}")
            chosen.append(next((k for k in hits if k in onpath), hits[0]))
        return chosen


def render_run(run_dir: str | os.PathLike, pressures: Sequence[float] | None = None,
               montage_image: bool = True, animation: bool = True, glyphs: bool = False,
               output: str | os.PathLike | None = None, height: int = FRAME_HEIGHT
               ) -> list[Path]:
    """Render the run in ``run_dir`` (see the module docstring); returns the files written.

    ``pressures`` (kPa): the stored states to draw as PNGs ``fibre_<state>_<P>kPa.png`` and in
    the montage (default: up to seven spread over the pressure programme); ``output``: folder
    (default ``<run_dir>/render``); ``height``: frame height in px. A pressure that is not a
    stored state raises ``ValueError``.
    """
    from clce_fem.output.tables import read_csv

    run_dir = Path(run_dir)
    out = Path(output) if output is not None else run_dir / "render"
    out.mkdir(parents=True, exist_ok=True)
    csv = run_dir / "results.csv"
    rows = read_csv(csv) if csv.exists() else []
    files: list[Path] = []
    path = run_dir / "fields.vtkhdf"
    fields = FieldSeries(path if path.exists() else run_dir / "fields.xdmf", rows or None)
    with RevolvedSeries(fields) if is_axisymmetric(run_dir) else fields as series:
        states = States(series.times, rows, series.pressures)
        chosen = states.pick(pressures)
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
    """``results.csv`` of a 3D run against the thick-wall (equilibrium paths and sweep) and
    membrane (sweep) models of the same case and the paper's observations: four panels vs
    pressure (kPa), written to ``path`` (default ``<run_dir>/curves.png``)."""
    from clce_fem.model.params import Case, Geometry, Loading, Material, Programme
    from clce_fem.output.tables import read_csv
    from clce_fem.pictures.curves import observation_points, plot_curves
    from clce_fem.reduced.paths import Sweep
    from clce_fem.reduced.study import run

    run_dir = Path(run_dir)
    rows = read_csv(run_dir / "results.csv")
    record = json.loads((run_dir / "run.json").read_text())
    c = record["case"]  # Case.to_dict() of the run
    m, pr, lo = c["material"], c["programme"], c["loading"]
    pmax = max(lo["pmax"], max(r["pressure_kPa"] for r in rows))
    case = Case(Geometry(**c["geometry"]), Material(**m), Programme(**pr),
                Loading(pmax, min(lo["dp"], pmax / 10), lo["tip_load"]), c["wavelength0"])
    thick = run(case, "thickwall", paths=paths)
    memb = run(case, "membrane", paths=False)
    path = Path(path) if path is not None else run_dir / "curves.png"
    mesh = record.get("mesh", {}).get("cells")
    label = f"3D FE ({mesh} cells)" if mesh else "3D FE"
    seen = [o for o in observation_points(pr["alignment"], pr["hand"], pr["twist_density"])
            if o[1] <= 1.05 * pmax]  # (the others would only stretch the axes)
    plot_curves(path, {"thick wall": thick.inflation, "membrane": memb.inflation},
                thick.branches, seen,
                title=f"{pr['alignment']} ({pr['hand']}), model {m['model']}: 3D run "
                      f"{run_dir.name} vs reduced models",
                pmax=pmax, fem={label: Sweep(rows=rows)}, fem_jumps=record.get("jumps", []))
    return path


def render_after_run(run_dir: str | os.PathLike,
                     progress: Callable[[str], None] = print) -> list[Path]:
    """The hook for the end of a 3D run (``--render``): :func:`render_run` and
    :func:`curve_figure` into ``<run_dir>/render``. A failure is reported through
    ``progress`` in one line and returns no files: the run's own results are already saved."""
    out = Path(run_dir) / "render"
    try:
        files = render_run(run_dir)
        files.append(curve_figure(run_dir, out / "curves.png"))
    except Exception as err:  # noqa: BLE001 - pictures must never fail a finished run
        progress(f"render: failed ({type(err).__name__}: {err}); the run's files are kept")
        return []
    progress(f"render: {len(files)} files in {out}")
    return files


def can_render(timeout: float = 60.0) -> bool:
    """Whether off-screen rendering works here (tried in a subprocess, which a crashing
    OpenGL driver cannot take down with it)."""
    code = ("from clce_fem.pictures.render import _offscreen; _offscreen(); import pyvista as pv; "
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
