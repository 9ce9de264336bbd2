"""Algorithm 3 end to end (issue 2's acceptance cases)."""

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


OMEGA = np.logspace(-2, 2, 200)  # non-uniform, log-spaced


def _tf(num, den):
    return ct.tf(num, den)


# (name, G0, lam, basis factory from the discrete poles of G0)
CASES = {
    # all poles at s = -lam: G0 maps to an FIR filter
    "fir": (_tf([1, 3.5, 1.5], [1, 2, 1]), 1.0, lambda p: gfs.fir(6)),
    "laguerre": (_tf([2, 0.6], [1, 1]), 2.0,
                 lambda p: gfs.laguerre(p[0].real, 4)),
    # lightly damped resonance, zeta = 0.025 at 2 rad/s
    "kautz": (_tf([1, 0.5, 4], [1, 0.1, 4]), 2.0,
              lambda p: gfs.kautz(p[0], 2)),
    # real and complex poles over two decades
    "takenaka_malmquist": (
        _tf(np.polymul([1, 0.5], np.polymul([1, 1.5], [1, 1, 6])),
            np.polymul([1, 0.1], np.polymul([1, 2], [1, 0.2, 4]))),
        0.8, lambda p: gfs.takenaka_malmquist(p[::-1])),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_exact_spectra_are_recovered(name):
    G0, lam, make_basis = CASES[name]
    S = gfs.filter_spectrum(G0, OMEGA)
    basis = make_basis(gfs.algorithm.poles_to_discrete(ct.poles(G0), lam))
    n0 = len(ct.poles(G0))
    fit = gfs.fit_spectrum(OMEGA, S, order=n0, lam=lam, basis=basis)
    G = fit.G
    assert isinstance(G, ct.TransferFunction) and G.isctime(strict=True)
    assert np.all(G.poles().real < 0), "unstable"
    assert np.all(G.zeros().real < 0), "not minimum phase"
    # |G(j omega)|^2 from python-control's own frequency response
    mag = ct.frequency_response(G, OMEGA).magnitude
    np.testing.assert_allclose(mag**2, S, rtol=1e-6)
    assert_roots_close(G.poles(), ct.poles(G0), rtol=1e-4)
    assert fit.order == n0 and fit.method == "lstsq"
    assert_roots_close(fit.G_ss.poles(), ct.poles(G0), rtol=1e-4)


def test_result_object():
    G0, lam, make_basis = CASES["kautz"]
    S = gfs.filter_spectrum(G0, OMEGA)
    fit = gfs.fit_spectrum(OMEGA, S, order=2, lam=lam, basis=gfs.kautz(
        gfs.algorithm.poles_to_discrete(ct.poles(G0), lam)[0], 6))
    assert fit.H.nstates == 6 and fit.G_ss.nstates == 2
    assert fit.Gd.dt is True and fit.G_ss.dt == 0
    assert fit.ssv.shape == (6,) and np.all((fit.ssv >= 0) & (fit.ssv <= 1 + 1e-9))
    paper = gfs.fit_spectrum(OMEGA, S, order=2, lam=lam, basis=fit.basis,
                             reduction="summand", refine=False)
    assert paper.H_reduced.nstates == 2 and paper.H.nstates == 6
    assert fit.hsv.shape == (6,) and np.all(np.diff(fit.hsv) <= 0)
    assert fit.coefficients.shape == (7,)
    np.testing.assert_allclose(fit.theta, gfs.algorithm.omega_to_theta(OMEGA, lam))
    w = np.logspace(-3, 3, 50)  # off the samples too
    np.testing.assert_allclose(fit.spectrum(w), gfs.filter_spectrum(G0, w), rtol=1e-6)
    np.testing.assert_allclose(fit.summand_spectrum(w), gfs.filter_spectrum(G0, w),
                               rtol=1e-6)
    assert np.abs(fit.error_db()).max() < 1e-5
    assert "order=2" in repr(fit) and "kautz" in repr(fit)
    G = gfs.shaping_filter(OMEGA, S, order=2, lam=lam, basis=fit.basis)
    assert_roots_close(G.poles(), fit.G.poles(), rtol=1e-10)


def test_defaults_are_documented_values():
    G0 = _tf([1, 2], [1, 0.5])
    S = gfs.filter_spectrum(G0, OMEGA)
    fit = gfs.fit_spectrum(OMEGA, S, relocate=False)
    assert fit.lam == pytest.approx(np.sqrt(OMEGA[0] * OMEGA[-1]))
    # data-placed poles: 4 per decade over the band
    assert len(fit.basis) == 16
    pc = np.sort(-gfs.algorithm.poles_to_continuous(fit.basis.poles, fit.lam).real)
    np.testing.assert_allclose(pc, np.logspace(-2, 2, 16), rtol=1e-9)
    assert fit.order == 1 and any("tol_db" in n for n in fit.notes)
    assert fit.weighting == "relative" and fit.reduction == "stochastic"
    assert fit.relative_degree == 0 and fit.prior is None
    assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)


def _road():
    # Section V: split power law, kappa = 0.76e-5, n0 = 0.15708 cycles/m,
    # delta1 = 1.6, delta2 = 1.1, N = 63 log-spaced samples on 0.01-10 c/m
    kappa, n0, d1, d2 = 0.76e-5, 0.15708, 1.6, 1.1
    n = np.logspace(-2, 1, 63)
    S = np.where(n < n0, kappa * (n / n0) ** (-2 * d1), kappa * (n / n0) ** (-2 * d2))
    return 2 * np.pi * n, S


# the DFT recipe leaves the filter free below the band, where it may rise
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning")
@pytest.mark.parametrize("order", [1, 8])
def test_paper_road_recipe_never_fails_silently(order):
    w, S = _road()
    try:
        fit = gfs.fit_spectrum(w, S, order=order, lam=0.2,
                               basis=gfs.fir(126), method="dft")
    except gfs.NotPositiveRealError as err:
        assert err.min_value <= 0 and 0 <= err.theta <= np.pi
        return
    assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)
    assert gfs.algorithm.is_positive_real(fit.H_reduced)


def test_relocation_adds_the_reduced_poles_to_the_basis():
    G0 = _tf([1, 2], [1, 0.5])
    S = gfs.filter_spectrum(G0, OMEGA)
    # relocation runs when the truncated model is off by more than tol_db/10
    # (without the refinement, whose rational start is exact here)
    fit = gfs.fit_spectrum(OMEGA, S, order=1, tol_db=1e-4, refine=False)
    assert len(fit.basis) == 17 and any("relocated" in n for n in fit.notes)
    assert len(gfs.fit_spectrum(OMEGA, S, order=1, refine=False).basis) == 16
    # the added pole is the first estimate of G0's (mapped to the disc)...
    assert np.min(np.abs(fit.basis.poles - gfs.algorithm.poles_to_discrete([-0.5], fit.lam))) < 1e-2
    # ...the relocated filter is near G0's pole, and the default fit (whose
    # rational start is exact) has it
    assert_roots_close(fit.G.poles(), [-0.5], rtol=1e-4)
    exact = gfs.fit_spectrum(OMEGA, S, order=1, tol_db=1e-4)
    assert_roots_close(exact.G.poles(), [-0.5], rtol=1e-8)
