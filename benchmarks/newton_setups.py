"""The solver set-ups that ``bench_newton.py --part ratio`` compares per Newton iteration: the
package as it is, the package before its applied performance fixes (rebuilt here by
monkeypatching), with only the directors reuse or only the compiled kernel undone, and the
proposal not applied yet; each paired with its neo-Hookean baseline."""

from __future__ import annotations

import contextlib

from mpi4py import MPI  # noqa: F401  (before dolfinx and petsc4py)

import ufl
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from benchmarks.newton_baseline import NeoHookeanBaseline
from clce_fem.fem.fibre import FibreProblem, SolverOptions
from clce_fem.model import ckernel

#: The set-ups of the ratio part and what each is.
SETUPS = {
    "package": "the package as it is",
    "before": "the package before its applied fixes (UFL's facet degree, residual with BC "
              "lifting, zero penalty tangent computed, directors minimised again in the "
              "Jacobian's update, NumPy material kernel), monkeypatched in the benchmark; the "
              "baseline likewise",
    "no_reuse": "the package with only the directors reuse undone (the Jacobian's update "
                "minimises the directors again), monkeypatched in the benchmark",
    "numpy_kernel": "the package with only the compiled material kernel undone (the NumPy "
                    "reference kernel), monkeypatched in the benchmark",
    "proposed": "the package with the proposal not applied yet (bt line search), in the "
                "benchmark only; the baseline with bt too",
}


@contextlib.contextmanager
def ufl_facet_degree():
    """While active, every ``ufl.Measure("ds", ...)`` loses its ``quadrature_degree``
    metadata, so UFL estimates the facet degree itself (22 for the load stiffness), as the
    package did before ``clce_fem.fem.fibre.FACET_DEGREE``."""
    original = ufl.Measure

    def measure(integral_type, *args, **kw):
        if integral_type == "ds" and kw.get("metadata"):
            kw["metadata"] = {k: v for k, v in kw["metadata"].items()
                              if k != "quadrature_degree"}
        return original(integral_type, *args, **kw)

    ufl.Measure = measure
    try:
        yield
    finally:
        ufl.Measure = original


class NoReuseProblem(FibreProblem):
    """The package's problem with only the directors reuse undone: the residual's cache
    ``_last_F`` is dropped before every material update, so the Jacobian's update minimises
    the directors again (as before the reuse). Same solution."""

    def update_material(self, tangent: bool = True) -> None:
        self._last_F = None
        super().update_material(tangent)


class NumpyKernelProblem(FibreProblem):
    """The package's problem with the NumPy reference kernel (material update and volumetric
    terms) instead of the compiled one (:mod:`clce_fem.model.ckernel`): the compiled kernel
    alone."""

    def update_material(self, tangent: bool = True) -> None:
        with ckernel.numpy_only():
            super().update_material(tangent)


class BeforeFixesProblem(NumpyKernelProblem, NoReuseProblem):
    """The package's problem with its applied performance fixes undone (monkeypatched here):
    facet integrals at UFL's estimated degree, the residual by ``assemble_residual`` with the
    BC lifting (a Jacobian assembly over the clamp's cells at every residual), the penalty
    tangent ``kappa cof (x) cof`` computed although ``kappa = 0``, and the Jacobian's
    material update minimising the directors again (:class:`NoReuseProblem`), the NumPy
    material kernel instead of the compiled one (:class:`NumpyKernelProblem`; its update
    runs the one of :class:`NoReuseProblem` inside ``ckernel.numpy_only()``). Same
    solution."""

    def __init__(self, *args, **kw):
        with ufl_facet_degree():
            super().__init__(*args, **kw)
        self._penalty = True

    def _residual(self, snes, x, b) -> None:  # the package's _residual before the fix
        for hook in self.before_evaluation:
            hook(snes)
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        fem_petsc.assign(x, self.w)
        self._update_guarded(tangent=False)
        fem_petsc.assemble_residual(snes, x, b, self.w, self.residual, self.jacobian, self.bcs)


#: The LCE problem class of each set-up; the others use the package's :class:`FibreProblem`.
PROBLEMS = {"before": BeforeFixesProblem, "no_reuse": NoReuseProblem,
            "numpy_kernel": NumpyKernelProblem}


def build_pair(case, fibre, label: str) -> tuple[FibreProblem, NeoHookeanBaseline]:
    """The LCE problem and its baseline of one setup (``label`` of :data:`SETUPS`)."""
    lce = PROBLEMS.get(label, FibreProblem)(case, fibre, SolverOptions())
    if label == "proposed":  # the baseline takes the LCE problem's line search
        lce.snes.getLineSearch().setType("bt")
    return lce, NeoHookeanBaseline(lce, before=label == "before")
