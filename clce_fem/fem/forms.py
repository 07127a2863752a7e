"""The residual and Jacobian forms of a mixed problem, from its kinematics' pieces.

The total potential energy of a :class:`~clce_fem.fem.problem.MixedProblem` is

    Pi(u, p) = int Wbar(Fb) dV + int p (J - 1) dV - P V(u) - f_tip . u_tip,

``Fb = J^(-1/3) F``, ``V`` the enclosed volume. Its first variation at frozen directors is the
residual ``int S : dF[v] + q (J - 1) dV + ...`` and the Jacobian is
``int dF[v] : C : dF[du] + S : d2F[v, du] + dp cof : dF[v] + q cof : dF[du] dV + ...``
(``d2F`` vanishes for the 3D displacement gradient, not for the axisymmetric ``F`` with twist).
The material enters only through the quadrature coefficients ``S``, ``C``, ``cof`` and
``J - 1`` (:mod:`clce_fem.fem.materialpoints`), so the forms stay small. Units: mm, kPa, mN.

Examples
--------
>>> from clce_fem.fem.forms import setup_forms
>>> setup_forms(problem)  # done by MixedProblem.__init__           # doctest: +SKIP
>>> problem.residual.rank, problem.jacobian.rank                    # doctest: +SKIP
(1, 2)
"""

from __future__ import annotations

import ufl
from dolfinx import fem


def setup_forms(problem) -> None:
    """Make the forms of ``problem`` from its kinematics (``problem._kinematics``).

    Sets ``F`` and ``p`` (UFL), ``dx`` (the volume integral with the kinematics' volume
    element), the constants ``pressure`` (kPa, 0) and ``tip_traction`` (the tip load over the
    tip face's area), ``volume_form`` and ``dvolume_form`` (``V`` and ``dV/dw``, the follower
    load), the compiled ``residual`` and ``jacobian`` and the clamp ``bcs``.

    Parameters
    ----------
    problem : MixedProblem
        Its state ``w``, space ``W``, quadrature rule and coefficients (``S``, ``C``,
        ``cofactor``, ``volume_change``) must exist.

    Examples
    --------
    >>> from clce_fem.fem.forms import setup_forms
    >>> setup_forms(problem)                                          # doctest: +SKIP
    >>> float(problem.pressure.value)                                 # doctest: +SKIP
    0.0
    """
    pb = problem
    msh = pb.fibre.mesh
    u, p = ufl.split(pb.w)
    wt, dw = ufl.TestFunction(pb.W), ufl.TrialFunction(pb.W)
    v, q = ufl.split(wt)
    du, dp = ufl.split(dw)
    kin = pb._kinematics(u, v, du)
    pb.F, pb.p = kin["F"], p
    measure = ufl.Measure("dx", domain=msh, metadata=pb.rule.measure_metadata)
    weight = kin["weight"]

    def dx(integrand):  # the volume integral, with the kinematics' volume element
        return (integrand if weight is None else integrand * weight) * measure

    pb.dx = dx
    pb.pressure = fem.Constant(msh, 0.0)
    area_tip = pb.comm.allreduce(fem.assemble_scalar(fem.form(kin["tip_area"])))
    pb.tip_traction = fem.Constant(msh, pb.case.loading.tip_load / area_tip)
    volume = kin["volume"]
    pb.volume_form = fem.form(volume)
    pb.dvolume_form = fem.form(ufl.derivative(volume, pb.w, wt))  # dV/dw: the load
    # external potential: -P V(u) - f_tip . u_tip (follower pressure + dead tip load)
    pi_ext = -pb.pressure * volume - pb.tip_traction * kin["tip_work"]
    i, j, k, m = ufl.indices(4)
    Cdu = ufl.as_tensor(pb.C[i, j, k, m] * kin["dF_trial"][k, m], (i, j))
    dF = kin["dF"]
    residual = (dx(ufl.inner(pb.S, dF)) + dx(q * pb.volume_change)
                + ufl.derivative(pi_ext, pb.w, wt))
    jacobian = (dx(ufl.inner(Cdu, dF)) + dx(dp * ufl.inner(pb.cofactor, dF))
                + dx(q * ufl.inner(pb.cofactor, kin["dF_trial"]))
                + ufl.derivative(ufl.derivative(pi_ext, pb.w, wt), pb.w, dw))
    if kin["d2F"] is not None:  # F is nonlinear in the unknowns: the geometric term
        jacobian += dx(ufl.inner(pb.S, kin["d2F"]))
    pb.residual, pb.jacobian = fem.form(residual), fem.form(jacobian)
    pb.bcs = kin["bcs"]
