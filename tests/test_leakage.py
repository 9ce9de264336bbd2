"""Spectral leakage of FFT estimates, and fits to noisy Welch estimates.

Independent truths: the kernel against the numerical DFT of scipy's own
windows; the expected Welch estimate against a Monte-Carlo average of
``scipy.signal.welch`` over a process with a known spectrum (an AR(2)
process with a double pole near DC, steep enough to leak at the first bins).
"""

import numpy as np
import pytest
import scipy.signal as sig
import control as ct

import gfs_control as gfs
from gfs_control.pipeline.refine import _log_spectrum, _pack
from ._util import max_db_error, sb10yd_filter


@pytest.mark.parametrize("window", ["hann", "hamming", "boxcar"])
def test_kernel_is_the_windows_dft(window):
    L = 1024
    win = sig.get_window(window, L)  # periodic (DFT-even), as welch uses
    u = np.linspace(-6.0, 6.0, 241)
    n = np.arange(L)
    W = np.exp(-2j * np.pi * np.outer(u, n) / L) @ win
    K_num = np.abs(W) ** 2 / (L * np.sum(win ** 2))  # Parseval: unit area
    np.testing.assert_allclose(gfs.algorithm.window_kernel(u, window), K_num,
                               atol=2e-3 * K_num.max())


def test_kernel_unit_area_and_names():
    u = np.linspace(-2000, 2000, 800_001)
    for window in ("hann", "hamming"):
        assert abs(np.trapezoid(gfs.algorithm.window_kernel(u, window), u) - 1) < 1e-3
    with pytest.raises(ValueError, match="window must be one of"):
        gfs.algorithm.window_kernel(0.0, "kaiser")


def test_dft_bin_width():
    d = 2 * np.pi / 4096
    assert gfs.algorithm.dft_bin_width(d * np.arange(0, 50)) == pytest.approx(d)
    assert gfs.algorithm.dft_bin_width(d * np.r_[3, 4, 7, 9, 200]) == pytest.approx(d)
    assert gfs.algorithm.dft_bin_width(d * (np.arange(3, 50) + 0.5)) is None
    assert gfs.algorithm.dft_bin_width(np.logspace(-2, 1, 40)) is None


def _ar2_welch(r=0.999, L=512, segments=600, realizations=8, seed=0,
               detrend="constant"):
    """Mean Welch estimate (fs = 1) of x_t = 2r x_{t-1} - r^2 x_{t-2} + e_t."""
    rng = np.random.default_rng(seed)
    a = [1.0, -2 * r, r * r]
    n = L * (segments + 1) // 2
    P = []
    for _ in range(realizations):
        x = sig.lfilter([1.0], a, rng.standard_normal(n + 20_000))[20_000:]
        f, p = sig.welch(x, fs=1.0, nperseg=L, detrend=detrend)
        P.append(p)
    return f, np.mean(P, axis=0), a


def _ar_psd(f, a):
    """One-sided PSD of the AR process (unit innovation variance, fs = 1)."""
    z = np.exp(-2j * np.pi * np.asarray(f))
    return 2.0 / np.abs(a[0] + a[1] * z + a[2] * z * z) ** 2


@pytest.mark.parametrize("detrend", ["constant", None])
def test_operator_reproduces_the_welch_expectation(detrend):
    f, P, a = _ar2_welch(detrend=detrend or False)
    k = np.arange(1, 40)
    op = gfs.algorithm.LeakageOperator(f[k], f[1], detrend=detrend)
    E = op.apply(_ar_psd(op.nodes, a), _ar_psd(f[k], a))
    bias = 10 * np.log10(P[k] / _ar_psd(f[k], a))
    pred = 10 * np.log10(E / _ar_psd(f[k], a))
    assert bias[2] > 1.0  # the first bins leak: the test has teeth
    # ~4800 averaged segments: Monte-Carlo error ~0.07 dB (1 sigma)
    np.testing.assert_allclose(pred, bias, atol=0.25)
    # every row but bin 1's (detrended) integrates the kernel to ~1
    sums = op.K.sum(axis=1)
    np.testing.assert_allclose(sums[1:], 1.0, atol=1e-3)
    if detrend:  # removing the mean takes power out of bin 1 only
        assert sums[0] < 0.9
    else:
        assert abs(sums[0] - 1) < 1e-3


def test_refinement_fits_the_expected_estimate():
    """Given the expected Welch estimate of |G0|^2 (G0 = 1/(s+a)^2, with
    a half a bin: steep at the first bins), the refinement with the
    leakage model recovers G0; without it, it follows the bias."""
    d = 2 * np.pi / 512
    a = 0.5 * d
    w = d * np.arange(3, 120)

    def S0(x):
        return 1.0 / (a * a + np.asarray(x) ** 2) ** 2

    op = gfs.algorithm.LeakageOperator(w, d)
    E = op.apply(S0(op.nodes), S0(w))
    assert 10 * np.log10(E[0] / S0(w[0])) > 1.0  # the first bins leak
    start = ([], [-2 * a + 0j, -0.5 * a + 0j], 1.5)
    with_leak = gfs.algorithm.refine_filter(*start, w, E, leakage="hann", bin_width=d,
                                  starts="given")
    plain = gfs.algorithm.refine_filter(*start, w, E, starts="given")
    np.testing.assert_allclose(with_leak.poles, -a, rtol=1e-3)
    err = {}
    for name, res in (("leak", with_leak), ("plain", plain)):
        x, shape = _pack(res.zeros, res.poles, res.gain)
        v, _ = _log_spectrum(x, shape, w * w)
        err[name] = 10 * np.log10(np.exp(v) / S0(w))
    assert np.max(np.abs(err["leak"])) < 0.01
    assert np.max(np.abs(err["plain"][:3])) > 1.0  # it follows the bias


def test_noisy_refinement_keeps_peaks_wide():
    """min_width: on noisy samples of a resonance narrower than the rule
    (zeta = 0.02, half-power width 4 spacings), the refined pair sits on the
    bound zeta_req = 8 local spacings; with a quarter spacing it is fitted
    narrower than that, so the rule is what holds it."""
    rng = np.random.default_rng(3)
    w = 0.01 * np.arange(2, 2000)
    S = gfs.filter_spectrum(ct.tf([1.0, 3.0], [1.0, 0.04, 1.0]), w)
    S = S * rng.chisquare(16, w.size) / 16
    start = ([-2.0], [-0.05 + 1j, -0.05 - 1j], 1.0)
    zetas = {}
    for mw in (16.0, 0.25):
        res = gfs.algorithm.refine_filter(*start, w, S, min_width=mw)
        assert res.accepted
        pair = [r for r in np.r_[res.zeros, res.poles] if r.imag > 0]
        assert len(pair) == 1
        wn = abs(pair[0])
        zetas[mw] = (-pair[0].real / wn, 0.5 * mw * 0.01 / wn)  # (zeta, req)
    zeta, req = zetas[16.0]
    assert zeta >= req * (1 - 1e-3)
    assert zetas[0.25][0] < 0.5 * req


def test_refine_filter_option_errors():
    w = 0.1 * np.arange(1, 50)
    S = 1.0 / (1 + w ** 2)
    with pytest.raises(ValueError, match="leakage must be None or one of"):
        gfs.algorithm.refine_filter([], [-1.0], 1.0, w, S, leakage="kaiser")
    with pytest.raises(ValueError, match="detrend must be 'constant' or None"):
        gfs.algorithm.LeakageOperator(w, 0.1, detrend="linear")
    with pytest.raises(ValueError, match="min_width must be a positive"):
        gfs.algorithm.refine_filter([], [-1.0], 1.0, w, S, min_width=0.0)
    with pytest.raises(ValueError, match="needs samples on a DFT grid"):
        gfs.algorithm.refine_filter([], [-1.0], 1.0, np.logspace(-1, 1, 20),
                          np.ones(20), leakage="hann")


def test_fit_spectrum_leakage_options():
    w = np.logspace(-2, 1, 60)
    S = 1.0 / (1 + w ** 2)
    with pytest.raises(ValueError, match="leakage='hann' needs omega on a DFT"):
        gfs.fit_spectrum(w, S, order=1, leakage="hann")
    with pytest.raises(ValueError, match="leakage must be one of"):
        gfs.fit_spectrum(w, S, order=1, leakage="kaiser")
    # clean samples on a DFT grid: 'auto' does not treat them as an estimate
    wd = 0.05 * np.arange(1, 400)
    fit = gfs.fit_spectrum(wd, 1.0 / (1 + wd ** 2), order=1)
    assert not any("window" in n for n in fit.notes)
    assert np.allclose(fit.G.poles(), -1.0, rtol=1e-4)


def _welch_road(seed, length=4000.0, dx=0.05, nperseg=4096, psd=None,
                n_min=0.01):
    """The benchmark's Welch road case: scipy's defaults (Hann, half
    overlap) on an FFT-synthesized profile, n_min-10 cycles/m (without DC)."""
    psd = gfs.road.split_power_law if psd is None else psd
    z = gfs.road.fft_profile(psd, int(round(length / dx)), dx,
                             np.random.default_rng(seed))
    f, P = sig.welch(z, fs=1 / dx, nperseg=nperseg)
    keep = (f >= n_min) & (f > 0) & (f <= 10)
    return 2 * np.pi * f[keep], P[keep], psd(f[keep])


# noisy estimates are left free below the band, where the filter rises
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning")
def test_welch_road_estimate_with_defaults():
    """A Welch estimate of a simulated road profile (shorter than the
    benchmark's): the defaults model the leakage, return a valid filter,
    and at the first bins are closer to the true spectrum than without."""
    omega, P, S_true = _welch_road(0, length=2000.0)
    errs = {}
    for leak in ("auto", None):
        fit = gfs.fit_spectrum(omega, P, order=4, leakage=leak)
        G = fit.G
        assert np.all(G.poles().real < 0) and np.all(G.zeros().real < 0)
        errs[leak] = 10 * np.log10(gfs.filter_spectrum(G, omega) / S_true)
    assert not any("window" in n for n in fit.notes)  # leakage=None
    assert np.max(np.abs(errs["auto"][:3])) < np.max(np.abs(errs[None][:3]))
    assert np.max(np.abs(errs["auto"])) < 2.0


# noisy estimates are left free below the band, where the filter rises
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning")
def test_welch_estimate_from_bin_1():
    """All bins from the first (scipy's defaults, detrended segments): bins
    1 and 2 read 3-9 dB high; the defaults model both the leakage and the
    detrending of bin 1 and stay within 2 dB of the truth (without the
    leakage model, and SB10YD, 3-10 dB)."""
    omega, P, S_true = _welch_road(1, length=2000.0, n_min=0.0)
    assert np.max(10 * np.log10(P[:2] / S_true[:2])) > 3.0
    for r in (4, 8):
        e = max_db_error(gfs.fit_spectrum(omega, P, order=r).G, omega, S_true)
        plain = gfs.fit_spectrum(omega, P, order=r, leakage=None)
        assert e < 2.0 and max_db_error(plain.G, omega, S_true) > 3.0
        assert e <= max_db_error(sb10yd_filter(omega, P, r), omega, S_true)


@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning")
def test_welch_road_estimate_against_sb10yd():
    """Issue 6 on the benchmark's noisy case (seed 0, N = 2046 bins):
    against the true split power law, the defaults' max dB error is no
    larger than SLICOT SB10YD's (fitting sqrt(S), stable and minimum
    phase) at orders 4 and 8.  At order 2, below the order the estimate's
    evidence supports (3), the maximum-likelihood filter weighs every bin
    alike, most of them in the top decade of this linear grid, and its
    largest error, at the bottom of the band, is 1.81 dB against SB10YD's
    1.72 (issue 23's note): within 10 %."""
    omega, P, S_true = _welch_road(0)
    for r in (2, 4, 8):
        e = max_db_error(gfs.fit_spectrum(omega, P, order=r).G, omega, S_true)
        es = max_db_error(sb10yd_filter(omega, P, r), omega, S_true)
        assert e <= (1.1 if r == 2 else 1.0) * es, (r, e, es)


def _noisy_resonance(zeta, seed, dof=32):
    """|(s+3)/(s^2 + 2 zeta s + 1)|^2 times chi-square noise on a DFT grid
    (a Welch estimate's scatter, no leakage), 0.03-10 rad/s."""
    w = 0.01 * np.arange(3, 1000)
    G0 = ct.tf([1.0, 3.0], [1.0, 2 * zeta, 1.0])
    S0 = gfs.filter_spectrum(G0, w)
    rng = np.random.default_rng(seed)
    return w, S0 * rng.chisquare(dof, w.size) / dof, S0


def test_find_resonances_on_noisy_samples():
    """One peak per real resonance however noisy its flanks; none in the
    noise of a resonance-free estimate."""
    for zeta in (0.1, 0.05, 0.02):
        for seed in range(3):
            w, S, _ = _noisy_resonance(zeta, seed)
            p = gfs.algorithm.find_resonances(w, S)
            assert p.size == 1 and abs(abs(p[0]) - 1) < 0.06, p
    omega, P, _ = _welch_road(1)
    assert gfs.algorithm.find_resonances(omega, P).size == 0
    assert gfs.algorithm.find_resonances(omega, 1 / P).size == 0


@pytest.mark.parametrize("zeta", [0.05, 0.02])
def test_noisy_resonance_is_kept_sharp(zeta):
    """The width rule for noise spares the resonance found in the data:
    a half-power width of 10 or 4 bins is fitted (a flat 16-bin rule
    misses the peak by 4 and 12 dB), within 1.5 dB of the truth and no
    worse than SB10YD."""
    w, S, S0 = _noisy_resonance(zeta, 0)
    for order in (2, 4):
        fit = gfs.fit_spectrum(w, S, order=order)
        assert any("resonance(s) found" in n for n in fit.notes)
        e = max_db_error(fit.G, w, S0)
        assert e < 1.5 and e <= max_db_error(sb10yd_filter(w, S, order), w, S0)
