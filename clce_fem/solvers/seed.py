"""The axisymmetric run as the 3D run's predictor: its states mapped onto the 3D mesh.

An axisymmetric state ``(u_R, phi, u_Z, p)(R, Z)`` is exact for a 3D fibre that keeps the
rotational symmetry, so it is an excellent Newton start for the 3D problem at the same pressure,
after a snap too. :class:`AxisymmetricPath` records the states of an axisymmetric run (an
observer of :class:`clce_fem.solvers.inflation.Inflation`) and :meth:`AxisymmetricPath.seed` gives
the 3D unknowns at a pressure: the state of the stable branch there (linear between two recorded
states of the same branch), revolved,

    x(X) = (R + u_R) e_r(Theta + phi) + (Z + u_Z) e_z,      u_3D = x - X,

and the multiplier ``p(R, Z)``. 3D nodes that lie just outside the meridian section (the
midpoints of a straight-sided mesh's bore chords, inside the bore) take the fields of the
nearest point of the section. Units: mm, kPa, rad.

Examples
--------
>>> from clce_fem.solvers.seed import AxisymmetricPath, Revolver, Seeder
>>> path = AxisymmetricPath(axi)  # an AxisymmetricProblem            # doctest: +SKIP
>>> Inflation(axi, None, observers=(path,)).run()                   # doctest: +SKIP
>>> seeder = Seeder(path, Revolver(axi, problem3d))                 # doctest: +SKIP
>>> Inflation(problem3d, "runs/twisted", seeder=seeder).run().status  # doctest: +SKIP
'completed'
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from dolfinx import fem, geometry

from clce_fem.output.tables import OFF_PATH


@dataclass
class AxisymmetricPath:
    """The recorded states of an axisymmetric run; an observer of its
    :class:`~clce_fem.solvers.inflation.Inflation` (``path(row)`` records the current state).

    Parameters
    ----------
    problem : AxisymmetricProblem
        The problem whose states are recorded.
    pressures : list of float
        Per state its pressure (kPa).
    stable : list of bool
        Whether it is stable in the axisymmetric sense (no ``m = 0`` mode, not on an
        arc-length path): a state the 3D run would land in.
    states : list of ndarray
        Its local unknowns.
    jumps_after : list of bool
        A snap follows the state.
    rotations : list of float
        The tip's rotation about +z (rad).
    limit_kPa : float, optional
        The run's pressure maximum when it ballooned.

    Examples
    --------
    >>> from clce_fem.solvers.seed import AxisymmetricPath
    >>> path = AxisymmetricPath(axi)                                  # doctest: +SKIP
    >>> Inflation(axi, None, observers=(path,)).run().status            # doctest: +SKIP
    'completed'
    """

    problem: object
    pressures: list[float] = field(default_factory=list)
    stable: list[bool] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    jumps_after: list[bool] = field(default_factory=list)
    rotations: list[float] = field(default_factory=list)
    limit_kPa: float | None = None

    def __call__(self, row: dict) -> None:
        """Record the problem's current state with its table ``row`` (an observer)."""
        self.pressures.append(float(row["pressure_kPa"]))
        # stable in the axisymmetric sense: the state the 3D run would land in
        self.stable.append(row.get("negative_modes_m0", 0) in (0, "") and
                           row.get("path") not in OFF_PATH)
        self.states.append(self.problem.w.x.array.copy())
        self.jumps_after.append(False)
        self.rotations.append(-np.radians(float(row["twist_deg"])))

    def finish(self, result) -> None:
        """Take the run's snaps and its end from its result: no interpolation across a snap;
        ``limit_kPa`` if it ballooned.

        Parameters
        ----------
        result : RunResult
            The axisymmetric run's.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.solvers.seed import AxisymmetricPath
        >>> path = AxisymmetricPath(None, pressures=[0.0, 10.0, 20.0], stable=[True] * 3,
        ...                         states=[np.zeros(2), np.ones(2), np.full(2, 3.0)],
        ...                         jumps_after=[False] * 3, rotations=[0.0, -0.1, -0.3])
        >>> from clce_fem.solvers.control import RunResult
        >>> path.finish(RunResult(jumps=[{"snap": True, "to_pressure_kPa": 20.0}]))
        >>> path.jumps_after
        [False, True, False]
        """
        for jump in result.jumps:
            if not jump["snap"]:
                continue
            for k, p in enumerate(self.pressures):
                if k and abs(p - jump["to_pressure_kPa"]) < 1e-9:
                    self.jumps_after[k - 1] = True
        self.limit_kPa = result.limit_kPa

    def state_at(self, pressure: float) -> np.ndarray | None:
        """The unknowns of the stable branch at a pressure.

        Linear between the recorded stable states on either side, unless a snap lies between
        them (then the state landed in).

        Parameters
        ----------
        pressure : float
            The pressure (kPa).

        Returns
        -------
        ndarray or None
            ``None`` above the last stable state.

        Examples
        --------
        >>> import numpy as np
        >>> from clce_fem.solvers.seed import AxisymmetricPath
        >>> path = AxisymmetricPath(None, pressures=[0.0, 10.0, 20.0], stable=[True] * 3,
        ...                         states=[np.zeros(2), np.ones(2), np.full(2, 3.0)],
        ...                         jumps_after=[False] * 3, rotations=[0.0, -0.1, -0.3])
        >>> path.state_at(5.0), path.state_at(25.0)
        (array([0.5, 0.5]), None)
        """
        idx = [k for k, s in enumerate(self.stable) if s]
        for a, b in zip(idx[:-1], idx[1:], strict=False):
            pa, pb = self.pressures[a], self.pressures[b]
            if pa - 1e-9 <= pressure <= pb + 1e-9 and pb > pa:
                if any(self.jumps_after[a:b]):  # across a snap: the landing state
                    return self.states[b].copy()
                t = (pressure - pa) / (pb - pa)
                return (1 - t) * self.states[a] + t * self.states[b]
        if idx and abs(pressure - self.pressures[idx[-1]]) < 1e-9:
            return self.states[idx[-1]].copy()
        return None


class Revolver:
    """The map of axisymmetric states onto the unknowns of a 3D problem (module docstring).

    Parameters
    ----------
    axi : AxisymmetricProblem
        On any communicator holding its whole mesh.
    problem : FibreProblem
        The 3D problem (the same fibre).

    Examples
    --------
    >>> from clce_fem.solvers.seed import Revolver
    >>> revolver = Revolver(axi, problem3d)                           # doctest: +SKIP
    >>> revolver.unknowns(axi.w.x.array).shape == problem3d.w.x.array.shape  # doctest: +SKIP
    True
    """

    def __init__(self, axi, problem) -> None:
        self.axi, self.problem = axi, problem
        g = problem.case.geometry
        self._targets = {}
        for i in (0, 1):
            V, _ = problem.W.sub(i).collapse()
            X = V.tabulate_dof_coordinates()
            R = np.hypot(X[:, 0], X[:, 1])
            Rq = np.clip(R, 0.0, g.rout)
            in_bore = X[:, 2] < g.length - g.cap_length - 1e-12
            Rq = np.where(in_bore, np.maximum(Rq, g.rin), Rq)
            points = np.zeros((len(X), 3))
            points[:, 0], points[:, 1] = Rq, np.clip(X[:, 2], 0.0, g.length)
            self._targets[i] = (X, R, np.arctan2(X[:, 1], X[:, 0]), self._cells(points), points)
        self._u = fem.Function(axi.V)
        self._p = fem.Function(axi.W.sub(1).collapse()[0])

    def _cells(self, points: np.ndarray) -> np.ndarray:
        msh = self.axi.fibre.mesh
        tree = geometry.bb_tree(msh, msh.topology.dim)
        candidates = geometry.compute_collisions_points(tree, points)
        colliding = geometry.compute_colliding_cells(msh, candidates, points)
        cells = np.full(len(points), -1, dtype=np.int32)
        for k in range(len(points)):
            links = colliding.links(k)
            if len(links):
                cells[k] = links[0]
        if np.any(cells < 0):  # round-off at the section's edges: the nearest cell
            miss = np.flatnonzero(cells < 0)
            near = geometry.compute_closest_entity(tree, geometry.create_midpoint_tree(
                msh, msh.topology.dim, np.arange(msh.topology.index_map(2).size_local,
                                                 dtype=np.int32)), msh, points[miss])
            cells[miss] = near
        return cells

    def unknowns(self, state: np.ndarray) -> np.ndarray:
        """The local 3D unknowns (owned and ghosts) of an axisymmetric state.

        Parameters
        ----------
        state : ndarray
            The axisymmetric problem's local unknowns (``AxisymmetricPath.states``).

        Returns
        -------
        ndarray
            Revolved displacement (mm) and multiplier (kPa), laid out as the 3D ``w``.

        Examples
        --------
        >>> problem3d.w.x.array[:] = revolver.unknowns(path.states[-1])   # doctest: +SKIP
        """
        axi, pb = self.axi, self.problem
        w_axi = fem.Function(axi.W)
        w_axi.x.array[:] = state
        self._u.interpolate(w_axi.sub(0))
        self._p.interpolate(w_axi.sub(1))
        X, R, theta, cells, points = self._targets[0]
        u = self._u.eval(points, cells)
        rr, ang, zz = R + u[:, 0], theta + u[:, 1], X[:, 2] + u[:, 2]
        disp = np.stack([rr * np.cos(ang) - X[:, 0], rr * np.sin(ang) - X[:, 1],
                         zz - X[:, 2]], axis=1)
        out = np.zeros_like(pb.w.x.array)
        _, dofs_u = pb.W.sub(0).collapse()
        out[np.asarray(dofs_u)] = disp.reshape(-1)
        _, _, _, cells_p, points_p = self._targets[1]
        _, dofs_p = pb.W.sub(1).collapse()
        out[np.asarray(dofs_p)] = self._p.eval(points_p, cells_p)[:, 0]
        return out


class Seeder:
    """The 3D run's predictor from an axisymmetric run.

    :meth:`predict` gives the 3D unknowns at a pressure, the tip rotation there and whether a
    snap lies since the last step. Switched off (:attr:`active`) where the 3D run finds a
    seeded state unstable; after a seeded step failed on a branch (:attr:`branch_failed`) it
    seeds only past a snap.

    Parameters
    ----------
    path : AxisymmetricPath
        The axisymmetric run's states.
    revolver : Revolver
        Their map onto the 3D unknowns.

    Examples
    --------
    >>> import types
    >>> import numpy as np
    >>> from clce_fem.solvers.seed import AxisymmetricPath, Seeder
    >>> path = AxisymmetricPath(None, pressures=[0.0, 10.0, 20.0], stable=[True] * 3,
    ...                         states=[np.zeros(2), np.ones(2), np.full(2, 3.0)],
    ...                         jumps_after=[False, True, False], rotations=[0.0, -0.1, -0.3])
    >>> revolver = types.SimpleNamespace(unknowns=lambda state: state)  # a stand-in
    >>> seeder = Seeder(path, revolver)
    >>> state, rotation, snap = seeder.predict(10.0, 20.0)
    >>> state, rotation, snap
    (array([3., 3.]), -0.3, True)
    """

    def __init__(self, path: AxisymmetricPath, revolver: Revolver) -> None:
        self.path, self.revolver = path, revolver
        self.active = True
        self.branch_failed = False  # a seeded step failed on this branch: seeds only past a snap

    @property
    def limit_kPa(self) -> float | None:
        """The pressure maximum past which the axisymmetric run ballooned (kPa), or None.

        Examples
        --------
        >>> import types
        >>> import numpy as np
        >>> from clce_fem.solvers.seed import AxisymmetricPath, Seeder
        >>> path = AxisymmetricPath(None, pressures=[0.0, 10.0, 20.0], stable=[True] * 3,
        ...                         states=[np.zeros(2), np.ones(2), np.full(2, 3.0)],
        ...                         jumps_after=[False, True, False], rotations=[0.0, -0.1, -0.3])
        >>> revolver = types.SimpleNamespace(unknowns=lambda state: state)  # a stand-in
        >>> seeder = Seeder(path, revolver)
        >>> seeder.limit_kPa is None
        True
        """
        return self.path.limit_kPa

    def balloons_above(self, pressure: float, margin: float = 0.1) -> bool:
        """Whether a 3D pressure maximum at ``pressure`` (kPa) is the last one.

        True when the axisymmetric run ballooned with no stable state above ``pressure``
        minus ``margin`` times its limit.

        Parameters
        ----------
        pressure : float
            The 3D pressure maximum (kPa).
        margin : float
            The fraction of the axisymmetric limit allowed below its last stable state.

        Examples
        --------
        >>> import types
        >>> import numpy as np
        >>> from clce_fem.solvers.seed import AxisymmetricPath, Seeder
        >>> path = AxisymmetricPath(None, pressures=[0.0, 10.0, 20.0], stable=[True] * 3,
        ...                         states=[np.zeros(2), np.ones(2), np.full(2, 3.0)],
        ...                         jumps_after=[False, True, False], rotations=[0.0, -0.1, -0.3])
        >>> revolver = types.SimpleNamespace(unknowns=lambda state: state)  # a stand-in
        >>> seeder = Seeder(path, revolver)
        >>> path.limit_kPa = 22.0  # the axisymmetric run ballooned past 22 kPa
        >>> seeder.balloons_above(19.0), seeder.balloons_above(17.0)
        (True, False)
        """
        if self.limit_kPa is None:
            return False
        top = max((p for p, s in zip(self.path.pressures, self.path.stable, strict=True) if s),
                  default=0.0)
        return pressure >= top - margin * self.limit_kPa

    def predict(self, p0: float, p1: float) -> tuple[np.ndarray, float, bool] | None:
        """The seeded state of a pressure step.

        Parameters
        ----------
        p0, p1 : float
            The step's start and end pressures (kPa).

        Returns
        -------
        tuple of (ndarray, float, bool) or None
            ``(3D unknowns, tip rotation about +z in rad, snap in (p0, p1])`` at ``p1``;
            ``None`` when there is no seeded state there (or the seeder is off).

        Examples
        --------
        >>> import types
        >>> import numpy as np
        >>> from clce_fem.solvers.seed import AxisymmetricPath, Seeder
        >>> path = AxisymmetricPath(None, pressures=[0.0, 10.0, 20.0], stable=[True] * 3,
        ...                         states=[np.zeros(2), np.ones(2), np.full(2, 3.0)],
        ...                         jumps_after=[False, True, False], rotations=[0.0, -0.1, -0.3])
        >>> revolver = types.SimpleNamespace(unknowns=lambda state: state)  # a stand-in
        >>> seeder = Seeder(path, revolver)
        >>> seeder.predict(0.0, 5.0)
        (array([0.5, 0.5]), 0.0, False)
        """
        if not self.active:
            return None
        state = self.path.state_at(p1)
        if state is None:
            return None
        k = [i for i, p in enumerate(self.path.pressures) if p <= p1 + 1e-9]
        j = [i for i, p in enumerate(self.path.pressures) if p <= p0 + 1e-9]
        snap = bool(k and j and any(self.path.jumps_after[j[-1]:k[-1]]))
        if self.branch_failed and not snap:
            return None
        self.branch_failed = False
        return self.revolver.unknowns(state), self._rotation(p1), snap

    def _rotation(self, pressure: float) -> float:
        """The axisymmetric tip rotation about +z (rad) at ``pressure``, from the stable
        states (the twist of the 3D state must be unwrapped against it: a snap turns the
        tip by more than half a turn)."""
        idx = [k for k, s in enumerate(self.path.stable) if s]
        p = np.array([self.path.pressures[k] for k in idx])
        phi = np.array([self.path.rotations[k] for k in idx])
        k = int(np.argmin(np.abs(p - pressure)))
        return float(phi[k])
