"""The compiled material kernel (clce_fem/model/kernel.c) against the NumPy reference it
translates."""

import numpy as np
import pytest

from clce_fem.model import ckernel
from clce_fem.model.director import helix_angles, programmed_directors
from clce_fem.model.material import isochoric_response, response
from clce_fem.model.params import Material, Programme

MATERIALS = {"model1": Material(mu=350.0), "model2": Material(mu=350.0, model=2, mu2=122.5),
             "neo-Hookean plug": Material(mu=3500.0, r=1.0, alpha=0.0)}


@pytest.fixture
def kernel(monkeypatch):
    """Switch the kernel: ``kernel("numpy")`` / ``kernel("c")``; restored afterwards."""
    def use(name):
        monkeypatch.setenv("CLCE_FEM_KERNEL", name)
        ckernel.reset()
    yield use
    monkeypatch.delenv("CLCE_FEM_KERNEL", raising=False)
    ckernel.reset()


def states(rng, n=400, ns=8):
    F = np.eye(3) + 0.35 * rng.standard_normal((n, 3, 3))
    F[np.linalg.det(F) < 0, :, 0] *= -1
    x = rng.standard_normal((n, 3))
    rho = np.hypot(x[:, 0], x[:, 1])
    e_z = np.tile([0.0, 0.0, 1.0], (n, 1))
    e_t = np.stack([-x[:, 1] / rho, x[:, 0] / rho, np.zeros(n)], axis=1)
    n0 = programmed_directors(helix_angles(Programme("twisted", ns=ns), 0.85), e_z, e_t)
    prev = n0 + 0.2 * rng.standard_normal(n0.shape)
    return F, n0, prev / np.linalg.norm(prev, axis=-1, keepdims=True)


@pytest.mark.parametrize("name", list(MATERIALS))
@pytest.mark.parametrize("fn", [response, isochoric_response], ids=["response", "isochoric"])
@pytest.mark.parametrize("relax", [True, False], ids=["consistent", "frozen"])
def test_c_kernel_equals_numpy(kernel, name, fn, relax):
    kernel("c")
    if not ckernel.available():
        pytest.skip("no C compiler")
    mat = MATERIALS[name]
    F, n0, prev = states(np.random.default_rng(3))
    c = fn(F, n0, mat, n_prev=prev, tangent=True, relax=relax)
    c_stress = fn(F, n0, mat, n_prev=prev, tangent=False)
    kernel("numpy")
    ref = fn(F, n0, mat, n_prev=prev, tangent=True, relax=relax)
    if mat.r > 1:  # the plug's energy does not depend on its (arbitrary) director
        np.testing.assert_allclose(c.n, ref.n, atol=1e-12)
    for got in (c, c_stress):
        np.testing.assert_allclose(got.W, ref.W, rtol=1e-13)
        np.testing.assert_allclose(got.P, ref.P, rtol=0, atol=1e-12 * np.abs(ref.P).max())
    assert c_stress.C is None
    np.testing.assert_allclose(c.C, ref.C, rtol=0, atol=1e-12 * np.abs(ref.C).max())


def test_jacobi_fallback_gives_the_smallest_eigenvector(kernel):
    """With ``rtol`` huge every point takes the Jacobi path; it must still be the minimiser."""
    kernel("c")
    if not ckernel.available():
        pytest.skip("no C compiler")
    F, n0, prev = states(np.random.default_rng(5), n=300)
    g1, gd = 0.05 - (1 - 1 / 5.5), -0.05 - (1 - 1 / 5.5) * 4.5
    closed = ckernel.directors_model1(F, n0, prev, g1, gd, iso=True)
    jacobi = ckernel.directors_model1(F, n0, prev, g1, gd, iso=True, rtol=1e3)
    Fb = np.linalg.det(F)[:, None, None] ** (-1 / 3) * F
    v = n0 @ Fb.transpose(0, 2, 1)
    M = g1 * (Fb @ Fb.transpose(0, 2, 1))[:, None] + gd * v[..., :, None] * v[..., None, :]
    lam = np.linalg.eigvalsh(M)[..., 0]
    for n in (closed, jacobi):
        np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1, atol=1e-13)
        Mn = np.einsum("nsij,nsj->nsi", M, n)
        np.testing.assert_allclose(Mn, lam[..., None] * n, atol=1e-10 * np.abs(M).max())
        assert np.all(np.einsum("nsi,nsi->ns", n, prev) >= 0)  # signs follow the reference
    np.testing.assert_allclose(jacobi, closed, atol=1e-9)


def test_inverted_element_is_reported(kernel):
    kernel("c")
    if not ckernel.available():
        pytest.skip("no C compiler")
    F, n0, _ = states(np.random.default_rng(1), n=10)
    F[4] = np.diag([1.0, 1.0, -0.5])
    with pytest.raises(FloatingPointError, match="inverted element"):
        ckernel.response(F, n0, n0, 350.0, 5.5, 0.05, 0.0, False, True, True, True)


def test_kernel_choice_is_checked(kernel):
    kernel("fortran")
    with pytest.raises(ckernel.KernelError, match="CLCE_FEM_KERNEL"):
        ckernel.available()
    kernel("numpy")
    assert not ckernel.available()


def test_build_into_an_empty_cache(kernel, monkeypatch, tmp_path):
    """A fresh cache directory gets one library, which the next load reuses."""
    monkeypatch.setenv("CLCE_FEM_CACHE_DIR", str(tmp_path / "cache"))
    kernel("c")
    try:
        ok = ckernel.available()
    except ckernel.KernelError:
        pytest.skip("no C compiler")
    assert ok
    libs = list((tmp_path / "cache").glob("libclce_kernel_*.so"))
    assert len(libs) == 1
    stamp = libs[0].stat().st_mtime_ns
    ckernel.reset()
    assert ckernel.available() and libs[0].stat().st_mtime_ns == stamp


@pytest.mark.parametrize("name", ["model1", "neo-Hookean plug"])
def test_accumulation_into_rows(kernel, name):
    """``into=(P, C, rows)`` adds each point's stress and tangent to its row (both kernels)."""
    F, n0, prev = states(np.random.default_rng(7), n=50)
    rows = np.random.default_rng(8).permutation(80)[:50]
    got = {}
    for impl in ("numpy", "c"):
        kernel(impl)
        if impl == "c" and not ckernel.available():
            pytest.skip("no C compiler")
        P, C = np.ones((80, 3, 3)), np.ones((80, 3, 3, 3, 3))
        res = isochoric_response(F, n0, MATERIALS[name], n_prev=prev, into=(P, C, rows))
        assert res.P is None and res.C is None
        got[impl] = (P, C)
        ref = isochoric_response(F, n0, MATERIALS[name], n_prev=prev)
        np.testing.assert_allclose(P[rows] - 1, ref.P, atol=1e-10 * np.abs(ref.P).max())
        np.testing.assert_allclose(C[rows] - 1, ref.C, atol=1e-10 * np.abs(ref.C).max())
        untouched = np.setdiff1d(np.arange(80), rows)
        assert np.all(P[untouched] == 1) and np.all(C[untouched] == 1)
    np.testing.assert_allclose(got["c"][1], got["numpy"][1], rtol=0,
                               atol=1e-12 * np.abs(got["numpy"][1]).max())


@pytest.mark.dolfinx
@pytest.mark.parametrize("penalty", [False, True])
def test_volumetric_terms_match_numpy(kernel, penalty):
    from clce_fem.fem.fibre import volumetric

    rng = np.random.default_rng(11)
    F, _, _ = states(rng, n=60)
    p = rng.standard_normal(60) * 50
    kappa = rng.random(60) * 1e3 if penalty else None
    out = {}
    for impl in ("numpy", "c"):
        kernel(impl)
        if impl == "c" and not ckernel.available():
            pytest.skip("no C compiler")
        out[impl] = volumetric(F, p, kappa, True)
    for a, b in zip(out["c"], out["numpy"], strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())
    J, cof, S, C = out["c"]
    if not penalty:  # p d(cof)/dF against finite differences of cof = J F^-T
        h, k = 1e-6, 3
        dF = np.zeros((3, 3))
        dF[1, 2] = h
        cof_h = np.linalg.det(F[k] + dF) * np.linalg.inv(F[k] + dF).T
        fd = p[k] * (cof_h - cof[k]) / h
        np.testing.assert_allclose(C[k][:, :, 1, 2], fd, atol=1e-4 * np.abs(fd).max())


def test_numpy_only_block(kernel):
    kernel("auto")
    before = ckernel.available()
    with ckernel.numpy_only():
        assert not ckernel.available()
    assert ckernel.available() == before
