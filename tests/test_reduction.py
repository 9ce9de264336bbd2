"""Discrete balanced truncation, routed around python-control's balred/hsvd."""

import numpy as np
import pytest
import scipy.linalg as sla
import control as ct

import gfs_control as gfs


@pytest.fixture
def summand():
    rng = np.random.default_rng(3)
    c = np.r_[3.0, 0.8 ** np.arange(1, 41) * rng.uniform(0.5, 1, 40)]
    return gfs.algorithm.spectral_summand(gfs.fir(40), c)


def test_python_control_balred_still_wrong_for_discrete(summand):
    # DESIGN.md fact 1: ct.balred ignores dt. If this starts failing,
    # python-control fixed it and the workaround can be revisited.
    red = ct.balred(summand, 4)
    assert red.dt == 0 or red.nstates != 4


def test_reduced_model_order_dt_and_hsv(summand):
    Hr = gfs.algorithm.balanced_truncation(summand, 4, input_normal=True)
    assert Hr.nstates == 4 and Hr.dt is True
    A, B, C = summand.A, summand.B, summand.C
    P = sla.solve_discrete_lyapunov(A, B @ B.T)
    Q = sla.solve_discrete_lyapunov(A.T, C.T @ C)
    ref = np.sqrt(np.sort(np.linalg.eigvals(P @ Q).real)[::-1])
    hsv = gfs.algorithm.hankel_singular_values(summand)
    np.testing.assert_allclose(hsv[:10], ref[:10], rtol=1e-9)
    np.testing.assert_allclose(gfs.algorithm.hankel_singular_values(summand, input_normal=True),
                               hsv, rtol=1e-9, atol=1e-14)
    # the reduced model is balanced with the leading singular values
    Pr, Qr = gfs.algorithm.gramians(Hr)
    np.testing.assert_allclose(Pr, np.diag(hsv[:4]), atol=1e-10)
    np.testing.assert_allclose(Qr, np.diag(hsv[:4]), atol=1e-10)
    # exact at z = -1 (theta = pi), where road spectra are most fragile
    np.testing.assert_allclose(gfs.algorithm.summand_spectrum(Hr, [np.pi]),
                               gfs.algorithm.summand_spectrum(summand, [np.pi]), rtol=1e-10)


def test_truncation_error_bound(summand):
    hsv = gfs.algorithm.hankel_singular_values(summand)
    th = np.linspace(0, np.pi, 2000)
    z = np.exp(1j * th)
    for r in (2, 5, 9):
        Hr = gfs.algorithm.balanced_truncation(summand, r)
        err = np.abs(gfs.algorithm.ss_response(summand, z) - gfs.algorithm.ss_response(Hr, z)).max()
        assert err <= 2 * hsv[r:].sum() * (1 + 1e-8)
        assert err >= hsv[r] * (1 - 1e-6)  # Hankel norm lower bound


def test_hsv_invariant_under_bilinear_map(summand):
    np.testing.assert_allclose(
        ct.hsvd(gfs.algorithm.d2c_bilinear(summand, 0.7))[:8],
        gfs.algorithm.hankel_singular_values(summand)[:8], rtol=1e-8)


def test_bad_order(summand):
    with pytest.raises(ValueError, match="order must be between 1 and 40"):
        gfs.algorithm.balanced_truncation(summand, 41)
    with pytest.raises(ValueError, match="sys must be a discrete-time"):
        gfs.algorithm.balanced_truncation(ct.ss(-1, 1, 1, 0), 1)
    low_rank = gfs.algorithm.spectral_summand(gfs.fir(5), [1, 0.3, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="exceeds the numerical rank"):
        gfs.algorithm.balanced_truncation(low_rank, 3)
