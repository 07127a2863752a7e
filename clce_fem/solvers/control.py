"""The controls and the result of a run of :class:`clce_fem.solvers.inflation.Inflation`: the
stepping's parameters (:class:`StepControl`), what a run returns (:class:`RunResult`) and the
exception that ends it early with its states kept (:class:`RunStopped`). Units: kPa, mm."""

from __future__ import annotations

from dataclasses import dataclass, field

from clce_fem.model import presets
from clce_fem.model.params import ParameterError
from clce_fem.model.presets import SNAP_METHODS
from clce_fem.solvers.relaxation import RelaxControl


class RunStopped(RuntimeError):
    """The run could not go on (no convergence, or ballooning); results are kept."""


@dataclass
class StepControl:
    """Adaptive stepping: ``min_step``, a fraction of the level spacing ``dp`` (below it the
    arc length takes over: on the coarse longitudinal fibre near its twist instability each
    failed pressure step cost the full 15 iterations, an arc-length step 6-9), the iteration
    count below which a step may grow (``easy_its``) and the growth factor; for the arc length
    the maximum number of steps, the iteration count below which the arc grows
    (``arc_easy_its``), the minimum arc length (Euclidean norm of the unknowns), and the
    diameter strain past which a path that keeps losing pressure (or a flow) is declared
    ballooning. ``snap``: "relax" (the damped flow, with ``relax`` its control) or
    "arc-length", how the end of a pressure-controlled branch is passed. ``stable_steps``:
    a pressure step must land on a stable state (the inertia of every step, not only of the
    recorded ones), as in the experiment: Newton can otherwise step across a bifurcation onto
    the unstable symmetric branch (the untwisted longitudinal fibre); cheap for the
    axisymmetric problem, which the runner turns it on for."""

    min_step: float = 1 / 8
    easy_its: int = 6
    growth: float = 1.5
    stability: bool = True
    arc_max_steps: int = 200
    arc_easy_its: int = 8
    arc_min_length: float = 1e-3
    balloon_diameter_strain: float = 3.0
    snap: str = "relax"
    relax: RelaxControl = field(default_factory=RelaxControl)
    predictor: str = presets.DEFAULT_PREDICTOR
    stable_steps: bool = False

    def __post_init__(self) -> None:
        if self.snap not in SNAP_METHODS:
            raise ParameterError(f"snap must be one of {', '.join(SNAP_METHODS)}, "
                                 f"got {self.snap!r}")
        if self.predictor not in presets.PREDICTORS:
            raise ParameterError(f"predictor must be one of {', '.join(presets.PREDICTORS)}, "
                                 f"got {self.predictor!r}")


@dataclass
class RunResult:
    """Rows written (one per converged pressure), jumps, status ("completed", "ballooned",
    "stopped: ..." or "interrupted ..."), timings (s), the reason a run ended before its last
    pressure and, if it ballooned, the pressure maximum past which it has no equilibrium
    (``limit_kPa``)."""

    rows: list[dict] = field(default_factory=list)
    jumps: list[dict] = field(default_factory=list)
    status: str = "running"
    timings: dict = field(default_factory=dict)
    stop_reason: str = ""
    limit_kPa: float | None = None
