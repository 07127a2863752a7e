"""The parameters of one case: geometry, material, director programme and loading, checked.

:class:`Case` holds one of each; :func:`clce_fem.model.params.make_case` builds it with the
paper's defaults. Every check raises :class:`~clce_fem.model.params.ParameterError` with one line
naming the parameter, the value and the allowed range, before any mesh is built. Units: mm, kPa,
mN, rad (``*_deg`` names in degrees). Import these from :mod:`clce_fem.model.params`.

Examples
--------
>>> from clce_fem.model.params import Case, Geometry, Loading, Material, Programme
>>> case = Case(Geometry(0.5, 0.85, 15.0), Material(mu=350.0), Programme("longitudinal"),
...             Loading(pmax=20.0))
>>> case.loading.pressures(), case.geometry.wall
([10.0, 20.0], 0.35)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from clce_fem.model import presets
from clce_fem.model.checks import ParameterError, _check, _finite

#: Most pressure levels ``pmax/dp`` of one programme (a 3D level takes seconds to minutes).
MAX_PRESSURE_LEVELS: int = 10_000


@dataclass(frozen=True)
class Geometry:
    """Hollow fibre geometry (checked on construction).

    Parameters
    ----------
    rin : float
        Inner radius (mm), ``0 < rin < rout``.
    rout : float
        Outer radius (mm).
    length : float
        Length (mm); the clamp and the cap must leave the middle half of the fibre free.
    clamp_length : float, default 1.0
        Length (mm) of the needle glued into the bore at Z = 0 (held fixed).
    cap_length : float, default 0.5
        Thickness (mm) of the adhesive plug sealing the bore at Z = length.

    Raises
    ------
    ParameterError
        If a value is outside its range.

    Examples
    --------
    >>> from clce_fem.model.params import Geometry
    >>> Geometry(rin=0.5, rout=0.85, length=15.0)
    Geometry(rin=0.5, rout=0.85, length=15.0, clamp_length=1.0, cap_length=0.5)
    >>> Geometry(rin=0.5, rout=0.4, length=15.0)
    Traceback (most recent call last):
        ...
    clce_fem.model.params.ParameterError: rout = 0.4 is out of range: allowed rout > rin = 0.5 mm
    """

    rin: float
    rout: float
    length: float
    clamp_length: float = 1.0
    cap_length: float = 0.5

    def __post_init__(self) -> None:
        rin, rout = _finite("rin", self.rin), _finite("rout", self.rout)
        length = _finite("length", self.length)
        _check(rin > 0, "rin", rin, "0 < rin < rout (mm)")
        _check(rout > rin, "rout", rout, f"rout > rin = {rin} mm")
        _check(length > 0, "length", length, "length > 0 (mm)")
        cl, cp = _finite("clamp_length", self.clamp_length), _finite("cap_length", self.cap_length)
        _check(cl >= 0, "clamp_length", cl, "clamp_length >= 0 (mm)")
        _check(cp > 0, "cap_length", cp, "cap_length > 0 (mm)")
        _check(cl + cp < 0.5 * length, "length", length,
               f"length > 2 (clamp_length + cap_length) = {2 * (cl + cp):g} mm (clamp "
               f"{cl:g} mm and cap {cp:g} mm leave the middle half of the fibre free)")

    @property
    def wall(self) -> float:
        """Wall thickness (mm).

        Returns
        -------
        float
            ``rout - rin`` (mm).

        Examples
        --------
        >>> from clce_fem.model.params import Geometry
        >>> round(Geometry(0.5, 0.85, 15.0).wall, 4)
        0.35
        """
        return self.rout - self.rin


@dataclass(frozen=True)
class Material:
    """Non-ideal neo-classical elastomer (checked on construction).

    ``r = 1, alpha = 0`` is neo-Hookean rubber (the isotropic check).

    Parameters
    ----------
    mu : float
        Shear modulus (kPa), ``> 0``.
    r : float, default :data:`~clce_fem.model.presets.R_ANISOTROPY`
        Polymer anisotropy (-), ``r > 1`` or exactly 1.
    alpha : float, default :data:`~clce_fem.model.presets.ALPHA`
        Non-ideality (-), ``>= 0``.
    model : {1, 2}
        1: the paper's energy; 2 (Theory-2) adds the anisotropic-modulus term ``mu2``.
    mu2 : float, default 0.0
        Anisotropic modulus (kPa) of model 2; must be 0 for model 1.
    energy : str, default "neoclassical"
        One of :data:`~clce_fem.model.presets.ENERGIES`: ``"gent"`` / ``"gent-averaged"``
        apply the finite extensibility ``jm`` per helix sample / to the helix average
        (:mod:`clce_fem.model.gent`).
    jm : float, default inf
        Gent limit (-) of ``2w/mu - 3``; ``inf``: none (the only value the neo-classical
        energy accepts).
    relaxation : str, default "none"
        One of :data:`~clce_fem.model.presets.RELAXATIONS`: ``"none"`` the pointwise energy
        (the paper's), ``"laminate"`` its relaxation by first-order laminates where it is not
        rank-one convex (:mod:`clce_fem.model.laminate`). A material made here is the
        pointwise one unless told; :func:`~clce_fem.model.params.make_case` and the commands
        use :data:`~clce_fem.model.presets.DEFAULT_RELAXATION`.

    Raises
    ------
    ParameterError
        If a value is outside its range or the combination is inconsistent.

    Examples
    --------
    >>> from clce_fem.model.params import Material
    >>> m = Material(mu=350.0)
    >>> m.r, m.alpha, m.model, m.energy, m.relaxation
    (5.5, 0.05, 1, 'neoclassical', 'none')
    >>> Material(mu=350.0, energy="gent", jm=20.0).jm
    20.0
    """

    mu: float
    r: float = presets.R_ANISOTROPY
    alpha: float = presets.ALPHA
    model: int = 1
    mu2: float = 0.0
    energy: str = "neoclassical"
    jm: float = math.inf
    relaxation: str = "none"

    def __post_init__(self) -> None:
        _check(self.relaxation in presets.RELAXATIONS, "relaxation", self.relaxation,
               " | ".join(presets.RELAXATIONS))
        _check(self.model in (1, 2), "model", self.model, "1 or 2")
        mu, r = _finite("mu", self.mu), _finite("r", self.r)
        _check(mu > 0, "mu", mu, "mu > 0 (kPa)")
        _check(r >= 1, "r", r, "r > 1, or r = 1 exactly for the isotropic check")
        _check(_finite("alpha", self.alpha) >= 0, "alpha", self.alpha, "alpha >= 0")
        _check(_finite("mu2", self.mu2) >= 0, "mu2", self.mu2, "mu2 >= 0 (kPa)")
        if self.model == 1 and self.mu2 != 0:
            raise ParameterError(f"mu2 = {self.mu2!r} needs model = 2 (model 1 has no mu2)")
        _check(self.energy in presets.ENERGIES, "energy", self.energy,
               " | ".join(presets.ENERGIES))
        try:
            jm = float(self.jm)
        except (TypeError, ValueError):
            raise ParameterError(f"jm = {self.jm!r} is not a number") from None
        _check(jm > 0, "jm", self.jm, "jm > 0 (Gent limit of 2w/mu - 3; inf = no limit)")
        if self.energy == "neoclassical" and jm != math.inf:
            raise ParameterError(f"jm = {self.jm!r} needs energy = 'gent' or 'gent-averaged' "
                                 "(the neo-classical energy has no jm)")


@dataclass(frozen=True)
class Programme:
    """The programmed cholesteric director profile ``theta(s)`` over one helix pitch.

    Parameters
    ----------
    alignment : str
        One of :data:`~clce_fem.model.presets.ALIGNMENTS`.
    hand : {"right", "left"}
        Handedness; a left-handed fibre is the mirror image (``theta -> -theta``).
    twist_density : float, default 18.0
        Programmed twist density (deg/mm) of a twisted fibre, at most twice the paper's 18.
    delta : float or None
        Wobble amplitude (rad), ``|delta| <= pi/2``; ``None``: the alignment's default.
    theta0 : float or None
        Mean angle from the fibre axis (rad); ``None``: the alignment's default (twisted
        fibres: the bias angle of ``twist_density``, signed by ``hand``).
    ns : int, default 8
        Helix samples per material point, ``>= 2``.

    Raises
    ------
    ParameterError
        If a value is outside its range.

    Examples
    --------
    >>> from clce_fem.model.params import Programme
    >>> Programme("twisted", hand="left").ns
    8
    >>> Programme("helical")
    Traceback (most recent call last):
        ...
    clce_fem.model.params.ParameterError: alignment = 'helical' is out of range: allowed ...
    """

    alignment: str
    hand: str = "right"
    twist_density: float = presets.TWIST_DENSITY_DEG_PER_MM
    delta: float | None = None
    theta0: float | None = None
    ns: int = 8

    def __post_init__(self) -> None:
        _check(self.alignment in presets.ALIGNMENTS, "alignment", self.alignment,
               " | ".join(presets.ALIGNMENTS))
        _check(self.hand in presets.HANDS, "hand", self.hand, " | ".join(presets.HANDS))
        td = _finite("twist_density", self.twist_density)
        tmax = 2 * presets.TWIST_DENSITY_MAX_DEG_PER_MM
        _check(0 < td <= tmax, "twist_density", td,
               f"0 < twist_density <= {tmax} deg/mm (the paper's bore flattens past "
               f"{presets.TWIST_DENSITY_MAX_DEG_PER_MM:g})")
        if self.delta is not None:
            _check(abs(_finite("delta", self.delta)) <= math.pi / 2, "delta", self.delta,
                   "|delta| <= pi/2 rad")
        if self.theta0 is not None:
            _check(abs(_finite("theta0", self.theta0)) <= math.pi, "theta0", self.theta0,
                   "|theta0| <= pi rad")
        _check(isinstance(self.ns, int) and self.ns >= 2, "ns", self.ns, "integer ns >= 2")

    def mean_angle(self, rout: float) -> tuple[float, float]:
        """The mean director angle and the wobble amplitude this programme uses on a fibre of
        outer radius ``rout`` (mm): ``theta0`` and ``delta`` as given, else derived.

        Returns
        -------
        tuple of float
            ``(theta0, delta)`` in rad, unsigned (a left hand mirrors them); twisted fibres
            without ``theta0``: :func:`~clce_fem.model.presets.bias_angle`.

        Examples
        --------
        >>> import math
        >>> from clce_fem.model.params import Programme
        >>> theta0, delta = Programme("twisted").mean_angle(0.85)
        >>> round(math.degrees(theta0), 2), delta
        (14.95, 0.2)
        """
        a = self.alignment
        delta = presets.DELTA[a] if self.delta is None else self.delta
        if self.theta0 is not None:
            return self.theta0, delta
        if a == "twisted":
            return presets.bias_angle(self.twist_density, rout), delta
        return presets.THETA0.get(a, 0.0), delta


@dataclass(frozen=True)
class Loading:
    """Quasi-static pressure programme ``0 -> pmax`` in steps ``dp``, with a tip dead load.

    Parameters
    ----------
    pmax : float
        Final gauge pressure (kPa), ``> 0``.
    dp : float, default 10.0
        Pressure step (kPa), ``0 < dp <= pmax``, at most ``MAX_PRESSURE_LEVELS`` levels.
    tip_load : float, default 5.886
        Dead load (mN) hanging from the capped end, ``>= 0`` (the paper's 0.6 g clamp).

    Raises
    ------
    ParameterError
        If a value is outside its range.

    Examples
    --------
    >>> from clce_fem.model.params import Loading
    >>> Loading(pmax=140.0).tip_load
    5.886
    """

    pmax: float
    dp: float = presets.PRESSURE_STEP_KPA
    tip_load: float = presets.TIP_LOAD_MN

    def __post_init__(self) -> None:
        pmax, dp = _finite("pmax", self.pmax), _finite("dp", self.dp)
        _check(pmax > 0, "pmax", pmax, "pmax > 0 (kPa)")
        _check(dp > 0, "dp", dp, "dp > 0 (kPa)")
        _check(dp <= pmax, "dp", dp, f"0 < dp <= pmax = {pmax} kPa")
        _check(math.ceil(pmax / dp - 1e-9) <= MAX_PRESSURE_LEVELS, "dp", dp,
               f"pmax/{MAX_PRESSURE_LEVELS} = {pmax / MAX_PRESSURE_LEVELS:g} <= dp <= pmax = "
               f"{pmax:g} kPa (at most {MAX_PRESSURE_LEVELS} pressure levels)")
        _check(_finite("tip_load", self.tip_load) >= 0, "tip_load", self.tip_load,
               "tip_load >= 0 (mN)")

    def pressures(self) -> list[float]:
        """The pressure levels of the programme, ending exactly at ``pmax``.

        Returns
        -------
        list of float
            ``dp, 2 dp, ..., pmax`` (kPa); the last step may be shorter.

        Examples
        --------
        >>> from clce_fem.model.params import Loading
        >>> Loading(pmax=25.0, dp=10.0).pressures()
        [10.0, 20.0, 25.0]
        """
        n = math.ceil(self.pmax / self.dp - 1e-9)
        return [min(self.pmax, k * self.dp) for k in range(1, n + 1)]


@dataclass(frozen=True)
class Case:
    """Everything that defines one inflation (usually made by :func:`make_case`).

    Parameters
    ----------
    geometry : Geometry
        The hollow fibre (mm).
    material : Material
        The elastomer (kPa).
    programme : Programme
        The programmed director profile.
    loading : Loading
        The pressure programme (kPa) and the tip load (mN).
    wavelength0 : float, default 650.0
        Initial Bragg reflection wavelength (nm).

    Examples
    --------
    >>> from clce_fem.model.params import make_case
    >>> case = make_case("longitudinal")
    >>> case.geometry.rout, case.material.mu, case.wavelength0
    (0.85, 350.0, 655.0)
    """

    geometry: Geometry
    material: Material
    programme: Programme
    loading: Loading
    wavelength0: float = field(default=650.0)

    def to_dict(self) -> dict:
        """Plain-dict record of the case (for JSON/TOML run records).

        Returns
        -------
        dict
            Nested dicts ``geometry``, ``material``, ``programme``, ``loading`` and the float
            ``wavelength0`` (nm); :func:`clce_fem.output.checkpoint.case_from_record` reads
            it back.

        Examples
        --------
        >>> from clce_fem.model.params import make_case
        >>> record = make_case("twisted").to_dict()
        >>> sorted(record)
        ['geometry', 'loading', 'material', 'programme', 'wavelength0']
        >>> record["geometry"]["rin"]
        0.5
        >>> record["material"]["jm"] is None  # no Gent limit: null in strict JSON, not Infinity
        True
        """
        record = asdict(self)
        if math.isinf(record["material"]["jm"]):
            record["material"]["jm"] = None
        return record

    def derived(self) -> dict[str, float]:
        """The values this case uses that it does not state (printed in a run's header and
        stored in ``run.json``): the mean director angle and wobble (deg, rad).

        Examples
        --------
        >>> from clce_fem.model.params import make_case
        >>> make_case("twisted").derived()
        {'theta0_deg': 14.9511, 'delta_rad': 0.2}
        """
        theta0, delta = self.programme.mean_angle(self.geometry.rout)
        return {"theta0_deg": round(math.degrees(theta0), 4), "delta_rad": delta}
