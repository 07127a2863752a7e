"""Far-field observables of a 3D inflation (:class:`FarField`), added to the
:class:`clce_fem.fem.measure.Probe` columns by :func:`vrun.run_3d`: the tip-based
``length_strain`` includes the clamp and the cap, so the axial stretch ``lam_ff`` and the twist
density ``tau_ff`` (rad/mm, per reference length; ``twist_ff_deg = -deg(tau_ff L0)`` has the
sign convention of ``twist_deg``) are read from the mean axial displacement and the mean
rotation of two cross-sections at ``Z = L0/2 -+ L0/6``, which is what the thick-wall model's
``z = lam Z``, ``theta = Theta + tau Z`` describe. The mid-length radii come from the Probe
(``diameter_strain``, ``inner_diameter_strain``, ``thickness_ratio``). Also the stored elastic
energy, the volume error of the middle third and the axial profiles of a state.
"""

from __future__ import annotations

import math

import numpy as np

#: Far-field sections at ``L0/2 -+ SECTION_OFFSET * L0``.
SECTION_OFFSET: float = 1.0 / 6.0


def _rotation(X: np.ndarray, x: np.ndarray, ref: np.ndarray | float) -> np.ndarray:
    """Rotation about +z (rad) of reference points ``X`` to ``x`` (N, 3) minus ``ref`` (rad),
    in (-pi, pi]: ``x`` is turned back by ``ref`` before the angle is taken."""
    c, s = np.cos(ref), np.sin(ref)
    x0, x1 = c * x[:, 0] + s * x[:, 1], -s * x[:, 0] + c * x[:, 1]
    return np.arctan2(X[:, 0] * x1 - X[:, 1] * x0, X[:, 0] * x0 + X[:, 1] * x1)


class FarField:
    """Far-field axial stretch and twist density of a :class:`~clce_fem.fem.fibre.FibreProblem`
    from two cross-sections, and the stored elastic energy (uJ) by the solver's own
    quadrature rule. MPI-safe (owned dofs, then allreduce)."""

    def __init__(self, problem, offset: float = SECTION_OFFSET) -> None:
        from dolfinx import fem

        self.problem = problem
        g = problem.case.geometry
        V = problem.V
        n_own = V.dofmap.index_map.size_local
        X = V.tabulate_dof_coordinates()[:n_own]
        self.X = X
        comm = problem.comm
        self.sections = []
        for target in (0.5 * g.length * (1 - 2 * offset), 0.5 * g.length * (1 + 2 * offset)):
            z_local = X[np.argmin(np.abs(X[:, 2] - target)), 2] if n_own else math.inf
            cand = comm.allgather(float(z_local))
            z = min(cand, key=lambda v: abs(v - target))
            self.sections.append((z, np.flatnonzero(np.abs(X[:, 2] - z) < 1e-9 * g.length)))
        self._phi = [0.0, 0.0]  # last rotation of each section (rad): the unwrapping reference
        self.u = fem.Function(V)
        self.energy_density = fem.Function(problem.rule.space(()))
        import ufl

        dx = ufl.Measure("dx", domain=problem.fibre.mesh,
                         metadata=problem.rule.measure_metadata)
        self._energy_form = fem.form(self.energy_density * dx)
        Xq = problem.rule.evaluate(ufl.SpatialCoordinate(problem.fibre.mesh))
        self.mid_points = problem.in_fibre & (np.abs(Xq[:, 2] - 0.5 * g.length)
                                              < offset * g.length)
        self.energy_offset = 0.0
        self.energy_offset = self.stored_energy()  # W(I) = 3 mu/2 is not zero: reference

    def _section(self, k: int) -> tuple[float, float]:
        """Mean axial displacement (mm) and rho^2-weighted mean rotation (rad, unwrapped) of
        section ``k``. The rotation is measured relative to the section's last one (as
        :class:`clce_fem.fem.measure.Probe` does for the tip), so it has no branch cut at +-180 deg
        as long as a section turns by less than that between two calls."""
        from mpi4py import MPI

        idx = self.sections[k][1]
        X = self.X[idx]
        u = self.u.x.array.reshape(-1, 3)[idx]
        x = X + u
        rho2 = X[:, 0] ** 2 + X[:, 1] ** 2
        local = np.array([u[:, 2].sum(), len(idx), (rho2 * _rotation(X, x, self._phi[k])).sum(),
                          rho2.sum()])
        tot = self.problem.comm.allreduce(local, op=MPI.SUM)
        self._phi[k] += float(tot[2] / tot[3])
        return float(tot[0] / tot[1]), self._phi[k]

    def stored_energy(self) -> float:
        """``int Wbar(J^(-1/3) F) dX`` over fibre and plug (uJ) at the current state, with the
        converged directors as the start of the director minimisation."""
        from mpi4py import MPI

        from dolfinx import fem

        from clce_fem.fem.quadrature import assign
        from clce_fem.model.material import isochoric_response

        p = self.problem
        F = p.rule.evaluate(p.F)
        W = np.zeros(len(F))
        for mask, mat in ((p.in_fibre, p.case.material), (p.in_cap, p.cap_material)):
            if not np.any(mask):
                continue
            lce = mat is p.case.material
            res = isochoric_response(F[mask], p.n0[mask] if lce else p.n0[mask][:, :1], mat,
                                     n_prev=p.directors_converged[mask] if lce else None,
                                     tangent=False)
            W[mask] = res.W
        assign(self.energy_density, W)
        return p.comm.allreduce(fem.assemble_scalar(self._energy_form), op=MPI.SUM)

    def volume_error_mid(self) -> tuple[float, float]:
        """``max |J - 1|`` and its RMS over the quadrature points of the middle third of the
        fibre (away from the clamp edge and the bonded plug, where the maximum sits)."""
        from mpi4py import MPI

        from clce_fem.fem.quadrature import read

        dJ = read(self.problem.volume_change, ())[self.mid_points]
        comm = self.problem.comm
        mx = comm.allreduce(float(np.abs(dJ).max()) if dJ.size else 0.0, op=MPI.MAX)
        s = comm.allreduce(np.array([float((dJ**2).sum()), dJ.size]), op=MPI.SUM)
        return mx, float(math.sqrt(s[0] / max(s[1], 1)))

    def profile(self) -> list[dict] | None:
        """Axial profiles of the current state on rank 0 (``None`` elsewhere): per reference
        node plane ``Z`` (mm), the mean deformed outer radius ``r_out_mm`` (outer-surface
        vertices), the mean axial displacement ``uz_mm`` and the rho^2-weighted mean rotation
        ``rot_deg`` (about +z) of the plane. Call after :meth:`observables`."""
        g = self.problem.case.geometry
        X = self.X
        u = self.u.x.array.reshape(-1, 3)[: len(X)]
        x = X + u
        rho0 = np.hypot(X[:, 0], X[:, 1])
        rho2 = rho0**2
        # rotation relative to the sections' (linear in Z from the clamp, Z = 0), so planes that
        # turned by more than 180 deg are not wrapped
        (z1, _), (z2, _) = self.sections
        ref = np.interp(X[:, 2], [0.0, z1, z2], [0.0, *self._phi], left=0.0)
        beyond = X[:, 2] > z2
        ref[beyond] = self._phi[1] + (X[beyond, 2] - z2) * (self._phi[1] - self._phi[0]) / (z2 - z1)
        ang = ref + _rotation(X, x, ref)
        outer = np.abs(rho0 - g.rout) < 1e-9 * g.rout
        data = np.column_stack([X[:, 2], np.hypot(x[:, 0], x[:, 1]), u[:, 2], rho2 * ang, rho2,
                                outer.astype(float)])
        parts = self.problem.comm.gather(data, root=0)
        if self.problem.comm.rank != 0:
            return None
        d = np.concatenate(parts)
        keys = np.round(d[:, 0] / g.length, 9)
        rows = []
        for k in np.unique(keys):
            sel = keys == k
            o = sel & (d[:, 5] > 0)
            if not o.any():  # planes of edge midpoints between layers carry no outer vertex
                continue
            rows.append({"Z_mm": float(d[sel, 0].mean()), "r_out_mm": float(d[o, 1].mean()),
                         "uz_mm": float(d[sel, 2].mean()),
                         "rot_deg": math.degrees(d[sel, 3].sum() / d[sel, 4].sum())})
        return rows

    def observables(self) -> dict[str, float]:
        """``lam_ff``, ``tau_ff`` (rad/mm), ``twist_ff_deg``, ``stored_energy_uJ`` (relative to
        the reference state), ``J_err_mid_max``, ``J_err_mid_rms`` and the section positions
        ``z1_mm, z2_mm``."""
        self.u.interpolate(self.problem.w.sub(0))
        (z1, _), (z2, _) = self.sections
        (w1, a1), (w2, a2) = self._section(0), self._section(1)
        lam = 1 + (w2 - w1) / (z2 - z1)
        tau = (a2 - a1) / (z2 - z1)
        L0 = self.problem.case.geometry.length
        jmax, jrms = self.volume_error_mid()
        return {"lam_ff": lam, "tau_ff": tau, "twist_ff_deg": -math.degrees(tau * L0),
                "stored_energy_uJ": self.stored_energy() - self.energy_offset,
                "J_err_mid_max": jmax, "J_err_mid_rms": jrms, "z1_mm": z1, "z2_mm": z2}
