"""The frames of a run's pictures: the inflated fibre in its reflection colour, as in the
paper's photos, a montage of frames and an animation.

:class:`Framer` draws one state: the deformed fibre hanging from the clamp (top), seen from the
side in parallel projection, its outer surface lit and coloured by the predicted Bragg
wavelength (:mod:`clce_fem.pictures.colour`), with a scale bar in mm and a label, optionally
white director glyphs. :func:`montage` puts frames side by side, :func:`write_animation` makes a
GIF (and an MP4 with ``ffmpeg``). Rendering is off-screen; without ``DISPLAY`` the VTK wheel's
EGL window (Mesa) is used (``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``), or ``Xvfb``
when VTK has no EGL. What is drawn of a run folder is :mod:`clce_fem.pictures.render`.

Examples
--------
>>> import numpy as np
>>> from clce_fem.pictures.frames import montage
>>> frame = np.zeros((4, 3, 3), dtype=np.uint8)
>>> montage([frame, frame], gap=2).shape
(4, 8, 3)
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from clce_fem.pictures import colour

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
    """The deformed surfaces of a tube along z: the outer one in its colour, and the others.

    Parameters
    ----------
    grid : pyvista.UnstructuredGrid
        A stored step (:class:`clce_fem.pictures.revolve.FieldSeries`): reference points
        (mm), point data ``displacement`` (mm), cell data ``wavelength_nm``.

    Returns
    -------
    outer : pyvista.PolyData
        The faces whose nodes are all at the largest reference radius, moved by the
        displacement, with point colours ``rgb`` from the wavelength.
    others : pyvista.PolyData or None
        The remaining faces (None when there are none).

    Examples
    --------
    >>> from clce_fem.pictures.frames import fibre_surfaces
    >>> outer, others = fibre_surfaces(series.grid(0))  # a FieldSeries   # doctest: +SKIP
    >>> outer.point_data["rgb"].dtype                                 # doctest: +SKIP
    dtype('uint8')
    """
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
    """One off-screen plotter and a fixed view for all frames of a run.

    The fibre along z hangs from the clamp (z = 0 at the top), seen from +y in parallel
    projection, framed to the bounds of all states, a scale bar of a round length below.

    Parameters
    ----------
    bounds : sequence of float
        ``(x0, x1, y0, y1, z0, z1)`` of every deformed state (mm).
    height : int
        Frame height (px); the width follows the fibre's aspect ratio.

    Examples
    --------
    >>> from clce_fem.pictures.frames import Framer
    >>> framer = Framer((-1.0, 1.0, -1.0, 1.0, 0.0, 15.0), height=240)  # doctest: +SKIP
    >>> image = framer.frame(series.grid(0), "P = 0 kPa")             # doctest: +SKIP
    >>> framer.close()                                                # doctest: +SKIP
    """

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
        """The image of one state.

        Parameters
        ----------
        grid : pyvista.UnstructuredGrid
            The state (:func:`fibre_surfaces`).
        label : str
            Written top left.
        glyphs : bool
            White rods along the mean director (``mean_director``) on the outer surface.

        Returns
        -------
        ndarray, shape (h, w, 3)
            uint8 RGB.

        Examples
        --------
        >>> image = framer.frame(series.grid(1), "P = 10 kPa", glyphs=True)  # doctest: +SKIP
        >>> image.shape[0]                                                # doctest: +SKIP
        240
        """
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
        """Close the plotter.

        Examples
        --------
        >>> framer.close()                                                # doctest: +SKIP
        """
        self.plotter.close()


def _save_png(img: np.ndarray, path: Path) -> Path:
    from PIL import Image

    Image.fromarray(img).save(path)
    return path


def montage(images: Sequence[np.ndarray], gap: int = 6) -> np.ndarray:
    """Frames side by side, ``gap`` px of background between them (shorter ones padded).

    Parameters
    ----------
    images : sequence of ndarray
        uint8 RGB frames ``(h, w, 3)``.
    gap : int
        Pixels between frames.

    Returns
    -------
    ndarray

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.pictures.frames import montage
    >>> tall, short = np.zeros((4, 3, 3), np.uint8), np.zeros((2, 5, 3), np.uint8)
    >>> montage([tall, short]).shape
    (4, 14, 3)
    """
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
    """A looping GIF of frames (Pillow), and an MP4 beside it with ``ffmpeg``.

    Parameters
    ----------
    images : sequence of ndarray
        uint8 RGB frames of one size.
    path : Path
        The GIF.
    seconds_per_frame : float
        The frame duration (s).
    mp4 : bool
        Also ``path.with_suffix('.mp4')`` when ``ffmpeg`` is on the PATH.

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from clce_fem.pictures.frames import write_animation
    >>> frames = [np.full((4, 6, 3), 80 * k, np.uint8) for k in range(3)]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     [f.name for f in write_animation(frames, Path(tmp) / "inflation.gif", mp4=False)]
    ['inflation.gif']
    """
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
