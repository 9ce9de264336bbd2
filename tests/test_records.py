"""Fits straight from a time series: Welch's dof, the estimate, fit_signal.

Independent truths: the closed form of Hann at 50 % overlap (Welch 1967;
Percival & Walden 1993, Sec. 6.17) and the research prototype's formula;
Monte-Carlo scatter of ``scipy.signal.welch`` on white noise (the density
is exactly 2 per Hz at fs = 1); two-channel records whose density matrix is
known exactly (``scipy.signal.lfilter`` of white noise with a common input;
circulant synthesis of a continuous 2 x 2 filter, no aliasing); and
``scipy.signal.coherence`` of the same record.
"""


import numpy as np
import pytest
import scipy.signal as sig
import control as ct

import gfs_control as gfs
import gfs_control.records as records

TWO_PI = 2 * np.pi


def _prototype_dof(nperseg, nseg):
    """/work/shared/research/estimates/cases.py ``welch_dof`` (Hann, 50 %)."""
    w = sig.get_window("hann", nperseg)
    D = nperseg // 2
    rho = [np.dot(w[j * D:], w[:nperseg - j * D]) / np.dot(w, w)
           for j in range(1, 3)]
    rho = np.r_[rho, np.zeros(max(0, nseg))]
    var = 1.0 + 2 * sum((1 - j / nseg) * rho[j - 1] ** 2 for j in range(1, nseg))
    return 2.0 * nseg / var


# ----------------------------------------------------------------- welch_dof

@pytest.mark.parametrize("K", [1, 2, 7, 100, 1561])
@pytest.mark.parametrize("L", [64, 256, 1024])
def test_dof_hann_half_overlap_is_the_closed_form(L, K):
    nu = gfs.algorithm.welch_dof("hann", L, L // 2, K)
    assert nu == pytest.approx(_prototype_dof(L, K), rel=1e-12)
    # rho_1 = 1/6 exactly for the periodic Hann window
    assert nu == pytest.approx(36 * K**2 / (19 * K - 1), rel=1e-12)


@pytest.mark.parametrize("K", [1, 5, 40])
def test_dof_boxcar_without_overlap_is_2K(K):
    assert gfs.algorithm.welch_dof("boxcar", 128, 0, K) == 2 * K
    # the same window given as an array
    assert gfs.algorithm.welch_dof(np.ones(128), 128, 0, K) == 2 * K


def test_dof_counts_every_overlapping_neighbour():
    # 75 % overlap: rho_1, rho_2, rho_3 > 0; more overlap, more dof (to a limit)
    nu50 = gfs.algorithm.welch_dof("hann", 256, 128, 50)
    nu75 = gfs.algorithm.welch_dof("hann", 256, 192, 99)
    w = sig.get_window("hann", 256)
    rho = [np.dot(w[:256 - 64 * j], w[64 * j:]) / np.dot(w, w) for j in (1, 2, 3)]
    expect = 2 * 99 / (1 + 2 * sum((1 - j / 99) * r**2
                                   for j, r in zip((1, 2, 3), rho)))
    assert nu75 == pytest.approx(expect, rel=1e-12)
    assert nu50 < nu75 < 2 * 99


@pytest.mark.parametrize("window, L, noverlap", [
    ("hann", 64, 32), ("hann", 64, 48), ("hamming", 64, 32),
    ("boxcar", 64, 0), ("boxcar", 64, 32), (("tukey", 0.5), 64, 16)])
def test_dof_matches_the_scatter_of_welch_on_white_noise(window, L, noverlap):
    """var(P / S) = 2 / nu at every interior bin; nu / 2 at Nyquist."""
    rng = np.random.default_rng(7)
    R, T = 2000, 640
    x = rng.standard_normal((R, T))
    f, P = sig.welch(x, nperseg=L, noverlap=noverlap, window=window, axis=-1)
    K = (T - noverlap) // (L - noverlap)
    nu = gfs.algorithm.welch_dof(window, L, noverlap, K)
    u = P / 2.0                             # S = 2 per Hz, unit variance
    assert abs(np.mean(u[:, 1:-1]) - 1) < 0.01
    assert np.var(u[:, 1:-1]) * nu / 2 == pytest.approx(1.0, rel=0.1)
    # Nyquist (L even): chi2 with 1 dof per segment, half the dof; scipy
    # gives this bin two-sided, S/2 = 1
    nu_bins = gfs.algorithm.welch_bin_dof(f, 1.0, nu)
    assert nu_bins[-1] == nu / 2 and nu_bins[0] == nu / 2
    u_nyq = P[:, -1] / 1.0
    assert abs(np.mean(u_nyq) - 1) < 0.03
    assert np.var(u_nyq) * nu_bins[-1] / 2 == pytest.approx(1.0, rel=0.15)


def test_welch_bin_dof_odd_segment_has_no_nyquist_bin():
    f = np.fft.rfftfreq(9, 1 / 3.0)          # fs = 3, last bin below 1.5
    nu = gfs.algorithm.welch_bin_dof(f[1:], 3.0, 10.0)
    np.testing.assert_array_equal(nu, 10.0)


# --------------------------------------------------------------- WelchEstimate

def test_estimate_is_scipy_welch_without_dc():
    rng = np.random.default_rng(3)
    x = sig.lfilter([1.0], [1.0, -0.7], rng.standard_normal(5000)) + 3.0
    est = gfs.welch_estimate(x, 20.0, nperseg=200, noverlap=50)
    f, P = sig.welch(x, 20.0, nperseg=200, noverlap=50)
    np.testing.assert_array_equal(est.frequency, f[1:])
    np.testing.assert_allclose(est.values[:-1], P[1:-1], rtol=1e-12)
    # scipy's Nyquist bin is two-sided; the estimate's one-sided like the rest
    assert est.values[-1] == pytest.approx(2 * P[-1], rel=1e-12)
    # segments as scipy counts them (the times of its spectrogram)
    assert est.n_segments == sig.spectrogram(x, nperseg=200, noverlap=50)[1].size
    assert est.dof.shape == est.frequency.shape
    assert est.dof[-1] == est.dof[0] / 2      # Nyquist (nperseg even)
    assert est.variance == pytest.approx(np.var(x))
    assert (est.nperseg, est.noverlap, est.fs, est.window) == (200, 50, 20.0, "hann")
    assert "200" in repr(est)


def test_estimate_defaults_follow_scipy():
    x = np.random.default_rng(0).standard_normal(1000)
    est = gfs.welch_estimate(x)
    assert (est.nperseg, est.noverlap, est.detrend) == (256, 128, "constant")
    assert gfs.welch_estimate(x[:100]).nperseg == 100
    assert gfs.welch_estimate(x, window=np.hanning(50)).nperseg == 50
    assert gfs.welch_estimate(x, detrend=False).detrend is None


def test_band_covers_white_noise_at_the_nominal_rate():
    rng = np.random.default_rng(11)
    inside = []
    for _ in range(40):
        est = gfs.welch_estimate(rng.standard_normal(4096), nperseg=128)
        lo, hi = est.band(0.95)
        assert np.all(lo < est.values) and np.all(est.values < hi)
        inside.append((lo < 2.0) & (2.0 < hi))    # the truth: S = 2
    rate = np.mean(inside)
    assert 0.9 < rate < 0.99, rate
    # the Nyquist bin too (one-sided, nu/2): the truth inside as often
    assert 0.85 < np.mean(np.array(inside)[:, -1]) <= 1.0
    lo90, hi90 = est.band(0.9)
    assert np.all(lo < lo90) and np.all(hi90 < hi)


def _two_channel_lfilter(T, seed, fs):
    """x1 = h1 * e1, x2 = h2 * e1 + e2 / 2 (h2 delays by 2 samples), and
    the exact one-sided density matrix per Hz at f: Phi_ij = 2/fs H_i H_j^*."""
    rng = np.random.default_rng(seed)
    e1, e2 = rng.standard_normal((2, T))
    b1, a1, b2, a2 = [1.0], [1.0, -0.5], [0.0, 0.0, 0.7], [1.0, -0.3]
    x = np.array([sig.lfilter(b1, a1, e1), sig.lfilter(b2, a2, e1) + 0.5 * e2])
    # the 2 x 2 filter from (e1, e2) to x in discrete time; lfilter's (b, a)
    # are in powers of 1/z, python-control's in powers of z: pad both
    def z(b, a):
        n = max(len(b), len(a))
        return [list(np.r_[c, np.zeros(n - len(c))]) for c in (b, a)]
    (n1, d1), (n2, d2) = z(b1, a1), z(b2, a2)
    Gd = ct.tf([[n1, [0.0]], [n2, [0.5]]], [[d1, [1.0]], [d2, [1.0]]], True)

    def Phi(f):
        # matrix_filter_spectrum takes the angle (rad per sample) in discrete time
        return 2 / fs * gfs.algorithm.matrix_filter_spectrum(ct.ss(Gd), TWO_PI * f / fs)
    return x, Phi


def test_two_channel_estimate_is_the_density_matrix_not_its_transpose():
    fs = 4.0
    x, Phi = _two_channel_lfilter(2**17, 5, fs)
    est = gfs.welch_estimate(x, fs, nperseg=256)
    P, S = est.values, Phi(est.frequency)
    assert P.shape == (128, 2, 2) and est.variance.shape == (2, 2)
    np.testing.assert_allclose(est.variance, np.cov(x, bias=True))
    np.testing.assert_array_equal(P, np.conj(np.swapaxes(P, 1, 2)))  # Hermitian
    # bin 1 left out: constant detrending removes part of it (Hann leaks
    # DC into bin 1; -0.8 dB on white noise), which fit_spectrum models
    # with leakage= and detrend=
    P, S, nd = P[1:], S[1:], est.dof[1:] / 2   # n_d: independent segments
    # autos: P/S ~ chi2_nu / nu, sd sqrt(2/nu)
    for i in range(2):
        z = (P[:, i, i].real / S[:, i, i].real - 1) * np.sqrt(nd)
        assert np.max(np.abs(z)) < 4.5 and 0.6 < np.mean(z**2) < 1.5
    # the cross-spectrum's phase, sd sqrt((1 - C) / (2 C n_d)) (Bendat &
    # Piersol, Random Data, 4th ed., Table 9.6); its sign is the convention
    C = gfs.algorithm.coherence_of(S)[:, 1, 0]
    dphi = np.angle(P[:, 1, 0] * np.conj(S[:, 1, 0]))
    z = dphi / np.sqrt((1 - C) / (2 * C * nd))
    assert np.max(np.abs(z)) < 4.5 and 0.6 < np.mean(z**2) < 1.5
    assert np.ptp(np.angle(S[:, 1, 0])) > 1.0  # a phase worth checking
    # the magnitude, relative sd 1 / (|gamma| sqrt(n_d)) (same table)
    zm = (np.abs(P[:, 1, 0]) / np.abs(S[:, 1, 0]) - 1) * np.sqrt(C * nd)
    assert np.max(np.abs(zm)) < 4.5
    # scipy's csd(x1, x2) is Phi_21: csd conjugates its first argument
    np.testing.assert_allclose(sig.csd(x[0], x[1], fs, nperseg=256)[1][1:-1],
                               est.values[:-1, 1, 0], rtol=1e-12)


# ----------------------------------------------------------------- fit_signal

def _synth_matrix(G, fs, n, rng):
    """n samples of a stationary Gaussian p-channel process with the one-
    sided density per Hz 2 G(j 2 pi f) G(j 2 pi f)^H (G driven by unit
    white noise, two-sided per rad/s), by circulant synthesis on M >= 8 n
    points (signed frequencies keep the phase of the cross-spectra)."""
    M = 1 << int(np.ceil(np.log2(8 * n)))
    k = np.arange(M)
    f = np.where(k < M // 2, k, k - M) * fs / M
    A = gfs.algorithm.ss_response(G, 2j * np.pi * f, squeeze=False) * np.sqrt(2 * fs / M)
    A[[0, M // 2]] = 0.0
    p = A.shape[2]
    Z = (rng.standard_normal((M, p)) + 1j * rng.standard_normal((M, p))) / np.sqrt(2)
    u = np.einsum("kij,kj->ik", A, Z)
    return (np.fft.ifft(u, axis=1) * M).real[:, :n]


def test_fit_signal_two_channels_matches_the_records_coherence():
    G0 = ct.ss(ct.tf([[[1], [0]], [[2], [1]]], [[[1, 1], [1]], [[1, 3], [1, 2]]]))
    fs, L = 10.0, 256
    x = _synth_matrix(G0, fs, 20000, np.random.default_rng(1))
    fit = gfs.fit_signal(x, fs, nperseg=L, order=8)
    assert isinstance(fit, gfs.MatrixSpectrumFit) and fit.G_ss.ninputs == 2
    est = fit.estimate
    assert fit.record_variance is est.variance
    assert fit.notes[-1].startswith("estimate: scipy.signal.csd")
    np.testing.assert_allclose(fit.omega, TWO_PI * est.frequency)
    f, C = sig.coherence(x[0], x[1], fs, nperseg=L)
    C = C[1:]
    Cf = fit.coherence(TWO_PI * est.frequency)[:, 0, 1]
    # large-sample sd of the estimated magnitude-squared coherence,
    # sqrt(2 / n_d) |gamma| (1 - gamma^2) (Bendat & Piersol, Random Data,
    # Table 9.6; the delta method on Fisher's z, var atanh|gamma_hat| =
    # 1/(2 n_d)), with n_d = nu/2 for the overlap (checked by Monte Carlo:
    # within 2 % at C = 0.3, 0.6, 0.8, Hann 50 %, 155 segments)
    nd = est.dof / 2
    z = (Cf - C) / (np.sqrt(2 / nd) * np.sqrt(Cf) * (1 - Cf))
    assert np.mean(np.abs(z) < 2) > 0.85 and np.max(np.abs(z)) < 4
    # and the fitted cross-spectrum has the estimate's phase (not its conjugate)
    dphi = np.angle(fit.spectrum()[:, 1, 0] * np.conj(est.values[:, 1, 0]))
    zp = dphi / np.sqrt((1 - Cf) / (2 * Cf * nd))
    assert np.mean(np.abs(zp) < 2) > 0.85 and np.max(np.abs(zp)) < 4
    rv = np.diag(fit.variance()) / np.diag(fit.record_variance)
    assert np.all(np.abs(rv - 1) < 0.15), rv


def test_fit_signal_passes_the_estimate_to_fit_spectrum(monkeypatch):
    """What fit_signal hands to fit_spectrum (no fit is run)."""
    calls = []

    def fake(omega, S, **kwargs):
        calls.append((omega, S, kwargs))
        return gfs.SpectrumFit(notes=[])

    monkeypatch.setattr(records, "fit_spectrum", fake)
    x = np.random.default_rng(0).standard_normal(3000)
    fit = gfs.fit_signal(x, 5.0, nperseg=300, order=2)
    omega, S, kw = calls[-1]
    est = fit.estimate
    assert omega is est.frequency and S is est.values
    assert kw["cycles"] is True and kw["onesided"] is True
    assert kw["dof"] is est.dof and kw["order"] == 2
    assert (kw["leakage"], kw["detrend"]) == ("hann", "constant")
    assert fit.record_variance == pytest.approx(np.var(x))
    note = fit.notes[-1]
    assert "scipy.signal.welch" in note and "nperseg=300" in note
    assert f"ν = {est.dof[0]:.1f}" in note and "19 segments" in note
    # windows without a leakage model, and other detrending
    gfs.fit_signal(x, nperseg=300, window=("tukey", 0.5))
    assert calls[-1][2]["leakage"] is None
    gfs.fit_signal(x, nperseg=300, window="hamming", detrend=None)
    assert (calls[-1][2]["leakage"], calls[-1][2]["detrend"]) == ("hamming", None)
    gfs.fit_signal(x, nperseg=300, detrend="linear")
    assert calls[-1][2]["leakage"] is None
    gfs.fit_signal(x, nperseg=300, leakage=None)          # the user's choice
    assert calls[-1][2]["leakage"] is None
    # p x p: no dof, leakage or detrend
    gfs.fit_signal(np.vstack([x, x[::-1]]), nperseg=300)
    assert not {"dof", "leakage", "detrend"} & set(calls[-1][2])
    assert calls[-1][1].shape == (150, 2, 2)


def _newcomer_record(fs, n, seed):
    """/work/shared/research/estimates/cases.py ``newcomer()``: a 2 Hz
    resonance (zeta 0.1) times a 5 Hz first-order low-pass, one-sided per
    Hz 2 |G(j 2 pi f)|^2, simulated by its ``synth`` (circulant, exact)."""
    wn, zeta = TWO_PI * 2.0, 0.1
    num = [wn**2]
    den = np.polymul([1, 2 * zeta * wn, wn**2], [1 / (TWO_PI * 5), 1])

    def S(f):
        s = 1j * TWO_PI * np.asarray(f, float)
        return 2 * np.abs(np.polyval(num, s) / np.polyval(den, s)) ** 2

    rng = np.random.default_rng(seed)
    M = 1 << int(np.ceil(np.log2(8 * n)))
    k = np.arange(M)
    s1 = S(np.minimum(k, M - k) * fs / M)
    s1[0] = 0.0
    Z = (rng.standard_normal(M) + 1j * rng.standard_normal(M)) / np.sqrt(2)
    return np.fft.fft(np.sqrt(s1 * fs / M) * Z).real[:n]


@pytest.mark.parametrize("L", [1024, 4096])
@pytest.mark.parametrize("seed", range(5))
def test_newcomer_record_gives_order_3_and_its_variance(L, seed):
    """Issue 23's newcomer: order 3 on every seed, the variance within 5 %
    of the record's."""
    x = _newcomer_record(50.0, 100_000, seed=seed)
    fit = gfs.fit_signal(x, 50.0, nperseg=L)
    assert fit.order == 3, fit.notes
    assert fit.variance() == pytest.approx(fit.record_variance, rel=0.05)


# ------------------------------------------------------------------- errors

@pytest.mark.parametrize("x, match", [
    (np.r_[1.0, np.nan, 2.0, 3.0], "x must be finite"),
    (np.where(np.arange(20).reshape(2, 10) == 13, np.inf, 1.0), "x must be finite"),
    (np.ones(10) + 1j, "x must be real"),
    (np.ones((2, 3, 50)), "x must have shape"),
    (np.ones((50, 2)), r"x must have shape \(T,\) or \(p, T\)"),
    ([1.0], "x must hold at least 2"),
    (["a", "b"], "x must be an array of numbers"),
])
def test_bad_records(x, match):
    with pytest.raises(ValueError, match=match):
        gfs.welch_estimate(x)
    with pytest.raises(ValueError, match=match):
        gfs.fit_signal(x)


@pytest.mark.parametrize("fs", [0.0, -1.0, np.nan, np.inf, "10 Hz", None, True])
def test_bad_fs(fs):
    with pytest.raises(ValueError, match=r"fs must be a positive number, got fs="):
        gfs.welch_estimate(np.ones(100), fs)


@pytest.mark.parametrize("kwargs, match", [
    (dict(nperseg=101),
     r"nperseg must be at most the length of x \(100\), got nperseg=101"),
    (dict(nperseg=1), "nperseg must be at least 2"),
    (dict(nperseg=2.5), "nperseg must be an integer, got nperseg=2.5"),
    (dict(nperseg=20, noverlap=20), "noverlap must satisfy 0 <= noverlap < nperseg=20"),
    (dict(nperseg=20, noverlap=-1), "noverlap=-1"),
    (dict(nperseg=20, window=np.ones(19)), "window must be a window name or"),
    (dict(window="no-such-window"), "window: .*got window='no-such-window'"),
    (dict(detrend="quadratic"),
     "detrend must be 'constant', 'linear' or None, got detrend="),
])
def test_bad_estimate_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gfs.welch_estimate(np.random.default_rng(0).standard_normal(100), **kwargs)


@pytest.mark.parametrize("name", ["cycles", "onesided", "dof"])
def test_fit_signal_sets_cycles_onesided_and_dof_itself(name):
    with pytest.raises(ValueError, match=f"{name} is set by fit_signal, got {name}="):
        gfs.fit_signal(np.ones(100), **{name: True})


def test_bad_dof_and_level():
    with pytest.raises(ValueError, match="n_segments must be a positive integer, got n_segments=0"):
        gfs.algorithm.welch_dof("hann", 64, 32, 0)
    with pytest.raises(ValueError, match="noverlap must satisfy"):
        gfs.algorithm.welch_dof("hann", 64, 64, 3)
    est = gfs.welch_estimate(np.random.default_rng(0).standard_normal(300))
    with pytest.raises(ValueError, match="level must lie in"):
        est.band(95)
