"""gfs.waves: Pierson-Moskowitz and JONSWAP against DNV-RP-C205.

m0 = Hs^2/16 by quadrature (exact for PM; JONSWAP to the accuracy of the
normalizing factor A_gamma = 1 - 0.287 ln(gamma), for which DNV-RP-C205
states no tolerance: the bounds below are the measured ones, with margin),
the peak at omega_p = 2 pi / Tp, the per-Hz form, and Fossen's linear model.
"""

import re
import warnings
from decimal import Decimal, localcontext

import numpy as np
import pytest
from scipy.integrate import quad

import gfs_control as gfs
from gfs_control import waves


def _m0(S, wp):
    opts = dict(limit=500, epsabs=0.0, epsrel=1e-11)
    return (quad(S, 0.0, 3 * wp, points=[wp], **opts)[0]
            + quad(S, 3 * wp, np.inf, **opts)[0])


@pytest.mark.parametrize("Hs,Tp", [(4.0, 10.0), (1.5, 6.0), (12.0, 16.0)])
def test_pierson_moskowitz_m0_is_exact(Hs, Tp):
    S = lambda w: waves.pierson_moskowitz(w, Hs=Hs, Tp=Tp)  # noqa: E731
    assert _m0(S, 2 * np.pi / Tp) == pytest.approx(Hs**2 / 16, rel=1e-9)


@pytest.mark.parametrize("gamma,tol", [(1.0, 1e-9), (2.0, 4e-3), (3.3, 4e-3),
                                       (5.0, 4e-3), (7.0, 2e-2)])
def test_jonswap_m0_to_the_accuracy_of_a_gamma(gamma, tol):
    S = lambda w: waves.jonswap(w, Hs=3.0, Tp=8.0, gamma=gamma)  # noqa: E731
    assert _m0(S, 2 * np.pi / 8.0) == pytest.approx(9.0 / 16, rel=tol)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 6.0])
def test_peak_is_at_two_pi_over_tp(gamma):
    Tp = 9.0
    wp = 2 * np.pi / Tp
    w = wp * np.linspace(0.9, 1.1, 20001)
    S = waves.jonswap(w, Hs=2.0, Tp=Tp, gamma=gamma)
    assert abs(w[np.argmax(S)] - wp) <= wp * 1e-5
    # Peak value: A_gamma gamma S_PM(omega_p), S_PM(omega_p) = 5/16 Hs^2/omega_p e^-5/4
    peak = ((1 - 0.287 * np.log(gamma)) * gamma
            * 5 / 16 * 2.0**2 / wp * np.exp(-1.25))
    assert float(waves.jonswap(wp, Hs=2.0, Tp=Tp, gamma=gamma)) == \
        pytest.approx(peak, rel=1e-13)


def test_jonswap_with_gamma_one_is_pierson_moskowitz():
    w = np.linspace(0.0, 4.0, 101)
    np.testing.assert_array_equal(waves.jonswap(w, Hs=2.0, Tp=7.0, gamma=1.0),
                                  waves.pierson_moskowitz(w, Hs=2.0, Tp=7.0))


def test_per_hz_form():
    # Per Hz, S(f) = 5/16 Hs^2 fp^4 f^-5 exp(-5/4 (fp/f)^4) (the same
    # spectrum written in f; the variance is unchanged).
    f = np.linspace(0.02, 0.5, 50)
    fp = 1 / 10.0
    ref = 5 / 16 * 4.0**2 * fp**4 / f**5 * np.exp(-1.25 * (fp / f) ** 4)
    np.testing.assert_allclose(
        waves.pierson_moskowitz(f, Hs=4.0, Tp=10.0, cycles=True), ref,
        rtol=1e-12)
    Sf = lambda f: waves.jonswap(f, Hs=4.0, Tp=10.0, cycles=True)  # noqa: E731
    Sw = lambda w: waves.jonswap(w, Hs=4.0, Tp=10.0)  # noqa: E731
    assert _m0(Sf, fp) == pytest.approx(_m0(Sw, 2 * np.pi * fp), rel=1e-9)


def test_zero_frequency_and_far_below_peak_are_zero_without_warnings():
    # The exponential cut underflows to 0 far below the peak; no warning
    # (pytest turns warnings into errors).
    S = waves.jonswap([0.0, 1e-3, 0.2], Hs=2.0, Tp=10.0)
    assert S[0] == 0.0 and S[1] == 0.0 and 0 < S[2] < 1e-6
    assert np.ndim(waves.pierson_moskowitz(0.5, Hs=1.0, Tp=8.0)) == 0


def test_dnv_gamma_piecewise_and_continuous():
    Hs = 4.0
    assert waves.dnv_gamma(Hs, 3.6 * 2.0) == 5.0
    assert waves.dnv_gamma(Hs, 5.0 * 2.0) == 1.0
    assert waves.dnv_gamma(Hs, 4.0 * 2.0) == pytest.approx(np.exp(5.75 - 4.6))
    # Continuous to the rounding of DNV's constants.
    assert waves.dnv_gamma(Hs, 3.6001 * 2.0) == pytest.approx(5.0, rel=2e-3)
    assert waves.dnv_gamma(Hs, 4.9999 * 2.0) == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("gamma", [1.0, 3.3])
def test_fossen_filter_matches_peak_and_is_a_least_squares_fit(gamma):
    Hs, Tp = 4.0, 10.0
    wp = 2 * np.pi / Tp
    h = waves.fossen_filter(Hs=Hs, Tp=Tp, gamma=gamma)
    assert np.all(h.poles().real < 0)
    np.testing.assert_allclose(h.zeros(), [0.0], atol=1e-14)
    S_peak = waves.jonswap(wp, Hs=Hs, Tp=Tp, gamma=gamma)
    w = wp * np.linspace(0.9, 1.1, 2001)
    H2 = gfs.filter_spectrum(h, w)
    assert abs(w[np.argmax(H2)] - wp) <= wp * 1e-4
    assert float(gfs.filter_spectrum(h, [wp])[0]) == pytest.approx(S_peak)
    # The fitted damping is a least-squares minimum: moving it costs.
    lam = h.den[0][0][1] / (2 * wp)
    grid = np.linspace(5 * wp / 2000, 5 * wp, 2000)
    S = waves.jonswap(grid, Hs=Hs, Tp=Tp, gamma=gamma)

    def cost(d):
        g = waves.fossen_filter(Hs=Hs, Tp=Tp, gamma=gamma, damping=d)
        return np.sum((gfs.filter_spectrum(g, grid) - S) ** 2)

    assert cost(lam) < min(cost(0.97 * lam), cost(1.03 * lam))


@pytest.mark.parametrize("fn,kw,match", [
    (waves.pierson_moskowitz, dict(Hs=0.0), "Hs must be a finite positive"),
    (waves.pierson_moskowitz, dict(Tp=-1.0), "Tp must be a finite positive"),
    (waves.jonswap, dict(gamma=0.5), r"gamma must be in \[1, 32.6\).*0.5"),
    (waves.jonswap, dict(gamma=40.0), r"gamma must be in \[1, 32.6\).*40.0"),
    (waves.jonswap, dict(sigma_a=0.0), "sigma_a must be a finite positive"),
])
def test_wave_spectra_reject_bad_arguments(fn, kw, match):
    args = dict(Hs=2.0, Tp=8.0) | kw
    with pytest.raises(ValueError, match=match):
        fn([0.5, 1.0], **args)


def test_bad_frequency_and_damping():
    with pytest.raises(ValueError, match=r"omega\[0\]=-0.5"):
        waves.jonswap([-0.5], Hs=2.0, Tp=8.0)
    with pytest.raises(ValueError, match="damping must be in"):
        waves.fossen_filter(Hs=2.0, Tp=8.0, damping=1.5)
    with pytest.raises(ValueError, match="damping must be a finite positive"):
        waves.fossen_filter(Hs=2.0, Tp=8.0, damping=-0.1)


# --- issue 21: parameters, extreme frequencies, float64 limits ---
#
# References: DNV-RP-C205 (2010) section 3.5.5 (eq. 3.5.5.1 for
# Pierson-Moskowitz, 3.5.5.2 for JONSWAP), evaluated in 50-digit decimal
# arithmetic so that nothing overflows or underflows before the one
# rounding to float64.

PI = Decimal("3.14159265358979323846264338327950288419716939937510")
W_EXTREME = [0.0, 1e-300, 1e-80, 1e-3, 0.3, 1.0, 10.0, 1e100, 1e300]
TINY = np.finfo(float).tiny


def _dec(x):
    return Decimal(float(x))


def _ref(w, Hs, Tp, gamma=1.0, sigma_a=0.07, sigma_b=0.09, cycles=False):
    """DNV-RP-C205 (3.5.5.1-2), inf where it exceeds float64."""
    with localcontext() as ctx:
        ctx.prec = 50
        w = _dec(w) * (2 * PI if cycles else 1)
        if w == 0:
            return 0.0
        Hs, g = _dec(Hs), _dec(gamma)
        wp = 2 * PI / _dec(Tp)
        y4 = (wp / w) ** 4
        S = Decimal(5) / 16 * Hs**2 * y4 / w * (-Decimal(5) / 4 * y4).exp()
        sig = _dec(sigma_a) if w <= wp else _dec(sigma_b)
        r = (-((w - wp) ** 2) / (2 * sig**2 * wp**2)).exp()
        S = S * (1 - Decimal("0.287") * g.ln()) * g**r * (2 * PI if cycles else 1)
        return float(S) if S < Decimal(np.finfo(float).max) else np.inf


def _assert_matches(S, ref, rtol):
    S, ref = np.asarray(S), np.asarray(ref)
    assert np.all(np.isfinite(S)) and np.all(S >= 0)
    normal = ref >= TINY
    np.testing.assert_allclose(S[normal], ref[normal], rtol=rtol, atol=0)
    np.testing.assert_allclose(S[~normal], ref[~normal], rtol=0, atol=1e-321)


def test_pierson_moskowitz_far_below_the_peak_is_exactly_zero():
    # issue 21: pierson_moskowitz([1e-80, 1.0], Hs=4, Tp=10) gave NaN and
    # RuntimeWarnings (warnings are errors here); the true value at 1e-80 is
    # exp(-1.25 (0.628 / 1e-80)^4) ~ exp(-2e320) = 0.  At 1 rad/s: (5/16)
    # Hs^2 wp^4 exp(-1.25 wp^4) = 0.641329...
    with warnings.catch_warnings():
        warnings.simplefilter("error")      # whatever pytest is told
        S = waves.pierson_moskowitz([1e-80, 1.0], Hs=4, Tp=10)
    assert S[0] == 0.0
    wp = 2 * np.pi / 10
    assert S[1] == pytest.approx(5 / 16 * 16 * wp**4 * np.exp(-1.25 * wp**4),
                                 rel=1e-15)
    assert S[1] == pytest.approx(_ref(1.0, 4.0, 10.0), rel=1e-15)


def test_pierson_moskowitz_with_a_tiny_peak_period():
    # issue 21: Tp = 1e-300 gave NaN.  omega_p = 6.28e300 rad/s: at 1 rad/s
    # the spectrum is 0 (exp(-1.25 (6e300)^4)); at omega_p it is (5/16)
    # Hs^2 / omega_p e^-1.25 = 2.23e-301.
    wp = 2 * np.pi / 1e-300
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        S = waves.pierson_moskowitz([1.0, wp, 1e308], Hs=4, Tp=1e-300)
    assert S[0] == 0.0
    assert S[1] == pytest.approx(5 / 16 * 16 / wp * np.exp(-1.25), rel=1e-12)
    _assert_matches(S, [_ref(w, 4.0, 1e-300) for w in (1.0, wp, 1e308)],
                    rtol=1e-12)


def test_wave_height_whose_density_overflows_is_named():
    # issue 21: Hs = 1e200 raised a bare OverflowError.  Hs^2 = 1e400: at 1
    # rad/s S = 4.0e398 cannot be a float64 and is refused, naming Hs; at
    # 1e100 rad/s the same spectrum is 4.87e-102 and is returned.
    for fn in (waves.pierson_moskowitz, waves.jonswap):
        with pytest.raises(ValueError, match=r"Hs=1e\+200, Tp=10.0.* give a "
                                             r"density of about .*e\+398 at "
                                             r"omega\[1\]=1.0, which overflows "
                                             r"float64"):
            fn([1e-80, 1.0], Hs=1e200, Tp=10)
    S = waves.pierson_moskowitz(1e100, Hs=1e200, Tp=10)
    assert S == pytest.approx(_ref(1e100, 1e200, 10.0), rel=2e-13)
    assert S == pytest.approx(5 / 16 * (2 * np.pi / 10) ** 4 * 1e-100, rel=2e-13)


@pytest.mark.parametrize("cycles", [False, True])
@pytest.mark.parametrize("gamma", [1.0, 3.3, 30.0])
@pytest.mark.parametrize("param,value", [
    (None, None), ("Hs", 1e-300), ("Hs", 1e200), ("Tp", 1e-300), ("Tp", 1e200),
    ("sigma_a", 1e-300), ("sigma_a", 1e200), ("sigma_b", 1e-300),
    ("sigma_b", 1e200)])
def test_jonswap_is_right_at_extreme_arguments(param, value, gamma, cycles):
    # Every frequency of W_EXTREME with every parameter at 1e-300 and 1e200:
    # the correctly rounded value to 1e-12 (0 where it underflows), or a
    # ValueError where it exceeds float64.  gamma = 1 is Pierson-Moskowitz.
    kw = dict(Hs=4.0, Tp=10.0, sigma_a=0.07, sigma_b=0.09)
    if param is not None:
        kw[param] = value
    ref = np.array([_ref(w, gamma=gamma, cycles=cycles, **kw)
                    for w in W_EXTREME])
    finite = np.isfinite(ref)
    w = np.array(W_EXTREME)
    if not finite.all():
        with pytest.raises(ValueError, match="overflows float64"):
            waves.jonswap(w, gamma=gamma, cycles=cycles, **kw)
    S = waves.jonswap(w[finite], gamma=gamma, cycles=cycles, **kw)
    _assert_matches(S, ref[finite], rtol=1e-12)
    if gamma == 1.0 and param in (None, "Hs", "Tp"):
        pm = waves.pierson_moskowitz(w[finite], Hs=kw["Hs"], Tp=kw["Tp"],
                                     cycles=cycles)
        np.testing.assert_array_equal(pm, S)


def test_deep_exponential_cut_is_not_lost_to_underflow():
    # Hs = 1e20 m: at omega_p / omega = 5, exp(-1.25 * 625) = 6e-340 is not a
    # float64 but S = 7.9e-297 is.  The textbook product (which multiplies by
    # that exponential last) gave 0.
    wp = 2 * np.pi / 10
    S = waves.pierson_moskowitz(wp / 5, Hs=1e20, Tp=10)
    assert S == pytest.approx(_ref(wp / 5, 1e20, 10.0), rel=1e-12)
    assert S == pytest.approx(7.924213864568e-297, rel=1e-12)


def test_no_floating_point_exception_even_when_numpy_raises():
    w = np.array(W_EXTREME)
    with np.errstate(over="raise", divide="raise", invalid="raise"):
        before = np.geterr()
        for kw in (dict(Hs=1e-300, Tp=1e200), dict(Hs=1e100, Tp=1e-300),
                   dict(Hs=4.0, Tp=10.0, sigma_a=1e-300, sigma_b=1e200)):
            waves.jonswap(w, **kw)
            waves.jonswap(w, cycles=True, **kw)
            waves.fossen_filter(Hs=kw["Hs"], Tp=10.0)
            waves.dnv_gamma(kw["Hs"], kw["Tp"])
        assert np.geterr() == before


#: Each helper with ordinary arguments: (call, its physical parameters).
ORDINARY = {
    "pierson_moskowitz": (
        lambda **kw: waves.pierson_moskowitz([0.5, 1.0], **kw),
        dict(Hs=4.0, Tp=10.0)),
    "jonswap": (lambda **kw: waves.jonswap([0.5, 1.0], **kw),
                dict(Hs=4.0, Tp=10.0, gamma=3.3, sigma_a=0.07, sigma_b=0.09)),
    "dnv_gamma": (lambda Hs, Tp: waves.dnv_gamma(Hs, Tp),
                  dict(Hs=4.0, Tp=10.0)),
    "fossen_filter": (waves.fossen_filter,
                      dict(Hs=4.0, Tp=10.0, gamma=3.3, damping=0.1)),
}
CALLS = [(name, p) for name, (_, kw) in ORDINARY.items() for p in kw]
BAD_VALUES = ["3", True, False, np.True_, 3 + 0j, np.complex128(3.0), np.nan,
              np.inf, -np.inf, 0.0, -1.0, [3.0], np.array([3.0, 4.0]), None,
              object()]


@pytest.mark.parametrize("bad", BAD_VALUES, ids=repr)
@pytest.mark.parametrize("name,param", CALLS)
def test_parameters_must_be_finite_positive_real_numbers(name, param, bad):
    # issue 21: "Strings and True are accepted as parameters" (True was Hs = 1
    # m).  fossen_filter's damping=None is its default (fitted), not bad.
    if (name, param) == ("fossen_filter", "damping") and bad is None:
        assert ORDINARY[name][0](**(ORDINARY[name][1] | {param: None}))
        return
    fn, kw = ORDINARY[name]
    with pytest.raises(ValueError, match=re.escape(
            f"{param} must be a finite positive number, got {param}={bad!r}")):
        fn(**(kw | {param: bad}))


def test_cycles_must_be_a_bool():
    for fn in (waves.pierson_moskowitz, waves.jonswap):
        with pytest.raises(ValueError, match="cycles must be True or False, "
                                             "got cycles='yes'"):
            fn([0.5], Hs=2.0, Tp=8.0, cycles="yes")


@pytest.mark.parametrize("cycles", [False, True], ids=["per-rad/s", "per-Hz"])
@pytest.mark.parametrize("Hs,Tp", [(4.0, 10.0), (1.5, 6.0), (12.0, 16.0)])
def test_pierson_moskowitz_m0_in_each_documented_unit(Hs, Tp, cycles):
    # DNV-RP-C205 (2010) 3.5.5.1: m0 = Hs^2 / 16, over omega in rad/s with S
    # per rad/s, or over f in Hz with S per Hz.
    S = lambda w: waves.pierson_moskowitz(w, Hs=Hs, Tp=Tp,  # noqa: E731
                                          cycles=cycles)
    peak = 2 * np.pi / Tp / (2 * np.pi if cycles else 1.0)
    assert _m0(S, peak) == pytest.approx(Hs**2 / 16, rel=1e-9)


# m0 / (Hs^2/16) - 1 by quadrature (A_gamma = 1 - 0.287 ln(gamma),
# DNV-RP-C205 3.5.5.2, is an approximate normalization; these are the
# values it gives, the same in both units and for any Hs and Tp).
JONSWAP_M0_ERROR = {1.0: 0.0, 1.5: -3.276e-3, 2.0: -2.172e-3, 3.3: 2.416e-3,
                    5.0: 2.7e-6, 7.0: -1.7535e-2, 10.0: -6.920e-2,
                    20.0: -0.39157, 30.0: -0.86102}


@pytest.mark.parametrize("cycles", [False, True], ids=["per-rad/s", "per-Hz"])
@pytest.mark.parametrize("gamma", sorted(JONSWAP_M0_ERROR))
def test_jonswap_m0_in_each_documented_unit(gamma, cycles):
    S = lambda w: waves.jonswap(w, Hs=3.0, Tp=8.0, gamma=gamma,  # noqa: E731
                                cycles=cycles)
    peak = 2 * np.pi / 8.0 / (2 * np.pi if cycles else 1.0)
    err = _m0(S, peak) / (9.0 / 16) - 1
    assert err == pytest.approx(JONSWAP_M0_ERROR[gamma], abs=5e-6)
    if gamma <= 5.0:         # what the docstring promises
        assert abs(err) < 3.5e-3


def test_fossen_filter_is_scale_free_and_refuses_what_float64_cannot_hold():
    # The damping depends on gamma only (the spectrum is self-similar in
    # omega / omega_p); K_w scales with Hs, so Hs = 1e200 (whose peak density
    # 3e397 overflows) still has a filter.
    h = waves.fossen_filter(Hs=4.0, Tp=10.0, gamma=3.3)
    for Hs, Tp in [(1.0, 3.0), (1e200, 10.0), (1e-300, 10.0), (4.0, 1e50)]:
        g = waves.fossen_filter(Hs=Hs, Tp=Tp, gamma=3.3)
        wp = 2 * np.pi / Tp
        lam = g.den[0][0][1] / (2 * wp)
        assert lam == pytest.approx(h.den[0][0][1] / (2 * 2 * np.pi / 10.0),
                                    rel=1e-15)
        # K_w = 2 lambda wp sigma_w, sigma_w^2 = S(wp) = A gamma (5/16) Hs^2
        # / wp e^-5/4.
        A = 1 - 0.287 * np.log(3.3)
        sigma_w = Hs * np.sqrt(A * 3.3 * 5 / 16 / wp * np.exp(-1.25))
        assert g.num[0][0][0] == pytest.approx(2 * lam * wp * sigma_w,
                                               rel=1e-13)
    for Tp in (1e-300, 1e200):      # omega_p^2 = 4e601 or 4e-399
        with pytest.raises(ValueError, match=re.escape(f"Tp={Tp!r}")
                           + ".* give the filter a coefficient"):
            waves.fossen_filter(Hs=4.0, Tp=Tp)


def test_dnv_gamma_at_extreme_arguments():
    # r = Tp / sqrt(Hs) = 1e350 overflows: gamma = 1 (r >= 5), no warning.
    assert waves.dnv_gamma(1e-300, 1e200) == 1.0
    assert waves.dnv_gamma(1e200, 1e-300) == 5.0
    assert waves.dnv_gamma(5e-324, np.finfo(float).max) == 1.0


def _textbook(w, Hs, Tp, gamma, cycles):
    """DNV-RP-C205 (3.5.5.1-2) in numpy, in the order this package has
    always evaluated it."""
    w = 2 * np.pi * w if cycles else w
    wp = 2 * np.pi / Tp
    x = wp / w
    pm = 5.0 / 16.0 * Hs**2 * x**4 / w * np.exp(-1.25 * x**4)
    sig = np.where(w <= wp, 0.07, 0.09)
    r = np.exp(-((w - wp) ** 2) / (2.0 * sig**2 * wp**2))
    S = (1.0 - 0.287 * np.log(gamma)) * pm * gamma**r
    return 2.0 * np.pi * S if cycles else S


@pytest.mark.parametrize("cycles", [False, True])
@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
@pytest.mark.parametrize("Hs,Tp", [(4.0, 10.0), (0.5, 3.0), (15.0, 20.0)])
def test_ordinary_arguments_give_the_numbers_they_always_gave(Hs, Tp, gamma,
                                                              cycles):
    # Ordinary parameters are evaluated as DNV-RP-C205 writes the spectra,
    # bitwise as before issue 21, from the peak up and down the exponential
    # cut to 1e-270 (fits and benchmarks depend on those bits); the
    # logarithmic form is for extreme arguments only.
    wp = 2 * np.pi / Tp
    w = wp * np.logspace(np.log10(0.21), 3, 400) / (2 * np.pi if cycles else 1)
    S = waves.jonswap(w, Hs=Hs, Tp=Tp, gamma=gamma, cycles=cycles)
    assert S.min() < 1e-270 < S.max()
    np.testing.assert_array_equal(S, _textbook(w, Hs, Tp, gamma, cycles))
    if gamma == 1.0:
        np.testing.assert_array_equal(
            waves.pierson_moskowitz(w, Hs=Hs, Tp=Tp, cycles=cycles), S)
