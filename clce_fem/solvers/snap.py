"""Passing the end of a pressure-controlled branch (a snap, or a turn so sharp that pressure
steps stall): :class:`BranchEnds`, the solvers the load stepping
(:class:`clce_fem.solvers.inflation.Inflation`) hands over to, in three ways.

- ``path`` (default): the equilibrium path followed in volume, the pressure its multiplier,
  through the pressure maximum and the unstable branch until the pressure is back up at the
  maximum on a stable branch: the landing state (:mod:`clce_fem.solvers.landing`). Where the
  path cannot be followed the damped flow below takes over from the furthest state reached.

The other two start with PETSc's SNESNEWTONAL, the pressure free, which takes the fibre round
sharp turns of a stable branch (the longitudinal fibre's twist onset).

- ``relax``: once the arc length has passed a pressure maximum (or cannot go on),
  the damped flow of :mod:`clce_fem.solvers.relaxation` at 1% above the maximum, as the fibre moves
  in the experiment, until it settles in a stable equilibrium (or comes to rest, where Newton
  cannot close the residual); that state is recorded (``path`` = "relaxation", with its
  ``residual_mN``; the flow itself in ``relaxation-N.csv``, checkpointed at every step) with
  the jump to it, and pressure control goes on from there.
- ``arc-length``: the arc length goes on along the connected path through its unstable part
  until the pressure is back up at the level; the snap is recorded where the new branch
  crosses the limit pressure. It traces the unstable branch but cannot leave the connected
  path (the longitudinal fibre's post-snap state lies on another branch).

Units: kPa, mm, deg.

Examples
--------
>>> from clce_fem.solvers.snap import BranchEnds
>>> ends = BranchEnds(problem, control, state, recorder)  # those of an Inflation  # doctest: +SKIP
>>> ends.start_arc(target=40.0)                                     # doctest: +SKIP
>>> ends.follow()  # to 40 kPa, or to where the fibre snaps to        # doctest: +SKIP
True
"""

from __future__ import annotations

import math

from clce_fem.output import tables as table_io
from clce_fem.solvers.arclength import ArcLength
from clce_fem.solvers.control import SNAP_OVERSHOOT
from clce_fem.solvers.landing import VolumePath
from clce_fem.solvers.relaxation import DampedFlow, relax

#: A relaxation that changes the length or diameter strain by more than this, or the twist by
#: more than :data:`SNAP_TWIST_DEG`, is recorded as a snap; a smaller one just carried the
#: fibre round a sharp turn of its branch.
SNAP_STRAIN = 0.01
SNAP_TWIST_DEG = 5.0



def _interpolate(below: dict, above: dict, pressure: float) -> dict:
    """The numeric observables at ``pressure`` (kPa) between two path points, linearly."""
    t = (pressure - below["pressure_kPa"]) / (above["pressure_kPa"] - below["pressure_kPa"])
    return {k: below[k] + t * (above[k] - below[k]) for k in below
            if isinstance(below[k], float) and isinstance(above.get(k), float)}


class BranchEnds:
    """The solvers past the end of a pressure-controlled branch of ``problem``.

    Parameters
    ----------
    problem : MixedProblem
        The 3D or axisymmetric problem.
    control : StepControl
        The stepping's controls (``snap``, arc-length and flow settings, stability).
    state : PathState
        The driver's position on the path, shared with the load stepping.
    recorder : Recorder
        Where every state of the path and of a flow is recorded.
    seeder : Seeder or None
        The axisymmetric run seeding a 3D one (it knows where the fibre balloons).

    Examples
    --------
    >>> from clce_fem.solvers.snap import BranchEnds
    >>> run = Inflation(problem, "runs/longitudinal")  # it makes its BranchEnds  # doctest: +SKIP
    >>> run.ends.rows is run.result.rows                               # doctest: +SKIP
    True
    """

    def __init__(self, problem, control, state, recorder, seeder=None) -> None:
        self.problem, self.control, self.state = problem, control, state
        self.recorder, self.seeder = recorder, seeder
        self.progress = recorder.progress
        self._arc_solver: ArcLength | None = None  # made on first use
        self._flow: DampedFlow | None = None
        self._volume_path: VolumePath | None = None

    @property
    def volume_path(self) -> VolumePath:
        """The follower of the path in volume (made on first use).

        Examples
        --------
        >>> ends.volume_path.start(60.0)                                  # doctest: +SKIP
        """
        if self._volume_path is None:
            self._volume_path = VolumePath(self)
        return self._volume_path

    @property
    def rows(self) -> list[dict]:
        """The rows recorded so far (a resume replaces the list).

        Examples
        --------
        >>> ends.rows[-1]["path"]                                         # doctest: +SKIP
        'pressure'
        """
        return self.recorder.result.rows

    def _owned(self, a):
        n = self.problem.W.dofmap.index_map.size_local * self.problem.W.dofmap.index_map_bs
        return a[:n]

    def _dot(self, a, b) -> float:
        return self.problem.comm.allreduce(float(self._owned(a) @ self._owned(b)))

    def _stop(self, reason: str, ballooned_at: float | None = None) -> bool:
        self.state.stop_reason = reason
        if ballooned_at is not None:
            self.state.stop_kind = "ballooned"
            self.recorder.result.limit_kPa = ballooned_at
        return False

    def start_arc(self, target: float) -> None:
        """Begin the arc length at the end of the pressure-controlled branch.

        The last pressure step is the path's tangent, its length the first arc.

        Parameters
        ----------
        target : float
            The pressure level to reach (kPa).

        Examples
        --------
        >>> ends.start_arc(40.0)                                          # doctest: +SKIP
        >>> state.arc["target"], state.arc["direction"]                   # doctest: +SKIP
        (40.0, 1)
        """
        w = self.problem.w.x.array
        tangent = None
        history = self.state.history
        if history is not None and history[0] == "pressure":
            tangent = w - history[2]
        self.state.history = None  # the pressure-controlled predictor is not valid past here
        length = math.sqrt(self._dot(tangent, tangent)) if tangent is not None else 1.0
        self.state.arc = {"target": target, "start": float(self.problem.pressure.value),
                          "tangent": tangent, "length": length, "direction": 1, "limit": None}

    def follow(self) -> bool:
        """Follow the path by arc length until it is back up at its target pressure.

        Arc-length continuation (PETSc SNESNEWTONAL, the pressure free) of ``state.arc``.
        Every point of the path is recorded (``path`` = "arc-length"; unstable states flagged
        by the inertia check). With ``snap="relax"`` the damped flow takes over past the
        pressure maximum (:meth:`relax`); with ``"arc-length"`` a snap is recorded as a jump
        from the limit point to where the new branch crosses the limit pressure.

        Returns
        -------
        bool
            False, with the reason in ``state.stop_reason``, when the fibre balloons or the
            path cannot be followed.

        Examples
        --------
        >>> ends.start_arc(40.0)                                          # doctest: +SKIP
        >>> ends.follow(), state.arc is None                              # doctest: +SKIP
        (True, True)
        """
        p, c, arc, s = self.problem, self.control, self.state.arc, self.state
        w = p.w.x
        flips = 0
        for _ in range(c.arc_max_steps):
            state, p_old = w.array.copy(), float(p.pressure.value)
            if self._arc_solver is None:
                self._arc_solver = ArcLength(p)
            ok, its, reason = self._arc_solver.step(arc["length"], arc["direction"],
                                                    p_max=arc["target"])
            if not ok:
                arc["length"] /= 2
                self.progress(f"    arc-length step cut to {arc['length']:.3g} ({reason})")
                if arc["length"] < c.arc_min_length:
                    return self._give_way(f"the arc-length path could not be followed beyond "
                                          f"{p_old:g} kPa ({reason})")
                continue
            step = w.array - state
            tangent = arc["tangent"]
            if tangent is not None and self._dot(step, tangent) < 0:  # went back along the path
                w.array[:] = state
                w.scatter_forward()
                p.pressure.value = p_old
                p.update_material(tangent=False)
                arc["direction"] = -arc["direction"]  # past a turn in pressure: the other way
                flips += 1
                if flips == 2:  # both ways lead back: a sharp bend, a shorter arc
                    arc["length"] /= 2
                    flips = 0
                    self.progress(f"    arc-length step cut to {arc['length']:.3g} (the "
                                  f"corrector went back along the path)")
                    if arc["length"] < c.arc_min_length:
                        return self._give_way(f"the arc-length path turns too sharply at "
                                              f"{p_old:g} kPa to be followed")
                continue
            flips = 0
            p.commit()
            P = float(p.pressure.value)
            arc["direction"], arc["tangent"] = (1 if P >= p_old else -1), step
            growth = (c.growth if its <= c.arc_easy_its
                      else 0.7 if its > c.arc_easy_its + 4 else 1.0)
            arc["length"] *= growth
            if arc["limit"] is None and P < p_old:  # past the pressure maximum
                arc["limit"] = len(self.rows) - 1
            row = self.recorder.record(P, its, path="arc-length")
            self.recorder.report(row, "arc")
            peak = (self.rows[arc["limit"]]["pressure_kPa"]
                    if arc["limit"] is not None else None)
            if (peak is not None and self.seeder is not None
                    and self.seeder.balloons_above(peak)):  # past the last maximum: balloons
                return self._stop(f"the fibre balloons: the 3D pressure maximum is "
                                  f"{peak:g} kPa (arc length), and the axisymmetric run has "
                                  f"no equilibrium past its own at "
                                  f"{self.seeder.limit_kPa:g} kPa", ballooned_at=peak)
            if arc["limit"] is not None and c.snap == "relax":  # the snap: as in the experiment
                limit = arc["limit"]
                s.arc = None
                s.stalled_at = self.rows[limit]["pressure_kPa"] * (1 + SNAP_OVERSHOOT)
                return self.relax(limit, kind="snap")
            if arc["limit"] is not None:
                limit = self.rows[arc["limit"]]
                if P >= limit["pressure_kPa"] > p_old:
                    self._note_jump(limit, _interpolate(self.rows[-2], row,
                                                        limit["pressure_kPa"]), "arc-length",
                                    info={"method": "arc-length"})
                    arc["limit"] = None
            if P >= arc["target"] - 1e-9:
                s.arc, s.P = None, arc["target"]
                return True
            if self.ballooning(row):
                return False
        return self._give_way(f"the arc-length path from {arc['start']:g} kPa did not reach "
                              f"{arc['target']:g} kPa in {c.arc_max_steps} steps")

    def _give_way(self, reason: str) -> bool:
        """The arc length cannot go on: with ``snap="relax"`` the damped flow takes over (at
        the pressure of the step that failed if the path did not get past it, else just above
        where it got to), else the run stops with ``reason``."""
        if self.control.snap != "relax":
            return self._stop(reason)
        self.progress(f"    {reason}: relaxing instead")
        last = self.rows[-1]["pressure_kPa"]  # where the path got to
        if self.state.stalled_at <= last:
            self.state.stalled_at = last * (1 + SNAP_OVERSHOOT)
        self.state.arc = None
        return self.relax()

    @property
    def balloon_limit(self) -> float:
        """The diameter strain past which a path or flow that finds no equilibrium balloons:
        ``control.balloon_diameter_strain``, or for a finite extensibility ``Jm`` the strain
        at which a circumferential stretch alone reaches its limit, ``sqrt(Jm + 3) - 1``
        (short of it the stiffening still holds the fibre).

        Examples
        --------
        >>> ends.balloon_limit  # the paper's energy: no limit of its own    # doctest: +SKIP
        3.0
        """
        jm = self.problem.case.material.jm
        return max(self.control.balloon_diameter_strain,
                   math.sqrt(jm + 3.0) - 1.0 if math.isfinite(jm) else 0.0)

    def ballooning(self, row: dict) -> str:
        """Whether a state is past the balloon limit, with the message why.

        Parameters
        ----------
        row : dict
            A recorded row (its ``diameter_strain``).

        Returns
        -------
        str
            The stop message (also set as ``state.stop_reason``, the run marked "ballooned")
            when the diameter strain is past :attr:`balloon_limit`, else "".

        Examples
        --------
        >>> ends.ballooning({"diameter_strain": 0.2, "pressure_kPa": 40.0})  # doctest: +SKIP
        ''
        """
        if row["diameter_strain"] <= self.balloon_limit:
            return ""
        peak = max(r["pressure_kPa"] for r in self.rows)
        self._stop(f"the fibre balloons: the pressure peaks at {peak:g} kPa and the fibre reaches "
                f"{row['diameter_strain']:.0%} diameter strain at "
                f"{row.get('pressure_kPa', self.problem.pressure.value):g} kPa without finding "
                f"an equilibrium (none above the peak)", ballooned_at=peak)
        return self.state.stop_reason

    def at_rest(self) -> bool:
        """Whether the last state is a flow's state at rest (not an equilibrium to solver
        tolerance).

        From there Newton cannot close the residual, so the next pressure is also reached by
        the flow (:meth:`relax` with ``kind="step"``).

        Examples
        --------
        >>> ends.at_rest()  # the last row is a pressure step's             # doctest: +SKIP
        False
        """
        last = self.rows[-1] if self.rows else {}
        return (last.get("path") == "relaxation"
                and (last.get("residual_mN") or 0.0) > 1e3 * self.problem.opts.atol)

    def relax(self, limit_row: int | None = None, kind: str = "stall") -> bool:
        """The damped flow at ``state.stalled_at`` until the fibre settles.

        Records the state it settles in and the passage to it; every flow step goes to
        ``relaxation-<n>.csv`` (and its picture) and the checkpoint, so a flow resumes.

        Parameters
        ----------
        limit_row : int, optional
            The row the flow starts from (default: the last one).
        kind : {"stall", "snap", "step", "seed"}
            "snap": past a pressure maximum (a jump); "stall": the path could not be followed
            (a jump if the state changed by more than :data:`SNAP_STRAIN` /
            :data:`SNAP_TWIST_DEG`); "step": the next pressure from a state at rest (no jump);
            "seed": from the revolved axisymmetric landing state (a jump).

        Returns
        -------
        bool
            False, with the reason in ``state.stop_reason``, if it does not settle.

        Examples
        --------
        >>> state.stalled_at = 1.01 * 42.0  # just above the pressure maximum  # doctest: +SKIP
        >>> ends.relax(kind="snap"), ends.rows[-1]["path"]                 # doctest: +SKIP
        (True, 'relaxation')
        """
        p, s, rec = self.problem, self.state, self.recorder
        n = sum(r.get("path") == "relaxation" for r in self.rows) + 1
        table = rec.output / f"relaxation-{n}.csv" if rec.output is not None else None
        flow = s.relaxing
        if flow is not None:  # resumed from its checkpoint
            flow.setdefault("kind", kind)
        else:  # a new flow
            flow = s.relaxing = {
                "pressure": s.stalled_at, "damping": None, "steps": 0, "pseudo_time": 0.0,
                "limit_row": len(self.rows) - 1 if limit_row is None else limit_row,
                "kind": kind}
            if table is not None and rec.rank0 and table.exists():
                table.unlink()
        limit = self.rows[flow["limit_row"]]
        P = p.pressure.value = flow["pressure"]
        start = {"step": "from the state at rest at", "snap": "past the pressure maximum at",
                 "seed": "from the revolved axisymmetric landing state, after the 3D state at"
                 }.get(flow["kind"], "where the path could not be followed, near")
        self.progress(f"  {start} {limit['pressure_kPa']:g} kPa: relaxing (damped flow) at "
                      f"{P:g} kPa" + (f", resumed after {flow['steps']} steps"
                                      if flow["steps"] else ""))
        s.history = None  # the secant predictor is not valid across the flow
        stable = (lambda: p.num_negative_modes() == 0) if self.control.stability else (lambda: True)

        def record(row: dict) -> None:  # every flow step is kept, and resumable
            row["step"] += flow["steps"]
            row["pseudo_time"] += flow["pseudo_time"]
            if table is not None and rec.rank0:
                table_io.append_row(table, row, columns=list(row))
            if rec.output is not None:
                rec.checkpoint(relax={**flow, "damping": row["damping_kPa"],
                                      "steps": row["step"] + 1,
                                      "pseudo_time": row["pseudo_time"]})

        if self._flow is None:
            self._flow = DampedFlow(p)
        res = relax(self._flow, rec.probe.observables, stable, self.control.relax, self.progress,
                    give_up=self.ballooning, record=record, damping=flow["damping"])
        s.relaxing = None
        if table is not None and rec.rank0 and table.exists():
            from clce_fem.pictures.curves import plot_relaxation

            plot_relaxation(table.with_suffix(".png"), table_io.read_csv(table),
                            f"snap {n}: damped flow at {P:g} kPa from the branch's end at "
                            f"{limit['pressure_kPa']:g} kPa ({res.message})")
        if not res.arrived:
            return self._stop(f"at {P:g} kPa, past the branch that ended at "
                              f"{limit['pressure_kPa']:g} kPa: {res.message}")
        s.P = P
        row = rec.record(P, sum(st["newton_its"] for st in res.steps), path="relaxation",
                         extra={"residual_mN": res.residual})
        rec.report(row, f"relaxed, {len(res.steps)} steps")
        self.progress(f"    {res.message}")
        if flow["kind"] == "step":
            if len(res.steps) <= self.control.easy_its:  # an easy flow: a longer next step
                s.step = min(s.step * self.control.growth, p.case.loading.dp)
        else:
            self._note_jump(limit, row, f"relaxation-{n}",
                            snap=True if flow["kind"] in ("snap", "seed") else None,
                            info={"method": "flow", "residual_mN": res.residual,
                                  "newton_its": row["newton_its"], "flow_steps": len(res.steps)})
        return True

    def _note_jump(self, limit: dict, to: dict, via: str, snap: bool | None = None,
                   info: dict | None = None) -> None:
        """Record the passage from the ``limit`` state (the end of a branch) to the state
        ``to``: a snap if ``snap``, or (``None``) if the length, diameter or twist changed by
        more than :data:`SNAP_STRAIN` / :data:`SNAP_TWIST_DEG`, else a sharp turn."""
        if snap is None:
            snap = (max(abs(to[k] - limit[k]) for k in ("length_strain", "diameter_strain"))
                    > SNAP_STRAIN or abs(to["twist_deg"] - limit["twist_deg"]) > SNAP_TWIST_DEG)
        self.recorder.note_jump(limit, to, via, snap, info)
