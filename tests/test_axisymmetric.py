"""The axisymmetric solver with twist: its F against the revolved 3D map, the consistent
Jacobian, Rivlin's tube, which tubes twist, and the Fourier-mode stability (all on the coarse
meridian mesh)."""

import math

import numpy as np
import pytest

pytest.importorskip("dolfinx")
pytestmark = pytest.mark.dolfinx

from mpi4py import MPI  # noqa: E402

import ufl  # noqa: E402
from dolfinx import fem, mesh  # noqa: E402
from dolfinx.fem import petsc as fem_petsc  # noqa: E402

from clce_fem.fem import meridian as aximesh  # noqa: E402
from clce_fem.fem.axisymmetric import (  # noqa: E402
    AxisymmetricProblem,
    deformation_gradient,
    second_variation,
    variation,
)
from clce_fem.fem.fourier import FourierStability, perturbation_gradient  # noqa: E402
from clce_fem.model.params import make_case  # noqa: E402
from clce_fem.reduced.rivlin import Tube  # noqa: E402
from clce_fem.reduced.thickwall import equilibrium  # noqa: E402
from clce_fem.solvers.arclength import ArcLength  # noqa: E402


@pytest.fixture(scope="module")
def twisted():
    """The paper's 18 deg/mm twisted fibre without tip load and its coarse meridian mesh."""
    case = make_case("twisted18", pmax=60.0, tip_load=False)
    return case, aximesh.build_mesh(case.geometry, "coarse")


def _solved(case, fibre, pressures) -> AxisymmetricProblem:
    """A new problem brought through ``pressures`` (kPa), each state committed."""
    prob = AxisymmetricProblem(case, fibre)
    for P in pressures:
        ok, _, reason = prob.solve(float(P))
        assert ok, (P, reason)
        prob.commit()
    return prob


# --- kinematics ---------------------------------------------------------------------------

def _fields(R, Z):
    """``(u_R, phi, u_Z)`` (mm, rad, mm): quadratics, so P2 holds them exactly; phi turns by
    several radians across the patch."""
    return np.array([0.05 + 0.1 * R * Z - 0.08 * Z**2 + 0.2 * R**2,
                     1.5 + 2.0 * R * Z - 0.7 * Z**2 + 3.0 * R**2,
                     0.1 * R - 0.05 * Z + 0.1 * R * Z + 0.03 * Z**2])


def _revolved(P):
    """The 3D map ``x(X) = r e_r(Theta + phi) + z e_z`` of :func:`_fields` at Cartesian X."""
    R, Theta, Z = math.hypot(P[0], P[1]), math.atan2(P[1], P[0]), P[2]
    u_R, phi, u_Z = _fields(R, Z)
    r = R + u_R
    return np.array([r * math.cos(Theta + phi), r * math.sin(Theta + phi), Z + u_Z])


def _rotation(angle):
    """Columns ``e_r(angle), e_theta(angle), e_z``."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_deformation_gradient_is_the_revolved_3d_gradient():
    """UFL's F of quadratic fields with a large twist, at random points of a patch of the
    meridian plane, against the Cartesian gradient of the revolved 3D map (fourth-order central
    differences) turned into the frames (rows e_r, e_theta, e_z at Theta + phi; columns E_R,
    E_Theta, E_Z at a random Theta); det F > 0; ``variation`` and ``second_variation`` equal
    the first and second differences of F (exact: F is quadratic in the unknowns)."""
    msh = mesh.create_rectangle(MPI.COMM_SELF, [[0.5, 0.0], [0.85, 2.0]], [2, 4])
    V = fem.functionspace(msh, ("Lagrange", 2, (3,)))
    u, v, du = fem.Function(V), fem.Function(V), fem.Function(V)
    u.interpolate(lambda x: _fields(x[0], x[1]))
    v.interpolate(lambda x: np.array([0.3 * x[0] * x[1] - 0.2, 1.0 + x[0]**2 - x[1],
                                      0.4 * x[1]**2]))
    du.interpolate(lambda x: np.array([x[1] - 0.1 * x[0]**2, 0.5 * x[0] * x[1], 0.2 - x[0]]))
    X = ufl.SpatialCoordinate(msh)
    R = X[0]
    rng = np.random.default_rng(0)
    ref_points = rng.dirichlet(np.ones(3), size=3)[:, :2]  # inside the reference triangle
    cells = np.arange(msh.topology.index_map(2).size_local, dtype=np.int32)

    def at_points(expr, shape=(3, 3)):
        return fem.Expression(expr, ref_points).eval(msh, cells).reshape(-1, *shape)

    F = at_points(deformation_gradient(u, R))
    points = at_points(X, (2,))
    h = 1e-3
    worst = 0.0
    for (R0, Z0), F_ufl, Theta in zip(points, F, rng.uniform(0, 2 * np.pi, len(points)),
                                      strict=True):
        P = np.array([R0 * math.cos(Theta), R0 * math.sin(Theta), Z0])
        grad = np.zeros((3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            grad[:, j] = (8 * (_revolved(P + e) - _revolved(P - e))
                          - (_revolved(P + 2 * e) - _revolved(P - 2 * e))) / (12 * h)
        phi = _fields(R0, Z0)[1]
        F_3d = _rotation(Theta + phi).T @ grad @ _rotation(Theta)
        worst = max(worst, np.abs(F_3d - F_ufl).max() / np.abs(F_ufl).max())
    assert len(points) == 3 * len(cells)
    assert worst < 1e-8  # fourth-order differences: truncation ~h^4, rounding ~eps/h
    assert np.linalg.det(F).min() > 0

    eps = fem.Constant(msh, 1e-3)
    dF = at_points(variation(u, v, R))
    central = (at_points(deformation_gradient(u + eps * v, R))
               - at_points(deformation_gradient(u - eps * v, R))) / (2 * 1e-3)
    # F is quadratic in u, so the central difference is exact up to rounding
    assert np.abs(central - dF).max() < 1e-10 * np.abs(dF).max()
    d2F = at_points(second_variation(v, du))
    mixed = (at_points(deformation_gradient(u + v + du, R)) - at_points(deformation_gradient(
        u + v, R)) - at_points(deformation_gradient(u + du, R)) + F)
    assert np.abs(d2F).max() > 0.1  # not vacuous: the twist row is of order one
    assert np.abs(mixed - d2F).max() < 1e-12 * np.abs(F).max()  # exact for a quadratic map
    zero = fem.Function(V)
    assert np.array_equal(at_points(variation(None, v, R)), at_points(variation(zero, v, R)))


# --- the consistent Jacobian --------------------------------------------------------------

def test_jacobian_matches_central_differences(twisted, jacobian_fd):
    """At the twisted fibre's equilibrium under 20 kPa (twist ~ -70 deg: the geometric term
    S : d2F matters) the assembled Jacobian times a random direction (zero on the Dirichlet
    dofs) against central differences of the residual, each evaluation's directors minimised
    from the same converged ones; the error falls like h^2; the Jacobian is symmetric."""
    case, fibre = twisted
    prob = _solved(case, fibre, (10.0, 20.0))
    x = prob.x.copy()
    fem_petsc.assign(prob.w, x)
    rng = np.random.default_rng(1)
    d = x.copy()
    d.array[:] = rng.standard_normal(d.array.size)
    for bc in prob.bcs:
        bc.set(d.array, alpha=0.0)
    b = prob.b.copy()
    prob._residual(None, x, b)
    assert b.norm() < 1e-8  # an equilibrium: SNES stopped at its atol = 1e-9
    Jd, errors = jacobian_fd(prob, x, d, (2e-5, 1e-5))
    assert errors[1] < 1e-5  # O(h^2) truncation for unit directions; rounding ~eps/h is far below
    assert errors[0] / errors[1] > 3.0  # second order: ~4 for half the step
    prob._residual(None, x, b)  # back to the equilibrium's state and stress
    # the twist's geometric term alone is far above that error: leaving it out would fail
    v = ufl.split(ufl.TestFunction(prob.W))[0]
    du = ufl.split(ufl.TrialFunction(prob.W))[0]
    G = fem_petsc.assemble_matrix(fem.form(prob.dx(ufl.inner(prob.S, second_variation(v, du)))))
    G.assemble()
    Gd = G.createVecLeft()
    G.mult(d, Gd)
    assert Gd.norm() > 30 * errors[1] * Jd.norm()
    At = prob.A.copy()
    At.transpose()
    At.axpy(-1.0, prob.A)
    assert At.norm() < 1e-10 * prob.A.norm()  # conservative load, symmetric tangent


# --- closed-form and reference answers -----------------------------------------------------

def test_neo_hookean_tube_matches_rivlin_and_does_not_twist():
    """Rivlin's closed neo-Hookean tube (no tip load) at 20, 60 and 100 kPa (the limit point
    is 139 kPa): the mid-length outer and inner radii and the far-field axial stretch (from the
    mean axial displacement of the sections at L/2 -+ L/6) against the exact solution; an
    isotropic tube does not twist, and is stable there."""
    mu = 350.0
    case = make_case("longitudinal", r=1.0, alpha=0.0, mu=mu, ns=2, tip_load=False,
                     pmax=100.0, dp=40.0)
    g = case.geometry
    tube = Tube(g.rin, g.rout, mu)
    prob = AxisymmetricProblem(case, aximesh.build_mesh(g, "coarse"))
    probe = prob.probe()
    Xd = prob.V.tabulate_dof_coordinates()

    def section(z):
        nearest = Xd[np.argmin(np.abs(Xd[:, 1] - z)), 1]
        return nearest, np.flatnonzero(np.abs(Xd[:, 1] - nearest) < 1e-9 * g.length)

    (z1, s1), (z2, s2) = section(g.length / 3), section(2 * g.length / 3)
    for P in (20.0, 60.0, 100.0):
        ok, _, reason = prob.solve(P)
        assert ok, reason
        prob.commit()
        obs = probe.observables()
        exact = tube.state(P)
        u = prob.w.sub(0).collapse().x.array.reshape(-1, 3)
        lam = 1 + (u[s2, 2].mean() - u[s1, 2].mean()) / (z2 - z1)
        b = g.rout * (1 + obs["diameter_strain"])
        a = g.rin * (1 + obs["inner_diameter_strain"])
        # a few times the coarse mesh's discretisation error, which shrinks on refinement
        assert b == pytest.approx(exact["b"], rel=5e-4), P
        assert a == pytest.approx(exact["a"], rel=5e-4), P
        assert lam - 1 == pytest.approx(exact["lam"] - 1, rel=1e-3), P
        assert abs(obs["twist_deg"]) < 1e-8, P  # isotropy: zero by symmetry, up to rounding
        assert np.degrees(np.abs(u[:, 1]).max()) < 1e-8, P
    assert obs["diameter_strain"] > 0.1  # a large inflation, not a linear one
    assert prob.stability()["stable"]  # 0.72 of the limit pressure: no mode m = 0..4


def test_twisted_fibre_twists_as_the_thick_wall_model(twisted):
    """The cholesteric fibre under 20 kPa turns its tip (clockwise for the right hand, like
    the thick-wall model) and its mid-length diameter strain is the thick-wall one."""
    case, fibre = twisted
    prob = _solved(case, fibre, (10.0, 20.0))
    obs = prob.probe().observables()
    ref = equilibrium(case, 20.0)
    assert obs["twist_deg"] < -10.0
    # the clamp (1 mm) and the rigid cap do not twist: ~10% less than the thick-wall twist
    assert abs(obs["twist_deg"] - ref["twist_deg"]) <= 0.25 * abs(ref["twist_deg"])
    # converged 2D meshes sit 0.3% from the (approximate, infinitely long) thick-wall model
    assert obs["diameter_strain"] == pytest.approx(ref["diameter_strain"], rel=0.02)


# --- stability ---------------------------------------------------------------------------

def test_reference_state_has_no_negative_mode(twisted):
    """At P = 0 without tip load nothing is unstable, for m = 0 (both ways) to 4."""
    case, fibre = twisted
    prob = AxisymmetricProblem(case, fibre)
    assert prob.num_negative_modes() == 0  # also fills C at the reference state
    fourier = FourierStability(prob)
    assert fourier.counts(range(5)) == {m: 0 for m in range(5)}


def test_fourier_m0_repeats_the_axisymmetric_inertia(twisted):
    """``count(0)`` equals the axisymmetric tangent's inertia along the twisted fibre's path:
    pressure steps to 55 kPa (stable), then arc-length steps past the pressure maximum until
    the axisymmetric tangent has a negative eigenvalue, where count(0) must have it too."""
    case, fibre = twisted
    prob = AxisymmetricProblem(case, fibre)
    fourier = FourierStability(prob)
    for P in np.arange(5.0, 55.1, 5.0):
        before = prob.w.x.array.copy()
        ok, _, reason = prob.solve(float(P))
        assert ok, (P, reason)
        prob.commit()
        if P in (20.0, 40.0, 55.0):
            n0 = prob.num_negative_modes()
            assert n0 == 0 and fourier.count(0) == n0, P
    tangent, direction = prob.w.x.array - before, 1
    arc = ArcLength(prob)
    for _ in range(6):  # 1-2 steps on the coarse mesh (length in the unknowns' norm)
        state, p_old = prob.w.x.array.copy(), float(prob.pressure.value)
        ok, _, reason = arc.step(30.0, direction, p_max=100.0)
        assert ok, reason
        step = prob.w.x.array - state
        assert float(step @ tangent) > 0  # forward along the path
        prob.commit()
        tangent = step
        direction = 1 if float(prob.pressure.value) >= p_old else -1
        n0 = prob.num_negative_modes()
        assert fourier.count(0) == n0
        if n0:
            break
    assert n0 == 1
    cols = prob.stability()
    assert cols["negative_modes_m0"] == 1 and not cols["stable"]
    assert cols["negative_modes"] == 1 + 2 * sum(cols[f"negative_modes_m{m}"]
                                                 for m in range(1, 5))


def test_m1_energy_vanishes_for_a_sideways_translation(twisted):
    """At the twisted state under 20 kPa (phi up to ~1.2 rad) the rigid translation
    ``a^ = U e^{i phi}, b^ = i a^, c = dp = 0``: ``perturbation_gradient`` gives dF = 0 exactly,
    and the m = 1 form's energy part (its pressure set to 0) of the interpolated field is
    ~1e-10 of that of a non-rigid field of the same size (d^ = b^ - i a^ = -a^)."""
    case, fibre = twisted
    prob = _solved(case, fibre, (10.0, 20.0))
    prob.update_material(tangent=True)
    phi = ufl.split(prob.w)[0][1]
    assert np.abs(prob.w.sub(0).collapse().x.array.reshape(-1, 3)[:, 1]).max() > 0.5
    U = 0.1  # mm
    R = ufl.SpatialCoordinate(fibre.mesh)[0]
    zero = fem.Function(fem.functionspace(fibre.mesh, ("Lagrange", 1)))
    a_re, a_im = U * ufl.cos(phi), U * ufl.sin(phi)
    x_re, x_im = ufl.as_vector([a_re, -a_im, zero]), ufl.as_vector([a_im, a_re, zero])
    dF_re = (perturbation_gradient(x_re, phi, R, 1, False)
             - perturbation_gradient(x_im, phi, R, 1, True))
    dF_im = (perturbation_gradient(x_im, phi, R, 1, False)
             + perturbation_gradient(x_re, phi, R, 1, True))
    size = fem.assemble_scalar(fem.form(prob.dx(ufl.inner(dF_re, dF_re)
                                                 + ufl.inner(dF_im, dF_im))))
    assert abs(size) < 1e-25  # symbolic cancellation: rounding only

    fourier = FourierStability(prob)
    form = fourier._form(1)[0]
    pressure = float(prob.pressure.value)
    prob.pressure.value = 0.0  # the energy part only
    A = fem_petsc.assemble_matrix(form)  # no clamp: a translation moves it
    A.assemble()
    prob.pressure.value = pressure
    Vc, real = fourier.W.sub(0).collapse()
    _, imag = fourier.W.sub(2).collapse()

    def quadratic_form(d_over_a):  # unknowns (a, d, c) with b^ = d^ + i a^
        field = fem.Function(fourier.W)
        for part, a in ((real, a_re), (imag, a_im)):
            f = fem.Function(Vc)
            d = d_over_a * a if d_over_a else zero
            f.interpolate(fem.Expression(ufl.as_vector([a, d, zero]),
                                         Vc.element.interpolation_points))
            field.x.array[part] = f.x.array
        x = A.createVecRight()
        x.array[:] = field.x.array[: x.array.size]
        y = x.duplicate()
        A.mult(x, y)
        return x.dot(y)

    rigid, stretched = quadratic_form(0.0), quadratic_form(-1.0)
    assert stretched > 1.0
    # only the squared P2 interpolation error of U e^{i phi} is left
    assert abs(rigid) < 1e-6 * stretched

