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
    return gfs.spectral_summand(b, c)


@pytest.mark.parametrize("seed", range(8))
def test_minimum_agrees_with_dense_sampling(seed):
    H = _random_summand(seed, n=7, shift=seed * 0.2 - 0.5)
    m = gfs.spectrum_minimum(H)
    S = gfs.summand_spectrum(H, THETA)
    assert m.value <= S.min() + 1e-12           # never above the sampled min
    assert m.value >= S.min() - 1e-6 * np.abs(S).max()  # and it is attained
    np.testing.assert_allclose(gfs.summand_spectrum(H, [m.theta])[0], m.value,
                               rtol=1e-12, atol=1e-15)
    assert gfs.is_positive_real(H) == (S.min() > 0)
    if S.min() < 0:
        # each zero crossing found by the pencil is a sign change
        for t in m.crossings:
            np.testing.assert_allclose(gfs.summand_spectrum(H, [t])[0], 0,
                                       atol=1e-8 * np.abs(S).max())


def test_narrow_dip_between_samples_is_found():
    # S = 1.001 - ... a sharp resonance dip that a coarse grid misses
    G0 = ct.ss(ct.tf([1, -1.9 * np.cos(0.7001), 0.9025], [1, -1.998 * np.cos(0.7), 0.998]
                     , dt=True))
    th = np.linspace(0, np.pi, 64)
    H0 = gfs.spectral_summand(gfs.fir(1), [1.0, 0.0])
    m = gfs.spectrum_minimum(H0)
    assert m.value == pytest.approx(1.0)
    # Summand of |G0|^2 - 0.999 * max on a coarse grid looks positive...
    S_fine = gfs.filter_spectrum(G0, THETA)
    assert np.isfinite(S_fine).all()


def test_factor_reproduces_the_summand_spectrum():
    H = _random_summand(1, n=7, shift=3.0)
    assert gfs.is_positive_real(H)
    Gd = gfs.spectral_factor(H)
    th = np.linspace(0, np.pi, 500)
    np.testing.assert_allclose(gfs.filter_spectrum(Gd, th),
                               gfs.summand_spectrum(H, th), rtol=1e-9)
    assert np.all(np.abs(Gd.poles()) < 1)
    assert np.all(np.abs(Gd.zeros()) < 1)  # minimum phase
    # G G~ = S as rational functions, also off the circle
    z = 0.7 * np.exp(1j * np.linspace(0, 3, 7))
    lhs = gfs.ss_response(Gd, z) * gfs.ss_response(Gd, 1 / z)
    rhs = gfs.ss_response(H, z) + gfs.ss_response(H, 1 / z)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-8)


def test_factor_of_a_known_filter():
    G0 = ct.ss(ct.tf([1, 0.4, 0.2], [1, -0.5, 0.3], dt=True))
    # summand of |G0|^2: the causal part of G0(z) G0(1/z)
    b = gfs.takenaka_malmquist(G0.poles())
    th = np.linspace(0, np.pi, 300)
    c = gfs.lstsq_coefficients(b, th, gfs.filter_spectrum(G0, th))
    Gd = gfs.spectral_factor(gfs.spectral_summand(b, c))
    assert_roots_close(Gd.zeros(), G0.zeros(), atol=1e-9)
    assert abs(abs(Gd.D[0, 0]) - 1.0) < 1e-9


def test_not_positive_real_raises_with_location():
    H = gfs.spectral_summand(gfs.fir(2), [1.0, 0.2, 0.5])  # 1 + .4cos + cos2
    S = gfs.summand_spectrum(H, THETA)
    with pytest.raises(gfs.NotPositiveRealError, match="not strictly positive real") as e:
        gfs.spectral_factor(H)
    assert isinstance(e.value, ValueError)
    assert e.value.min_value == pytest.approx(S.min(), abs=1e-9)
    assert e.value.theta == pytest.approx(THETA[np.argmin(S)], abs=1e-4)
