"""The programming protocols and the paper's fibres they start from and make.

A :class:`Protocol` names how a director programme is made (``stretch``: polydomain ->
longitudinal; ``stretch-twist``: polydomain -> twisted; ``inflate``: longitudinal ->
circumferential) with its parameters; :func:`source_case` is the paper's fibre it starts from,
:func:`prescribed_case` the paper's prescribed-profile fibre it makes. The simulation itself is
:mod:`clce_fem.programming.simulate`. Units: mm, kPa, deg/mm.

Examples
--------
>>> from clce_fem.programming.protocol import Protocol, source_case
>>> protocol = Protocol("inflate")
>>> protocol.source, protocol.target, source_case(protocol).programme.alignment
('longitudinal', 'circumferential', 'longitudinal')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from clce_fem.model import presets
from clce_fem.model.params import ONLY_FOR, Case, ParameterError, make_case


@dataclass
class Protocol:
    """A programming protocol and its parameters.

    Parameters
    ----------
    name : str
        One of :data:`clce_fem.model.presets.PROTOCOLS`: ``stretch``, ``stretch-twist``,
        ``inflate``.
    stretch : float
        Axial programming stretch (stretch, stretch-twist), 0.5 to 4.
    twist_density : float
        Twist imposed after stretching (stretch-twist), deg/mm of the stretched fibre.
    hand : {"right", "left"}
        Handedness of that twist.
    pressure : float, optional
        Programming pressure (inflate, kPa); ``None``: the pressure of the length minimum.
    relaxed : float
        Fraction of the stress relaxed by bond exchange, ``0 < relaxed <= 1`` (1: all; the
        paper measures ~0.8 after 60 min).
    steps : int
        Load steps of the imposed deformation.

    Raises
    ------
    ParameterError
        For a value out of range (one line naming it).

    Examples
    --------
    >>> from clce_fem.programming.protocol import Protocol
    >>> Protocol("stretch-twist", twist_density=9.0).twist_density
    9.0
    >>> Protocol("twist")
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: protocol = 'twist': allowed stretch | stretch-twist |
    inflate
    """

    name: str = "stretch"
    stretch: float = presets.PROGRAMMING_STRETCH
    twist_density: float = presets.TWIST_DENSITY_DEG_PER_MM
    hand: str = "right"
    pressure: float | None = None
    relaxed: float = 1.0
    steps: int = 20

    def __post_init__(self) -> None:
        def check(ok: bool, name: str, value: object, allowed: str) -> None:
            if not ok:
                raise ParameterError(f"{name} = {value!r}: allowed {allowed}")

        check(self.name in presets.PROTOCOLS, "protocol", self.name,
              " | ".join(presets.PROTOCOLS))
        check(math.isfinite(self.stretch) and 0.5 <= self.stretch <= 4.0, "stretch",
              self.stretch, "0.5 <= stretch <= 4")
        tmax = 2 * presets.TWIST_DENSITY_MAX_DEG_PER_MM
        check(math.isfinite(self.twist_density) and 0 <= self.twist_density <= tmax,
              "twist_density", self.twist_density, f"0 <= twist_density <= {tmax:g} deg/mm")
        check(self.hand in presets.HANDS, "hand", self.hand, " | ".join(presets.HANDS))
        if self.pressure is not None:
            check(math.isfinite(self.pressure) and self.pressure >= 0, "pressure",
                  self.pressure, "pressure >= 0 kPa")
        check(math.isfinite(self.relaxed) and 0 < self.relaxed <= 1, "relaxed", self.relaxed,
              "0 < relaxed <= 1")
        check(isinstance(self.steps, int) and self.steps >= 1, "steps", self.steps,
              "integer steps >= 1")

    @property
    def source(self) -> str:
        """The alignment of the fibre the protocol starts from.

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> Protocol("stretch").source, Protocol("inflate").source
        ('polydomain', 'longitudinal')
        """
        return presets.PROTOCOLS[self.name][0]

    @property
    def target(self) -> str:
        """The alignment of the fibre the protocol makes.

        Examples
        --------
        >>> from clce_fem.programming.protocol import Protocol
        >>> Protocol("stretch").target, Protocol("inflate").target
        ('longitudinal', 'circumferential')
        """
        return presets.PROTOCOLS[self.name][1]


def source_case(protocol: Protocol, **overrides) -> Case:
    """The paper's fibre a protocol starts from, free (no tip load).

    Of the protocol's hand (a mirror image: it only signs the small imperfection of its
    programme).

    Parameters
    ----------
    protocol : Protocol
        The protocol.
    **overrides
        Passed to :func:`clce_fem.model.params.make_case`.

    Returns
    -------
    Case

    Examples
    --------
    >>> from clce_fem.programming.protocol import Protocol, source_case
    >>> case = source_case(Protocol("stretch"))
    >>> case.programme.alignment, case.loading.tip_load
    ('polydomain', 0.0)
    """
    kw: dict = {"tip_load": False, "relaxation": "none"}  # as the networks' energy
    kw.update(overrides)
    case = make_case(protocol.source, **kw)
    # the hand of the twist to come: a polydomain fibre has none of its own, but its model's
    # imperfection and seeds turn with it, so that a left-handed programme mirrors exactly
    return replace(case, programme=replace(case.programme, hand=protocol.hand))


def prescribed_case(protocol: Protocol, **overrides) -> Case:
    """The paper's prescribed-profile fibre that a protocol makes (for comparison).

    Its sample (:data:`~clce_fem.model.presets.SAMPLES`: ``twisted18``, ``twisted9``) where
    the paper has one at that twist density, else the alignment with that density.

    Parameters
    ----------
    protocol : Protocol
        The protocol.
    **overrides
        Passed to :func:`clce_fem.model.params.make_case`.

    Returns
    -------
    Case

    Examples
    --------
    >>> from clce_fem.programming.protocol import Protocol, prescribed_case
    >>> case = prescribed_case(Protocol("stretch-twist", twist_density=18.0))
    >>> case.programme.alignment, case.programme.twist_density
    ('twisted', 18.0)
    """
    kw, name = {"relaxation": "none"}, protocol.target  # beside the networks' energy
    if protocol.target in ONLY_FOR["hand"]:  # another fibre has no hand
        kw["hand"] = protocol.hand
    if protocol.target == "twisted" and protocol.twist_density > 0:
        name = f"twisted{protocol.twist_density:g}"
        if name not in presets.SAMPLES:
            name, kw["twist_density"] = "twisted", protocol.twist_density
    kw.update(overrides)
    return make_case(name, **kw)
