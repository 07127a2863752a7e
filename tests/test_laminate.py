"""The relaxed energy: ellipticity, first-order laminates, their known answers and checks."""

import contextlib

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from clce_fem.model import ckernel
from clce_fem.model.director import helix_angles
from clce_fem.model.ellipticity import acoustic_minimum, projected_curvature
from clce_fem.model.laminate import level_energy
from clce_fem.model.laminate import relaxed_response as _relaxed
from clce_fem.model.laminate_newton import _phases
from clce_fem.model.material import response
from clce_fem.model.params import Material, ParameterError, make_case

R = 5.5


def relaxed_response(F, n0, mat, start=None):
    return _relaxed(response, F, n0, mat, start)


def wall_state(lt: float, lz: float, g: float = 0.0) -> np.ndarray:
    """An isochoric wall state in (e_r, e_theta, e_z): hoop ``lt``, axial ``lz``, twist ``g``."""
    F = np.diag([1 / (lt * lz), lt, lz])
    F[1, 2] = g * lt
    return F


def sample(name: str):
    case = make_case(name)
    theta = helix_angles(case.programme, case.geometry.rout)
    n0 = np.stack([0 * theta, np.sin(theta), np.cos(theta)], axis=1)
    return case.material, n0


def desimone_dolzmann(F: np.ndarray, r: float) -> float:
    """The quasiconvex envelope of the ideal energy over mu/2, one director along e_z."""
    G = F @ (r ** (-1 / 6) * np.diag([1.0, 1.0, np.sqrt(r)]))
    l1, l2, l3 = np.sort(np.linalg.svd(G, compute_uv=False))
    if l3 / l2 >= np.sqrt(r):
        return r ** (1 / 3) * (l1**2 + l2**2 + l3**2 / r)
    if l1 < r ** (-1 / 6):
        return r ** (1 / 3) * (l1**2 + 2 / (l1 * np.sqrt(r)))
    return 3.0


def test_ellipticity_is_lost_where_the_fibres_go_and_agrees_with_second_differences():
    mat, n0 = sample("twisted18")
    F = wall_state(1.5, 1.0)[None]
    q, N, a = acoustic_minimum(F, response(F, n0, mat).C)
    assert q[0] / mat.mu < -0.5  # helical: the normal lies in the theta-z plane
    assert abs(N[0, 0]) < 1e-2 and abs(np.dot(a[0], np.linalg.inv(F[0]).T @ N[0])) < 1e-12
    h = 1e-4  # q is the second derivative of W along the isochoric rank-one line
    W = [response(F + s * h * np.einsum("i,j->ij", a[0], N[0])[None], n0, mat).W[0]
         for s in (-1, 0, 1)]
    assert (W[0] - 2 * W[1] + W[2]) / h**2 == pytest.approx(q[0], rel=1e-3)
    mat, n0 = sample("circumferential")  # elliptic along its whole programme
    F = wall_state(1.5, 1.0)[None]
    assert acoustic_minimum(F, response(F, n0, mat).C)[0][0] > 0


def test_compiled_and_numpy_acoustic_minimum_agree():
    if not ckernel.available():
        pytest.skip("no compiled kernel")
    mat, n0 = sample("longitudinal")
    F = np.stack([wall_state(1.2, 0.9, 0.1), wall_state(2.1, 0.6), wall_state(1.0, 1.0)])
    C = response(F, n0, mat).C
    q_c = acoustic_minimum(F, C)[0]
    with ckernel.numpy_only():
        q_n = acoustic_minimum(F, C)[0]
    assert np.allclose(q_c, q_n, rtol=1e-10, atol=1e-9)


def test_compiled_and_numpy_acoustic_screens_agree_on_the_onset():
    mat, n0 = sample("twisted18")
    rng = np.random.default_rng(3)
    F = np.array([wall_state(1 + rng.random(), 0.5 + 0.6 * rng.random(),
                             0.4 * rng.random() - 0.2) for _ in range(300)])
    C = response(F, n0, mat).C
    exact = acoustic_minimum(F, C)[0] < 0
    for kernel in ("c", "numpy"):  # the screened test decides as the exact minimum does
        with ckernel.numpy_only() if kernel == "numpy" else contextlib.nullcontext():
            assert np.array_equal(acoustic_minimum(F, C, None, 0.1 * mat.mu)[0] < 0, exact)
    assert 0 < exact.sum() < len(F)


def test_compiled_and_numpy_local_solvers_agree():
    """The searches find the same relaxed energy; from the same laminate both Newton methods
    reach the same one, with the same stress and tangent (where two laminates tie, which of
    them a search returns may depend on round-off)."""
    if not ckernel.available():
        pytest.skip("no compiled kernel")
    for name, states in (("twisted18", [(1.5, 1.0, 0.1), (1.8, 0.6, -0.2), (1.2, 0.8, 0.05)]),
                         ("longitudinal", [(1.5, 1.0, 0.0), (2.1, 0.6, 0.1)])):
        mat, n0 = sample(name)
        F = np.array([wall_state(*s) for s in states])
        ref, lam_ref = _relaxed(response, F, n0, mat)
        res, lam = _relaxed(response, F, n0, mat, compiled=True)
        assert lam.active.all() and np.array_equal(lam.active, lam_ref.active)
        assert np.allclose(res.W, ref.W, rtol=1e-10)
        start = lam_ref.copy()  # both from the reference's laminates
        res, lam = _relaxed(response, F, n0, mat, start, compiled=True)
        assert res.iterations <= 2 and np.allclose(res.W, ref.W, rtol=1e-12)
        assert np.allclose(lam.lam, lam_ref.lam, atol=1e-6)
        assert np.abs(res.P - ref.P).max() < 1e-8 * mat.mu
        assert np.abs(res.C - ref.C).max() < 1e-7 * mat.mu


@pytest.mark.parametrize("F", [wall_state(1.3, 1.0), wall_state(1.6, 1.0),
                               wall_state(1.8, 0.9), wall_state(1.2, 1.5),
                               wall_state(1 / 0.8 / 1.6, 1.6)])
def test_ideal_energy_reaches_desimone_dolzmann_where_laminates_suffice(F):
    mat = Material(mu=2.0, r=R, alpha=0.0)  # mu/2 = 1: the closed form as it is
    res, lam = relaxed_response(F[None], np.array([[0.0, 0.0, 1.0]]), mat)
    exact = desimone_dolzmann(F, R)
    assert exact != 3.0  # not the soft regime, which needs laminates within laminates
    assert res.W[0] == pytest.approx(exact, rel=1e-5)
    assert bool(lam.active[0]) == (res.W_unrelaxed[0] > exact + 1e-9)


def test_soft_regime_needs_laminates_within_laminates():
    F = np.diag([1.05, 1.05, 1 / 1.05**2])  # l1 >= r^(-1/6): fully soft
    mat = Material(mu=2.0, r=R, alpha=0.0)
    n0 = np.array([[0.0, 0.0, 1.0]])
    res, _ = relaxed_response(F[None], n0, mat)
    assert desimone_dolzmann(F, R) == 3.0
    assert 3.0 + 1e-3 < res.W[0] < res.W_unrelaxed[0]  # first order: above the envelope
    assert level_energy(response, 2)(F[None], n0, mat).W[0] == pytest.approx(3.0, rel=1e-5)


def test_non_ideal_relaxed_energy_is_bracketed():
    mat, n0 = sample("twisted18")
    rng = np.random.default_rng(4)
    for lt, lz, g in zip(rng.uniform(1.0, 2.2, 6), rng.uniform(0.55, 1.2, 6),
                         rng.uniform(-0.3, 0.3, 6), strict=True):
        F = wall_state(lt, lz, g)
        res, _ = relaxed_response(F[None], n0, mat)
        ideal = [desimone_dolzmann(F @ _rotation_to_z(n), R) for n in n0]  # alpha = 0 part
        lower = mat.mu / 2 * np.mean(ideal)
        assert lower - 1e-9 <= res.W[0] <= res.W_unrelaxed[0] + 1e-9


def _rotation_to_z(n: np.ndarray) -> np.ndarray:
    """A rotation Q with Q e_z = n, so that l(n)^(1/2) = Q l(e_z)^(1/2) Q^T."""
    Q = Rotation.align_vectors([n], [[0.0, 0.0, 1.0]])[0].as_matrix()
    return Q


def test_relaxed_stress_and_tangent_are_derivatives_of_the_relaxed_energy():
    mat, n0 = sample("twisted18")
    F = wall_state(1.5, 1.0, 0.05)[None]
    res, lam = relaxed_response(F, n0, mat)
    assert lam.active[0] and res.W[0] < res.W_unrelaxed[0]
    rng = np.random.default_rng(1)
    h = 1e-5
    for _ in range(3):
        dF = rng.normal(size=(1, 3, 3))
        plus, _ = relaxed_response(F + h * dF, n0, mat, start=lam)
        minus, _ = relaxed_response(F - h * dF, n0, mat, start=lam)
        assert (plus.W - minus.W)[0] / (2 * h) == pytest.approx(np.sum(res.P * dF), rel=1e-7)
        dP = (plus.P - minus.P) / (2 * h)
        CdF = np.einsum("nijkl,nkl->nij", res.C, dF)
        assert np.abs(dP - CdF).max() < 1e-6 * np.abs(CdF).max()


def test_laminate_balances_tractions_and_is_frame_indifferent():
    mat, n0 = sample("longitudinal")
    F = wall_state(1.5, 1.0, 0.02)[None]
    res, lam = relaxed_response(F, n0, mat)
    Fp, Fm, _ = _phases(F, lam.lam, lam.a, lam.N)
    jump = (response(Fp, n0, mat).P - response(Fm, n0, mat).P)[0] @ lam.N[0]
    m = np.linalg.inv(F[0]).T @ lam.N[0]  # the jump is normal to the isochoric plane only
    tangential = jump - np.dot(jump, m) / np.dot(m, m) * m
    assert np.linalg.norm(tangential) < 1e-7 * mat.mu
    Q = Rotation.random(random_state=3).as_matrix()
    turned, _ = relaxed_response(Q @ F, n0, mat)
    assert turned.W[0] == pytest.approx(res.W[0], rel=1e-12)
    assert np.allclose(turned.P[0], Q @ res.P[0], atol=1e-7 * mat.mu)


def test_relaxed_is_below_pointwise_equal_where_elliptic_and_continuous_at_onset():
    mat, n0 = sample("twisted18")
    lts = np.linspace(1.0, 1.6, 25)
    F = np.stack([wall_state(lt, 1.0) for lt in lts])
    res, lam = relaxed_response(F, n0, mat)
    drop = res.W_unrelaxed - res.W
    assert np.all(drop >= -1e-9)
    elliptic = res.q > 0
    assert np.any(elliptic) and np.any(~elliptic)
    assert np.all(drop[elliptic & ~lam.active] == 0)
    onset = np.argmax(~elliptic)  # the first state that loses it: a laminate barely lower
    assert drop[onset] < 1e-2 * mat.mu and np.all(np.diff(drop[onset:]) > -1e-3 * mat.mu)


def test_first_order_relaxation_restores_ellipticity_where_the_fibres_go():
    mat, n0 = sample("longitudinal")
    for F in (wall_state(1.5, 1.0), wall_state(2.1, 0.6)):
        res, lam = relaxed_response(F[None], n0, mat)
        assert lam.active[0] and res.q[0] < 0
        q_relaxed = acoustic_minimum(F[None], res.C)[0][0]
        assert q_relaxed >= -1e-6 * mat.mu
        # and along random isochoric rank-one lines, from the energy alone
        rng = np.random.default_rng(7)
        N = rng.normal(size=(1, 4, 3))
        N /= np.linalg.norm(N, axis=2)[:, :, None]
        _, a = projected_curvature(F[None], res.C, N)
        for j in range(4):
            D = 1e-3 * np.outer(a[0, j], N[0, j])[None]
            W = [relaxed_response(F[None] + s * D, n0, mat, start=lam)[0].W[0]
                 for s in (-1, 0, 1)]
            assert W[0] - 2 * W[1] + W[2] >= -1e-9 * mat.mu


def test_relaxation_option_is_checked():
    assert make_case("twisted18", relaxation="laminate").material.relaxation == "laminate"
    with pytest.raises(ParameterError, match="relaxation"):
        Material(mu=350.0, relaxation="rank-one")


def test_reduced_models_evaluate_the_relaxed_energy():
    from clce_fem import inflate

    runs = {e: inflate(make_case("twisted18", pmax=50.0, relaxation=e), "thickwall")
            for e in ("none", "laminate")}
    rows = {e: {r["pressure_kPa"]: r for r in run.rows} for e, run in runs.items()}
    same = differ = 0
    for P, relaxed in rows["laminate"].items():
        pointwise = rows["none"].get(P)
        if pointwise is None:
            continue
        assert relaxed["ellipticity_min"] == pytest.approx(pointwise["ellipticity_min"],
                                                          abs=1e-6) or relaxed[
            "laminate_fraction"] > 0 or pointwise["nonelliptic_fraction"] > 0
        if relaxed["laminate_fraction"] == 0 and pointwise["nonelliptic_fraction"] == 0:
            assert relaxed["diameter_strain"] == pytest.approx(pointwise["diameter_strain"],
                                                              rel=1e-9)
            same += 1
        elif relaxed["laminate_fraction"] > 0:
            assert relaxed["diameter_strain"] > pointwise["diameter_strain"]  # softer
            differ += 1
    assert same > 0 and differ > 0


def test_records_without_a_relaxation_are_the_pointwise_energy():
    from clce_fem.output.checkpoint import case_from_record

    record = make_case("twisted18", relaxation="laminate").to_dict()
    assert case_from_record(record).material.relaxation == "laminate"
    del record["material"]["relaxation"]  # a run.json written before the relaxed energy
    assert case_from_record(record).material.relaxation == "none"


def test_relaxed_energy_is_the_default():
    """What users get (in a fresh interpreter: this suite's own runs use the pointwise energy,
    tests/conftest.py): make_case and the commands relax the energy, a bare Material does not."""
    import subprocess
    import sys

    code = ("import clce_fem; from clce_fem.cli.parsers import inflate_parser; "
            "from clce_fem.cli.options import case_from_args; "
            "print(clce_fem.make_case('twisted').material.relaxation, "
            "case_from_args(inflate_parser().parse_args([])).material.relaxation, "
            "clce_fem.Material(mu=350.0).relaxation)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out == ["laminate", "laminate", "none"]
