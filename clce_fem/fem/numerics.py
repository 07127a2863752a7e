"""Numerical options of the 3D solver (:class:`SolverOptions`) and the constants behind their
defaults: the plug's stiffness, the volumetric penalty, the element degrees and the facet
quadrature. Re-exported by :mod:`clce_fem.fem.fibre`. Units: kPa, mN.

Examples
--------
>>> from clce_fem.fem.numerics import SolverOptions
>>> opts = SolverOptions(degree=3)
>>> opts.quad_degree, opts.line_search
(4, 'basic')
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from clce_fem.model.params import ParameterError
from clce_fem.model.presets import DEFAULT_LINE_SEARCH, LINE_SEARCHES

#: Shear modulus of the UV-adhesive plug over the fibre's ``mu``: a stiff isotropic solid. The
#: real adhesive is ~1000x stiffer than the LCE, but the plug turns rigidly with the tip, and the
#: linearised rotation of a very stiff body costs Newton many iterations; at 10x the plug's own
#: strain is already negligible next to the fibre's.
CAP_STIFFNESS_RATIO: float = 10.0

#: Volumetric penalty over shear modulus, ``kappa / mu``, on top of the P1 multiplier (0: the
#: plain Taylor-Hood constraint, which enforces ``J = 1`` only weakly: ``J - 1`` is orthogonal to
#: P1 and varies inside each element). Off by default: the penalty makes ``J`` pointwise closer
#: to 1 at the price of a mild locking, more Newton iterations and the twisted tube's stalling
#: pressure steps (validation/REPORT.md, sections 1 and 4b); an option (``--bulk-ratio``).
BULK_RATIO: float = 0.0
#: The penalty the validation runs beside the default (``--bulk-ratio``; validation/REPORT.md).
PENALTY_BULK_RATIO: float = 100.0

#: Quadrature degree of the pressure and tip-load facet integrals on the default P2
#: displacement (exact for them, see forms); :func:`facet_degree` for another degree.
FACET_DEGREE: int = 4

#: Newton updates shortened by halving until no element inverts (``SolverOptions.guard_steps``):
#: at most this many halvings (1/64 of the update); past them the update is taken as it is.
MAX_STEP_HALVINGS: int = 6

#: Volume quadrature degree of the axisymmetric forms (the ``R`` weight and ``1/R`` terms make
#: them non-polynomial; a lower degree moves the observables, a higher one does not).
AXI_QUAD_DEGREE: int = 4
#: Facet quadrature degree of the axisymmetric (revolved) pressure and tip-load integrals.
AXI_FACET_DEGREE: int = 6

#: Displacement degrees the solver offers (the multiplier is one lower: Taylor-Hood).
DEGREES: tuple[int, ...] = (2, 3)


def facet_degree(degree: int) -> int:
    """Exact quadrature degree of the facet integrands ``x . J F^-T N``.

    On a straight-sided mesh with a P``degree`` displacement: ``degree`` for ``x`` plus
    ``2 (degree - 1)`` for the cofactor (quadratic in the gradient).

    Parameters
    ----------
    degree : int
        The displacement's polynomial degree.

    Returns
    -------
    int

    Examples
    --------
    >>> from clce_fem.fem.numerics import FACET_DEGREE, facet_degree
    >>> facet_degree(2) == FACET_DEGREE, facet_degree(3)
    (True, 7)
    """
    return 3 * degree - 2


@dataclass
class SolverOptions:
    """Numerical options of the finite-element problems.

    Parameters
    ----------
    degree : int
        The displacement's polynomial degree, one of :data:`DEGREES` (the multiplier's is one
        lower).
    quad_degree : int, optional
        Quadrature degree of every volume integral, 1 to 12 (``None``: ``2 (degree - 1)``,
        i.e. 2 for the default P2-P1, exact for the squared displacement gradient).
    imperfection : float
        Added to every programmed angle ``theta(s)`` (rad) to break the symmetric saddle of
        the untwisted alignments (docs/model.md section 4).
    bulk_ratio : float
        The volumetric penalty ``kappa/2 (J - 1)^2`` added to the multiplier, ``kappa`` over
        the local shear modulus (:data:`BULK_RATIO`).
    cap_ratio : float
        The plug's shear modulus over the fibre's (:data:`CAP_STIFFNESS_RATIO`).
    rtol, atol : float
        SNES tolerances on the residual norm (``atol`` in mN).
    max_it : int
        Newton iterations per solve.
    linear_solver : str
        The LU factorisation package.
    lag_factorisation : int, optional
        1 solves each Newton step by that LU, ``k > 1`` by GMRES (to ``rtol 1e-10``)
        preconditioned by an LU refactorised every ``k``-th Jacobian, counted across load
        steps (``-snes_lag_preconditioner k -snes_lag_preconditioner_persists``; the Jacobian
        itself is assembled every iteration, so Newton's convergence is unchanged); ``None``
        picks :data:`clce_fem.fem.linsolve.LAGGED_LU_LAG` from
        :data:`clce_fem.fem.linsolve.LAGGED_LU_MIN_DOFS` global dofs on, else 1.
    line_search : str
        The SNES line search, one of :data:`clce_fem.model.presets.LINE_SEARCHES`: ``basic``
        (the default: the full Newton step, one residual per iteration), ``cp`` (minimises the
        energy along the step: two), ``bt`` (backtracks on the residual norm).
    guard_steps : bool
        Before the line search, halve a Newton update until ``J > 0`` at every quadrature
        point (at most :data:`MAX_STEP_HALVINGS` times) instead of letting the inverted element
        fail the solve and cut the load step (:class:`clce_fem.fem.stepguard.InversionGuard`).
        Off by default: it does not pay on the twisted fibre (``python -m
        benchmarks.bench_linesearch --alignments twisted --kinds basic,basic+guard``).

    Raises
    ------
    ParameterError
        For a value out of range (one line naming it).

    Examples
    --------
    >>> from clce_fem.fem.numerics import SolverOptions
    >>> SolverOptions()
    SolverOptions(degree=2, quad_degree=2, imperfection=0.001, bulk_ratio=0.0, cap_ratio=10.0,
                  rtol=1e-09, atol=1e-09, max_it=15, linear_solver='mumps',
                  lag_factorisation=None, line_search='basic', guard_steps=False)
    >>> SolverOptions(degree=4)
    Traceback (most recent call last):
    ...
    clce_fem.model.params.ParameterError: degree = 4 is not allowed: one of 2, 3 (the
    displacement's)
    """

    degree: int = 2
    quad_degree: int | None = None
    imperfection: float = 1e-3
    bulk_ratio: float = BULK_RATIO
    cap_ratio: float = CAP_STIFFNESS_RATIO
    rtol: float = 1e-9
    atol: float = 1e-9
    max_it: int = 15
    linear_solver: str = "mumps"
    lag_factorisation: int | None = None
    line_search: str = DEFAULT_LINE_SEARCH
    guard_steps: bool = False

    def __post_init__(self) -> None:
        if self.degree not in DEGREES:
            raise ParameterError(f"degree = {self.degree!r} is not allowed: one of "
                                 f"{', '.join(map(str, DEGREES))} (the displacement's)")
        if self.quad_degree is None:
            self.quad_degree = 2 * (self.degree - 1)
        if not (isinstance(self.quad_degree, int) and 1 <= self.quad_degree <= 12):
            raise ParameterError(f"quad_degree = {self.quad_degree!r} is not allowed: an "
                                 "integer from 1 to 12")
        for name, low in (("bulk_ratio", 0.0), ("cap_ratio", 1e-6)):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= low):
                raise ParameterError(f"{name} = {value!r} is out of range: a finite number "
                                     f">= {low:g}")
        if self.line_search not in LINE_SEARCHES:
            raise ParameterError(f"line_search = {self.line_search!r} is not allowed: one of "
                                 f"{', '.join(LINE_SEARCHES)}")
