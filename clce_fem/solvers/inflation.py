"""Load stepping: the quasi-static inflation of a fibre, as in the experiment.

The pressure is raised towards each level of the programme (``dp`` apart) with **adaptive
steps**: a step that converges in few Newton iterations lets the next one grow (x1.5, never past
the next level), a step that fails is halved; below ``min_step`` (a fraction of ``dp``) the
pressure-controlled branch is taken to have ended (a limit point: the fibre would snap, or a
turn so sharp that pressure steps stall). From there the path is followed by **arc-length
continuation** (PETSc's SNESNEWTONAL, the pressure a free load parameter). Past a pressure
maximum, by default (``snap="relax"``), the fibre **moves as it does in the experiment**: the
damped flow of :mod:`clce_fem.solvers.relaxation` just above the maximum, until it settles, which is
recorded (``path`` = "relaxation") with the jump to it; pressure control then goes on. With
``snap="arc-length"`` the arc length goes on through the unstable part, until the pressure is
back up at the level (it cannot leave the connected path: :mod:`clce_fem.solvers.snap`). A fibre
that balloons (no equilibrium above a pressure maximum) stops the run with that message. Every
converged state is appended to the CSV and the XDMF file at once, so an interrupted or failed
run keeps everything computed so far.

The 0.6 g tip load is applied first, at zero pressure, with the same adaptive stepping.

Examples
--------
>>> from clce_fem.solvers.inflation import Inflation, StepControl
>>> run = Inflation(problem, "runs/twisted", StepControl(stability=False))  # doctest: +SKIP
>>> result = run.run()                                              # doctest: +SKIP
>>> result.status, result.rows[-1]["pressure_kPa"]                  # doctest: +SKIP
('completed', 40.0)
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from pathlib import Path

from clce_fem.fem.problem import MixedProblem
from clce_fem.output.findings import describe, stability_findings
from clce_fem.solvers.control import RunResult, RunStopped, StepControl  # noqa: F401  (re-exported)
from clce_fem.solvers.recorder import PathState, Recorder
from clce_fem.solvers.snap import BranchEnds


class Inflation:
    """Drive one problem through the pressure programme of its case.

    Parameters
    ----------
    problem : MixedProblem
        The 3D (:class:`~clce_fem.fem.fibre.FibreProblem`) or axisymmetric
        (:class:`~clce_fem.fem.axisymmetric.AxisymmetricProblem`) problem.
    output : path or None
        The run folder (``results.csv``, ``fields.xdmf``, ``run.json``, ``checkpoint/``).
    control : StepControl, optional
        The adaptive stepping and the way past a branch's end.
    progress : callable or None
        Receives one line per recorded state (rank 0 only); None is silent.
    resume : bool
        Continue from the checkpoint in ``output`` (same case, mesh and ranks).
    seeder : Seeder, optional
        The predictor of every pressure step from an axisymmetric run
        (:class:`clce_fem.solvers.seed.Seeder`).
    observers : tuple of callables
        Called with every recorded row, before it is written.

    Attributes
    ----------
    state : PathState
        Where the run is on the path (what a checkpoint holds).
    recorder : Recorder
        The writer of the run folder.
    result : RunResult
        The rows and jumps so far.

    Examples
    --------
    >>> from clce_fem.solvers.inflation import Inflation
    >>> run = Inflation(problem, None, progress=None)  # rows in memory only  # doctest: +SKIP
    >>> run.run().status                                              # doctest: +SKIP
    'completed'
    """

    def __init__(self, problem: MixedProblem, output: str | Path | None = None,
                 control: StepControl | None = None,
                 progress: Callable[[str], None] | None = print, resume: bool = False,
                 seeder=None, observers: tuple[Callable[[dict], None], ...] = ()):
        self.problem, self.control = problem, control or StepControl()
        self.seeder = seeder
        self.state = PathState(step=problem.case.loading.dp)
        self.recorder = Recorder(problem, self.state, output, progress, observers,
                                 stability=self.control.stability)
        self.ends = BranchEnds(problem, self.control, self.state, self.recorder, seeder)
        self.probe, self.progress = self.recorder.probe, self.recorder.progress
        self.result: RunResult = self.recorder.result
        self._landing: dict | None = None  # a seeded landing state the 3D Newton cannot take
        self.resumed = resume
        if resume:
            self.recorder.restore()
            self.result = self.recorder.result
        self.recorder.open_fields(append=resume)

    def write_record(self, extra: dict | None = None) -> None:
        """Write ``run.json`` (:meth:`clce_fem.solvers.recorder.Recorder.write_record`).

        Parameters
        ----------
        extra : dict, optional
            Further entries of the record.

        Examples
        --------
        >>> run.write_record({"mesh_level": "coarse"})  # status "running"  # doctest: +SKIP
        """
        self.recorder.write_record({"control": self.control.control, "snap": self.control.snap,
                                    **(extra or {})})

    # --- one load parameter, adaptive steps ---------------------------------------------
    def _ramp(self, apply: Callable[[float], None], start: float, stop: float, step: float,
              pressure_of: Callable[[float], float], name: str) -> tuple[float, int]:
        """Advance the load parameter ``name`` from ``start`` to ``stop``; returns (reached,
        Newton iterations). Each step starts from the secant predictor through the last two
        converged states of the same parameter (a few Newton iterations instead of many), or
        its tangent (``control.predictor``); a step whose predicted state fails at once is
        retried from the last converged state before it is cut."""
        s = self.state
        if s.history is not None and s.history[0] != name:
            s.history = None
        value, its_total = start, 0
        w = self.problem.w.x
        while value < stop - 1e-12:
            trial = min(stop, value + step)
            apply(trial)
            converged = w.array.copy()
            phi_before = self.probe.tip_rotation
            seed = (self.seeder.predict(value, trial)
                    if self.seeder is not None and name == "pressure" else None)
            use_tangent = seed is None and name == "pressure" and (
                self.control.predictor == "tangent"
                or (self.control.predictor == "auto" and s.history is None))
            tangent = self.problem.pressure_tangent() if use_tangent else None
            predicted = True
            if seed is not None:  # the axisymmetric state at this pressure, revolved
                w.array[:] = seed[0]
                self.probe.tip_rotation = seed[1]
            elif tangent is not None:  # Euler predictor: the path's tangent at the last state
                w.array[:] += tangent * (trial - value)
            elif s.history is not None and value > s.history[1]:  # secant predictor
                _, v_prev, w_prev = s.history
                w.array[:] += (converged - w_prev) * (trial - value) / (value - v_prev)
            else:
                predicted = False
            w.scatter_forward()
            ok, its, reason = self.problem.solve(pressure_of(trial))
            its_total += its
            if seed is not None and seed[2] and not (ok and self._seed_stable()):
                # past the axisymmetric snap the 3D run cannot take the landing state as it
                # is: its damped flow starts from there (run()), not from the branch's end
                self._landing = {"pressure": pressure_of(trial), "rotation": seed[1],
                                 "state": w.array.copy() if ok else seed[0],
                                 "why": "is unstable in 3D" if ok else f"fails ({reason})"}
                self.seeder.active = False
                w.array[:] = converged
                w.scatter_forward()
                self.probe.tip_rotation = phi_before
                self.problem.pressure.value = pressure_of(value)
                self.problem.update_material(tangent=False)
                return value, its_total
            if (ok and name == "pressure" and self.control.stable_steps
                    and self.problem.num_negative_modes() > 0):  # not where the fibre can be
                ok, reason = False, "unstable state"
            if not ok and seed is not None:  # near the branch's end: own steps to the snap
                self.seeder.branch_failed = True
            if not ok and predicted and (its == 0 or seed is not None):
                # the predicted state itself failed (an inverted element; cut steps would fail
                # at once too, ending the branch early): the same step from the last state
                self.progress(f"    {'seeded' if seed is not None else 'predicted'} state "
                              f"failed ({reason}): the step again from the last converged state")
                self.probe.tip_rotation = phi_before
                seed = None
                w.array[:] = converged
                w.scatter_forward()
                ok, its, reason = self.problem.solve(pressure_of(trial))
                its_total += its
            if ok:
                self.problem.commit()
                if seed is not None and seed[2] and self.result.rows:
                    s.pending_jump = self.result.rows[-1]
                s.history = (name, value, converged)
                value = trial
                if its <= self.control.easy_its:  # grow, but never past the level spacing
                    step = min(step * self.control.growth, self.problem.case.loading.dp)
                s.step = step
                continue
            w.array[:] = converged
            w.scatter_forward()
            self.probe.tip_rotation = phi_before
            self.problem.pressure.value = pressure_of(value)  # the converged state's own
            self.problem.update_material(tangent=False)
            s.stalled_at = pressure_of(trial)
            step /= 2
            s.step = step
            self.progress(f"    step cut to {step:.3g} ({reason} after {its} its)"
                          + (f": {self.problem.failure.strip().splitlines()[-1]}"
                             if self.problem.failure else ""))
            # the tip ramp's parameter is a fraction of the load, the pressure's is in kPa
            scale = self.problem.case.loading.dp if name == "pressure" else 1.0
            if step < self.control.min_step * scale:
                apply(value)
                return value, its_total
        return value, its_total

    # --- the programme --------------------------------------------------------------
    def run(self) -> RunResult:
        """Run the programme: the tip load at P = 0, then the pressure levels.

        A resumed run starts from the checkpoint's state. Ctrl-C and SIGTERM (on every rank)
        end it cleanly, with everything computed so far written.

        Returns
        -------
        RunResult
            Its ``status``: "completed", "ballooned", "stopped: ..." or "interrupted ...".

        Examples
        --------
        >>> result = Inflation(problem, "runs/twisted").run()            # doctest: +SKIP
        >>> result.status, len(result.jumps)                             # doctest: +SKIP
        ('completed', 0)
        """
        levels = self.problem.case.loading.pressures()
        s, ends, rec = self.state, self.ends, self.recorder
        self.problem.interrupted = None

        def terminate(signum, frame):
            """Ctrl-C or SIGTERM: a clean shutdown. Raised inside a SNES callback the exception
            reaches Python as a PETSc error, so the problem is told too."""
            self.problem.interrupted = signum
            raise KeyboardInterrupt(f"signal {signum}")

        # every rank (mpiexec forwards the signal to all), so that all of them stop together
        old = {sig: signal.signal(sig, terminate) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            if not self.resumed:
                self._tip_load()
                s.step = self.problem.case.loading.dp  # the tip ramp's step is a fraction
                if self.control.control == "volume":
                    ends.volume_path.start(levels[-1], mode="run")
            for k, level in enumerate(levels, start=1):
                while level > s.P + 1e-12:
                    if s.relaxing is not None:  # resumed in the middle of a flow
                        if not ends.relax():
                            raise RunStopped(s.stop_reason)
                        continue
                    if s.volume is not None:  # following the path in volume
                        if not ends.volume_path.follow():
                            raise RunStopped(s.stop_reason)
                        continue
                    if s.arc is None and ends.at_rest():  # Newton cannot close it
                        s.stalled_at = min(level, s.P + s.step)
                        if not ends.relax(kind="step"):
                            raise RunStopped(s.stop_reason)
                        continue
                    if s.arc is None:
                        reached, its = self._ramp(lambda v: None, s.P, level, s.step,
                                                  pressure_of=lambda v: v, name="pressure")
                        if reached >= level - 1e-12:
                            s.P = level
                            rec.report(rec.record(level, its), f"{k}/{len(levels)}")
                            break
                        if reached > s.P:
                            s.P = reached
                            rec.record(reached, its)
                        if self._landing is not None:  # the seed's snap, taken by the flow
                            self._flow_from_landing()
                            continue
                        if self.control.snap == "path":
                            self.progress(f"  pressure steps stall near {reached:g} kPa: "
                                          "following the path in volume")
                            ends.volume_path.start(level)
                            continue
                        self.progress(f"  pressure steps stall near {reached:g} kPa: "
                                      "following the path by arc length")
                        ends.start_arc(level)
                    if not ends.follow():  # to the level, or to where a snap lands
                        raise RunStopped(s.stop_reason)
            self.result.status = "completed"
        except RunStopped as err:
            self.result.stop_reason = str(err)
            self.result.status = ("ballooned" if s.stop_kind == "ballooned"
                                  else f"stopped: {err}")
        except KeyboardInterrupt as err:
            self.result.status = f"interrupted ({err or 'Ctrl-C'})"
        finally:
            for sig, handler in old.items():
                signal.signal(sig, handler)
            rec.close()
        found = describe(stability_findings(self.result.rows))  # the status does not say it
        self.progress(f"  {self.result.status}" + (f": {self.result.stop_reason}"
                                                   if s.stop_kind == "ballooned" else "")
                      + f"; {found}")
        return self.result

    def _flow_from_landing(self) -> None:
        """The damped flow from the revolved axisymmetric landing state of a snap at its
        pressure (the 3D Newton failed there, or found it unstable); the 3D run steps on its
        own from where the flow settles."""
        land, self._landing = self._landing, None
        self.progress(f"  the axisymmetric landing state at {land['pressure']:g} kPa "
                      f"{land['why']}: the damped flow from there")
        self.problem.w.x.array[:] = land["state"]
        self.problem.w.x.scatter_forward()
        self.probe.tip_rotation = land["rotation"]
        self.state.stalled_at = land["pressure"]
        if not self.ends.relax(kind="seed"):
            raise RunStopped(self.state.stop_reason)

    def _seed_stable(self) -> bool:
        """Whether the current (seeded, converged) 3D state is stable."""
        return not self.control.stability or self.problem.num_negative_modes() == 0

    def _tip_load(self) -> None:
        """The 0.6 g clamp hung from the tip at zero pressure (adaptive steps of its weight)."""
        p, tip = self.problem, self.problem.case.loading.tip_load
        its = 0
        if tip > 0:
            full = float(p.tip_traction.value)

            def set_tip(frac: float) -> None:
                p.tip_traction.value = frac * full

            reached, its = self._ramp(set_tip, 0.0, 1.0, 1.0, lambda frac: 0.0, "tip")
            if reached < 1.0:
                raise RunStopped(f"the tip load alone did not converge "
                                 f"(reached {reached:.0%} of {tip:g} mN)")
        self.recorder.report(self.recorder.record(0.0, its),
                             f"0/{len(p.case.loading.pressures())}")
