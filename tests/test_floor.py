"""The floor for spectra spanning more range than a rational fit follows
(issue 11: Pierson-Moskowitz and JONSWAP sampled from 0.2 rad/s, DNV-RP-C205
section 3.5.5, Hs = 4 m, Tp = 8 s)."""

import warnings

import numpy as np
import pytest

import gfs_control as gfs
from gfs_control.pipeline.samples import FLOOR_AUTO, FLOOR_SPAN_DB

W = np.arange(20, 301) / 100


def _pm(scale=1.0):
    return scale * gfs.waves.pierson_moskowitz(W, Hs=4.0, Tp=8.0)


def test_auto_floor_only_beyond_its_span():
    S = _pm()
    smp = gfs.algorithm.apply_floor(gfs.algorithm.prepare_samples(W, S), "auto")
    level = smp.floor_level * smp.s_scale
    assert np.isclose(level, FLOOR_AUTO * S.max(), rtol=1e-12)
    assert smp.n_floored == np.count_nonzero(S < level)
    # raised samples sit at the floor, the others are untouched
    np.testing.assert_allclose(smp.s * smp.s_scale, np.maximum(S, level),
                               rtol=1e-12)
    assert np.array_equal(smp.scored, S > level)
    # a spectrum within the span: nothing done
    w = np.logspace(-2, 2, 100)
    S2 = 1.0 / (1.0 + w**2) ** 2 + 1e-12     # 80 dB
    assert 10 * np.log10(S2.max() / S2.min()) < FLOOR_SPAN_DB
    assert gfs.algorithm.apply_floor(gfs.algorithm.prepare_samples(w, S2), "auto").n_floored == 0
    # a rational spectrum spanning more: no exponential cut, no floor
    w = np.logspace(-2, 2.5, 100)
    S3 = 1.0 / (1.0 + w**2) ** 3               # 150 dB
    assert 10 * np.log10(S3.max() / S3.min()) > FLOOR_SPAN_DB
    assert gfs.algorithm.apply_floor(gfs.algorithm.prepare_samples(w, S3), "auto").n_floored == 0


def test_user_floor_applies_to_any_span():
    w = np.logspace(-2, 2, 100)
    S = 1.0 / (1.0 + w**2)                    # 80 dB
    smp = gfs.algorithm.apply_floor(gfs.algorithm.prepare_samples(w, S), 1e-3)
    assert smp.n_floored == np.count_nonzero(S < 1e-3 * S.max())
    assert np.all(smp.s[smp.scored] > smp.floor_level)


@pytest.mark.parametrize("floor", ["yes", 0.0, 1.0, -1e-3, np.nan, [1e-3]])
def test_bad_floor_names_the_argument(floor):
    with pytest.raises(ValueError, match="floor"):
        gfs.fit_spectrum(W, _pm(), order=2, floor=floor)


@pytest.fixture(scope="module")
def pm_fit():
    return gfs.fit_spectrum(W, _pm(), order=8)


def test_pm_from_0p2_is_fitted_above_the_floor(pm_fit):
    fit, S = pm_fit, _pm()
    assert np.isclose(fit.floor, FLOOR_AUTO * S.max(), rtol=1e-12)
    above = S > fit.floor
    # the score and the note are measured above the floor, on the filter
    # returned, and agree with python-control's frequency response
    err = gfs.filter_spectrum(fit.G, W[above]) / S[above]
    max_db = np.max(np.abs(10 * np.log10(err)))
    assert np.isclose(fit.score.max_db, max_db, rtol=1e-6)
    assert max_db < 1.0
    assert any("raised to that floor" in n for n in fit.notes)
    assert f"{max_db:.3g} dB over the {above.sum()} samples" in fit.notes[-1]
    assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)
    # below the floor the spectrum lies under it: the filter is at most its
    # largest error above the floor there (a raised sample counts only where
    # the filter stands above it)
    below = gfs.filter_spectrum(fit.G, W[~above])
    assert np.all(below <= fit.floor * 10 ** (max_db / 10) * (1 + 1e-9))
    # (counted on both sides, the raised samples cost 0.48 dB above the floor)
    assert max_db < 0.25


def test_a_sample_at_the_floor_counts_only_above_it():
    # |1/(s + 1)|^2 with its top 4 samples raised to a floor: the scorer and
    # the refinement's loss count a raised sample only where the filter is
    # above it, so the refinement recovers the filter exactly; counted on
    # both sides the raise costs 2.6 dB
    w = np.logspace(-1, 1, 30)
    exact = 1 / (1 + w**2)
    level = exact[-5]
    S = np.maximum(exact, level)
    g = gfs.algorithm.Roots([], [-1.0], 1.0)
    assert gfs.algorithm.Scorer(w, S, floor=level)(g).max_db < 1e-12
    assert gfs.algorithm.Scorer(w, S)(g).max_db > 5.0
    up = gfs.algorithm.Roots([], [-1.0], np.sqrt(2.0))   # 3 dB above S
    assert np.isclose(gfs.algorithm.Scorer(w, S, floor=level)(up).max_db,
                      10 * np.log10(2.0), rtol=1e-12)
    res = gfs.algorithm.refine_filter([], [-1.3], 1.2, w, S, floor=level)
    np.testing.assert_allclose(res.poles, [-1.0], rtol=1e-9)
    assert np.isclose(res.gain, 1.0, rtol=1e-9) and res.after < 1e-9
    two_sided = gfs.algorithm.refine_filter([], [-1.3], 1.2, w, S)
    assert two_sided.after > 1.0


def test_floor_does_not_depend_on_units(pm_fit):
    fit = gfs.fit_spectrum(W * 1e3, _pm(1e-7) / 1e3, order=8)
    assert np.isclose(fit.floor, pm_fit.floor * 1e-10, rtol=1e-12)
    above = pm_fit.S > pm_fit.floor
    # the same fit, to the refinement's stopping tolerance (as test_trust)
    np.testing.assert_allclose(fit.error_db()[above],
                               pm_fit.error_db()[above], atol=1e-4)


def test_without_a_floor_the_riccati_factor_fails_loudly():
    with pytest.raises(gfs.NotPositiveRealError, match="floor=1e-6"):
        gfs.fit_spectrum(W, _pm(), order=2, floor=None)


def test_plot_shows_the_floor(pm_fit):
    ax_s, ax_e = pm_fit.plot()
    assert np.isclose(ax_s.get_ylim()[0], pm_fit.floor / 100)
    assert any(line.get_label() == "floor" for line in ax_s.get_lines())
    import matplotlib.pyplot as plt
    plt.close("all")
