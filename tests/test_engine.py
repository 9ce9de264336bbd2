"""The refinement engine (issue 22): vector fitting on omega^2,
Levenberg-Marquardt and Lawson, and the swappable loss.

Truth is independent of the engine: analytic spectra with known factors
(``S = |G0(j omega)|^2``, python-control's frequency response for G0), and
scipy's own ``least_squares`` for the polish.
"""

import numpy as np
import pytest
import control as ct
from scipy.optimize import least_squares

import gfs_control as gfs
from gfs_control.pipeline.objective import FilterResiduals, LogError
from gfs_control.pipeline.polish import chebyshev, lawson, levenberg_marquardt
from gfs_control.pipeline.refine import _pack
from gfs_control.pipeline.vectfit import vector_fit
from ._util import assert_roots_close

s = ct.tf("s")


def _spectrum(G0, w):
    """|G0(j w)|^2 from python-control's frequency response."""
    return np.abs(G0(1j * w)) ** 2


@pytest.mark.parametrize("G0", [
    (s + 3) / (s**2 + 1.2 * s + 4),                       # relative degree 1
    2 / ((s + 1) * (s**2 + 0.1 * s + 9)),                 # 3, sharp peak
    (s**2 + 0.5 * s + 2) / ((s + 0.3) * (s + 7)),         # biproper
    (s + 0.5) * (s + 20) / ((s + 1) * (s + 2) * (s + 40) * (s + 90)),
])
def test_vector_fit_recovers_exact_factors(G0):
    w = np.logspace(-2, 3, 300)
    S = _spectrum(G0, w)
    z0, p0 = ct.zeros(G0), ct.poles(G0)
    # start from poles and zeros a factor 3 off
    start_p = np.where(p0.imag == 0, 3 * p0.real, p0 * 1.5).astype(complex)
    start_z = -np.logspace(0, 1, z0.size).astype(complex)
    vf = vector_fit(w, np.log(S), np.ones(w.size), start_z, start_p,
                    iterations=20)
    assert vf is not None and vf.rms_db < 1e-6
    assert_roots_close(vf.poles, p0, rtol=1e-5)
    assert_roots_close(vf.zeros, z0, rtol=1e-5)
    k0 = abs(G0.num[0][0][0] / G0.den[0][0][0])
    assert vf.gain == pytest.approx(k0, rel=1e-6)


def test_vector_fit_needs_enough_samples_and_no_extra_zeros():
    w = np.logspace(-1, 1, 4)
    assert vector_fit(w, np.zeros(4), np.ones(4), [], [-1.0, -2.0, -3.0]) \
        is None                                   # 4 samples, 3 poles
    assert vector_fit(w, np.zeros(4), np.ones(4), [-1.0, -2.0], [-1.0]) \
        is None                                   # more zeros than poles


def test_levenberg_marquardt_matches_scipy_least_squares():
    """Same minimum as scipy's trust region on a filter-fitting problem."""
    G0 = (s + 2) / (s**2 + 0.6 * s + 1.5)
    w = np.logspace(-1, 1.5, 120)
    S = _spectrum(G0, w) * np.exp(0.05 * np.sin(7 * np.log(w)))  # no exact fit
    prob = FilterResiduals(w, S)
    x, shape = _pack(np.array([-1.0 + 0j]),
                     np.array([-0.5 + 1.0j, -0.5 - 1.0j]), 1.0)
    y0, lo, hi = prob.start(x, shape)

    def fun(y):
        return prob(y, shape)

    ours = levenberg_marquardt(fun, y0, lo, hi, max_iter=200, rel_gain=1e-12)
    ref = least_squares(lambda y: fun(y)[0], y0, jac=lambda y: fun(y)[1],
                        bounds=(lo, hi), method="trf", x_scale="jac",
                        ftol=1e-14, xtol=1e-14, gtol=1e-14)
    assert ours.cost == pytest.approx(2 * ref.cost, rel=1e-6)
    assert ours.steps < 60


def test_levenberg_marquardt_stays_in_the_box_and_stops_at_a_target():
    fun = lambda y: (y - 3.0, np.eye(2))  # noqa: E731  minimum outside the box
    res = levenberg_marquardt(fun, np.zeros(2), np.full(2, -1.0),
                              np.full(2, 1.0), max_iter=50)
    assert np.allclose(res.y, 1.0) and np.all(res.y <= 1.0)
    res = levenberg_marquardt(lambda y: (y - 3.0, np.eye(2)), np.zeros(2),
                              np.full(2, -9.0), np.full(2, 9.0),
                              done=lambda y: bool(np.all(y > 0.5)))
    assert res.reason == "target" and res.steps >= 1


def test_lawson_lowers_the_largest_error_below_the_least_squares_one():
    """On an order-1 fit of an order-2 spectrum the RMS optimum is not the
    minimax one: Lawson's rounds bring the largest error down."""
    G0 = 1 / (s**2 + 0.9 * s + 1)
    w = np.logspace(-1.5, 1.5, 200)
    S = _spectrum(G0, w)
    prob = FilterResiduals(w, S)
    x, shape = _pack(np.array([], complex), np.array([-1.0 + 0j]), 1.0)
    y0, lo, hi = prob.start(x, shape)

    def fun(y):
        return prob(y, shape)

    y1 = levenberg_marquardt(fun, y0, lo, hi, max_iter=100,
                             rel_gain=1e-12).y
    rms1, max1 = prob.rms_max(y1, shape)
    out = lawson(fun, lambda y: prob.errors(y, shape),
                 prob.weights * 10 / np.log(10), y1, lo, hi, rounds=30)
    rms2, max2 = prob.rms_max(out.y, shape)
    assert max2 < 0.95 * max1 and out.cost == pytest.approx(max2)
    assert rms2 >= rms1 - 1e-9          # least squares had the smaller RMS


def test_chebyshev_reaches_a_stationary_minimax_fit():
    """Where Lawson's one-step rounds stop short, sequential linear
    programming reaches a minimax fit: a lower largest error, and the
    first-order condition of a minimax point holds (zero is a convex
    combination of the signed gradients of the errors that reach the
    largest; checked by NNLS, independently of the linear programs)."""
    from scipy.optimize import nnls

    # one pole and one zero for a spectrum with two poles and a zero: the
    # minimax fit is inside the bounds (a pole-only fit of a second-order
    # spectrum puts its pole on the lower bound of the box)
    G0 = (s + 3) / ((s + 1) * (s + 5))
    w = np.logspace(-1.5, 1.5, 200)
    S = _spectrum(G0, w)
    prob = FilterResiduals(w, S)
    x, shape = _pack(np.array([-2.0 + 0j]), np.array([-1.0 + 0j]), 1.0)
    y0, lo, hi = prob.start(x, shape)

    def fun(y):
        return prob(y, shape)

    y1 = levenberg_marquardt(fun, y0, lo, hi, max_iter=100,
                             rel_gain=1e-12).y
    scale = prob.weights * 10 / np.log(10)
    y2 = lawson(fun, lambda y: prob.errors(y, shape), scale, y1, lo, hi,
                rounds=16).y
    max2 = np.abs(prob.errors(y2, shape)).max()

    def errors(y):
        return prob.error_jacobian(y, shape)

    out = chebyshev(errors, y2, lo, hi, rel_gain=1e-10, max_iter=50)
    e, E = errors(out.y)
    # the Jacobian against central differences of the errors
    h = 1e-6
    fd = np.column_stack([(prob.errors(out.y + h * u, shape)
                           - prob.errors(out.y - h * u, shape)) / (2 * h)
                          for u in np.eye(out.y.size)])
    assert np.allclose(E, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
    assert out.cost == pytest.approx(np.abs(e).max())
    assert out.cost < max2 - 1e-3
    assert np.all((out.y > lo) & (out.y < hi))
    active = np.abs(e) >= out.cost * (1 - 1e-7)
    assert np.count_nonzero(active) >= out.y.size + 1
    signed = (np.sign(e[active])[:, None] * E[active]).T
    lam, res = nnls(np.vstack([signed, np.ones(signed.shape[1])]),
                    np.r_[np.zeros(signed.shape[0]), 1.0])
    assert res < 1e-6, (res, lam)


def test_minimax_refinement_reaches_the_trust_region_engines_optimum():
    """JONSWAP (DNV-RP-C205, Hs = 4 m, Tp = 8 s) on 0.4-3 rad/s at orders
    4 and 8, ``refine='minimax'``: at most the largest errors the
    trust-region engine of c248204 reached (4.016 and 0.149 dB, its
    ``benchmarks/targets22.py minimax`` figures) plus 1 %, and below the
    least-squares default's."""
    w = np.arange(40, 301) / 100
    S = gfs.waves.jonswap(w, Hs=4.0, Tp=8.0)
    for order, c248 in ((4, 4.016), (8, 0.149)):
        mm = gfs.fit_spectrum(w, S, order=order, refine="minimax")
        lsq = gfs.fit_spectrum(w, S, order=order)
        assert mm.score.max_db <= 1.01 * c248, (order, mm.score.max_db)
        assert mm.score.max_db < lsq.score.max_db
        assert np.all(mm.G.poles().real < 0) and np.all(mm.G.zeros().real < 0)
    # on other units the same optimum, to 1 % (Lawson's rounds alone ended
    # 7 % apart here: 0.213 dB, and 0.228 with omega x 1e3, S x 1e6)
    scaled = gfs.fit_spectrum(1e3 * w, 1e6 * S, order=8, refine="minimax")
    assert mm.order == 8    # the last of the loop
    assert scaled.score.max_db == pytest.approx(mm.score.max_db, rel=0.01)


def test_refine_filter_recovers_an_exact_filter_in_few_evaluations():
    G0 = (s + 0.5) / ((s + 1) * (s**2 + 0.2 * s + 4))
    w = np.logspace(-1.5, 1.5, 400)
    S = _spectrum(G0, w)
    res = gfs.algorithm.refine_filter([-2.0], [-3.0, -0.3 + 1.5j, -0.3 - 1.5j], 1.0,
                            w, S)
    assert res.accepted and res.after < 1e-6
    assert_roots_close(res.poles, ct.poles(G0), rtol=1e-5)
    assert res.nfev < 100          # vector fitting lands on it
    err = 10 * np.log10(np.abs(res.G(1j * w)) ** 2 / S)
    assert np.max(np.abs(err)) < 1e-6
    assert np.all(res.G.poles().real < 0) and np.all(res.G.zeros().real < 0)


def test_refine_filter_validates_max_steps():
    w = np.logspace(-1, 1, 20)
    with pytest.raises(ValueError, match="max_steps"):
        gfs.algorithm.refine_filter([], [-1.0], 1.0, w, 1 / (1 + w**2), max_steps=-1)


def test_a_swapped_loss_is_what_is_minimized():
    """A loss that weights only the lower half of the band makes the fit
    exact there (and only there)."""
    G0 = 1 / (s**2 + 0.5 * s + 1)
    w = np.logspace(-1, 1, 120)
    S = _spectrum(G0, w) * np.where(w > 1.2, 2.0, 1.0)   # a step above 1.2
    low = (w <= 1.2).astype(float)

    class LowerHalf(LogError):
        def __init__(self, ls):
            super().__init__(ls, np.where(low > 0, 1.0, 1e-6))

    ls = np.log(S)
    res = gfs.algorithm.refine_filter([], [-0.6 + 0.8j, -0.6 - 0.8j], 1.0, w, S,
                            loss=LowerHalf(ls), starts="given")
    e = 10 * np.log10(gfs.filter_spectrum(res.G, w) / S)
    assert np.max(np.abs(e[low > 0])) < 1e-4
    assert np.max(np.abs(e[low == 0])) > 2.5       # the step is not fitted
