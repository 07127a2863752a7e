"""The near-incompressible neo-Hookean baseline of ``bench_newton.py``: the same mixed space,
tags, BCs, quadrature, follower pressure, tip load and solver as a
:class:`~clce_fem.fem.fibre.FibreProblem`, with plain UFL forms; and the check that it solves the
same discrete problem as the package's solver with a neo-Hookean material."""

from __future__ import annotations

from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

import clce_fem.fem.fibre as solver_mod
from benchmarks.bench_common import relative_difference, say
from clce_fem.fem import fibremesh as geo
from clce_fem.fem.fibre import FibreProblem
from clce_fem.fem.snes import assemble_clamped
from validation.vlib import pointwise_case


class NeoHookeanBaseline:
    """Near-incompressible neo-Hookean fibre on ``problem.W`` with the problem's tags, BCs,
    quadrature, follower pressure, tip load and solver: the forms are derived by UFL from
    ``Pi = int mu/2 (J^-2/3 tr C - 3) + p (J - 1) dX - P V(u) - f_tip . u_tip``.

    As the package: facet integrals at ``clce_fem.fem.fibre.FACET_DEGREE`` and the residual
    without BC lifting; ``before=True``: as the package was before those fixes (UFL's own
    facet degree, ``assemble_residual`` with lifting)."""

    def __init__(self, problem: FibreProblem, before: bool = False):
        pb = problem
        self.lift = before
        msh, tags = pb.fibre.mesh, pb.fibre.facet_tags
        self.comm, self.W, self.opts = pb.comm, pb.W, pb.opts
        self.w = fem.Function(pb.W, name="baseline")
        u, p = ufl.split(self.w)
        wt, dw = ufl.TestFunction(pb.W), ufl.TrialFunction(pb.W)
        Q0 = fem.functionspace(msh, ("DG", 0))
        mu = fem.Function(Q0)
        mu.x.array[:] = pb.case.material.mu
        cap = pb.fibre.cell_tags.find(geo.CAP)
        mu.x.array[Q0.dofmap.list[cap].reshape(-1)] = pb.opts.cap_ratio * pb.case.material.mu
        F = ufl.Identity(3) + ufl.grad(u)
        J = ufl.det(F)
        psi = mu / 2 * (J ** (-2 / 3) * ufl.tr(F.T * F) - 3) + p * (J - 1)
        dx = ufl.Measure("dx", domain=msh, metadata=pb.rule.measure_metadata)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags,
                         metadata={} if before else
                         {"quadrature_degree": solver_mod.FACET_DEGREE})
        X, N = ufl.SpatialCoordinate(msh), ufl.FacetNormal(msh)
        self.pressure = fem.Constant(msh, 0.0)
        self.tip_traction = fem.Constant(msh, float(pb.tip_traction.value))
        cof = J * ufl.inv(F).T
        loaded = ds(geo.INNER) + ds(geo.CAP_INNER)
        pi = psi * dx + (self.pressure * ufl.dot(X + u, cof * N) / 3 * loaded
                         - self.tip_traction * u[2] * ds(geo.TIP))
        R = ufl.derivative(pi, self.w, wt)
        self.residual = fem.form(R)
        self.jacobian = fem.form(ufl.derivative(R, self.w, dw))
        self.bcs = pb.bcs  # the same clamp dofs of problem.W
        self.A = fem_petsc.create_matrix(self.jacobian)
        self.b = fem_petsc.create_vector(pb.W)
        self.x = fem_petsc.create_vector(pb.W)
        snes = PETSc.SNES().create(self.comm)
        snes.setFunction(self._residual, self.b)
        snes.setJacobian(self._jacobian, self.A, self.A)
        snes.setType("newtonls")
        snes.getLineSearch().setType(pb.snes.getLineSearch().getType())
        snes.setTolerances(rtol=pb.opts.rtol, atol=pb.opts.atol, max_it=pb.opts.max_it)
        ksp = snes.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType(pb.opts.linear_solver)
        self.snes = snes

    def _residual(self, snes, x, b) -> None:
        if self.lift:
            fem_petsc.assemble_residual(snes, x, b, self.w, self.residual, self.jacobian,
                                        self.bcs)
            return
        # as the package: b = R(x), with x - g on the clamped rows (the lifting is zero)
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        assemble_clamped(b, self.residual, self.bcs, x0=x)

    def _jacobian(self, snes, x, A, P) -> None:
        fem_petsc.assemble_jacobian(snes, x, A, P, self.w, self.jacobian, None, self.bcs)

    def solve(self, pressure: float) -> tuple[bool, int, str]:
        """One load step to ``pressure`` from the current state: converged, iterations,
        SNES reason."""
        self.pressure.value = pressure
        fem_petsc.assign(self.w, self.x)
        self.snes.solve(None, self.x)
        reason = self.snes.getConvergedReason()
        fem_petsc.assign(self.x, self.w)
        self.w.x.scatter_forward()
        return reason > 0, self.snes.getIterationNumber(), str(reason)

    def commit(self) -> None:
        """Nothing to keep between load steps (no directors)."""

    def reset(self) -> None:
        """Back to the reference state: zero displacement, multiplier and pressure."""
        self.w.x.array[:] = 0.0
        self.w.x.scatter_forward()
        self.pressure.value = 0.0


def check_baseline(case_kw: dict, mesh, pressure: float) -> dict:
    """The UFL baseline against the package's own solver with r = 1, alpha = 0 (the
    neo-classical energy is then neo-Hookean): same discrete problem, so the same solution."""
    case = pointwise_case(**case_kw, r=1.0, alpha=0.0)
    pb = FibreProblem(case, mesh)
    base = NeoHookeanBaseline(pb)
    ok1, its1, _ = pb.solve(pressure)
    ok2, its2, _ = base.solve(pressure)
    nu = pb.W.dofmap.index_map.size_local * pb.W.dofmap.index_map_bs
    out = {"pressure": pressure, "converged": [bool(ok1), bool(ok2)], "its": [its1, its2],
           "relative_difference": relative_difference(pb.w.x.array[:nu], base.w.x.array[:nu],
                                                      pb.comm)}
    say(f"baseline check at {pressure:g} kPa: package solver with r=1, alpha=0 vs UFL "
        f"neo-Hookean: relative difference {out['relative_difference']:.2e} "
        f"(its {its1} vs {its2})")
    return out
