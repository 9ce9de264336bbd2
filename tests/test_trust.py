"""Issue 10: defaults that say what they did, on any scale.

One test per reproducer of the issue; the property tests of the same
families are in ``test_trust_properties.py``.
"""

import re
import threading
import warnings

import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from ._util import assert_roots_close, max_db_error

s = ct.tf("s")
W60 = np.logspace(-2, 2, 60)


def _no_warnings(fn, *args, **kwargs):
    """fn(*args, **kwargs), failing on any warning it lets escape."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    assert not caught, [str(w.message) for w in caught]
    return out


# 1. order=None meets tol_db on the returned filter ---------------------------

@pytest.mark.parametrize("G0, order", [
    (1 / (s + 1) ** 3, 3),                        # was order 1, 48.9 dB
    (1 / ((s + 1) * (s + 10)), 2),                # was 14 dB
    (100 / ((s + 1) * (s + 10) * (s + 30)), 3),   # was 6.3 dB
    (1 / (s**2 + 0.2 * s + 1), 2),                # was order 3, a pair at -240.6
    (1 / (s + 1), 1),
    ((s + 2) / (s + 1), 1),
])
def test_auto_order_meets_tol_on_the_returned_filter(G0, order):
    S = gfs.filter_spectrum(G0, W60)
    fit = _no_warnings(gfs.fit_spectrum, W60, S)
    assert fit.order == order == fit.G_ss.nstates
    err = max_db_error(fit.G, W60, S)   # python-control's own response
    assert err <= fit.score.max_db + 1e-9 and err < 0.05
    # the denominator to 1e-6: a triple pole moves by the cube root of its
    # coefficients' rounding, 1.9e-4 for an exact (5e-11 dB) filter
    np.testing.assert_allclose(np.poly(fit.G.poles()).real,
                               np.poly(ct.poles(G0)).real, rtol=1e-6)
    p0 = ct.poles(G0)
    gaps = np.abs(p0[:, None] - p0[None, :]) + np.eye(p0.size)
    if gaps.min() > 1e-3:                                # simple poles
        assert_roots_close(fit.G.poles(), p0, rtol=1e-4)
    # the note states the returned filter's own figure
    note = next(n for n in fit.notes if n.startswith(f"order {order}:"))
    assert "within tol_db=1.0 dB" in note
    stated = float(re.search(r"\(([-0-9.e+]+) dB\)", note).group(1))
    assert stated == pytest.approx(fit.score.max_db, rel=1e-2, abs=1e-12)


def test_auto_order_that_misses_tol_warns_with_the_measured_figure():
    # a 10 dB step between two samples: no filter of order <= (N - 1) / 2
    # = 3 follows it to 0.001 dB (order 3 comes to 0.01 dB)
    w = np.logspace(-1, 1, 8)
    S = np.r_[1.0, 1.0, 1.0, 1.0, 10.0, 10.0, 10.0, 10.0]
    with pytest.warns(gfs.FitWarning, match=r"no order up to 3 is within "
                      r"tol_db=0.001 dB; returned order \d, [0-9.e-]+ dB"):
        fit = gfs.fit_spectrum(w, S, tol_db=1e-3)
    assert fit.score.max_db > 1e-3
    assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)
    assert any("no order up to" in n for n in fit.notes)
    final = fit.notes[-1]
    assert f"max |error| {fit.score.max_db:.3g} dB" in final


def test_cancelling_pairs_are_removed():
    r = gfs.algorithm.Roots([-240.6, -1.0], [-240.6 * (1 + 1e-9), -2.0], 3.0)
    clean = r.without_cancelling_pairs()
    assert clean.order == 1 and clean.zeros.size == 1
    w = np.logspace(-2, 4, 50)
    np.testing.assert_allclose(gfs.algorithm.log_spectrum(clean, w),
                               gfs.algorithm.log_spectrum(r, w), atol=1e-8)


def test_constant_spectrum_is_a_static_filter():
    # was UnboundLocalError on a linear grid
    w = np.arange(1.0, 61.0)
    fit = _no_warnings(gfs.fit_spectrum, w, 3.0 * np.ones(60))
    assert fit.order == 0 and fit.G_ss.nstates == 0
    assert float(fit.G.dcgain()) == pytest.approx(np.sqrt(3.0), rel=1e-9)


# 2. the refinement is kept only if the returned filter improves --------------

def test_refinement_never_makes_a_good_fit_worse():
    # roots 4 decades apart: the refinement's box used to distort the start
    w = np.logspace(-3, 3, 200)
    G0 = (s + 0.1) * (s + 10) / ((s + 0.01) * (s + 100))
    S = gfs.filter_spectrum(G0, w)
    plain = gfs.fit_spectrum(w, S, refine=False)
    fit = _no_warnings(gfs.fit_spectrum, w, S)         # was 5.8 dB
    assert fit.score.max_db <= plain.score.max_db + 1e-12
    assert max_db_error(fit.G, w, S) < 0.1


def test_refine_filter_keeps_far_apart_real_roots():
    w = np.logspace(-3, 3, 200)
    z, p = np.array([-0.1, -10.0]), np.array([-0.01, -100.0])
    S = np.exp(gfs.algorithm.log_spectrum(gfs.algorithm.Roots(z, p, 1.0), w))
    res = gfs.algorithm.refine_filter(z, p, 1.0, w, S)
    assert res.before < 1e-10     # the start is scored as it is
    assert_roots_close(res.poles, p, rtol=1e-6)


# 3. more samples do not flatten a sharp resonance ----------------------------

@pytest.mark.parametrize("N", [1000, 4000])
def test_sharp_resonance_at_many_samples(N):
    w = np.logspace(-1, 1, N)
    G0 = 1 / (s**2 + 2e-3 * s + 1)
    S = gfs.filter_spectrum(G0, w)
    fit = gfs.fit_spectrum(w, S, order=2)                 # was 5.05 dB at 4000
    assert max_db_error(fit.G, w, S) < 0.01
    assert_roots_close(fit.G.poles(), ct.poles(G0), rtol=1e-5)


# 4. the sample at omega = 0 counts ------------------------------------------

def test_sample_at_zero_frequency():
    # 1/(s+1) is one of the first-order filters through these two samples
    fit = _no_warnings(gfs.fit_spectrum, [0.0, 1.0], [1.0, 0.5], order=1)
    np.testing.assert_allclose(fit.error_db(), 0.0, atol=1e-6)  # was -3.97
    w = np.r_[0.0, np.logspace(-2, 2, 40)]
    S = gfs.filter_spectrum(1 / (s + 1), w)
    fit = gfs.fit_spectrum(w, S, order=1)
    assert abs(fit.error_db()[0]) < 1e-6
    assert_roots_close(fit.G.poles(), [-1.0], rtol=1e-6)


# 5. results do not depend on the scale of S and omega ------------------------

@pytest.mark.parametrize("k", [-17, -12, 29, 100])
def test_road_at_any_scale_of_S(k):
    w, S = gfs.road.road_example()
    ref = gfs.fit_spectrum(w, S, order=4, extrapolation="flat")
    fit = _no_warnings(gfs.fit_spectrum, w, S * 10.0**k, order=4, extrapolation="flat")
    # the same fit, to the refinement's stopping tolerance
    np.testing.assert_allclose(fit.error_db(), ref.error_db(), atol=1e-4)
    assert_roots_close(fit.G_ss.poles(), ref.G_ss.poles(), rtol=1e-3)


@pytest.mark.parametrize("k", [-12, 12])
def test_road_at_any_scale_of_omega(k):
    w, S = gfs.road.road_example()
    ref = gfs.fit_spectrum(w, S, order=4, extrapolation="flat")
    fit = _no_warnings(gfs.fit_spectrum, w * 10.0**k, S, order=4, extrapolation="flat")
    np.testing.assert_allclose(fit.error_db(), ref.error_db(), atol=1e-4)
    assert_roots_close(fit.G_ss.poles(), ref.G_ss.poles() * 10.0**k, rtol=1e-3)


def test_omega_beyond_what_a_transfer_function_holds():
    # the refinement used to be corrupted by its exp(+-300) clip; now the fit
    # is the same, and a filter whose coefficients would overflow is refused
    w, S = gfs.road.road_example()
    with pytest.raises(ValueError, match="cannot be represented in double "
                       "precision.*express omega in other units"):
        gfs.fit_spectrum(w * 1e150, S, order=4)


@pytest.mark.parametrize("factor", [1e-3, 1e3])
def test_lam_far_from_the_band(factor):
    w, S = gfs.road.road_example()
    lam = factor * (w[0] if factor < 1 else w[-1])
    if factor < 1:
        fit = _no_warnings(gfs.fit_spectrum, w, S, order=4, lam=lam,
                           extrapolation="flat")
    else:   # the extension stops 6 decades below lam: none fits, so free
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            fit = gfs.fit_spectrum(w, S, order=4, lam=lam, extrapolation="flat")
        assert fit.extrapolation == "free"
        # a warning where more than half of a finite variance lies outside
        # the band; a biproper filter (no finite variance) says so instead
        said = [str(c.message) for c in caught
                if "the filter's extrapolation sets" in str(c.message)]
        if not np.isfinite(fit.variance()):
            assert not said and any("biproper" in n for n in fit.notes)
        else:
            outside = 1 - fit.variance((w[0], w[-1])) / fit.variance()
            assert len(said) == (1 if outside > 0.5 else 0)
            if said:
                assert f"sets {outside:.0%} of fit.variance" in said[0]
    assert fit.lam == lam and max_db_error(fit.G, w, S) < 1.0


def test_strictly_proper_spectrum_at_low_frequencies():
    # was "array must not contain infs or NaNs", with BadCoefficients warnings
    w = np.logspace(-7, -4, 60)
    a = 10**-5.5
    S = 1 / (1 + (w / a) ** 2) ** 3
    fit = _no_warnings(gfs.fit_spectrum, w, S, order=3)
    assert max_db_error(fit.G, w, S) < 1e-6
    assert_roots_close(fit.G.poles(), [-a] * 3, rtol=1e-4)


def test_spectrum_far_above_the_band_does_not_underflow():
    w = np.logspace(-2, 2, 60)
    G0 = 1 / (s + 1) ** 4
    fit = gfs.fit_spectrum(w, gfs.filter_spectrum(G0, w), order=4)
    far = np.array([1e9, 1e10, 1e12, 1e30])
    expect = 1.0 / (1.0 + far**2) ** 4       # |G0(j omega)|^2
    got = fit.spectrum(far)
    np.testing.assert_allclose(got, expect, rtol=1e-6)
    np.testing.assert_allclose(fit.error_db(far, expect), 0.0, atol=1e-6)
    # beyond double precision the error is still finite (computed in logs)
    assert np.isfinite(fit.error_db([1e80], [1e-300])[0])


# 6. no refusals on plain spectra ---------------------------------------------

def test_rising_power_law_is_fitted_under_the_default_positivity():
    w = W60
    fit = _no_warnings(gfs.fit_spectrum, w, w**4, order=2)  # was NotPositiveReal
    assert max_db_error(fit.G, w, w**4) < 0.01
    assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)
    assert any("fixed by" in n for n in fit.notes)


def test_positivity_error_states_a_true_minimum():
    w, S = gfs.road.road_example()
    with pytest.raises(gfs.NotPositiveRealError) as info:
        gfs.fit_spectrum(w, S, order=8, positivity="raise",
                         **{k: v for k, v in gfs.paper_recipe().items()})
    err = info.value
    text = str(err)
    if err.min_value > 0:
        assert "below the margin" in text
    else:
        assert f"reaches {err.min_value:.4g}" in text


# 8. clear errors --------------------------------------------------------------

@pytest.mark.parametrize("kwargs, match", [
    (dict(lam="abc"), r"lam must be a positive real number, got lam='abc'"),
    (dict(lam=1 + 1j), r"lam must be a positive real number, got lam=\(1\+1j\)"),
    (dict(lam=[1.0]), r"lam must be a positive real number, got lam=\[1.0\]"),
    (dict(lam=1e300), r"lam must lie within 6 decades of the band"),
    (dict(lam=True), r"lam must be a positive real number, got lam=True"),
    (dict(tol_db="1"), r"tol_db must be a real number, got tol_db='1'"),
    (dict(tol_db=None), r"tol_db must be a real number, got tol_db=None"),
    (dict(tol_db=-1.0), r"tol_db must be a positive number"),
    (dict(order=True), r"order must be an integer, got order=True"),
    (dict(order=0), r"order must be a positive integer, got order=0"),
    (dict(relocate="no"), r"relocate must be True or False, got relocate='no'"),
    (dict(n_grid=-5, method="dft", basis=gfs.fir(20)),
     r"n_grid must be an integer >= 2, got n_grid=-5"),
    (dict(n_grid=0, method="dft", basis=gfs.fir(20)),
     r"n_grid must be an integer >= 2, got n_grid=0"),
    (dict(n_grid=10, method="dft", basis=gfs.fir(20)),
     r"n_grid must be at least M \+ 1 = 21, got n_grid=10"),
    (dict(s_pi=np.nan, method="dft", basis=gfs.fir(20)),
     r"s_pi must be a finite number >= 0"),
    (dict(interpolation="spline"), r"interpolation must be one of"),
    (dict(detrend="linear"), r"detrend must be 'constant' or None"),
])
def test_option_errors_name_the_option(kwargs, match):
    S = gfs.filter_spectrum(1 / (s**2 + 0.5 * s + 1), W60)
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # no RuntimeWarning before the error
        with pytest.raises(ValueError, match=match):
            gfs.fit_spectrum(W60, S, **kwargs)


@pytest.mark.parametrize("omega, S, match", [
    ([0.0], [1.0], r"omega must contain a positive frequency, got omega=\[0.\]"),
    ([], [], r"omega must not be empty"),
    ([1.0, 2.0], [1.0], r"same length"),
])
def test_sample_errors_name_the_argument(omega, S, match):
    with pytest.raises(ValueError, match=match):
        gfs.fit_spectrum(omega, S)


def test_masked_samples_are_dropped():
    S = gfs.filter_spectrum(1 / (s**2 + 0.5 * s + 1), W60)
    mask = W60 > 50
    S_bad = np.where(mask, np.nan, S)   # masked values are never read
    fit = gfs.fit_spectrum(np.ma.masked_array(W60, mask=mask),
                           np.ma.masked_array(S_bad, mask=mask), order=2)
    ref = gfs.fit_spectrum(W60[~mask], S[~mask], order=2)
    assert fit.omega.size == np.count_nonzero(~mask)
    np.testing.assert_allclose(fit.error_db(), ref.error_db(), atol=1e-9)


# 10. shared state --------------------------------------------------------------

def test_concurrent_fits_leave_the_warning_filters_alone():
    before = list(warnings.filters)
    w, S = gfs.road.road_example()
    out = []
    threads = [threading.Thread(
        target=lambda: out.append(gfs.fit_spectrum(
            w, S, order=4, extrapolation="flat").score.max_db))
        for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(out) == 3 and len(set(out)) == 1
    assert warnings.filters == before
    state = np.geterr()
    gfs.fit_spectrum(w, S, order=2, extrapolation="flat")
    assert np.geterr() == state


# 11. warnings that escaped ---------------------------------------------------

def test_periodogram_with_its_zero_frequency_bin():
    from scipy.signal import lfilter, periodogram

    x = lfilter([1.0], [1.0, -0.9], np.random.default_rng(1).standard_normal(4096))
    f, P = periodogram(x)     # P[0] ~ 1e-30: the mean was removed
    # a raw periodogram is an estimate with nu = 2 (read off its scatter):
    # fitted by its likelihood, not at the geometric mean of its chi^2_2
    # samples (e^-0.577 = 0.56 of their level, where a dB fit sat), so the
    # variance over the band agrees with the integral of the samples
    fit = _no_warnings(gfs.fit_spectrum, 2 * np.pi * f, P, order=2)
    assert any("estimated from the scatter" in n for n in fit.notes)
    assert 1.0 < fit.dof[0] < 3.5
    keep = f > 0
    w = 2 * np.pi * f[keep]
    ratio = (np.trapezoid(fit.spectrum(w) * w, np.log(w))
             / np.trapezoid(P[keep] * w, np.log(w)))
    assert 0.8 < ratio < 1.2, ratio
    assert any("treated as zeros of the spectrum" in n for n in fit.notes)
    assert np.isnan(fit.error_db()[0]) or fit.S[0] < 1e-20
    assert np.nanmax(np.abs(fit.error_db()[1:])) < 40  # chi^2_2 scatter


def test_subnormal_sample():
    S = gfs.filter_spectrum(1 / (s**2 + 0.5 * s + 1), W60)
    S[30] = 1e-310
    fit = _no_warnings(gfs.fit_spectrum, W60, S)     # was 3031 dB, overflow
    keep = np.arange(60) != 30
    assert max_db_error(fit.G, W60[keep], S[keep]) < 1e-6
    assert fit.order == 2
