"""Run parameters: geometry, material, director programme and loading, with input checks.

Every check raises :class:`ParameterError` with one line naming the parameter, the value and the
allowed range, before any mesh is built. Units: mm, kPa, mN, rad (``*_deg`` names in degrees).

:func:`make_case` builds a :class:`Case` from the paper's samples and any override. The classes
are defined in :mod:`clce_fem.model.case` and the error in :mod:`clce_fem.model.checks`; import
them from here.
"""

from __future__ import annotations

import math

from clce_fem.model import presets
from clce_fem.model.case import MAX_PRESSURE_LEVELS
from clce_fem.model.checks import _check, _finite

# The re-exports, in the order the API page (docs/api/params.md) shows them: their import order.
# isort: off
from clce_fem.model.checks import ParameterError
from clce_fem.model.case import Geometry, Material, Programme, Loading, Case
# isort: on

__all__ = ["MAX_PRESSURE_LEVELS", "ParameterError", "Geometry", "Material", "Programme",
           "Loading", "Case", "make_case"]


#: The programme parameters that only some alignments use: given for another one, they would
#: change nothing (a left-handed longitudinal fibre is the same fibre), so they are refused.
ONLY_FOR: dict[str, tuple[str, ...]] = {
    "hand": ("twisted",), "twist_density": ("twisted",),
    "theta0": ("longitudinal", "circumferential", "twisted"),
    "delta": ("longitudinal", "circumferential", "twisted"),
}


def check_effect(alignment: str, name: str, value: object) -> None:
    """Refuse a programme parameter that the ``alignment`` has no use for.

    Parameters
    ----------
    alignment : str
        One of :data:`~clce_fem.model.presets.ALIGNMENTS`.
    name : str
        The parameter (a key of :data:`ONLY_FOR`; others always have an effect).
    value : object
        Its value; ``None`` (not given) is always accepted.

    Raises
    ------
    ParameterError
        If it is given for an alignment that does not use it.

    Examples
    --------
    >>> from clce_fem.model.params import check_effect
    >>> check_effect("twisted", "twist_density", 9.0)
    >>> try:
    ...     check_effect("longitudinal", "twist_density", 9.0)
    ... except ValueError as err:
    ...     print(str(err)[:51])
    twist_density = 9.0 has no effect on a longitudinal
    """
    users = ONLY_FOR.get(name)
    if value is None or users is None or alignment in users:
        return
    which = " or ".join(f"the {a}" for a in users)
    also = " (alignment twisted, twisted9 or twisted18)" if users == ("twisted",) else ""
    raise ParameterError(f"{name} = {value!r} has no effect on a {alignment} fibre: it is a "
                         f"parameter of {which} fibre{also}")


def make_case(alignment: str = "twisted", *, hand: str | None = None,
              twist_density: float | None = None, model: int = 1,
              rin: float | None = None, rout: float | None = None,
              length: float | None = None, mu: float | None = None, r: float | None = None,
              alpha: float | None = None, mu2: float | None = None,
              delta: float | None = None, theta0: float | None = None, ns: int = 8,
              pmax: float | None = None, dp: float = presets.PRESSURE_STEP_KPA,
              tip_load: bool | float = True, wavelength0: float | None = None,
              clamp_length: float = 1.0, cap_length: float = 0.5,
              energy: str = "neoclassical", jm: float | None = None,
              relaxation: str | None = None) -> Case:
    """A :class:`Case` with the paper's defaults for ``alignment``, overridden by any argument.

    Every argument overrides only itself: no default follows another parameter.

    Parameters
    ----------
    alignment : str, default "twisted"
        One of :data:`~clce_fem.model.presets.ALIGNMENTS` (the paper's geometry, Table 1,
        the alignment's modulus, pressure range and initial wavelength), or the name of one of
        the paper's samples, :data:`~clce_fem.model.presets.SAMPLES` (``twisted18``,
        ``twisted9``: also its twist density, fitted modulus and measured bias angle).
    hand, twist_density, delta, theta0, ns
        The director programme: see :class:`Programme` (deg/mm, rad); ``hand`` ``None``:
        right; ``twist_density`` ``None``: the sample's, else 18 deg/mm; ``theta0``
        ``None``: the sample's, else derived (twisted: ``atan(Rout tau0)``, printed in a run's
        header). One that the alignment has no use for (:data:`ONLY_FOR`) is refused.
    model : {1, 2}
        The energy: see :class:`Material`.
    rin, rout, length, clamp_length, cap_length : float, optional
        Geometry overrides (mm): see :class:`Geometry`.
    mu, r, alpha, mu2 : float, optional
        Material overrides (kPa, -, -, kPa); ``None``: the paper's values.
    pmax, dp : float, optional
        Final pressure and step (kPa); ``pmax`` defaults to the paper's range.
    tip_load : bool or float, default True
        True: the paper's 0.6 g clamp (5.886 mN); False: none; a float: the force in mN.
    wavelength0 : float, optional
        Initial Bragg wavelength (nm); ``None``: the paper's.
    energy : str, default "neoclassical"
        See :class:`Material`; a Gent energy needs ``jm``.
    jm : float, optional
        Gent limit (-), required with a Gent energy (the paper has none).
    relaxation : str, optional
        ``"none"`` the pointwise energy, ``"laminate"`` its relaxation by laminates (default
        :data:`~clce_fem.model.presets.DEFAULT_RELAXATION`, read when called): see
        :class:`Material`.

    Returns
    -------
    Case
        The checked case.

    Raises
    ------
    ParameterError
        If any parameter is outside its range.

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> make_case("twisted").material.mu, make_case("twisted", twist_density=9).material.mu
    (370.0, 370.0)
    >>> nine = make_case("twisted9")  # the paper's sample: its fitted mu and measured angle
    >>> nine.material.mu, nine.programme.twist_density, round(nine.programme.theta0, 4)
    (400.0, 9.0, 0.1118)
    >>> case = make_case("circumferential", pmax=50.0, tip_load=False)
    >>> case.loading.pressures()[-1], case.loading.tip_load
    (50.0, 0.0)
    """
    _check(alignment in presets.SAMPLES, "alignment", alignment,
           " | ".join(presets.SAMPLES) + " (an alignment or one of the paper's samples)")
    sample = presets.SAMPLES[alignment]
    alignment = str(sample["alignment"])
    given = {"hand": hand, "twist_density": twist_density, "theta0": theta0, "delta": delta}
    for name, value in given.items():
        check_effect(alignment, name, value)
    hand = "right" if hand is None else hand
    if twist_density is None:
        twist_density = float(sample.get("twist_density", presets.TWIST_DENSITY_DEG_PER_MM))
    if theta0 is None:
        theta0 = sample.get("theta0")
    if mu is None and model == 1:
        mu = sample.get("mu")
    g = presets.GEOMETRY[alignment]
    geometry = Geometry(rin if rin is not None else g["rin"],
                        rout if rout is not None else g["rout"],
                        length if length is not None else g["length"],
                        clamp_length=clamp_length, cap_length=cap_length)
    if mu is None:
        mu = presets.mu_default(alignment, model)
    if mu2 is None:
        mu2 = presets.MU2_MODEL2 if model == 2 else 0.0
    if energy != "neoclassical" and jm is None:
        raise ParameterError(f"jm is needed with energy = {energy!r}: allowed jm > 0")
    material = Material(mu=mu, r=presets.R_ANISOTROPY if r is None else r,
                        alpha=presets.ALPHA if alpha is None else alpha, model=model, mu2=mu2,
                        energy=energy, jm=math.inf if jm is None else jm,
                        relaxation=presets.DEFAULT_RELAXATION if relaxation is None
                        else relaxation)
    programme = Programme(alignment, hand=hand, twist_density=twist_density, delta=delta,
                          theta0=theta0, ns=ns)
    if tip_load is True:
        force = presets.TIP_LOAD_MN
    elif tip_load is False:
        force = 0.0
    else:
        force = float(tip_load)
    loading = Loading(pmax if pmax is not None else presets.PRESSURE_MAX_KPA[alignment], dp,
                      force)
    lam0 = presets.WAVELENGTH0_NM[alignment] if wavelength0 is None else wavelength0
    _check(_finite("wavelength0", lam0) > 0, "wavelength0", lam0, "> 0 nm")
    return Case(geometry, material, programme, loading, lam0)
