"""Exact positive-real test and the Riccati spectral factor (30)-(32)."""

import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from ._util import assert_roots_close

THETA = np.linspace(0, np.pi, 200001)


def _random_summand(seed, n=6, shift=0.0):
    rng = np.random.default_rng(seed)
    b = gfs.takenaka_malmquist([0.8, -0.3, 0.6 + 0.5j, 0.6 - 0.5j, 0.1, 0.9j, -0.9j][:n])
    c = np.r_[1.0 + shift, 0.4 * rng.standard_normal(len(b))]
    return gfs.algorithm.spectral_summand(b, c)


@pytest.mark.parametrize("seed", range(8))
def test_minimum_agrees_with_dense_sampling(seed):
    H = _random_summand(seed, n=7, shift=seed * 0.2 - 0.5)
    m = gfs.algorithm.spectrum_minimum(H)
    S = gfs.algorithm.summand_spectrum(H, THETA)
    assert m.value <= S.min() + 1e-12           # never above the sampled min
    assert m.value >= S.min() - 1e-6 * np.abs(S).max()  # and it is attained
    np.testing.assert_allclose(gfs.algorithm.summand_spectrum(H, [m.theta])[0], m.value,
                               rtol=1e-12, atol=1e-15)
    assert gfs.algorithm.is_positive_real(H) == (S.min() > 0)
    if S.min() < 0:
        # each zero crossing found by the pencil is a sign change
        for t in m.crossings:
            np.testing.assert_allclose(gfs.algorithm.summand_spectrum(H, [t])[0], 0,
                                       atol=1e-8 * np.abs(S).max())


@pytest.mark.parametrize("p", [1, 2])
@pytest.mark.parametrize("seed", range(6))
def test_positive_real_through_the_expansion_agrees(seed, p):
    # is_positive_real(expansion=(basis, c)) samples the spectrum through
    # the basis expansion: the same verdict as from the state space, both
    # against a dense sampling of the spectrum, at levels on either side
    rng = np.random.default_rng(seed)
    b = gfs.takenaka_malmquist([0.8, -0.3, 0.6 + 0.5j, 0.6 - 0.5j, 0.1, 0.7])
    c = 0.4 * rng.standard_normal((len(b) + 1, p, p)) if p > 1 else \
        0.4 * rng.standard_normal(len(b) + 1)
    c[0] = c[0] + (1.0 + 0.3 * seed - 0.6) * (np.eye(p) if p > 1 else 1.0)
    H = gfs.algorithm.spectral_summand(b, c)
    S = gfs.algorithm.summand_spectrum(H, THETA[::10])
    smin = S.min() if p == 1 else np.linalg.eigvalsh(S)[:, 0].min()
    for floor in (smin - 0.05, smin + 0.05):
        want = bool(smin > floor)
        assert gfs.algorithm.is_positive_real(H, floor=floor) == want
        assert gfs.algorithm.is_positive_real(H, floor=floor,
                                              expansion=(b, c)) == want


def test_narrow_dip_between_samples_is_found():
    # S = 1 - 1.02 P/P(0.7), P the Poisson kernel of poles 0.9999 e^{+-0.7j}:
    # negative only in a sliver around theta = 0.7 that a grid misses.
    p = 0.9999 * np.exp(0.7j)
    basis = gfs.takenaka_malmquist([p, np.conj(p)])
    fine = np.linspace(0, np.pi, 400001)
    z = np.exp(1j * fine)
    P = (np.abs(1 - abs(p) ** 2) / np.abs(z - p) ** 2
         + np.abs(1 - abs(p) ** 2) / np.abs(z - np.conj(p)) ** 2)
    k = np.argmin(np.abs(fine - 0.7))
    S = 1 - 1.02 * P / P[k]
    H = gfs.algorithm.spectral_summand(basis, gfs.algorithm.lstsq_coefficients(basis, fine, S))
    grid = np.linspace(0, np.pi, 4096)
    assert gfs.algorithm.summand_spectrum(H, grid).min() > 0   # sampling says positive
    m = gfs.algorithm.spectrum_minimum(H)
    assert m.value < 0 and abs(m.theta - 0.7) < 1e-3
    dense = gfs.algorithm.summand_spectrum(H, fine).min()   # 400001 points
    assert m.value <= dense + 1e-12 and m.value == pytest.approx(dense, abs=1e-3)
    assert not gfs.algorithm.is_positive_real(H)
    assert m.crossings.size == 2 and np.all(np.abs(m.crossings - 0.7) < 1e-3)


def test_factor_reproduces_the_summand_spectrum():
    H = _random_summand(1, n=7, shift=3.0)
    assert gfs.algorithm.is_positive_real(H)
    Gd = gfs.algorithm.spectral_factor(H)
    th = np.linspace(0, np.pi, 500)
    np.testing.assert_allclose(gfs.filter_spectrum(Gd, th),
                               gfs.algorithm.summand_spectrum(H, th), rtol=1e-9)
    assert np.all(np.abs(Gd.poles()) < 1)
    assert np.all(np.abs(Gd.zeros()) < 1)  # minimum phase
    # G G~ = S as rational functions, also off the circle
    z = 0.7 * np.exp(1j * np.linspace(0, 3, 7))
    lhs = gfs.algorithm.ss_response(Gd, z) * gfs.algorithm.ss_response(Gd, 1 / z)
    rhs = gfs.algorithm.ss_response(H, z) + gfs.algorithm.ss_response(H, 1 / z)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-8)


def test_factor_of_a_known_filter():
    G0 = ct.ss(ct.tf([1, 0.4, 0.2], [1, -0.5, 0.3], dt=True))
    # summand of |G0|^2: the causal part of G0(z) G0(1/z)
    b = gfs.takenaka_malmquist(G0.poles())
    th = np.linspace(0, np.pi, 300)
    c = gfs.algorithm.lstsq_coefficients(b, th, gfs.filter_spectrum(G0, th))
    Gd = gfs.algorithm.spectral_factor(gfs.algorithm.spectral_summand(b, c))
    assert_roots_close(Gd.zeros(), G0.zeros(), atol=1e-9)
    assert abs(abs(Gd.D[0, 0]) - 1.0) < 1e-9


def test_not_positive_real_raises_with_location():
    H = gfs.algorithm.spectral_summand(gfs.fir(2), [1.0, 0.2, 0.5])  # 1 + .4cos + cos2
    S = gfs.algorithm.summand_spectrum(H, THETA)
    with pytest.raises(gfs.NotPositiveRealError, match="not strictly positive real") as e:
        gfs.algorithm.spectral_factor(H)
    assert isinstance(e.value, ValueError)
    assert e.value.min_value == pytest.approx(S.min(), abs=1e-9)
    assert e.value.theta == pytest.approx(THETA[np.argmin(S)], abs=1e-4)
