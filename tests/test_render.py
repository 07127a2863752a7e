"""Tests of the reflection colours (clce_fem.pictures.colour) and the pictures of a run
(clce_fem.pictures.render).

The render test writes a tiny synthetic run: a tube made from a dolfinx box mesh, with the
functions of ``demos/inflate.py`` (same names and spaces) at two pressures, the wavelength
620 nm at the first and 480 nm at the second.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from clce_fem.pictures import colour
from clce_fem.pictures.frames import BACKGROUND, _nice_bar
from clce_fem.pictures.render import States

# --- colour ----------------------------------------------------------------------------------


@pytest.mark.parametrize(("wavelength", "channel"), [(450.0, 2), (530.0, 1), (620.0, 0)])
def test_band_colour_channel(wavelength, channel):
    rgb = colour.wavelength_to_srgb(wavelength)
    assert rgb.shape == (3,)
    assert np.argmax(rgb) == channel
    assert rgb[channel] > 0.5  # a visible band is bright


def test_near_infrared_is_dark():
    assert colour.wavelength_to_srgb(900.0).max() < 1e-3
    assert colour.wavelength_to_srgb(750.0).max() < 0.05
    dark_red = colour.wavelength_to_srgb(720.0)
    assert np.argmax(dark_red) == 0 and dark_red.max() < 0.35
    assert colour.wavelength_to_srgb(np.nan).max() == 0.0


def test_hue_runs_from_red_to_blue():
    lam = np.arange(620.0, 449.0, -1.0)  # red -> blue
    hue = colour.hue_deg(colour.wavelength_to_srgb(lam))
    assert np.all(np.diff(hue) > 0)  # hue angle grows from red (~15 deg) to blue (~250 deg)
    assert hue[0] < 30 and 230 < hue[-1] < 270


def test_colour_is_vectorised_and_bounded():
    lam = np.linspace(350.0, 950.0, 24).reshape(2, 3, 4)
    rgb = colour.wavelength_to_srgb(lam)
    assert rgb.shape == (2, 3, 4, 3)
    assert rgb.min() >= 0.0 and rgb.max() <= 1.0
    assert np.array_equal(colour.wavelength_to_rgb8(lam), np.round(255 * rgb).astype(np.uint8))
    # one global brightness scale: the brightest band (yellow-green) reaches full scale
    assert math.isclose(colour.wavelength_to_srgb(np.arange(380.0, 781.0)).max(), 1.0,
                        abs_tol=1e-9)


def test_cmf_fit_matches_cie_table():
    # CIE 1931 2-degree values at 450, 555 and 600 nm
    ref = np.array([[0.3362, 0.0380, 1.7721], [0.5121, 1.0000, 0.0057], [1.0622, 0.6310, 0.0008]])
    fit = colour.cmf_xyz([450.0, 555.0, 600.0])
    assert np.abs(fit - ref).max() < 0.02


# --- states of a run (no pyvista needed) ---------------------------------------------------


def _row(p: float, lam: float, path: str = "pressure", stable=None) -> dict:
    return {"pressure_kPa": p, "wavelength_nm": lam, "path": path, "stable": stable}


def test_states_time_is_pressure():
    rows = [_row(0.0, 605.0), _row(5.0, 600.0), _row(10.0, 591.0)]
    s = States([0.0, 5.0, 10.0], rows)
    assert s.pressures == [0.0, 5.0, 10.0]
    assert s.pick([10.0]) == [2]
    assert "591 nm" in s.label(2) and "P = 10 kPa" in s.label(2)
    assert s.pick([7.0]) == [1] and s.pick([88.5]) == [2]  # the nearest stored state


def test_states_time_is_row_on_an_arc_length_path():
    rows = [_row(0.0, 605.0), _row(50.0, 520.0), _row(48.0, 500.0, "arc-length", 0.0),
            _row(50.0, 480.0, "arc-length", 1.0), _row(60.0, 470.0)]
    s = States([0.0, 1.0, 2.0, 3.0, 4.0], rows)
    assert s.pressures == [0.0, 50.0, 48.0, 50.0, 60.0]
    assert s.pick([50.0]) == [1]  # the state of the pressure programme first
    assert s.pick(None) == [0, 1, 4]
    assert "unstable" in s.label(2) and "arc-length" in s.label(2)


def test_scale_bar_is_round():
    assert _nice_bar(13.0) == 2.0
    assert _nice_bar(30.0) == 5.0
    assert _nice_bar(0.9) == 0.2


# --- rendering a synthetic run ---------------------------------------------------------------

RIN, ROUT, LENGTH = 1.0, 1.5, 6.0  # mm


def _write_run(folder, wavelengths=(620.0, 480.0), pressures=(0.0, 10.0)):
    """A tube ``RIN < rho < ROUT``, ``0 < z < LENGTH`` with the fields of a 3D run: radial
    displacement growing with the pressure, a uniform wavelength per step."""
    from mpi4py import MPI

    import basix.ufl
    from dolfinx import fem, io, mesh

    msh = mesh.create_box(MPI.COMM_SELF, [[RIN, 0.0, 0.0], [ROUT, 1.0, LENGTH]], [2, 16, 6],
                          mesh.CellType.tetrahedron)
    x = msh.geometry.x
    rho, phi, z = x[:, 0].copy(), 2 * np.pi * x[:, 1], x[:, 2].copy()
    x[:, 0], x[:, 1], x[:, 2] = rho * np.cos(phi), rho * np.sin(phi), z
    cell = msh.basix_cell()
    V = fem.functionspace(msh, ("Lagrange", 1, (3,)))
    Q = fem.functionspace(msh, ("Lagrange", 1))
    D = fem.functionspace(msh, ("DG", 0))
    Dv = fem.functionspace(msh, basix.ufl.element("DG", cell, 0, shape=(3,)))
    u, p = fem.Function(V, name="displacement"), fem.Function(Q, name="pressure_multiplier")
    n, s = fem.Function(Dv, name="mean_director"), fem.Function(D, name="director_order")
    st, lam = fem.Function(D, name="thickness_stretch"), fem.Function(D, name="wavelength_nm")
    n.interpolate(lambda y: np.stack([-y[1], y[0], 0 * y[2]]) / np.hypot(y[0], y[1]))
    s.x.array[:] = 1.0
    with io.XDMFFile(MPI.COMM_SELF, str(folder / "fields.xdmf"), "w") as f:
        f.write_mesh(msh)
        for P, wl in zip(pressures, wavelengths, strict=True):
            grow = 0.02 * P
            u.interpolate(lambda y, g=grow: np.stack([g * y[0], g * y[1], 0 * y[2]]))
            st.x.array[:] = wl / wavelengths[0]
            lam.x.array[:] = wl
            for fn in (u, p, n, s, st, lam):
                f.write_function(fn, P)


def _dominant_hue(img: np.ndarray) -> float:
    """Median hue (deg) of the saturated, not-dark pixels of an RGB image."""
    rgb = img.reshape(-1, 3).astype(float) / 255
    sat = (rgb.max(axis=1) - rgb.min(axis=1)) / np.maximum(rgb.max(axis=1), 1e-9)
    keep = (sat > 0.5) & (rgb.max(axis=1) > 0.15)
    assert keep.sum() > 500, "no coloured fibre in the image"
    return float(np.median(colour.hue_deg(rgb[keep])))


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    pytest.importorskip("pyvista")
    pytest.importorskip("vtkmodules.vtkIOXdmf2")  # VTK's XDMF reader
    pytest.importorskip("dolfinx")
    from clce_fem.pictures import render

    if not render.can_render():
        pytest.skip("no off-screen OpenGL here")
    run = tmp_path_factory.mktemp("run")
    _write_run(run)
    return run, render.render_run(run, height=240, glyphs=True)


def test_render_writes_frames_montage_and_gif(rendered):
    from PIL import Image

    run, files = rendered
    names = [f.name for f in files]
    assert names[:2] == ["fibre_00_0kPa.png", "fibre_01_10kPa.png"]
    assert "montage.png" in names and "inflation.gif" in names
    frames = [np.asarray(Image.open(f).convert("RGB")) for f in files[:2]]
    h, w, _ = frames[0].shape
    assert h == 240 and w >= 240 and w % 2 == 0 and frames[1].shape == frames[0].shape
    mont = np.asarray(Image.open(run / "render" / "montage.png").convert("RGB"))
    assert mont.shape == (h, 2 * w + 6, 3)
    gif = Image.open(run / "render" / "inflation.gif")
    assert gif.n_frames == 2 and gif.size == (w, h)
    bg = np.array([int(BACKGROUND[k:k + 2], 16) for k in (1, 3, 5)])
    for img in frames:  # not blank: a good part of the picture is not background
        assert (np.abs(img.astype(int) - bg).sum(axis=2) > 30).mean() > 0.05


def test_render_hue_moves_to_blue(rendered):
    from PIL import Image

    _, files = rendered
    red, blue = (_dominant_hue(np.asarray(Image.open(f).convert("RGB"))) for f in files[:2])
    assert red < 40 or red > 340  # 620 nm: orange-red
    assert 170 < blue < 250  # 480 nm: cyan-blue


def test_without_pyvista_render_names_the_extra(tmp_path, monkeypatch, capsys):
    """A missing pyvista is one line naming the `render` extra, exit 2, before any run."""
    import builtins

    from clce_fem.cli import main as cli

    real = builtins.__import__

    def no_pyvista(name, *args, **kwargs):
        if name == "pyvista" or name.startswith("pyvista."):
            raise ImportError("No module named 'vtk'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyvista)
    out = tmp_path / "o"
    assert cli.main(["inflate", "--kinematics", "thickwall", "--render", "--output",
                     str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "pip install -e '.[render]'" in err, err
    assert not out.exists()
