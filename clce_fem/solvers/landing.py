"""Following the equilibrium path in volume: through a snap to its landing state, or a whole run.

Past the end of a pressure-controlled branch the fibre snaps; the state it lands in lies on the
same equilibrium path, further on, where the pressure has come back up to the jump pressure on a
stable branch. :class:`VolumePath` follows that path with the enclosed volume as the load
parameter (:class:`~clce_fem.solvers.volume.VolumeControl`: the pressure is the volume's
multiplier, so the path goes through the pressure maximum and its unstable, descending part):

1. steps ``dV`` from the branch's end, each from the secant predictor through the last two
   states of the path (in the state and the pressure), the step grown after an easy Newton
   solve and cut after a failed one;
2. where volume steps cannot go on (the volume turns back, e.g. as a bulge forms), the
   pseudo-arc length in the whole state along the same secant takes over;
3. the pressure maximum is tracked; once the path is back up at it, the state there is found by
   interpolating between the two path points on either side and one pressure-controlled Newton
   solve: with no unstable mode it is the **landing state** (otherwise the path goes on). The
   jump is recorded from the maximum to it, ``method`` "path", with its residual, the path's
   lowest pressure between the two (the propagation pressure of a bulge that travels along the
   tube: the plateau's volume range is recorded with it) and the Newton iterations it took.

Every path point is recorded (``path`` "volume"; its ``negative_modes_volume`` are the unstable
modes with the volume held) and checkpointed, so a landing resumes. A whole volume-controlled
run (``control="volume"``) is the same path from the unloaded state to the last pressure, with
no jumps (``path`` "volume-control"). Units: mm, mm^3, kPa.

Examples
--------
>>> from clce_fem.solvers.landing import VolumePath
>>> follower = VolumePath(ends)  # the BranchEnds of an Inflation   # doctest: +SKIP
>>> follower.start(target=60.0, mode="snap")                        # doctest: +SKIP
>>> follower.follow()  # to the landing state, then pressure control goes on  # doctest: +SKIP
True
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from clce_fem.solvers.control import SNAP_OVERSHOOT
from clce_fem.solvers.volume import Constraint, VolumeControl

#: The first volume step, a fraction of the unloaded bore's volume, where the pressure steps
#: give no secant.
FIRST_STEP = 0.02
#: The first volume step past a branch's end, a fraction of the last pressure step's volume
#: change: small, so that the path resolves the pressure maximum the steps stalled below.
PEAK_STEP = 0.25
#: The shortest volume step, a fraction of the unloaded bore's volume: below it the pseudo-arc
#: takes over.
MIN_STEP = 1e-4
#: The shortest pseudo-arc, a fraction of the first one: below it the damped flow takes over.
MIN_ARC = 1e-3
#: Turns of the volume (back, then forward again) at most along one path: more is a neutral
#: mode (a bulge moving to and fro along the tube) that the path would follow without end.
MAX_TURNS = 2
#: Volume steps (in units of the last one that converged) that jump past a fold of the volume.
FOLD_JUMPS: tuple[float, ...] = (1.0, 3.0, 9.0)
#: A plateau of the path: the pressures within this fraction of its lowest pressure.
PLATEAU = 2e-3


class VolumePath:
    """Follow the equilibrium path of the problem of ``ends`` in volume.

    Parameters
    ----------
    ends : BranchEnds
        The solvers past a branch's end: its problem, controls, path state and recorder.

    Examples
    --------
    >>> follower = VolumePath(ends)                                   # doctest: +SKIP
    >>> follower.start(target=250.0, mode="run")  # a volume-controlled run  # doctest: +SKIP
    >>> follower.follow()                                              # doctest: +SKIP
    True
    """

    def __init__(self, ends) -> None:
        self.ends = ends
        self.problem, self.control = ends.problem, ends.control
        self.state, self.recorder = ends.state, ends.recorder
        self.solver = VolumeControl(self.problem)

    def _owned(self, a: np.ndarray) -> np.ndarray:
        pb = self.problem
        return a[:pb.W.dofmap.index_map.size_local * pb.W.dofmap.index_map_bs]

    def _rest_volume(self) -> float:
        return float(self.ends.rows[0]["volume_mm3"]) if self.ends.rows else self.problem.volume()

    def start(self, target: float, mode: str = "snap") -> None:
        """Begin following the path at the current (converged) state.

        Parameters
        ----------
        target : float
            The pressure to reach (kPa): the programme's level (``mode`` "snap") or its last
            pressure (``mode`` "run").
        mode : {"snap", "run"}
            "snap": from the end of a pressure-controlled branch to the landing state;
            "run": a whole volume-controlled run.

        Examples
        --------
        >>> follower.start(60.0)                                          # doctest: +SKIP
        >>> state.volume["mode"], state.volume["peak_row"]                # doctest: +SKIP
        ('snap', 12)
        """
        pb, s = self.problem, self.state
        V = pb.volume()
        dV = FIRST_STEP * self._rest_volume()
        prev = None
        if s.history is not None and s.history[0] == "pressure":  # the last pressure step
            w = pb.w.x.array.copy()
            pb.w.x.array[:] = s.history[2]
            pb.w.x.scatter_forward()
            V_prev = pb.volume()
            pb.w.x.array[:] = w
            pb.w.x.scatter_forward()
            if V > V_prev:
                dV, prev = V - V_prev, {"P": float(s.history[1]), "V": V_prev,
                                        "w": s.history[2].copy()}
                if mode == "snap":
                    dV *= PEAK_STEP
        s.history = None  # the pressure-controlled secant is not valid past here
        at = len(self.ends.rows) - 1
        s.volume = {"mode": mode, "target": target, "start_row": at,
                    "peak_row": at if mode == "snap" else None, "descended": False,
                    "dV": dV, "arc": None, "shrinking": False, "turns": 0, "steps": 0,
                    "its": 0,
                    "prev": prev, "peak_w": pb.w.x.array.copy()}

    def follow(self) -> bool:
        """Follow ``state.volume`` until it lands (``mode`` "snap") or reaches its target.

        Returns
        -------
        bool
            True where pressure control can go on (landed, or at the target); False with
            ``state.stop_reason`` set where the fibre balloons or the path and the damped
            flow fallback both fail.

        Examples
        --------
        >>> follower.start(60.0)                                          # doctest: +SKIP
        >>> follower.follow(), state.volume is None                       # doctest: +SKIP
        (True, True)
        """
        pb, c, s = self.problem, self.control, self.state
        vs = s.volume
        w = pb.w.x
        rest = self._rest_volume()
        for _ in range(c.path_max_steps):
            P0, V0, w0 = float(pb.pressure.value), pb.volume(), w.array.copy()
            ok, its, reason = self._step(vs, P0, V0, w0)
            vs["its"] += its
            if not ok:
                w.array[:] = w0
                w.scatter_forward()
                pb.pressure.value = P0
                pb.update_material(tangent=False)
                if vs["arc"] is None:
                    vs["dV"] /= 2
                    self.ends.progress(f"    volume step cut to {vs['dV'] / rest:.3g} V0 "
                                       f"({reason})")
                    if vs["dV"] < MIN_STEP * rest and self._jump_fold(vs, P0, V0, w0):
                        continue
                    if vs["dV"] < MIN_STEP * rest and vs["prev"] is not None:
                        vs["arc"] = vs["arc0"] = 0.5 * self._secant_length(vs, P0, w0)
                        self.ends.progress("    the volume cannot go on: pseudo-arc length "
                                           "along the path instead")
                    elif vs["dV"] < MIN_STEP * rest:
                        return self._give_way(f"volume steps fail at {P0:g} kPa ({reason})")
                    continue
                vs["arc"] /= 2
                self.ends.progress(f"    pseudo-arc cut to {vs['arc']:.3g} ({reason})")
                if vs["arc"] < MIN_ARC * vs["arc0"]:
                    return self._give_way(f"the path cannot be followed beyond {P0:g} kPa "
                                          f"({reason})")
                continue
            pb.commit()
            P, V = float(pb.pressure.value), pb.volume()
            if (V < V0) != vs["shrinking"]:  # the volume turns (back, or forward again)
                vs["shrinking"] = V < V0
                vs["turns"] += 1
            vs["prev"] = {"P": P0, "V": V0, "w": w0}
            vs["steps"] += 1
            if vs["arc"] is None:
                vs["dV_ok"] = V - V0
            grow = c.growth if its <= c.easy_its else (0.7 if its > c.easy_its + 3 else 1.0)
            if vs["arc"] is None:
                vs["dV"] *= grow
            else:
                vs["arc"] *= grow
            if (vs["mode"] == "run" or not vs["descended"]) and P >= vs["target"] - 1e-9:
                return self._finish_at(vs["target"], its)
            row = self._record(P, its)
            if vs["mode"] == "snap" and self._left_the_path(row):
                return self._give_way(f"the path in volume is unstable at {P:g} kPa with the "
                                      "volume held too (it crossed a bifurcation: the fibre "
                                      "leaves it)")
            if vs["turns"] > MAX_TURNS:
                return self._give_way(f"the volume turns back and forth {vs['turns']} times near "
                                      f"{P:g} kPa (a neutral mode: a bulge that moves along the "
                                      f"tube)")
            if vs["mode"] == "snap":
                peak = self.ends.rows[vs["peak_row"]]["pressure_kPa"]
                if P > peak and not vs["descended"]:
                    vs["peak_row"], vs["peak_w"] = len(self.ends.rows) - 1, w.array.copy()
                elif P < peak:
                    vs["descended"] = True
                elif vs["descended"] and self._land(peak):
                    return True
            if row["diameter_strain"] > self.ends.balloon_limit:
                if vs["mode"] == "snap":  # another branch may hold the fibre: the flow decides,
                    # from the pressure maximum, as the fibre would go
                    w.array[:] = vs["peak_w"]
                    w.scatter_forward()
                    pb.update_material(tangent=False)
                    return self._give_way(f"the path in volume balloons past {P:g} kPa")
                self.ends.ballooning(row)
                return False
        return self._give_way(f"the volume path did not land in {c.path_max_steps} steps")

    def _jump_fold(self, vs: dict, P0: float, V0: float, w0: np.ndarray) -> bool:
        """Past a fold of the volume (a snap under volume control): Newton at a larger volume
        from the current state, as the fibre in a syringe-driven experiment would jump. Leaves
        the new state as the current one (its secant not across the jump) if one converges."""
        pb, w = self.problem, self.problem.w.x
        base = vs.get("dV_ok") or FIRST_STEP * self._rest_volume()
        for factor in FOLD_JUMPS:
            ok, its, reason = self.solver.solve(Constraint.volume(V0 + factor * base),
                                                pressure=P0)
            vs["its"] += its
            if ok:
                self.ends.progress(f"    a fold of the volume at {P0:g} kPa: jumped to "
                                   f"{float(pb.pressure.value):g} kPa at +{factor:g} steps")
                pb.commit()
                vs.update(prev=None, dV=base, folds=vs.get("folds", 0) + 1)
                vs["steps"] += 1
                self._record(float(pb.pressure.value), its)
                return True
            w.array[:] = w0
            w.scatter_forward()
            pb.pressure.value = P0
            pb.update_material(tangent=False)
        return False

    def _secant_length(self, vs: dict, P0: float, w0: np.ndarray) -> float:
        dw = self._owned(w0 - vs["prev"]["w"])
        dP = P0 - vs["prev"]["P"]
        return math.sqrt(self.problem.comm.allreduce(float(dw @ dw)) + dP * dP)

    def _step(self, vs: dict, P0: float, V0: float, w0: np.ndarray) -> tuple[bool, int, str]:
        """One step of the path from ``(w0, P0, V0)``: in volume, or on the pseudo-arc."""
        w, prev = self.problem.w.x, vs["prev"]
        if vs["arc"] is None:
            target = V0 + vs["dV"]
            P = P0
            if prev is not None and V0 - prev["V"] > 0:  # secant predictor in volume
                f = vs["dV"] / (V0 - prev["V"])
                w.array[:] = w0 + f * (w0 - prev["w"])
                P = P0 + f * (P0 - prev["P"])
                w.scatter_forward()
            return self.solver.solve(Constraint.volume(target), pressure=P)
        length = self._secant_length(vs, P0, w0)
        dw, dP = w0 - prev["w"], P0 - prev["P"]
        f = vs["arc"] / length
        w.array[:] = w0 + f * dw
        w.scatter_forward()
        constraint = Constraint(0.0, dP / length, 0.0, P0, vs["arc"],
                                c_w=self._owned(dw) / length, w0=self._owned(w0))
        return self.solver.solve(constraint, pressure=P0 + f * dP)

    def _record(self, P: float, its: int, path: str | None = None) -> dict:
        vs = self.state.volume
        extra = {"negative_modes_volume": ""}
        path = path or ("volume-control" if vs["mode"] == "run" else "volume")
        row = self.recorder.record(P, its, path=path, extra=extra)
        if isinstance(row.get("negative_modes"), numbers.Integral):
            n0 = row.get("negative_modes_m0", row["negative_modes"])
            row["negative_modes_volume"] = (row["negative_modes"] - n0
                                            + self.solver.negative_modes(n0))
        self.recorder.report(row, f"V {row['volume_mm3'] / self._rest_volume():.3g} V0")
        return row

    def _left_the_path(self, row: dict) -> bool:
        """Whether a path point has an unstable mode with the volume held: the path crossed
        a bifurcation there (axisymmetric: of the axisymmetric modes, as for a landing)."""
        n0 = row.get("negative_modes_m0", row.get("negative_modes"))
        if not isinstance(n0, numbers.Integral):
            return False
        return self.solver.negative_modes(n0) > 0

    def _interpolate_to(self, pressure: float) -> None:
        """The state between the last two path points where the pressure is ``pressure``."""
        pb, prev = self.problem, self.state.volume["prev"]
        P1 = float(pb.pressure.value)
        t = (pressure - prev["P"]) / (P1 - prev["P"]) if P1 != prev["P"] else 1.0
        pb.w.x.array[:] = prev["w"] + t * (pb.w.x.array - prev["w"])
        pb.w.x.scatter_forward()

    def _land(self, peak: float) -> bool:
        """The state at the jump pressure ``peak`` between the last two path points, solved
        under pressure control: the landing state if it is stable (recorded, with its jump)."""
        pb, s, vs = self.problem, self.state, self.state.volume
        P1, w1 = float(pb.pressure.value), pb.w.x.array.copy()
        self._interpolate_to(peak)
        ok, its, reason = pb.solve(peak)
        stable = ok and (not self.control.stability or pb.num_negative_modes() == 0)
        if not stable:
            self.ends.progress(f"    back at {peak:g} kPa on the path, but "
                               + ("the state there is unstable" if ok else
                                  f"no equilibrium there ({reason})") + ": on along the path")
            pb.w.x.array[:] = w1
            pb.w.x.scatter_forward()
            pb.pressure.value = P1
            pb.update_material(tangent=False)
            return False
        pb.commit()
        residual = pb.iterations[-1][-1] if pb.iterations and pb.iterations[-1] else 0.0
        row = self.recorder.record(peak, its, path="pressure", extra={"residual_mN": residual})
        self.recorder.report(row, "landed")
        limit = self.ends.rows[vs["peak_row"]]
        between = self.ends.rows[vs["peak_row"]:-1]
        valley = min(between, key=lambda r: r["pressure_kPa"])
        rest = self._rest_volume()
        plateau = [r["volume_mm3"] for r in between
                   if r["pressure_kPa"] <= valley["pressure_kPa"] * (1 + PLATEAU)]
        info = {"method": "path", "residual_mN": residual, "newton_its": vs["its"] + its,
                "path_steps": vs["steps"], "volume_turns": vs["turns"],
                "valley_kPa": valley["pressure_kPa"],
                "plateau_volume_ratio": (max(plateau) - min(plateau)) / rest}
        self.recorder.note_jump(limit, row, "volume path", True, info)
        s.volume, s.P = None, peak
        return True

    def _finish_at(self, pressure: float, its: int) -> bool:
        """The path's last step (``its`` Newton iterations) got up to or past ``pressure`` with
        no pressure maximum on the way (a sharp turn of a stable branch, or the end of a
        volume-controlled run): the state at ``pressure`` is recorded in its place (the
        path's own point where Newton cannot find it)."""
        pb, s = self.problem, self.state
        P1, w1 = float(pb.pressure.value), pb.w.x.array.copy()
        solved = False
        if P1 > pressure + 1e-9:
            self._interpolate_to(pressure)
            ok, more, _reason = pb.solve(pressure)
            its += more
            if ok:
                pb.commit()
                solved = True
            else:
                pb.w.x.array[:] = w1
                pb.w.x.scatter_forward()
                pb.pressure.value = P1
                pb.update_material(tangent=False)
                pressure = P1
        # a stable branch's state solved at the level is a pressure step's, as if the path
        # had not been needed
        self._record(pressure, its, path="pressure" if solved and s.volume["mode"] == "snap"
                     else None)
        s.volume, s.P = None, pressure
        return True

    def _give_way(self, reason: str) -> bool:
        """The path cannot be followed: the damped flow from the furthest state reached, just
        above the pressure maximum (``mode`` "snap"), else the run stops."""
        s, vs = self.state, self.state.volume
        s.volume = None
        if vs["mode"] == "run" or self.control.snap == "arc-length":
            return self.ends._stop(reason)
        self.ends.progress(f"    {reason}: the damped flow instead")
        peak = self.ends.rows[vs["peak_row"]]["pressure_kPa"]
        s.stalled_at = max(peak, self.ends.rows[-1]["pressure_kPa"]) * (1 + SNAP_OVERSHOOT)
        return self.ends.relax(vs["peak_row"], kind="snap" if vs["descended"] else "stall")
