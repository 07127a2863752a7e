"""The controls and the result of a run of :class:`clce_fem.solvers.inflation.Inflation`: the
stepping's parameters (:class:`StepControl`), what a run returns (:class:`RunResult`) and the
exception that ends it early with its states kept (:class:`RunStopped`). Units: kPa, mm.

Examples
--------
>>> from clce_fem.solvers.control import StepControl
>>> StepControl(snap="arc-length", stability=False).snap
'arc-length'
"""

from __future__ import annotations

from dataclasses import dataclass, field

from clce_fem.model import presets
from clce_fem.model.params import ParameterError
from clce_fem.model.presets import SNAP_METHODS
from clce_fem.solvers.relaxation import RelaxControl

#: Past a pressure maximum the damped flow runs this fraction above it, where the branch has
#: no equilibrium.
SNAP_OVERSHOOT = 0.01


class RunStopped(RuntimeError):
    """The run could not go on (no convergence, or ballooning); results are kept.

    Examples
    --------
    >>> from clce_fem.solvers.control import RunStopped
    >>> try:
    ...     raise RunStopped("the tip load alone did not converge")
    ... except RuntimeError as err:
    ...     print(err)
    the tip load alone did not converge
    """


@dataclass
class StepControl:
    """The adaptive stepping of a run and the way past a branch's end.

    Parameters
    ----------
    min_step : float
        The smallest pressure step, a fraction of the level spacing ``dp``: below it the
        branch is taken to have ended and the arc length takes over (it passes sharp turns
        in fewer Newton iterations than ever smaller pressure steps).
    easy_its : int
        Newton iterations at or below which the next step grows.
    growth : float
        The growth factor of a step (and of an arc).
    stability : bool
        The inertia of every recorded state (``stable``, ``negative_modes``).
    arc_max_steps : int
        Arc-length steps at most per continuation.
    arc_easy_its : int
        Newton iterations at or below which the arc grows.
    arc_min_length : float
        The shortest arc (Euclidean norm of the unknowns, mm and kPa).
    balloon_diameter_strain : float
        The diameter strain past which a path that keeps losing pressure (or a flow) is
        declared ballooning.
    path_max_steps : int
        Steps at most of a path followed in volume (one landing, or a volume-controlled run).
    snap : {"path", "relax", "arc-length"}
        How the end of a pressure-controlled branch is passed: the equilibrium path followed
        in volume to the landing state (the damped flow where it cannot be followed:
        :mod:`clce_fem.solvers.landing`), the damped flow at once (``relax`` its control) or
        the pressure arc length through the unstable part.
    control : {"pressure", "volume"}
        The load parameter of the whole run: the pressure (the experiment's), or the
        enclosed volume, the pressure its multiplier (no snaps: the path goes through them).
    relax : RelaxControl
        The damped flow's control.
    predictor : str
        The predictor of a pressure step, one of :data:`clce_fem.model.presets.PREDICTORS`.
    stable_steps : bool
        A pressure step must land on a stable state (the inertia of every step, not only of
        the recorded ones), as in the experiment: Newton can otherwise step across a
        bifurcation onto the unstable symmetric branch (the untwisted longitudinal fibre);
        cheap for the axisymmetric problem, which the runner turns it on for.

    Raises
    ------
    ParameterError
        For an unknown ``snap`` or ``predictor``.

    Examples
    --------
    >>> from clce_fem.solvers.control import StepControl
    >>> control = StepControl()
    >>> control.snap, control.control, control.predictor, control.relax.damping
    ('path', 'pressure', 'secant', 0.1)
    >>> StepControl(snap="jump")
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: snap must be one of path, relax, arc-length, got 'jump'
    >>> StepControl(control="flow")
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: control must be one of pressure, volume, got 'flow'
    """

    min_step: float = 1 / 8
    easy_its: int = 6
    growth: float = 1.5
    stability: bool = True
    arc_max_steps: int = 200
    arc_easy_its: int = 8
    arc_min_length: float = 1e-3
    balloon_diameter_strain: float = 3.0
    path_max_steps: int = 400
    snap: str = presets.DEFAULT_SNAP
    control: str = "pressure"
    relax: RelaxControl = field(default_factory=RelaxControl)
    predictor: str = presets.DEFAULT_PREDICTOR
    stable_steps: bool = False

    def __post_init__(self) -> None:
        if self.snap not in SNAP_METHODS:
            raise ParameterError(f"snap must be one of {', '.join(SNAP_METHODS)}, "
                                 f"got {self.snap!r}")
        if self.control not in presets.CONTROLS:
            raise ParameterError(f"control must be one of {', '.join(presets.CONTROLS)}, "
                                 f"got {self.control!r}")
        if self.predictor not in presets.PREDICTORS:
            raise ParameterError(f"predictor must be one of {', '.join(presets.PREDICTORS)}, "
                                 f"got {self.predictor!r}")


@dataclass
class RunResult:
    """What a run returns.

    Parameters
    ----------
    rows : list of dict
        One row per recorded state (the columns of results.csv).
    jumps : list of dict
        The passages past a branch's end (snaps and sharp turns).
    status : str
        "running", then "completed", "ballooned", "stopped: ..." or "interrupted ...".
    timings : dict
        Seconds (``total_s``, ...).
    stop_reason : str
        Why a run ended before its last pressure.
    limit_kPa : float, optional
        If it ballooned: the pressure maximum past which it has no equilibrium (kPa).

    Examples
    --------
    >>> from clce_fem.solvers.control import RunResult
    >>> RunResult()
    RunResult(rows=[], jumps=[], status='running', timings={}, stop_reason='', limit_kPa=None)
    """

    rows: list[dict] = field(default_factory=list)
    jumps: list[dict] = field(default_factory=list)
    status: str = "running"
    timings: dict = field(default_factory=dict)
    stop_reason: str = ""
    limit_kPa: float | None = None
