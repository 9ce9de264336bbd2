"""Property-based tests (hypothesis): recovery, validation, guarantees."""

import numpy as np
import pytest
import control as ct
from hypothesis import assume, given, settings, strategies as st, HealthCheck

import gfs_control as gfs
from ._util import assert_roots_close

# road spectra fitted with the defaults: the free fit is kept where holding
# the level below the band costs in-band error, and says how much of its
# variance lies below the band (tests/test_band.py checks those warnings)
pytestmark = pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning",
)


OMEGA = np.logspace(-2, 2, 120)
# derandomize: CI runs the same examples every time (no flaky failures), and
# a failure found locally with a random seed is added as an explicit case
SETTINGS = dict(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])


@st.composite
def filters(draw, max_order=5, max_relative_degree=2, decades=1.0,
            gain_decades=1.0):
    """Stable minimum-phase G0 of order 1-`max_order` and relative degree
    0-`max_relative_degree`, roots over 2 `decades` (two by default)."""
    n = draw(st.integers(1, max_order))
    rd = draw(st.integers(0, min(n, max_relative_degree)))

    def roots(k):
        out = []
        while len(out) < k:
            wn = 10 ** draw(st.floats(-decades, decades))
            if k - len(out) >= 2 and draw(st.booleans()):
                z = draw(st.floats(0.05, 0.9))
                q = complex(-z * wn, wn * np.sqrt(1 - z * z))
                out += [q, q.conjugate()]
            else:
                out.append(-wn)
        return out

    z, p = roots(n - rd), roots(n)
    # no pole-zero cancellation: G0 is minimal, of order n
    assume(all(abs(a - b) > 1e-2 * abs(b) for a in z for b in p))
    return ct.zpk(z, p, 10 ** draw(st.floats(-gain_decades, gain_decades)))


def _valid(G):
    return np.all(G.poles().real < 0) and np.all(G.zeros().real < 0)


@settings(max_examples=25, **SETTINGS)
@given(G0=filters())
def test_random_filters_recovered_with_a_representing_basis(G0):
    lam = 1.0
    S = gfs.filter_spectrum(G0, OMEGA)
    basis = gfs.takenaka_malmquist(gfs.algorithm.poles_to_discrete(ct.poles(G0), lam))
    fit = gfs.fit_spectrum(OMEGA, S, order=len(ct.poles(G0)), lam=lam, basis=basis)
    assert _valid(fit.G)
    assert np.abs(fit.error_db()).max() < 1e-3
    assert_roots_close(fit.G.poles(), ct.poles(G0), rtol=1e-3)


@settings(max_examples=25, **SETTINGS)
@given(G0=filters())
def test_random_filters_with_defaults_are_valid_and_close(G0):
    S = gfs.filter_spectrum(G0, OMEGA)
    fit = gfs.fit_spectrum(OMEGA, S, order=len(ct.poles(G0)))
    assert _valid(fit.G)
    assert gfs.algorithm.is_positive_real(fit.H_reduced)
    # without knowledge of G0 the local refinement can stop short (repeated
    # poles are the hard case): close, not exact; see the seeded study below
    assert np.abs(fit.error_db()).max() < 6.0


@pytest.mark.parametrize("num, den", [
    # cases hypothesis found: a broad resonance, a notch, a notch and a peak
    ([1, 1], [1, 10.5, 6, 10]),
    ([1, 10.25, 3.5, 10], [1, 2, 2, 1]),
    ([2.001, 5.742, 0.329, 0.097], [1, 2.904, 5.592, 2.933, 0.85, 0.222]),
])
def test_found_cases_are_recovered_with_defaults(num, den):
    G0 = ct.tf(num, den)
    fit = gfs.fit_spectrum(OMEGA, gfs.filter_spectrum(G0, OMEGA),
                           order=len(den) - 1)
    assert _valid(fit.G)
    assert np.abs(fit.error_db()).max() < 1e-3


def test_defaults_recover_most_random_filters_exactly():
    # 40 seeded draws; the defaults (no knowledge of G0) recover nearly all
    rng = np.random.default_rng(1)
    errs = []
    for _ in range(40):
        n = int(rng.integers(1, 6))
        rd = int(rng.integers(0, min(n, 2) + 1))
        wn = lambda k: 10 ** rng.uniform(-1, 1, k)
        G0 = ct.zpk(-wn(n - rd), -wn(n), 1.0)
        fit = gfs.fit_spectrum(OMEGA, gfs.filter_spectrum(G0, OMEGA), order=n)
        assert _valid(fit.G)
        errs.append(np.abs(fit.error_db()).max())
    assert np.mean(np.array(errs) < 0.01) >= 0.9, errs


@st.composite
def malformed(draw):
    w = np.logspace(-1, 1, 30)
    S = 1 + 1 / (1 + w**2)
    kw = {}
    kind = draw(st.sampled_from(["nan_w", "nan_S", "inf_S", "neg_w", "dup_w",
                                 "length", "2d", "empty", "lam", "order",
                                 "zero_S", "order_big"]))
    i = draw(st.integers(0, 29))
    if kind == "nan_w":
        w = w.copy(); w[i] = np.nan
    elif kind == "nan_S":
        S = S.copy(); S[i] = np.nan
    elif kind == "inf_S":
        S = S.copy(); S[i] = -np.inf
    elif kind == "neg_w":
        w = w.copy(); w[i] = -draw(st.floats(1e-6, 1e6))
    elif kind == "dup_w":
        w = w.copy(); w[(i + 1) % 30] = w[i]
    elif kind == "length":
        S = S[: draw(st.integers(0, 29))]
    elif kind == "2d":
        w = np.tile(w, (2, 1))
    elif kind == "empty":
        w, S = w[:0], S[:0]
    elif kind == "lam":
        kw["lam"] = draw(st.sampled_from([0.0, -1.0, np.nan, np.inf]))
    elif kind == "order":
        kw["order"] = draw(st.integers(-5, 0))
    elif kind == "zero_S":
        S = np.zeros_like(S)
    elif kind == "order_big":
        kw["basis"] = gfs.fir(5)
        kw["order"] = draw(st.integers(6, 50))
    return w, S, kw


@settings(max_examples=60, **SETTINGS)
@given(case=malformed())
def test_malformed_inputs_raise_value_error_only(case):
    w, S, kw = case
    with pytest.raises(ValueError):
        gfs.fit_spectrum(w, S, **kw)


# a low order may miss the band's variance, and say so (tests/test_numbers.py)
@pytest.mark.filterwarnings(
    "ignore:the filter's variance over the data band:gfs_control.FitWarning")
@settings(max_examples=25, **SETTINGS)
@given(seed=st.integers(0, 2**32 - 1), order=st.integers(1, 8),
       noise=st.floats(0.0, 1.0))
def test_no_fit_is_ever_unstable_or_non_minimum_phase(seed, order, noise):
    # random smooth multi-decade spectra, multiplied by random noise
    rng = np.random.default_rng(seed)
    w = np.logspace(-2, 2, 80)
    logS = np.cumsum(rng.normal(0, 0.3, w.size))
    S = np.exp(logS) * np.exp(noise * rng.standard_normal(w.size))
    try:
        fit = gfs.fit_spectrum(w, S, order=order)
    except ValueError:  # allowed: a documented refusal, never a bad filter
        return
    assert _valid(fit.G) and _valid(fit.G_ss)


# noisy estimates are left free below the band, where the filter may rise
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning",
    # an order too low, or a dB fit of chi-square scatter, misses the variance
    "ignore:the filter's variance over the data band:gfs_control.FitWarning")
@settings(max_examples=20, **SETTINGS)
@given(G0=filters(), seed=st.integers(0, 2**32 - 1), order=st.integers(1, 8),
       dof=st.sampled_from([8, 16, 64]))
def test_noisy_fft_estimates_give_valid_filters(G0, seed, order, dof):
    """Noisy samples on a DFT grid take the leakage and width-rule paths:
    the filter is still stable and minimum phase, never NaN, and the fit
    says what it did."""
    rng = np.random.default_rng(seed)
    w = 0.02 * np.arange(3, 600)  # a DFT grid over 2.3 decades
    S = gfs.filter_spectrum(G0, w) * rng.chisquare(dof, w.size) / dof
    fit = gfs.fit_spectrum(w, S, order=order)
    assert _valid(fit.G) and _valid(fit.G_ss)
    assert np.all(np.isfinite(fit.error_db()))
    assert any("window" in n for n in fit.notes)
