"""The material kernel: energy, director minimisation, stress and consistent tangent."""

import math

import numpy as np
import pytest

from clce_fem.model.director import helix_angles, programmed_directors
from clce_fem.model.energy import sample_terms
from clce_fem.model.material import isochoric_response, response
from clce_fem.model.params import Material, Programme
from clce_fem.model.presets import ALIGNMENTS

EZ, ET = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])  # (z, theta, rho) basis
MODEL1 = Material(mu=350.0)
MODEL2 = Material(mu=350.0, model=2, mu2=122.5)


def helix(alignment, hand="right", ns=8):
    return programmed_directors(helix_angles(Programme(alignment, hand=hand, ns=ns), 0.85),
                                EZ, ET)[0]


def l_sqrt(n, r, power):
    """``l(n)^power`` for l(n) = r^(-1/3)(I + (r-1) n n)."""
    nn = np.outer(n, n)
    return r ** (-power / 3) * (np.eye(3) - nn) + (r ** (2 / 3)) ** power * nn


def random_rotation(rng):
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))


def random_F(rng, n, amp=0.35):
    F = np.eye(3) + amp * rng.standard_normal((n, 3, 3))
    F[np.linalg.det(F) < 0, :, 0] *= -1
    return F


@pytest.mark.parametrize("model", [MODEL1, MODEL2], ids=["model1", "model2"])
@pytest.mark.parametrize("alignment", ALIGNMENTS)
def test_reference_state(alignment, model):
    """W(I) = 3 mu/2, n = n0, and the stress at F = I is purely hydrostatic (its isochoric
    part vanishes)."""
    n0 = helix(alignment)
    res = response(np.eye(3)[None], n0, model)
    assert res.W[0] == pytest.approx(1.5 * model.mu, rel=1e-12)
    assert np.allclose(np.abs(np.einsum("ski,ski->sk", res.n, n0[None])), 1.0, atol=1e-10)
    assert np.allclose(res.P[0], model.mu * np.eye(3), atol=1e-10 * model.mu)
    assert np.abs(isochoric_response(np.eye(3)[None], n0, model).P).max() < 1e-10 * model.mu


def test_soft_modes_cost_nothing_without_nonideality():
    rng = np.random.default_rng(1)
    ideal = Material(mu=350.0, alpha=0.0)
    for _ in range(20):
        n0 = rng.standard_normal(3)
        n0 /= np.linalg.norm(n0)
        n = rng.standard_normal(3)
        n /= np.linalg.norm(n)
        F = l_sqrt(n, ideal.r, 0.5) @ random_rotation(rng) @ l_sqrt(n0, ideal.r, -0.5)
        w = response(F[None], n0[None], ideal).W[0]
        assert abs(w - 1.5 * ideal.mu) < 1e-10 * ideal.mu
        assert response(F[None], n0[None], MODEL1).W[0] > 1.5 * MODEL1.mu + 1e-6 or np.allclose(
            np.abs(n @ n0), 1.0)


def shear_path(psi, r):
    """The tube's shear-only soft path for n0 = e_z (docs/model.md section 4)."""
    lam = math.sqrt((1 + (r - 1) * math.cos(psi) ** 2) / r)
    gamma = (r - 1) * math.cos(psi) * math.sin(psi) / (r * lam)
    return np.array([[lam, 0, 0], [gamma, 1 / lam, 0], [0, 0, 1.0]])


def test_shear_only_soft_path():
    ideal = Material(mu=350.0, alpha=0.0)
    psis = np.linspace(0, math.pi / 2, 11)
    F = np.stack([shear_path(p, ideal.r) for p in psis])
    w = response(F, EZ[None], ideal).W
    assert np.abs(w - 1.5 * ideal.mu).max() < 1e-10 * ideal.mu
    w_nonideal = response(F, EZ[None], MODEL1).W
    assert np.all(w_nonideal[1:] > 1.5 * MODEL1.mu + 1e-3)


def test_isotropic_limit_is_neo_hookean():
    rng = np.random.default_rng(2)
    F = random_F(rng, 50)
    rubber = Material(mu=200.0, r=1.0, alpha=0.0)
    res = response(F, helix("twisted"), rubber)
    assert np.allclose(res.W, 100.0 * np.einsum("nij,nij->n", F, F), rtol=1e-12)
    assert np.allclose(res.P, 200.0 * F, rtol=1e-12)


@pytest.mark.parametrize("model", [MODEL1, MODEL2], ids=["model1", "model2"])
def test_frame_indifference_and_head_tail(model):
    rng = np.random.default_rng(3)
    F = random_F(rng, 30)
    n0 = helix("twisted")
    Q = np.stack([random_rotation(rng) for _ in range(30)])
    w = response(F, n0, model).W
    assert np.allclose(response(Q @ F, n0, model).W, w, rtol=1e-10)
    assert np.allclose(response(F, -n0, model).W, w, rtol=1e-10)


def finite_differences(fn, F, h):
    """Central differences of ``fn(F) -> array (N, ...)`` in each component of F."""
    cols = []
    for i in range(3):
        for j in range(3):
            E = np.zeros((3, 3))
            E[i, j] = h
            cols.append((fn(F + E) - fn(F - E)) / (2 * h))
    out = np.stack(cols, axis=-1)
    return out.reshape(out.shape[:-1] + (3, 3))


@pytest.mark.parametrize("isochoric", [False, True], ids=["plain", "isochoric"])
@pytest.mark.parametrize("model", [MODEL1, MODEL2], ids=["model1", "model2"])
def test_stress_and_tangent_against_finite_differences(model, isochoric):
    """Random deformations, some of them stretching hard across n0 so the director rotates far."""
    rng = np.random.default_rng(4)
    n0 = helix("twisted")
    F = random_F(rng, 12)
    F[:4] = np.diag([0.6, 2.2, 1 / 1.32])[None] + 0.05 * rng.standard_normal((4, 3, 3))
    kernel = isochoric_response if isochoric else response
    ref = kernel(F, n0, model)
    rotation = np.degrees(np.arccos(np.clip(np.abs(np.einsum("nki,ki->nk", ref.n, n0)), 0, 1)))
    assert rotation.max() > 45, "the test must include far-rotated directors"
    h = 1e-5
    P_fd = finite_differences(lambda G: kernel(G, n0, model, n_prev=ref.n, tangent=False).W,
                              F, h)
    C_fd = finite_differences(lambda G: kernel(G, n0, model, n_prev=ref.n, tangent=False).P,
                              F, h)
    assert np.abs(P_fd - ref.P).max() / np.abs(ref.P).max() < 1e-6
    assert np.abs(C_fd - ref.C).max() / np.abs(ref.C).max() < 1e-6
    # the frozen-director Jacobian is measurably different: the relaxation term matters
    frozen = kernel(F, n0, model, tangent=True, relax=False).C
    assert np.abs(frozen - ref.C).max() / np.abs(ref.C).max() > 1e-2


def test_tangent_is_major_symmetric():
    rng = np.random.default_rng(5)
    C = response(random_F(rng, 10), helix("polydomain"), MODEL2).C
    assert np.allclose(C, C.transpose(0, 3, 4, 1, 2), atol=1e-8 * np.abs(C).max())


def dense_sphere(m):
    """A fine grid over the hemisphere (the objective is even in n)."""
    k = np.arange(m) + 0.5
    z = k / m
    phi = math.pi * (1 + 5**0.5) * k
    return np.stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z], 1)


def test_model2_director_is_global_minimum():
    rng = np.random.default_rng(6)
    N = 60
    F = random_F(rng, N, amp=0.5)
    n0 = rng.standard_normal((N, 3))
    n0 /= np.linalg.norm(n0, axis=1)[:, None]
    res = response(F, n0[:, None, :], MODEL2, tangent=False)
    grid = dense_sphere(20000)
    for p in range(N):
        Fp = np.broadcast_to(F[p], (len(grid), 3, 3))
        w_grid = sample_terms(Fp, np.broadcast_to(n0[p], (len(grid), 3)), grid, MODEL2)["w"]
        assert res.W[p] <= w_grid.min() + 1e-9 * abs(w_grid.min())


def test_model2_from_poor_start_still_finds_minimum():
    """Started from the worst director (the maximiser of model 1), model 2 still converges to
    the same minimum as from a good start: the fallback never returns a non-minimum."""
    rng = np.random.default_rng(7)
    F = random_F(rng, 40, amp=0.5)
    n0 = helix("longitudinal")
    good = response(F, n0, MODEL2, tangent=False)
    bad_start = np.cross(good.n, np.array([0.3, 0.5, 0.81]))
    bad_start /= np.linalg.norm(bad_start, axis=-1)[..., None]
    again = response(F, n0, MODEL2, n_prev=bad_start, tangent=False)
    assert np.allclose(again.W, good.W, rtol=1e-11)


def test_ufl_energy_matches_numpy():
    pytest.importorskip("dolfinx")
    from mpi4py import MPI

    import dolfinx
    import ufl

    from clce_fem.model.energy import ufl_sample_energy

    rng = np.random.default_rng(8)
    F = random_F(rng, 1)[0]
    n0, n = rng.standard_normal(3), rng.standard_normal(3)
    n0, n = n0 / np.linalg.norm(n0), n / np.linalg.norm(n)
    mesh = dolfinx.mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1)
    for mat in (MODEL1, MODEL2):
        expr = ufl_sample_energy(dolfinx.fem.Constant(mesh, F), dolfinx.fem.Constant(mesh, n0),
                                 dolfinx.fem.Constant(mesh, n), mat)
        value = dolfinx.fem.assemble_scalar(dolfinx.fem.form(expr * ufl.dx))
        expected = sample_terms(F[None], n0[None], n[None], mat)["w"][0]
        assert value == pytest.approx(expected, rel=1e-12)
