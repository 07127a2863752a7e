"""Load stepping: the quasi-static inflation of a fibre, as in the experiment.

The pressure is raised towards each level of the programme (``dp`` apart) with **adaptive
steps**: a step that converges in few Newton iterations lets the next one grow (x1.5, never past
the next level), a step that fails is halved; below ``min_step`` (a fraction of ``dp``) the
pressure-controlled branch is taken to have ended (a limit point: the fibre would snap, or a
turn so sharp that pressure steps stall). From there the path is followed by **arc-length
continuation** (PETSc's SNESNEWTONAL, the pressure a free load parameter). Past a pressure
maximum, by default (``snap="relax"``), the fibre **moves as it does in the experiment**: the
damped flow of :mod:`clce_fem.relaxation` just above the maximum, until it settles, which is
recorded (``path`` = "relaxation") with the jump to it; pressure control then goes on. With
``snap="arc-length"`` the arc length goes on through the unstable part, until the pressure is
back up at the level (it cannot leave the connected path: :mod:`clce_fem.snap`). A fibre that
balloons (no equilibrium above a pressure maximum) stops the run with that message. Every
converged state is appended to the CSV and the XDMF file at once, so an interrupted or failed
run keeps everything computed so far.

The 0.6 g tip load is applied first, at zero pressure, with the same adaptive stepping.
"""

from __future__ import annotations

import json
import signal
import time
from collections.abc import Callable
from pathlib import Path

from . import checkpoint
from . import io as table_io
from .arclength import ArcLength
from .problem import MixedProblem
from .relaxation import DampedFlow
from .snap import BranchEnds
from .stepping import RunResult, RunStopped, StepControl  # noqa: F401  (re-exported)


class Inflation(BranchEnds):
    """Drive one problem (:class:`~clce_fem.problem.MixedProblem`: 3D or axisymmetric)
    through the pressure programme of its case."""

    def __init__(self, problem: MixedProblem, output: str | Path | None = None,
                 control: StepControl | None = None,
                 progress: Callable[[str], None] | None = print, resume: bool = False,
                 seeder=None, observers: tuple[Callable[[dict], None], ...] = ()):
        """``output``: the run folder (results.csv, fields.xdmf, run.json, checkpoint/);
        ``resume``: continue from the checkpoint in ``output`` (same case, mesh and ranks);
        ``seeder``: a :class:`clce_fem.seed.Seeder`, the predictor of every pressure step
        from an axisymmetric run; ``observers``: called with every recorded row."""
        self.problem, self.control = problem, control or StepControl()
        self.seeder, self.observers = seeder, tuple(observers)
        # the solvers past a branch's end, made on first use (clce_fem.snap)
        self._arc_solver: ArcLength | None = None
        self._flow: DampedFlow | None = None
        self._pending_jump: dict | None = None  # a seeded step crossed a snap from this row
        self._landing: dict | None = None  # a seeded landing state the 3D Newton cannot take
        self.stop_kind = ""  # "ballooned": a result of the model, not a failure
        self.probe = problem.probe()
        self.rank0 = problem.comm.rank == 0
        self.progress = progress if self.rank0 and progress else (lambda msg: None)
        self.output = Path(output) if output is not None else None
        self.fields = None
        if self.output is not None:
            if self.rank0:
                self.output.mkdir(parents=True, exist_ok=True)
            problem.comm.barrier()
        self.result = RunResult()
        self.t0 = time.perf_counter()
        self._history: tuple | None = None  # (parameter, value, state) of the last step
        self._P, self._step = 0.0, problem.case.loading.dp  # pressure reached, next step (kPa)
        self._arc: dict | None = None  # arc-length continuation in progress
        self._stalled_at = 0.0  # pressure of the last failed step (kPa)
        self._relaxing: dict | None = None  # damped flow in progress (clce_fem.snap)
        self._serial = 0
        self.stop_reason = ""
        self.resumed = False
        if resume:
            if self.output is None:
                raise ValueError("resume needs the run folder (output)")
            self._restore()
        if self.output is not None:
            self.fields = problem.field_writer(self.probe, self.output / "fields.xdmf",
                                               append=self.resumed)

    # --- one load parameter, adaptive steps ---------------------------------------------
    def _ramp(self, apply: Callable[[float], None], start: float, stop: float, step: float,
              pressure_of: Callable[[float], float], name: str) -> tuple[float, int]:
        """Advance the load parameter ``name`` from ``start`` to ``stop``; returns (reached,
        Newton iterations). Each step starts from the secant predictor through the last two
        converged states of the same parameter (measured on the coarse twisted fibre: 24
        iterations for a 2.5 kPa step without it, 4-5 with it), or its tangent
        (``control.predictor``); a step whose predicted state fails at once is retried from
        the last converged state before it is cut."""
        if self._history is not None and self._history[0] != name:
            self._history = None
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
                or (self.control.predictor == "auto" and self._history is None))
            tangent = self.problem.pressure_tangent() if use_tangent else None
            predicted = True
            if seed is not None:  # the axisymmetric state at this pressure, revolved
                w.array[:] = seed[0]
                self.probe.tip_rotation = seed[1]
            elif tangent is not None:  # Euler predictor: the path's tangent at the last state
                w.array[:] += tangent * (trial - value)
            elif self._history is not None and value > self._history[1]:  # secant predictor
                _, v_prev, w_prev = self._history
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
                # the predicted state itself failed (an inverted element; on the default-mesh
                # twisted tube the cut steps then failed at once until the branch was taken to
                # have ended, at 38.8 instead of 52.8 kPa): the same step from the last state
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
                    self._pending_jump = self.result.rows[-1]
                self._history = (name, value, converged)
                value = trial
                if its <= self.control.easy_its:  # grow, but never past the level spacing
                    step = min(step * self.control.growth, self.problem.case.loading.dp)
                self._step = step
                continue
            w.array[:] = converged
            w.scatter_forward()
            self.probe.tip_rotation = phi_before
            self.problem.pressure.value = pressure_of(value)  # the converged state's own
            self.problem.update_material(tangent=False)
            self._stalled_at = pressure_of(trial)
            step /= 2
            self._step = step
            self.progress(f"    step cut to {step:.3g} ({reason} after {its} its)"
                          + (f": {self.problem.failure.strip().splitlines()[-1]}"
                             if self.problem.failure else ""))
            if step < self.control.min_step * self.problem.case.loading.dp:
                apply(value)
                return value, its_total
        return value, its_total

    def _record(self, pressure: float, its: int, path: str = "pressure",
                extra: dict | None = None) -> dict:
        p = self.problem
        row = {"pressure_kPa": pressure, **self.probe.observables(), "path": path,
               **(extra or {})}
        if self.control.stability:
            row.update(p.stability())
        else:
            row["stable"], row["negative_modes"] = "", ""
        row["newton_its"] = its
        row["wall_time_s"] = time.perf_counter() - self.t0
        self.result.rows.append(row)
        if self._pending_jump is not None:  # a seeded step landed past a snap
            self._note_jump(self._pending_jump, row, "seed", snap=True)
            self._pending_jump = None
        for observe in self.observers:
            observe(row)
        if self.rank0 and self.output is not None:
            table_io.write_csv(self.output / "results.csv", self.result.rows)
        if self.fields is not None:
            self.fields.write(len(self.result.rows) - 1)  # XDMF time = row of results.csv
        if self.output is not None:
            self._checkpoint()
        return row

    # --- checkpoint and resume ---------------------------------------------------------
    def _checkpoint(self, relax: dict | None = None) -> None:
        """Save the current state; ``relax``: the damped flow's, in the middle of one."""
        p = self.problem
        self._serial += 1
        arrays = {"w": p.w.x.array, "directors": p.directors_converged}
        meta = {"serial": self._serial, "pressure": float(p.pressure.value), "P": self._P,
                "step": self._step, "tip_traction": float(p.tip_traction.value),
                "phi_ref": self.probe.tip_rotation, "rows": self.result.rows,
                "jumps": self.result.jumps, "elapsed_s": time.perf_counter() - self.t0}
        if relax is not None:
            meta["relax"] = relax
        if self._history is not None:
            meta["history"] = list(self._history[:2])
            arrays["history_state"] = self._history[2]
        if self._arc is not None:
            meta["arc"] = {k: v for k, v in self._arc.items() if k != "tangent"}
            if self._arc["tangent"] is not None:
                arrays["arc_tangent"] = self._arc["tangent"]
        checkpoint.save(self.output / "checkpoint", p.comm, arrays, meta)

    def _restore(self) -> None:
        arrays, meta = checkpoint.restore(self.problem, self.output / "checkpoint")
        self.probe.tip_rotation = meta["phi_ref"]
        self.result.rows, self.result.jumps = meta["rows"], meta["jumps"]
        self._P, self._step, self._serial = meta["P"], meta["step"], meta["serial"]
        if "history" in meta:
            self._history = (*meta["history"], arrays["history_state"])
        if "arc" in meta:
            self._arc = {**meta["arc"], "tangent": arrays.get("arc_tangent")}
        self._relaxing = meta.get("relax")
        self.t0 -= meta["elapsed_s"]
        self.resumed = True
        self.progress(f"resumed from the checkpoint at {meta['pressure']:g} kPa "
                      f"({len(self.result.rows)} states recorded)")

    # --- the programme --------------------------------------------------------------
    def run(self) -> RunResult:
        """Tip load at P = 0, then the pressure levels (from the checkpoint's state when
        resumed); returns the :class:`RunResult`."""
        levels = self.problem.case.loading.pressures()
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
                self._step = self.problem.case.loading.dp  # the tip ramp's own step is a
                # fraction of the load, not kPa (benchmark: first level in 4 solves, not 1)
            for k, level in enumerate(levels, start=1):
                while level > self._P + 1e-12:
                    if self._relaxing is not None:  # resumed in the middle of a flow
                        if not self._relax():
                            raise RunStopped(self.stop_reason)
                        continue
                    if self._arc is None and self._at_rest():  # Newton cannot close it
                        self._stalled_at = min(level, self._P + self._step)
                        if not self._relax(kind="step"):
                            raise RunStopped(self.stop_reason)
                        continue
                    if self._arc is None:
                        reached, its = self._ramp(lambda v: None, self._P, level, self._step,
                                                  pressure_of=lambda v: v, name="pressure")
                        if reached >= level - 1e-12:
                            self._P = level
                            self._report(self._record(level, its), f"{k}/{len(levels)}")
                            break
                        if reached > self._P:
                            self._P = reached
                            self._record(reached, its)
                        if self._landing is not None:  # the seed's snap, taken by the flow
                            self._flow_from_landing()
                            continue
                        self.progress(f"  pressure steps stall near {reached:g} kPa: "
                                      "following the path by arc length")
                        self._arc = self._start_arc(level)
                    if not self._follow():  # to the level, or to where a snap lands
                        raise RunStopped(self.stop_reason)
            self.result.status = "completed"
        except RunStopped as err:
            self.result.stop_reason = str(err)
            self.result.status = ("ballooned" if self.stop_kind == "ballooned"
                                  else f"stopped: {err}")
        except KeyboardInterrupt as err:
            self.result.status = f"interrupted ({err or 'Ctrl-C'})"
        finally:
            for sig, handler in old.items():
                signal.signal(sig, handler)
            if self.fields is not None:
                self.fields.close()
            self.result.timings["total_s"] = time.perf_counter() - self.t0
        self.progress(f"  {self.result.status}" + (f": {self.result.stop_reason}"
                                                   if self.stop_kind == "ballooned" else ""))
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
        self._stalled_at = land["pressure"]
        if not self._relax(kind="seed"):
            raise RunStopped(self.stop_reason)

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
        self._report(self._record(0.0, its), f"0/{len(p.case.loading.pressures())}")

    def _report(self, row: dict, where: str) -> None:
        """One progress line: pressure, position in the programme (``where``), Newton
        iterations, the observables, stability and the time so far (no time left: past a
        limit point the rest of a run cannot be foreseen)."""
        elapsed = time.perf_counter() - self.t0
        stable = {True: "stable", False: "UNSTABLE"}.get(row["stable"], "")
        self.progress(
            f"P = {row['pressure_kPa']:6.2f} kPa [{where}] Newton {row['newton_its']:3d} | "
            f"length {row['length_strain']:+.3f} diameter {row['diameter_strain']:+.3f} "
            f"twist {row['twist_deg']:+7.1f} deg  {row['wavelength_nm']:5.0f} nm {stable}"
            f" | {elapsed:6.1f} s")

    def write_record(self, extra: dict | None = None) -> None:
        """The run's JSON record: parameters, versions, timings, jumps, status."""
        if not self.rank0 or self.output is None:
            return
        import dolfinx
        import numpy
        from petsc4py import PETSc

        p = self.problem
        record = {
            "case": p.case.to_dict(),
            "solver": vars(p.opts),
            "mesh": {"cells": p.fibre.num_cells, "level": str(p.fibre.sizes),
                     "dofs": p.W.dofmap.index_map.size_global * p.W.dofmap.index_map_bs},
            "mpi_ranks": p.comm.size,
            "versions": {"dolfinx": dolfinx.__version__, "numpy": numpy.__version__,
                         "petsc": ".".join(map(str, PETSc.Sys.getVersion()))},
            "kinematics": p.kinematics,
            "status": self.result.status,
            "stop_reason": self.result.stop_reason,
            "limit_pressure_kPa": self.result.limit_kPa,
            "jumps": self.result.jumps,
            "timings": self.result.timings,
            **(extra or {}),
        }
        table_io.atomic_write(self.output / "run.json",
                               json.dumps(record, indent=2, default=str))
