"""Reflection colour of a cholesteric layer: Bragg wavelength (nm) -> sRGB.

A cholesteric film reflects a band of wavelengths around its Bragg wavelength
``lambda = n_ave * pitch`` (docs/model.md section 10). The colour seen is that band, lit by
equal-energy white light, integrated against the CIE 1931 2-degree colour matching functions
and shown in sRGB:

1. band: a Gaussian reflectance of full width at half maximum ``fwhm_nm`` (nm) around the
   Bragg wavelength, peak reflectance ``reflectance`` (0-1);
2. ``XYZ = integral R(lambda) [xbar, ybar, zbar] dlambda / integral ybar dlambda`` (so a perfect
   white reflector has ``Y = 1``), on a 1 nm grid over 360-830 nm;
3. XYZ -> linear sRGB (IEC 61966-2-1 matrix); a colour outside the gamut (every narrow band
   is) has its chroma reduced at constant Oklab lightness and hue (B. Ottosson, "A perceptual
   color space for image processing", 2020) until no channel is negative;
4. one global scale for all wavelengths, so that the brightest band (yellow-green) just reaches
   full scale: relative brightness stays physical, a deep-blue or far-red band is dark and a
   near-infrared one (> ~720 nm) is black;
5. the sRGB transfer curve ("gamma").

The colour matching functions are the multi-lobe piecewise-Gaussian fit of C. Wyman,
P.-P. Sloan and P. Shirley, "Simple Analytic Approximations to the CIE XYZ Color Matching
Functions", Journal of Computer Graphics Techniques 2(2), 1-11 (2013), eq. (2)-(3): within a
few percent of the tabulated CIE 1931 functions, no data tables.

Everything is vectorised: any array shape of wavelengths gives that shape + ``(3,)``.

Examples
--------
>>> from clce_fem.pictures.colour import wavelength_to_rgb8
>>> wavelength_to_rgb8([650.0, 530.0])  # the twisted fibre's red, then green
array([[174,   0,  25],
       [  0, 197, 100]], dtype=uint8)
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Display default (nm) for the width of the reflection band: not a fitted physics input (the
#: band of a cholesteric is ``Delta n * pitch``, a few tens of nm); it only sets how saturated
#: the rendered colour is.
BAND_FWHM_NM: float = 50.0

#: Wyman-Sloan-Shirley (2013) lobes ``(weight, mu nm, sigma below mu nm, sigma above mu nm)``.
_LOBES: dict[str, tuple[tuple[float, float, float, float], ...]] = {
    "x": ((1.056, 599.8, 37.9, 31.0), (0.362, 442.0, 16.0, 26.7), (-0.065, 501.1, 20.4, 26.2)),
    "y": ((0.821, 568.8, 46.9, 40.5), (0.286, 530.9, 16.3, 31.1)),
    "z": ((1.217, 437.0, 11.8, 36.0), (0.681, 459.0, 26.0, 13.8)),
}
#: CIE XYZ -> linear sRGB (D65 primaries), IEC 61966-2-1.
_XYZ_TO_SRGB: NDArray[np.float64] = np.array([[3.2406, -1.5372, -0.4986],
                                              [-0.9689, 1.8758, 0.0415],
                                              [0.0557, -0.2040, 1.0570]])
#: Oklab: linear sRGB -> LMS, and cube-rooted LMS -> Lab (Ottosson 2020).
_OKLAB_M1: NDArray[np.float64] = np.array([[0.4122214708, 0.5363325363, 0.0514459929],
                                           [0.2119034982, 0.6806995451, 0.1073969566],
                                           [0.0883024619, 0.2817188376, 0.6299787005]])
_OKLAB_M2: NDArray[np.float64] = np.array([[0.2104542553, 0.7936177850, -0.0040720468],
                                           [1.9779984951, -2.4285922050, 0.4505937099],
                                           [0.0259040371, 0.7827717662, -0.8086757660]])
_OKLAB_M1_INV, _OKLAB_M2_INV = np.linalg.inv(_OKLAB_M1), np.linalg.inv(_OKLAB_M2)
#: Integration grid (nm) of the reflection band.
_GRID_NM: NDArray[np.float64] = np.arange(360.0, 831.0, 1.0)


def cmf_xyz(wavelength_nm: ArrayLike) -> NDArray[np.float64]:
    """CIE 1931 2-degree colour matching functions (Wyman-Sloan-Shirley multi-lobe fit).

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths (nm), any shape.

    Returns
    -------
    ndarray, shape (..., 3)
        ``[xbar, ybar, zbar]``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.pictures.colour import cmf_xyz
    >>> np.round(cmf_xyz([450.0, 555.0]), 3)  # ybar peaks near 555 nm
    array([[0.344, 0.033, 1.782],
           [0.517, 0.998, 0.006]])
    """
    lam = np.asarray(wavelength_nm, dtype=float)[..., None]
    out = []
    for key in "xyz":
        total = np.zeros(lam.shape[:-1])
        for w, mu, s_lo, s_hi in _LOBES[key]:
            t = (lam[..., 0] - mu) / np.where(lam[..., 0] < mu, s_lo, s_hi)
            total = total + w * np.exp(-0.5 * t * t)
        out.append(total)
    return np.stack(out, axis=-1)


def band_xyz(peak_nm: ArrayLike, fwhm_nm: float = BAND_FWHM_NM,
             reflectance: float = 1.0) -> NDArray[np.float64]:
    """CIE XYZ of a Gaussian reflection band under equal-energy light.

    Parameters
    ----------
    peak_nm : array_like
        Band centres (nm), any shape.
    fwhm_nm : float, default :data:`BAND_FWHM_NM`
        Full width at half maximum (nm), ``> 0``.
    reflectance : float, default 1.0
        Peak reflectance (0-1).

    Returns
    -------
    ndarray, shape (..., 3)
        ``XYZ`` relative to a perfect white reflector (``Y = 1``).

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.pictures.colour import band_xyz
    >>> np.round(band_xyz(555.0), 4)
    array([0.2629, 0.4506, 0.0098])
    """
    if not fwhm_nm > 0:
        raise ValueError(f"fwhm_nm = {fwhm_nm}: allowed > 0 nm")
    peak = np.asarray(peak_nm, dtype=float)
    sigma = fwhm_nm / (2.0 * np.sqrt(2.0 * np.log(2.0)))
    cmf = cmf_xyz(_GRID_NM)  # (n, 3)
    band = reflectance * np.exp(-0.5 * ((_GRID_NM - peak[..., None]) / sigma) ** 2)
    return band @ cmf / cmf[:, 1].sum()


def _oklab_to_linear_rgb(lab: NDArray[np.float64]) -> NDArray[np.float64]:
    lms = (lab @ _OKLAB_M2_INV.T) ** 3
    return lms @ _OKLAB_M1_INV.T


def _to_linear_rgb(xyz: NDArray[np.float64]) -> NDArray[np.float64]:
    """Linear sRGB of ``xyz``. Every narrow band lies outside the sRGB gamut: its chroma is
    reduced at constant Oklab lightness and hue until no channel is negative (40 bisection
    steps), so spectral reds stay red and the hue keeps its order along the spectrum."""
    rgb = xyz @ _XYZ_TO_SRGB.T
    lab = np.cbrt(rgb @ _OKLAB_M1.T) @ _OKLAB_M2.T
    lo, hi = np.zeros(lab.shape[:-1]), np.ones(lab.shape[:-1])
    inside = _oklab_to_linear_rgb(lab).min(axis=-1) >= 0.0
    lo[inside] = 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        trial = lab * np.stack([np.ones_like(mid), mid, mid], axis=-1)
        ok = _oklab_to_linear_rgb(trial).min(axis=-1) >= 0.0
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    out = lab * np.stack([np.ones_like(lo), lo, lo], axis=-1)
    return np.maximum(_oklab_to_linear_rgb(out), 0.0)


@cache
def _full_scale(fwhm_nm: float) -> float:
    """The largest linear channel of any band over 380-780 nm (the global normalisation)."""
    peaks = np.arange(380.0, 781.0, 1.0)
    return float(_to_linear_rgb(band_xyz(peaks, fwhm_nm)).max())


def srgb_encode(linear: ArrayLike) -> NDArray[np.float64]:
    """The sRGB transfer curve ("gamma").

    Parameters
    ----------
    linear : array_like
        Linear values, clipped to [0, 1].

    Returns
    -------
    ndarray
        Encoded values in [0, 1], the shape of ``linear``.

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.pictures.colour import srgb_encode
    >>> np.round(srgb_encode([0.0, 0.002, 0.5, 1.0, 2.0]), 4)
    array([0.    , 0.0258, 0.7354, 1.    , 1.    ])
    """
    c = np.clip(np.asarray(linear, dtype=float), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def wavelength_to_srgb(wavelength_nm: ArrayLike, fwhm_nm: float = BAND_FWHM_NM,
                       reflectance: float = 1.0) -> NDArray[np.float64]:
    """Displayed sRGB of the reflection band centred at a Bragg wavelength.

    Parameters
    ----------
    wavelength_nm : array_like
        Bragg wavelengths (nm), any shape; NaN gives black.
    fwhm_nm : float, default :data:`BAND_FWHM_NM`
        Band width (nm).
    reflectance : float, default 1.0
        Peak reflectance (0-1).

    Returns
    -------
    ndarray, shape (..., 3)
        Gamma-encoded floats in [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> from clce_fem.pictures.colour import wavelength_to_srgb
    >>> np.round(wavelength_to_srgb([450.0, np.nan]), 3)
    array([[0.116, 0.   , 0.747],
           [0.   , 0.   , 0.   ]])
    """
    lam = np.asarray(wavelength_nm, dtype=float)
    bad = ~np.isfinite(lam)
    lin = _to_linear_rgb(band_xyz(np.where(bad, 1e4, lam), fwhm_nm, reflectance))
    lin = lin / _full_scale(float(fwhm_nm))
    lin[bad] = 0.0
    return srgb_encode(lin)


def wavelength_to_rgb8(wavelength_nm: ArrayLike, fwhm_nm: float = BAND_FWHM_NM,
                       reflectance: float = 1.0) -> NDArray[np.uint8]:
    """:func:`wavelength_to_srgb` as 8-bit integers 0-255 (for images and VTK).

    Parameters
    ----------
    wavelength_nm : array_like
        Bragg wavelengths (nm).
    fwhm_nm : float, default :data:`BAND_FWHM_NM`
        Band width (nm).
    reflectance : float, default 1.0
        Peak reflectance (0-1).

    Returns
    -------
    ndarray of uint8, shape (..., 3)
        RGB.

    Examples
    --------
    >>> from clce_fem.pictures.colour import wavelength_to_rgb8
    >>> wavelength_to_rgb8([610.0, 800.0])  # orange; near infrared is black
    array([[255,  95,   0],
           [  0,   0,   0]], dtype=uint8)
    """
    rgb = wavelength_to_srgb(wavelength_nm, fwhm_nm, reflectance)
    return np.round(255.0 * rgb).astype(np.uint8)


def hue_deg(rgb: ArrayLike) -> NDArray[np.float64]:
    """HSV hue of RGB values.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        RGB values, any scale.

    Returns
    -------
    ndarray, shape (...)
        Hue (deg: 0 red, 120 green, 240 blue); NaN for greys.

    Examples
    --------
    >>> from clce_fem.pictures.colour import hue_deg
    >>> hue_deg([[1.0, 0.0, 0.0], [0.5, 0.5, 0.5], [0.0, 0.0, 1.0]])
    array([  0.,  nan, 240.])
    """
    c = np.asarray(rgb, dtype=float)
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    hi, lo = c.max(axis=-1), c.min(axis=-1)
    d = np.where(hi - lo > 0, hi - lo, np.nan)
    h = np.where(hi == r, ((g - b) / d) % 6.0,
                 np.where(hi == g, (b - r) / d + 2.0, (r - g) / d + 4.0))
    return 60.0 * h
