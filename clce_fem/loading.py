"""Load stepping: the quasi-static inflation of a fibre, as in the experiment.

The pressure is raised towards each level of the programme (``dp`` apart) with **adaptive
steps**: a step that converges in few Newton iterations lets the next one grow (x1.5, never past
the next level), a step that fails is halved; below ``min_step`` the branch has ended. Then a
**pseudo-dynamic jump** looks for the branch the fibre snaps to: a sequence of viscous
(implicit gradient-flow) solves at the target pressure, anchored at the last state, with the
viscosity relaxed to zero; if that settles, the jump is recorded (from-pressure, from-state,
to-state) and loading goes on, otherwise the run stops with a message. Every converged state is
appended to the CSV and the XDMF file at once, so an interrupted or failed run keeps everything
computed so far.

The 0.6 g tip load is applied first, at zero pressure, with the same adaptive stepping.
"""

from __future__ import annotations

import json
import math
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from . import io as table_io
from .measure import FieldWriter, Probe
from .solver import FibreProblem


class RunStopped(RuntimeError):
    """The run could not go on (no convergence, even after a jump); results are kept."""


@dataclass
class StepControl:
    """Adaptive stepping (kPa): ``min_step``, the iteration count below which a step may grow
    (``easy_its``), the growth factor, and the pseudo-dynamic jump's viscosity schedule
    (multiples of ``mu / wall^2``, kPa/mm^2)."""

    min_step: float = 0.05
    easy_its: int = 6
    growth: float = 1.5
    stability: bool = True
    jump_viscosities: tuple[float, ...] = (10.0, 3.0, 1.0, 0.3, 0.1, 0.03, 0.01)
    jump_pseudo_steps: int = 12


@dataclass
class RunResult:
    """Rows written (one per converged pressure), jumps, status message and timings (s)."""

    rows: list[dict] = field(default_factory=list)
    jumps: list[dict] = field(default_factory=list)
    status: str = "running"
    timings: dict = field(default_factory=dict)


def _terminate(signum, frame):  # SIGTERM -> the same clean shutdown as Ctrl-C
    raise KeyboardInterrupt(f"signal {signum}")


class Inflation:
    """Drive one :class:`FibreProblem` through the pressure programme of its case."""

    def __init__(self, problem: FibreProblem, output: str | Path | None = None,
                 control: StepControl | None = None,
                 progress: Callable[[str], None] | None = print):
        self.problem, self.control = problem, control or StepControl()
        self.probe = Probe(problem)
        self.rank0 = problem.comm.rank == 0
        self.progress = progress if self.rank0 and progress else (lambda msg: None)
        self.output = Path(output) if output is not None else None
        self.fields = None
        if self.output is not None:
            if self.rank0:
                self.output.mkdir(parents=True, exist_ok=True)
            problem.comm.barrier()
            self.fields = FieldWriter(problem, self.probe, self.output / "fields.xdmf")
        self.result = RunResult()
        self.t0 = time.perf_counter()
        self._history: tuple | None = None  # (parameter, value, state) of the last step

    # --- one load parameter, adaptive steps ---------------------------------------------
    def _ramp(self, apply: Callable[[float], None], start: float, stop: float, step: float,
              pressure_of: Callable[[float], float], name: str) -> tuple[float, int]:
        """Advance the load parameter ``name`` from ``start`` to ``stop``; returns (reached,
        Newton iterations). Each step starts from the secant predictor through the last two
        converged states of the same parameter (measured on the coarse twisted fibre: 24
        iterations for a 2.5 kPa step without it, 4-5 with it)."""
        if self._history is not None and self._history[0] != name:
            self._history = None
        value, its_total = start, 0
        w = self.problem.w.x
        while value < stop - 1e-12:
            trial = min(stop, value + step)
            apply(trial)
            converged = w.array.copy()
            if self._history is not None:  # secant predictor along the path
                _, v_prev, w_prev = self._history
                if value > v_prev:
                    w.array[:] += (converged - w_prev) * (trial - value) / (value - v_prev)
                    w.scatter_forward()
            ok, its, reason = self.problem.solve(pressure_of(trial))
            its_total += its
            if ok:
                self.problem.commit()
                self._history = (name, value, converged)
                value = trial
                if its <= self.control.easy_its:
                    step *= self.control.growth
                continue
            w.array[:] = converged
            w.scatter_forward()
            self.problem.update_material(tangent=False)
            step /= 2
            self.progress(f"    step cut to {step:.3g} ({reason} after {its} its)"
                          + (f": {self.problem.failure.strip().splitlines()[-1]}"
                             if self.problem.failure else ""))
            if step < self.control.min_step:
                apply(value)
                return value, its_total
        return value, its_total

    def _record(self, pressure: float, its: int) -> dict:
        p = self.problem
        row = {"pressure_kPa": pressure, **self.probe.observables()}
        if self.control.stability:
            neg = p.num_negative_modes()
            row["stable"], row["negative_modes"] = neg == 0, neg
        else:
            row["stable"], row["negative_modes"] = "", ""
        row["newton_its"] = its
        row["wall_time_s"] = time.perf_counter() - self.t0
        self.result.rows.append(row)
        if self.rank0 and self.output is not None:
            table_io.write_csv(self.output / "results.csv", self.result.rows)
        if self.fields is not None:
            self.fields.write(pressure)
        return row

    def _jump(self, pressure: float) -> bool:
        """Pseudo-dynamic search for the branch the fibre snaps to at ``pressure`` (kPa)."""
        p, c = self.problem, self.control
        self._history = None  # the path is left: no predictor across a jump
        before = dict(self.result.rows[-1]) if self.result.rows else {}
        scale = p.case.material.mu / p.case.geometry.wall**2
        backup = p.w.x.array.copy()
        for eta in c.jump_viscosities:
            for _ in range(c.jump_pseudo_steps):
                ok, its, reason = p.solve(pressure, eta=eta * scale)
                if not ok:
                    break
                p.commit()
            self.progress(f"    jump search at {pressure:g} kPa: viscosity {eta:g}, "
                          f"{'ok' if ok else reason}")
        ok, its, reason = p.solve(pressure)
        if not ok:
            p.w.x.array[:] = backup
            p.w.x.scatter_forward()
            p.commit()
            return False
        p.commit()
        after = self._record(pressure, its)
        self.result.jumps.append({"from_pressure_kPa": before.get("pressure_kPa"),
                                  "to_pressure_kPa": pressure, "from": before, "to": after})
        self.progress(f"  JUMP to {pressure:g} kPa: length {before.get('length_strain', 0):+.3f}"
                      f" -> {after['length_strain']:+.3f}, twist "
                      f"{before.get('twist_deg', 0):+.1f} -> {after['twist_deg']:+.1f} deg")
        return True

    # --- the programme --------------------------------------------------------------
    def run(self) -> RunResult:
        """Tip load at P = 0, then the pressure levels; returns the :class:`RunResult`."""
        p, case = self.problem, self.problem.case
        levels = case.loading.pressures()
        old = signal.signal(signal.SIGTERM, _terminate) if self.rank0 else None
        try:
            tip = case.loading.tip_load
            its = 0
            if tip > 0:
                def set_tip(frac: float) -> None:
                    p.tip_traction.value = frac * self._tip_full
                self._tip_full = float(p.tip_traction.value)
                reached, its = self._ramp(set_tip, 0.0, 1.0, 1.0, lambda frac: 0.0, "tip")
                if reached < 1.0:
                    raise RunStopped(f"the tip load alone did not converge "
                                     f"(reached {reached:.0%} of {tip:g} mN)")
            row = self._record(0.0, its)
            self._report(row, 0, len(levels))
            P, step = 0.0, case.loading.dp
            for k, level in enumerate(levels, start=1):
                reached, its = self._ramp(lambda v: None, P, level, step,
                                          pressure_of=lambda v: v, name="pressure")
                if reached < level - 1e-12:
                    if reached > P:
                        self._record(reached, its)
                    self.progress(f"  branch ends near {reached:g} kPa: trying a jump")
                    if not self._jump(level):
                        raise RunStopped(f"no equilibrium found at {level:g} kPa after the "
                                         f"branch ended at {reached:g} kPa (pressure control "
                                         f"cannot follow it; try a smaller --dp)")
                else:
                    self._report(self._record(level, its), k, len(levels))
                P = level
            self.result.status = "completed"
        except RunStopped as err:
            self.result.status = f"stopped: {err}"
        except KeyboardInterrupt as err:
            self.result.status = f"interrupted ({err or 'Ctrl-C'})"
        finally:
            if old is not None:
                signal.signal(signal.SIGTERM, old)
            if self.fields is not None:
                self.fields.close()
            self.result.timings["total_s"] = time.perf_counter() - self.t0
        self.progress(f"  {self.result.status}")
        return self.result

    def _report(self, row: dict, k: int, n: int) -> None:
        elapsed = time.perf_counter() - self.t0
        left = elapsed / k * (n - k) if k else math.nan
        self.progress(
            f"P = {row['pressure_kPa']:6.1f} kPa [{k}/{n}] Newton {row['newton_its']:3d} | "
            f"length {row['length_strain']:+.3f} diameter {row['diameter_strain']:+.3f} "
            f"twist {row['twist_deg']:+7.1f} deg  {row['wavelength_nm']:5.0f} nm "
            f"{'stable' if row['stable'] is True else 'UNSTABLE' if row['stable'] is False else ''}"
            f" | {elapsed:6.1f} s" + (f", ~{left:.0f} s left" if k else ""))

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
            "status": self.result.status,
            "jumps": self.result.jumps,
            "timings": self.result.timings,
            **(extra or {}),
        }
        table_io.atomic_write(self.output / "run.json",
                               json.dumps(record, indent=2, default=str))
