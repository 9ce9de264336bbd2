"""Fits that never fail silently (issue 3): positivity, S(inf) = 0, noise, input."""

import warnings

import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from ._util import assert_roots_close

# road spectra fitted with the defaults: the free fit is kept where holding
# the level below the band costs in-band error, and says how much of its
# variance lies below the band (tests/test_band.py checks those warnings)
pytestmark = pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning",
    # the paper's bare recipe at low order (tests/test_numbers.py checks it)
    "ignore:the filter's variance over the data band:gfs_control.FitWarning",
)


ROAD_W, ROAD_S = gfs.road.road_example()  # Section V: kappa=0.76e-5, N=63


def _assert_valid(fit):
    assert np.all(fit.G.poles().real < 0), "unstable"
    assert np.all(fit.G.zeros().real < 0), "not minimum phase"
    assert np.all(fit.G_ss.poles().real < 0)
    # the summand that was factored passed the exact test on the whole circle
    assert gfs.algorithm.is_positive_real(fit.H_reduced)
    assert fit.positivity.minimum.value > 0


@pytest.mark.parametrize("order", [1, 2, 4, 8])
def test_road_defaults(order):
    # whichever extrapolation the band rule keeps, what it says is one of
    # the documented band warnings (tests/test_band.py checks their figures)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit = gfs.fit_spectrum(ROAD_W, ROAD_S, order=order)
    known = ("extrapolation='auto': holding", "the flat extrapolation is",
             "the filter's variance over the data band",
             "the filter's extrapolation sets")
    for c in caught:
        assert issubclass(c.category, gfs.FitWarning), c.message
        assert str(c.message).startswith(known), c.message
    _assert_valid(fit)
    assert fit.G_ss.nstates == order
    assert fit.relative_degree == 1  # slope -2.2 at the top of the band


# free below the band (the DFT recipe): the filter may rise there
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning")
@pytest.mark.parametrize("order", [1, 2, 4, 8])
def test_road_paper_recipe_arguments(order):
    fit = gfs.fit_spectrum(ROAD_W, ROAD_S, order=order, lam=0.2,
                           basis=gfs.fir(126), method="dft")
    _assert_valid(fit)


@pytest.mark.parametrize("order", [1, 8])
def test_road_exact_paper_recipe(order):
    fit = gfs.fit_spectrum(ROAD_W, ROAD_S, order=order, **gfs.paper_recipe())
    _assert_valid(fit)
    assert fit.H_reduced.nstates == order


def test_constrained_fix_stays_close_to_the_unconstrained_fit():
    # DFT recipe without prior: the full FIR summand dips below zero near pi
    kw = dict(order=8, lam=0.2, basis=gfs.fir(126), method="dft", prior=None)
    fit = gfs.fit_spectrum(ROAD_W, ROAD_S, **kw)
    assert fit.positivity.scheme == "constrained"
    assert any("not strictly positive real" in n for n in fit.notes)
    raw = gfs.algorithm.summand_spectrum(fit.H_raw, fit.theta)
    assert raw.min() < 0 or gfs.algorithm.spectrum_minimum(fit.H_raw).value < 0
    ok = raw > 0
    e_raw = np.abs(10 * np.log10(raw[ok] / ROAD_S[ok])).max()
    e_fix = np.abs(10 * np.log10(fit.summand_spectrum()[ok] / ROAD_S[ok])).max()
    assert e_fix <= e_raw + 3.0
    lift = gfs.fit_spectrum(ROAD_W, ROAD_S, positivity="lift", **kw)
    assert lift.positivity.scheme == "lift"
    e_lift = np.abs(10 * np.log10(lift.summand_spectrum()[ok] / ROAD_S[ok])).max()
    assert e_fix < e_lift
    # the filter itself is no worse than the unconstrained summand was
    assert np.abs(fit.error_db()).max() <= e_raw
    with pytest.raises(gfs.NotPositiveRealError, match="not strictly positive real") as err:
        gfs.fit_spectrum(ROAD_W, ROAD_S, positivity="raise", **kw)
    assert err.value.min_value < 0 and err.value.omega > 0


# noisy estimates are left free below the band, where the filter may rise
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning")
@pytest.mark.parametrize("seed", range(25))
def test_welch_noisy_road(seed):
    # a Welch estimate with 8 averages: chi-square with 16 degrees of freedom
    rng = np.random.default_rng(seed)
    S = ROAD_S * rng.chisquare(16, ROAD_S.size) / 16
    for order in (4, 8):
        fit = gfs.fit_spectrum(ROAD_W, S, order=order)
        _assert_valid(fit)


@pytest.mark.parametrize("num, den", [
    ([2.0], [1, 0.5]),                                   # relative degree 1
    ([1.0, 0.3], [1, 1.2, 0.8, 0.1]),                    # relative degree 2
    ([3.0], [1, 0.6, 4]),                                # rel. degree 2, resonant
])
def test_strictly_proper_spectra(num, den):
    G0 = ct.tf(num, den)
    w = np.logspace(-2, 2, 150)
    S = gfs.filter_spectrum(G0, w)
    lam = 1.0
    basis = gfs.takenaka_malmquist(gfs.algorithm.poles_to_discrete(ct.poles(G0), lam))
    n0 = len(den) - 1
    fit = gfs.fit_spectrum(w, S, order=n0, lam=lam, basis=basis)
    assert fit.relative_degree == n0 - (len(num) - 1)
    assert np.abs(fit.error_db()).max() < 0.1
    assert fit.G_ss.nstates == n0 and np.allclose(fit.G_ss.D, 0)
    assert_roots_close(fit.G.poles(), ct.poles(G0), rtol=1e-4)
    _assert_valid(fit)


def test_explicit_prior():
    chi = gfs.road.convergence_factor(0.3)
    G0 = ct.tf([1, 2], [1, 0.5])
    w = np.logspace(-2, 2, 100)
    S = gfs.filter_spectrum(G0 * chi, w)
    fit = gfs.fit_spectrum(w, S, order=1, prior=chi)
    assert fit.G_ss.nstates == 2   # prior states added to the fitted order
    assert np.abs(fit.error_db()).max() < 1e-6
    assert_roots_close(fit.G.poles(), [-0.5, -0.3], rtol=1e-6)
    with pytest.raises(ValueError, match="prior must be minimum phase"):
        gfs.fit_spectrum(w, S, prior=ct.tf([1, -1], [1, 1]))
    with pytest.raises(ValueError, match="prior must be stable"):
        gfs.fit_spectrum(w, S, prior=ct.tf([1], [1, -1]))
    with pytest.raises(ValueError, match="prior must be a continuous-time system, got dt=True"):
        gfs.fit_spectrum(w, S, prior=ct.tf([1], [1, 0.5], dt=True))


def test_complex_and_negative_samples():
    G0 = ct.tf([1, 2], [1, 0.5])
    w = np.logspace(-2, 2, 100)
    S = gfs.filter_spectrum(G0, w)
    rng = np.random.default_rng(0)
    noisy = S * (1 + 0.1j * rng.standard_normal(w.size))  # eq. (7)
    a = gfs.fit_spectrum(w, noisy, order=1)
    b = gfs.fit_spectrum(w, S, order=1)
    np.testing.assert_allclose(a.spectrum(), b.spectrum(), rtol=1e-9)
    S_neg = S.copy()
    S_neg[10] = -0.1 * S[10]                                 # noise below zero
    fit = gfs.fit_spectrum(w, S_neg, order=1)
    _assert_valid(fit)
    assert np.isnan(fit.error_db()[10])


W = np.logspace(-1, 1, 20)
SS = 1 + 1 / (1 + W**2)


@pytest.mark.parametrize("kwargs, match", [
    (dict(omega=np.r_[W[:-1], np.nan], S=SS), r"omega must be finite, found nan at index 19"),
    (dict(omega=W, S=np.r_[SS[:-1], np.inf]), r"S must be finite, found inf at index 19"),
    (dict(omega=W, S=SS[:-1]), r"omega and S must have the same length, got len\(omega\)=20 and len\(S\)=19"),
    (dict(omega=[], S=[]), r"omega must not be empty"),
    (dict(omega=W[None, :], S=SS), r"omega must be a 1-D array, got an array of shape \(1, 20\)"),
    (dict(omega=W, S=np.ones((20, 2, 3))), r"S must have shape \(N,\) .* got shape \(20, 2, 3\)"),
    (dict(omega=np.r_[-1.0, W[1:]], S=SS), r"omega must be non-negative .* found omega\[0\]=-1.0"),
    (dict(omega=np.r_[W[:-1], W[0]], S=SS), r"omega must not contain duplicates, found omega=0.1"),
    (dict(omega=W, S=SS, lam=0.0), r"lam must be a finite positive number, got lam=0.0"),
    (dict(omega=W, S=SS, lam=-2), r"lam must be a finite positive number, got lam=-2"),
    (dict(omega=W, S=SS, order=-1), r"order must be a positive integer, got order=-1"),
    (dict(omega=W, S=SS, order=2.5), r"order must be an integer, got order=2.5"),
    (dict(omega=W, S=SS, order=5, basis=gfs.fir(4)), r"order must not exceed the basis size M=4, got order=5"),
    (dict(omega=W, S=SS, basis=gfs.fir(30)), r"least squares needs at least M\+1=31 samples .* got 20"),
    (dict(omega=W, S=np.zeros(20)), r"S is zero everywhere"),
    (dict(omega=W, S=-SS), r"S has no positive sample"),
    (dict(omega=W, S=SS, method="fft"), r"method must be one of .* got method='fft'"),
    (dict(omega=W, S=SS, method="dft"), r"method='dft' needs an FIR basis"),
    (dict(omega=W, S=SS, basis="fir"), r"basis must be an OrthonormalBasis .* got str"),
    (dict(omega=W, S=SS, tol_db=0), r"tol_db must be a positive number, got tol_db=0"),
    (dict(omega=W, S=SS, positivity="maybe"), r"positivity must be one of"),
    (dict(omega=["a", "b"], S=[1, 2]), r"omega must be a 1-D array of numbers"),
    (dict(omega=W + 0j, S=SS), r"omega must be real"),
])
def test_malformed_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gfs.fit_spectrum(**kwargs)


@pytest.mark.parametrize("make, match", [
    (lambda: gfs.takenaka_malmquist([0.5, 1.0]), r"poles\[1\] must lie strictly inside the unit circle"),
    (lambda: gfs.takenaka_malmquist([0.5, -1.5]), r"poles\[1\] must lie strictly inside"),
    (lambda: gfs.takenaka_malmquist([0.3 + 0.4j]), r"has no conjugate"),
    (lambda: gfs.fir(0), r"M must be a positive integer"),
    (lambda: gfs.laguerre(0.5, 0), r"M must be a positive integer"),
])
def test_malformed_basis(make, match):
    with pytest.raises(ValueError, match=match):
        make()
