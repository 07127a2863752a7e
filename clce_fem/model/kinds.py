"""The model kinds: the one table of what a run can be, and what each kind needs.

A run is one of four kinds: the two reduced models (the membrane balloon and the thick-wall
tube: NumPy, seconds) and the two finite-element kinematics (axisymmetric with twist, and 3D:
DOLFINx). :data:`KINDS` says for each whether it is reduced, the table its runs write, its
mesh levels and default level, the functions that build its mesh and its problem (or its
reduced model), and the kind whose runs can seed its pressure steps. Every dispatch on a kind
reads this table; the finite-element parts are named as ``"module:attribute"`` and imported
only when asked for (:meth:`Kind.load`), so that the reduced kinds need no DOLFINx.

Examples
--------
>>> from clce_fem.model.kinds import KINDS, REDUCED, FINITE_ELEMENTS
>>> list(KINDS)
['membrane', 'thickwall', 'axisymmetric', '3d']
>>> REDUCED, FINITE_ELEMENTS
(('membrane', 'thickwall'), ('axisymmetric', '3d'))
>>> KINDS["3d"].default_level, KINDS["3d"].seeds, KINDS["thickwall"].table
('default', ('axisymmetric',), 'inflation.csv')
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from clce_fem.model.checks import ParameterError


@dataclass(frozen=True)
class Kind:
    """One model kind (a row of :data:`KINDS`).

    Parameters
    ----------
    name : str
        Its name (``--kinematics NAME``).
    reduced : bool
        A reduced model (NumPy, the whole equilibrium path) rather than finite elements.
    summary : str
        One line on what it is.
    table : str
        The table of states its runs write in their folder.
    levels : str, optional
        Finite elements: the module whose ``level_names()`` lists its mesh levels.
    default_level : str, optional
        Finite elements: the mesh level of a run that names none.
    mesh : str, optional
        Finite elements: ``"module:function"`` building its mesh, ``f(geometry, level,
        comm=...)``.
    problem : str, optional
        Finite elements: ``"module:Class"`` of its problem, ``Class(case, fibre, options)``.
    model : str, optional
        Reduced: ``"module:Class"`` of its model, ``Class(case, ...)``.
    seeds : tuple of str
        The kinds whose runs can start each of its pressure steps.

    Examples
    --------
    >>> from clce_fem.model.kinds import KINDS
    >>> KINDS["axisymmetric"].level_names()[:3]
    ('coarse', 'default', 'fine')
    """

    name: str
    reduced: bool
    summary: str
    table: str = "results.csv"
    levels: str | None = None
    default_level: str | None = None
    mesh: str | None = None
    problem: str | None = None
    model: str | None = None
    seeds: tuple[str, ...] = ()

    def load(self, part: str) -> object:
        """The object named by ``part`` (``"mesh"``, ``"problem"`` or ``"model"``), imported.

        Examples
        --------
        >>> from clce_fem.model.kinds import KINDS
        >>> KINDS["membrane"].load("model").__name__
        'MembraneModel'
        """
        where = getattr(self, part)
        if where is None:
            raise ValueError(f"kind {self.name!r} has no {part}")
        module, _, name = where.partition(":")
        return getattr(importlib.import_module(module), name)

    def level_names(self) -> tuple[str, ...]:
        """Its mesh levels, coarse to fine (none for a reduced model).

        Examples
        --------
        >>> from clce_fem.model.kinds import KINDS
        >>> KINDS["membrane"].level_names()
        ()
        """
        if self.levels is None:
            return ()
        return tuple(importlib.import_module(self.levels).level_names())


#: Every model kind, in the order of their cost.
KINDS: dict[str, Kind] = {k.name: k for k in (
    Kind("membrane", True, "the paper's balloon: one homogeneous wall state per pressure",
         table="inflation.csv", model="clce_fem.reduced.membrane:MembraneModel"),
    Kind("thickwall", True, "the thick-wall tube: the wall's radial profile, Gauss points",
         table="inflation.csv", model="clce_fem.reduced.thickwall:ThickWallModel"),
    Kind("axisymmetric", False, "finite elements on the meridian section, with twist",
         levels="clce_fem.fem.meridian", default_level="fine",
         mesh="clce_fem.fem.meridian:build_mesh",
         problem="clce_fem.fem.axisymmetric:AxisymmetricProblem"),
    Kind("3d", False, "3D finite elements with the clamp, the plug and the tip load",
         levels="clce_fem.fem.mesh", default_level="default",
         mesh="clce_fem.fem.gmshmesh:build_mesh", problem="clce_fem.fem.fibre:FibreProblem",
         seeds=("axisymmetric",)),
)}
#: The reduced kinds and the finite-element ones.
REDUCED: tuple[str, ...] = tuple(n for n, k in KINDS.items() if k.reduced)
FINITE_ELEMENTS: tuple[str, ...] = tuple(n for n, k in KINDS.items() if not k.reduced)


def kind(name: str, among: tuple[str, ...] | None = None) -> Kind:
    """The kind called ``name``, one of ``among`` (default: every kind).

    Raises
    ------
    ParameterError
        One line, for another name.

    Examples
    --------
    >>> from clce_fem.model.kinds import kind
    >>> kind("3d").reduced
    False
    >>> kind("shell")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: kinematics = 'shell' is out of range: allowed ...
    """
    allowed = tuple(KINDS) if among is None else among
    if name not in allowed:
        raise ParameterError(f"kinematics = {name!r} is out of range: allowed "
                             + " | ".join(allowed))
    return KINDS[name]
