"""Issue 11's benchmark families: what the defaults do, and the must-shows.

The families are those of ``benchmarks/cases.py`` (:func:`family_cases`,
loaded from there so that the tests and the benchmark table score the same
data): von Karman u and v, Kaimal and Dryden w (gfs.wind), Pierson-Moskowitz
and JONSWAP on 0.4-3 and 0.2-3 rad/s (gfs.waves, DNV-RP-C205), two spectra
with zeros at the origin, a narrow resonance and a Welch estimate of Yule's
sunspot AR(2) model.  Each is scored against its true spectrum, over the
band or where the case says (above 1e-4 x the peak for the waves from 0.2
rad/s, at the peak bin for the Welch estimate).

The ``xfail(strict=True)`` marks are the must-shows of issue 11 that the
defaults miss today, each with what was measured; when the defaults are
fixed they XPASS, fail strictly, and the mark is removed.
"""

import functools
import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest

import gfs_control as gfs
from ._util import max_db_error, sb10yd_filter

_spec = importlib.util.spec_from_file_location(
    "_benchmark_cases",
    Path(__file__).resolve().parent.parent / "benchmarks" / "cases.py")
cases = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cases)

FAMILIES = {c.name: c for c in cases.family_cases()}


@functools.cache
def _fit(name, order):
    """The defaults' filter for a family, or the exception they raise."""
    c = FAMILIES[name]
    try:
        with warnings.catch_warnings():
            # FitWarnings and numerical warnings are part of what is
            # measured here, not errors of the test.
            warnings.simplefilter("ignore")
            return gfs.fit_spectrum(c.omega, c.S, order=order).G
    except ValueError as exc:
        return exc


def _error(G, c):
    m = slice(None) if c.mask is None else c.mask
    return max_db_error(G, c.omega[m], c.S_true[m])


def _ours(name, order):
    G = _fit(name, order)
    if isinstance(G, Exception):
        raise AssertionError(f"the defaults raised {type(G).__name__}: {G}")
    return _error(G, FAMILIES[name])


def _xfail(reason):
    return pytest.mark.xfail(strict=True, reason=reason)


def _param(name, order, reason=None):
    return pytest.param(name, order, id=f"{name}-r{order}",
                        marks=() if reason is None else _xfail(reason))


ORDERS = (2, 4, 8)


@pytest.mark.parametrize("name,order", [
    _param(n, r) for n in FAMILIES for r in ORDERS + FAMILIES[n].extra_orders])
def test_defaults_give_a_stable_minimum_phase_filter(name, order):
    G = _fit(name, order)
    if isinstance(G, Exception):
        raise AssertionError(f"the defaults raised {type(G).__name__}: {G}")
    assert G.poles().size <= order + 4   # order, plus at most a prior
    assert np.all(G.poles().real < 0), "not stable"
    assert np.all(G.zeros().real < 0), "not minimum phase"


# --- per family and order: the defaults at least as close as SB10YD ---

#: Rows where SB10YD is closer on the one estimate a family holds, with the
#: mean over seeds that shows it is that estimate's luck, not the method's.
_CLOSER = {
    ("ar2-welch", 4): (
        "the likelihood fit (order 4 lowered to the smallest BIC, 2) is 0.49 "
        "dB off at the peak bin of seed 0 against SB10YD's 0.41; over seeds "
        "0-9 of ar2_welch_case the means are 0.83 against 0.87 dB (0.76/1.31 "
        "at r=2, 0.83/1.28 at r=8)"),
}


@pytest.mark.parametrize("name,order", [
    _param(n, r, _CLOSER.get((n, r)))
    for n in FAMILIES for r in ORDERS + FAMILIES[n].extra_orders])
def test_defaults_at_least_as_close_as_sb10yd(name, order):
    c = FAMILIES[name]
    peer = _error(sb10yd_filter(c.omega, c.S, order), c)
    ours = _ours(name, order)
    assert ours <= peer, (ours, peer)


# --- the thresholds of issue 11 ---

@pytest.mark.parametrize("name", ["pm-0.4-3", "jonswap-0.4-3"])
def test_waves_on_0p4_to_3_within_1_db_at_order_8(name):
    assert _ours(name, 8) <= 1.0


@pytest.mark.parametrize("name,order", [("zero-s", 2), ("zero-s2", 3)])
def test_zeros_at_the_origin_within_0p05_db(name, order):
    """s/(s^2+0.4s+1) at order 2 and s^2/(s+1)^3 at order 3 (measured
    today: 0.039 and 1e-4 dB)."""
    assert _ours(name, order) <= 0.05


def test_jonswap_from_0p2_within_2_db_above_the_floor_at_order_8():
    """1261 dB of range: the default floor (1e-6 x the peak) takes it; 0.64
    dB measured."""
    c = FAMILIES["jonswap-0.2-3"]
    assert np.array_equal(c.mask, c.S_true > cases.FLOOR * c.S_true.max())
    assert _ours("jonswap-0.2-3", 8) <= 2.0


def test_ar2_welch_within_2_db_at_the_peak_at_order_4():
    """The benchmark's draw (seed 0): 0.21 dB measured."""
    assert _ours("ar2-welch", 4) <= 2.0


@_xfail("over 10 draws the defaults miss 2 dB at the peak on seed 6 (2.06 "
        "dB; mean 1.03 dB; SB10YD is within 1.83 dB on all ten, mean 0.87)")
def test_ar2_welch_within_2_db_at_the_peak_at_order_4_on_ten_draws():
    errors = []
    for seed in range(10):
        c = cases.ar2_welch_case(seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            G = gfs.fit_spectrum(c.omega, c.S, order=4).G
        errors.append(_error(G, c))
    assert max(errors) <= 2.0, np.round(errors, 2)


def test_ar2_case_is_what_it_says():
    """The Welch estimate: 64 bins of 1/128 cycles/year, the scored bin
    next to the AR(2) peak (about 11.3 years), the truth its spectrum."""
    c = FAMILIES["ar2-welch"]
    f = c.omega / (2 * np.pi)
    np.testing.assert_allclose(f, np.arange(1, 65) / 128)
    k = int(np.argmax(c.S_true))
    assert np.flatnonzero(c.mask).tolist() == [k]
    assert 10.5 < 1 / f[k] < 12.5


def test_noisy_top_slope_tries_the_degrees_within_two_standard_errors(
        monkeypatch):
    """The 64-bin AR(2) estimate reads w^-4.0 at the top, the truth falls
    like w^-2.04 there: the slope is uncertain (degrees 2 and 1 both within
    two standard errors), and the likelihood search fits relative degrees 1
    and 2 at every order, keeping the one of smaller BIC."""
    c = FAMILIES["ar2-welch"]
    smp = gfs.algorithm.prepare_samples(c.omega, c.S)
    slope, se = gfs.algorithm.top_slope(smp.w, smp.s)
    assert smp.noisy and slope < -3.5 and se > 0.25
    lam = gfs.algorithm.check_lam(None, smp)
    assert [pc.r for pc in gfs.algorithm.prior_choices(smp, "auto", lam)] == [2, 1]
    bics = {}
    fit_one = gfs.algorithm.LikelihoodSearch.fit

    def spy(search, n, d):
        cand = fit_one(search, n, d)
        bics[n, cand.roots.relative_degree] = search.criterion(cand)
        return cand

    monkeypatch.setattr(gfs.algorithm.LikelihoodSearch, "fit", spy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gfs.FitWarning)
        fit = gfs.fit_spectrum(c.omega, c.S, order=2)
    assert {(2, 1), (2, 2)} <= set(bics)
    kept = fit.G.poles().size - fit.G.zeros().size
    assert bics[2, kept] == min(bics[2, 1], bics[2, 2])
    # the kept filter is closer to the truth at the peak than SB10YD
    assert _error(fit.G, c) <= _error(sb10yd_filter(c.omega, c.S, 2), c)


def test_long_noisy_estimate_keeps_one_prior():
    """2046 bins: the slope's standard error is small, one degree."""
    c = cases.welch_road_case()
    smp = gfs.algorithm.prepare_samples(c.omega, c.S)
    slope, se = gfs.algorithm.top_slope(smp.w, smp.s)
    assert smp.noisy and se < 0.05
    lam = gfs.algorithm.check_lam(None, smp)
    assert len(gfs.algorithm.prior_choices(smp, "auto", lam)) == 1


@pytest.mark.parametrize("seed", range(4))
def test_resonance_found_on_a_short_noisy_estimate(seed):
    """A sharper AR(2), phi = (1.6, -0.9) (pole radius 0.95, zeta about
    0.09 in continuous time): its 64-bin Welch peak stands about 15 dB out
    but is only a few bins wide; the search on the 5-sample average finds
    it within a fifth of a decade (the raw search found it on 2 of these 4
    draws)."""
    c = _sharp_ar2(seed)
    w0 = c.omega[np.argmax(c.S_true)]
    found = gfs.algorithm.find_resonances(c.omega, c.S)
    assert found.size >= 1
    assert np.min(np.abs(np.log10(np.abs(found) / w0))) <= 0.2


def _sharp_ar2(seed):
    old = cases.AR2_PHI
    try:
        cases.AR2_PHI = (1.6, -0.9)
        return cases.ar2_welch_case(seed)
    finally:
        cases.AR2_PHI = old


def test_no_resonance_on_long_welch_road_estimates():
    """The averaged search adds no peak on 2046-bin Welch road estimates."""
    for seed in range(3):
        c = cases.welch_road_case(seed)
        assert gfs.algorithm.find_resonances(c.omega, c.S).size == 0


def _resonance_noisy():
    """The benchmark's chi-square estimate of a resonance (N = 997)."""
    return next(c for c in cases.make_cases(quick=True)
                if c.name == "resonance-noisy")


def test_no_notch_from_the_skirts_of_a_noisy_peak():
    """Notches are searched on the raw estimate only: the 5-sample average
    of 1/S shows the skirts of the resonance (a quarter of a decade either
    side of it) as two notches, which the raw search does not."""
    c = _resonance_noisy()
    assert gfs.algorithm.find_resonances(c.omega, 1 / c.S, averaged=False).size == 0
    skirts = gfs.algorithm.find_resonances(c.omega, 1 / c.S)
    assert skirts.size == 2
    peak = gfs.algorithm.find_resonances(c.omega, c.S)
    assert peak.size == 1 and abs(abs(peak[0]) - 1.0) < 0.05
    d = np.abs(np.log10(np.abs(skirts) / abs(peak[0])))
    assert np.all((d > 0.2) & (d < 0.3))


def test_noisy_resonance_at_order_8_closer_than_sb10yd():
    """With notches searched on the raw estimate, the order-8 default fit
    of the noisy resonance is 1.16 dB from the truth (2.61 dB when the
    averaged skirts were taken for notches); SB10YD's is 1.47 dB."""
    c = _resonance_noisy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gfs.FitWarning)
        fit = gfs.fit_spectrum(c.omega, c.S, order=8)
    ours = max_db_error(fit.G, c.omega, c.S_true)
    theirs = max_db_error(sb10yd_filter(c.omega, c.S, 8), c.omega, c.S_true)
    assert ours < 1.3 and ours < theirs
