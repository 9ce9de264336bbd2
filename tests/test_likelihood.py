"""The likelihood of an estimate: Whittle residuals, evidence, lines, band.

Truth is simulated: ``P_k = S(omega_k) chi2_nu / nu`` with independent bins
(the distribution Welch's estimate has bin by bin; Percival & Walden 1993,
eq. 292b), for filters G0 chosen here, so that the order, the spectrum and
the coverage of a band can be checked against what generated the data.
"""

import warnings

import numpy as np
import pytest
import scipy.signal as sig

import control as ct
import gfs_control as gfs
from gfs_control.pipeline.likelihood import (Whittle, bin_correlation, dof_from_noise,
                                    goodness_of_fit, spectral_lines,
                                    whittle_deviance)

W = np.geomspace(0.02, 10.0, 400)   # not a DFT grid: no window
G2 = ct.tf([4.0], [1.0, 0.8, 4.0])              # a resonance, order 2
G3 = ct.tf([0.8, 0.8], [1.0, 1.0, 4.16, 0.8])   # order 3: -0.2, -0.4 +- 1.96j


def _estimate(G, nu, seed, w=W):
    S = gfs.filter_spectrum(G, w)
    return S, S * np.random.default_rng(seed).chisquare(nu, w.size) / nu


def test_whittle_residuals_are_the_deviance_and_its_derivative():
    rng = np.random.default_rng(0)
    ls, v = rng.normal(size=50), rng.normal(size=50)
    nu = rng.uniform(2, 40, 50)
    loss = Whittle(ls, nu)
    r, drdv = loss(v)
    assert np.isclose(r @ r, whittle_deviance(ls, v, nu), rtol=1e-12)
    h = 1e-6
    fd = (loss(v + h)[0] - loss(v - h)[0]) / (2 * h)
    assert np.allclose(drdv, fd, rtol=1e-5, atol=1e-7)
    # at u = 1 exactly: the limit -sqrt(nu/2)
    r0, d0 = loss(ls)
    assert np.all(r0 == 0) and np.allclose(d0, -np.sqrt(nu / 2))


def test_bin_correlation_of_the_hann_window():
    # |rho_1|^2 = 4/9, |rho_2|^2 = 1/36 for Hann (w^2 = 3/8 - cos/2 + cos2/8)
    assert bin_correlation("hann") == pytest.approx(1 + 2 * (4 / 9 + 1 / 36),
                                                    rel=1e-9)
    assert bin_correlation(None) == 1.0


def test_dof_read_off_the_scatter_of_a_welch_estimate():
    rng = np.random.default_rng(3)
    L = 256
    for K in (4, 16, 64):
        x = rng.standard_normal((K + 1) * L // 2)
        f, P = sig.welch(x, nperseg=L)
        w = sig.get_window("hann", L)
        rho = np.dot(w[L // 2:], w[:L // 2]) / np.dot(w, w)
        nu = 2 * K / (1 + 2 * (1 - 1 / K) * rho ** 2)     # Welch (1967)
        est = dof_from_noise(gfs.algorithm.noise_level(f[1:-1], P[1:-1]), "hann")
        assert est == pytest.approx(nu, rel=0.3), (K, est, nu)


def test_goodness_of_fit_is_calibrated_under_the_truth():
    rng = np.random.default_rng(4)
    p = [goodness_of_fit(np.log(rng.chisquare(10, 400) / 10), np.zeros(400),
                         10) for _ in range(300)]
    assert 0.02 <= np.mean(np.array(p) < 0.05) <= 0.09


@pytest.mark.parametrize("G0,true_order", [(G2, 2), (G3, 3)])
def test_order_none_finds_the_true_order(G0, true_order):
    for seed in range(5):
        S, P = _estimate(G0, 20, seed)
        fit = gfs.fit_spectrum(W, P, dof=20)
        assert fit.order == true_order, (seed, fit.notes)
        assert fit.G_ss.nstates == true_order
        assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)
        assert np.max(np.abs(10 * np.log10(fit.spectrum(W) / S))) < 1.0
        assert fit.p_value > 0.01
        assert any("smallest BIC" in n for n in fit.notes)


def test_noise_band_covers_the_truth():
    cover = []
    for seed in range(8):
        S, P = _estimate(G3, 20, 100 + seed)
        fit = gfs.fit_spectrum(W, P, dof=20, order=3)
        lo, hi = fit.spectrum_band(level=0.95)
        assert np.all(lo < fit.spectrum()) and np.all(fit.spectrum() < hi)
        cover.append(np.mean((lo <= S) & (S <= hi)))
    assert 0.9 <= np.mean(cover) <= 1.0, cover


def test_spectrum_band_needs_an_estimate_and_a_level():
    fit = gfs.fit_spectrum(W, gfs.filter_spectrum(G2, W), order=2)
    with pytest.raises(ValueError, match="estimate"):
        fit.spectrum_band()
    S, P = _estimate(G2, 20, 0)
    est = gfs.fit_spectrum(W, P, dof=20, order=2)
    for level in (0.0, 1.0, True, "0.9"):
        with pytest.raises(ValueError, match="level"):
            est.spectrum_band(level=level)


def test_an_order_above_the_evidence_is_lowered_with_a_note():
    S, P = _estimate(G2, 10, 7)
    fit = gfs.fit_spectrum(W, P, dof=10, order=8)
    assert fit.order < 8
    assert any("order=8 lowered" in n for n in fit.notes)
    err = np.max(np.abs(10 * np.log10(fit.spectrum(W) / S)))
    assert err < 1.5


def test_a_spectral_line_is_named_and_left_out():
    rng = np.random.default_rng(0)
    fs, T = 52.0, 52 * 44
    x = sig.lfilter([1.0], [1, -0.9], rng.standard_normal(T + 500))[500:]
    x += 3.0 * np.sin(2 * np.pi * 3.0 * np.arange(T) / fs)
    f, P = sig.welch(x, fs=fs, nperseg=256)
    K = (T - 256) // 128 + 1
    nu = 2 * K / (1 + 2 * (1 - 1 / K) / 36)
    with pytest.warns(gfs.FitWarning, match=r"spectral line.*\(3\.0\d* cycles"):
        fit = gfs.fit_spectrum(f[1:], P[1:], cycles=True, dof=nu)
    assert fit.lines.size == 1
    assert fit.lines[0] / (2 * np.pi) == pytest.approx(3.0, abs=0.1)
    # off the line's bins the filter follows the estimate's continuum
    off = np.abs(f[1:] - 3.0) > 0.5
    err = 10 * np.log10(fit.spectrum(2 * np.pi * f[1:][off]) / P[1:][off])
    assert np.sqrt(np.mean(err ** 2)) < 1.5


def test_a_narrow_resonance_is_fitted_not_left_out():
    # zeta = 0.005 at 2 rad/s: a peak about a sample spacing wide
    G = ct.tf([4.0], [1.0, 0.02, 4.0])
    S, P = _estimate(G, 40, 1)
    fit = gfs.fit_spectrum(W, P, dof=40)
    assert fit.lines.size == 0 and fit.order == 2


def test_lines_found_against_their_neighbours():
    P = np.random.default_rng(2).chisquare(30, 300) / 30
    assert spectral_lines(np.log(P), 30) == []
    P[[50, 200]] *= [100.0, 1000.0]
    found = spectral_lines(np.log(P), 30)
    assert [int(b[2]) for b in found] == [200, 50]


def test_dof_estimated_from_the_scatter_is_said():
    S, P = _estimate(G2, 16, 2)
    fit = gfs.fit_spectrum(W, P)
    assert any("estimated from the scatter" in n for n in fit.notes)
    assert fit.dof is not None and fit.dof[0] == pytest.approx(16, rel=0.35)


def test_a_long_welch_estimate_is_an_estimate():
    # the brief's newcomer: a third-order process at fs = 50 Hz, a long
    # record (K ~ 195 averages at nperseg = 1024: 0.2 dB scatter, below
    # NOISY_DB = 0.3) passed to fit_spectrum without dof.  On its DFT grid
    # the scatter marks an estimate (NOISY_DFT_DB = 0.05 dB), nu is read off
    # it and the order is the process's; fitted as exact samples it was 13
    wn, z, wc = 2 * np.pi * 2.0, 0.1, 2 * np.pi * 5.0
    G0 = ct.tf([wn**2 * wc], np.polymul([1, 2 * z * wn, wn**2], [1, wc]))
    # circulant synthesis of a record with the one-sided spectrum
    # 2 |G0(j 2 pi f)|^2 per Hz (no aliasing of a sampled model)
    fs, n = 50.0, 100000
    M = 1 << int(np.ceil(np.log2(8 * n)))
    fk = np.minimum(np.arange(M), M - np.arange(M)) * fs / M
    amp = np.sqrt(2 * gfs.filter_spectrum(G0, 2 * np.pi * fk) * fs / M)
    amp[0] = 0.0
    rng = np.random.default_rng(0)
    Z = (rng.standard_normal(M) + 1j * rng.standard_normal(M)) / np.sqrt(2)
    f, P = sig.welch(np.fft.fft(amp * Z).real[:n], fs=fs, nperseg=1024)
    smp = gfs.algorithm.prepare_samples(2 * np.pi * f[1:], P[1:])
    assert smp.bin_width is not None and 0.05 < smp.noise_db < 0.3
    assert smp.noisy
    fit = gfs.fit_spectrum(f[1:], P[1:], cycles=True)
    assert fit.order == 3, fit.notes
    assert any("estimated from the scatter" in n for n in fit.notes)
    # a spectrum evaluated on such a grid is no estimate
    w = np.arange(20, 301) / 100
    clean = gfs.algorithm.prepare_samples(w, gfs.waves.jonswap(w, Hs=3.0, Tp=9.0))
    assert clean.bin_width is not None and not clean.noisy


def test_the_likelihood_fit_does_not_depend_on_units():
    S, P = _estimate(G3, 20, 5)
    a = gfs.fit_spectrum(W, P, dof=20)
    b = gfs.fit_spectrum(W * 1e3, P * 1e-6, dof=20)
    assert a.order == b.order
    assert np.allclose(a.spectrum(W) * 1e-6, b.spectrum(W * 1e3), rtol=1e-4)


@pytest.mark.parametrize("dof,match", [
    (0.0, "finite and positive"), (-2, "finite and positive"),
    (np.inf, "finite and positive"), (np.ones(3), "one per sample"),
    (True, "positive number"), ("ten", "positive number")])
def test_bad_dof_is_named(dof, match):
    S, P = _estimate(G2, 20, 0)
    with pytest.raises(ValueError, match=match) as err:
        gfs.fit_spectrum(W, P, dof=dof)
    assert "dof" in str(err.value)


def test_dof_per_sample_follows_the_samples_when_sorted():
    S, P = _estimate(G2, 20, 3)
    nu = np.full(W.size, 20.0)
    nu[-1] = 10.0
    order = np.random.default_rng(0).permutation(W.size)
    a = gfs.fit_spectrum(W, P, dof=nu, order=2)
    b = gfs.fit_spectrum(W[order], P[order], dof=nu[order], order=2)
    assert np.allclose(a.spectrum(W), b.spectrum(W), rtol=1e-9)
    assert b.dof[-1] == 10.0


def test_no_warning_escapes_a_likelihood_fit():
    S, P = _estimate(G3, 8, 9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")      # numpy's RuntimeWarnings too
        gfs.fit_spectrum(W, P, dof=8)


def test_an_estimate_no_filter_explains_gives_a_fit_warning():
    # the scatter of chi2_20 samples given as nu = 2000: at every order the
    # deviance is far beyond its distribution, and the fit says so
    S, P = _estimate(G2, 20, 0)
    with pytest.warns(gfs.FitWarning, match=r"goodness of fit .* p = .*"
                      r"no filter of this family explains") as rec:
        fit = gfs.fit_spectrum(W, P, dof=2000)
    assert len(rec) == 1 and fit.p_value < 1e-10
    assert any("goodness of fit p" in n for n in fit.notes)
