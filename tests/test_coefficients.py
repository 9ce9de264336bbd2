"""Coefficient estimators: least squares (26)-(28) and the DFT path (34)."""

import numpy as np
import pytest

import gfs_control as gfs
from gfs_control.pipeline import coefficients


def _trig_poly(c, theta):
    k = np.arange(1, len(c))
    return c[0] + 2 * np.cos(np.outer(theta, k)) @ c[1:]


def test_regressor_is_eq_28():
    b = gfs.laguerre(0.4, 3)
    th = np.array([0.1, 1.0, 2.5])
    X = gfs.algorithm.regressor(b, th)
    assert X.shape == (3, 4)
    np.testing.assert_allclose(X[:, 0], 1.0)
    np.testing.assert_allclose(X[:, 1:], 2 * b.freqresp(th).real.T)


def test_lstsq_recovers_coefficients_in_the_span():
    b = gfs.takenaka_malmquist([0.5, 0.3 + 0.4j, 0.3 - 0.4j])
    c = np.array([2.0, 0.3, -0.2, 0.1])
    th = np.sort(np.random.default_rng(0).uniform(0, np.pi, 40))
    S = gfs.algorithm.regressor(b, th) @ c
    np.testing.assert_allclose(gfs.algorithm.lstsq_coefficients(b, th, S), c, atol=1e-13)


def test_lstsq_blocks_equal_one_solve(monkeypatch):
    monkeypatch.setattr(coefficients, "_CHUNK", 64)
    b = gfs.laguerre(0.7, 6)
    rng = np.random.default_rng(1)
    th = np.sort(rng.uniform(0, np.pi, 1000))
    S = 1 / (1.2 - np.cos(th)) + 0.01 * rng.standard_normal(th.size)
    ref, *_ = np.linalg.lstsq(gfs.algorithm.regressor(b, th), S, rcond=None)
    np.testing.assert_allclose(gfs.algorithm.lstsq_coefficients(b, th, S), ref, rtol=1e-11)
    w = 1 / S
    ref_w, *_ = np.linalg.lstsq(gfs.algorithm.regressor(b, th) * w[:, None], S * w, rcond=None)
    np.testing.assert_allclose(gfs.algorithm.lstsq_coefficients(b, th, S, weights=w), ref_w,
                               rtol=1e-10)


def test_lstsq_needs_enough_samples():
    with pytest.raises(ValueError, match=r"got N=3 samples for M\+1=5 coefficients"):
        gfs.algorithm.lstsq_coefficients(gfs.fir(4), [0.1, 0.2, 0.3], [1, 1, 1])


def test_dft_and_lstsq_agree_on_a_trigonometric_polynomial():
    # A spectrum that vanishes at theta = pi, as Section V's recipe assumes:
    # S(theta) = |1 + e^{-j theta}|^2 |1 + 0.5 e^{-j theta}|^2 (degree 2).
    M, K = 6, gfs.algorithm.dft_grid_size(6)
    th = np.pi * np.arange(K) / K  # the grid nodes, theta = 0 included
    z = np.exp(1j * th)
    S = np.abs(1 + 1 / z) ** 2 * np.abs(1 + 0.5 / z) ** 2
    c_dft = gfs.algorithm.dft_coefficients(th, S, M)
    c_ls = gfs.algorithm.lstsq_coefficients(gfs.fir(M), th, S)
    np.testing.assert_allclose(c_dft, c_ls, atol=1e-13)
    np.testing.assert_allclose(c_dft[:3], [3.5, 2.25, 0.5], atol=1e-13)
    np.testing.assert_allclose(_trig_poly(c_dft, th), S, atol=1e-12)


def test_section_v_grid():
    assert gfs.algorithm.dft_grid_size(126) == 128  # 129 points on [0, pi], 256 in all
    th = np.array([0.5, 1.0, 2.0])
    S = np.array([4.0, 3.0, 1.0])
    K = 8
    grid = np.pi * np.arange(K + 1) / K
    got = gfs.algorithm.uniform_grid_samples(th, S, K)
    # S = 0 at theta = pi, first two samples extrapolated to theta = 0
    ref = np.interp(grid, [0.0, 0.5, 1.0, 2.0, np.pi], [5.0, 4.0, 3.0, 1.0, 0.0])
    np.testing.assert_allclose(got, ref)
    held = gfs.algorithm.uniform_grid_samples(th, S, K, s_pi=None)
    assert held[-1] == 1.0
    cub = gfs.algorithm.uniform_grid_samples(th, S, K, kind="cubic")
    assert cub.shape == (K + 1,) and abs(cub[-1]) < 1e-14
    with pytest.raises(ValueError, match="kind must be 'linear' or 'cubic'"):
        gfs.algorithm.uniform_grid_samples(th, S, K, kind="quadratic")


def test_dft_is_eq_34():
    rng = np.random.default_rng(2)
    th = np.sort(rng.uniform(0.05, 3.0, 30))
    S = 1 + rng.uniform(size=30)
    M, K = 10, 16
    half = gfs.algorithm.uniform_grid_samples(th, S, K)
    full = np.r_[half, half[K - 1:0:-1]]
    l = np.arange(2 * K)
    ref = [np.sum(full * np.exp(2j * np.pi * k * l / (2 * K))).real / (2 * K)
           for k in range(M + 1)]
    np.testing.assert_allclose(gfs.algorithm.dft_coefficients(th, S, M, n_grid=K), ref,
                               atol=1e-14)
    with pytest.raises(ValueError, match="n_grid must be at least M"):
        gfs.algorithm.dft_coefficients(th, S, M, n_grid=8)


def test_lsi_without_constraints_is_the_least_squares_solution():
    """No constraint rows: the unconstrained solution, without calling NNLS
    (scipy 1.17's NNLS aborts the interpreter on a problem with no
    unknowns)."""
    from gfs_control.pipeline.coefficients import _lsi

    rng = np.random.default_rng(0)
    R = np.triu(rng.standard_normal((5, 5))) + 3 * np.eye(5)
    qb = rng.standard_normal(5)
    c = _lsi(R, qb, np.zeros((0, 5)), np.zeros(0))
    np.testing.assert_allclose(c, np.linalg.solve(R, qb), rtol=1e-12)
