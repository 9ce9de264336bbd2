"""Each stage of fit_spectrum on its own (issue 10's design): samples,
priors, basis, coefficients, positive summand, factor and reduce, assembly,
refinement, the order search and the one scoring function."""

import warnings

import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from gfs_control.selection import OrderSearch
from ._util import assert_roots_close

s = ct.tf("s")
W = np.logspace(-2, 2, 80)


def _pipeline(G0, w=W, order=None, **kw):
    """The stages by hand, as fit_spectrum runs them."""
    S = gfs.filter_spectrum(G0, w)
    opts = gfs.algorithm.check_options(order=order, **kw)
    smp = gfs.algorithm.prepare_samples(w, S)
    lam = gfs.algorithm.check_lam(opts.lam, smp)
    pri = gfs.algorithm.choose_prior(smp, opts.prior, lam)
    basis = gfs.algorithm.choose_basis(smp, pri.s_fit, lam, opts)
    est = gfs.algorithm.estimate(smp, pri.s_fit, basis, lam, opts)
    notes = []
    pr = gfs.algorithm.positive_summand(est, opts.positivity, notes)
    red = gfs.algorithm.factor_and_reduce(est, pr, opts.reduction, opts.positivity)
    return S, opts, smp, lam, pri, est, pr, red, notes


def test_prepare_samples_normalizes_by_powers_of_two():
    w = np.array([3.0, 0.0, 12.0, 6.0])
    S = np.array([1e-8, 4e-8, 2e-8, 3e-8])
    smp = gfs.algorithm.prepare_samples(w, S + 0.5j)        # imaginary part: noise
    assert np.all(np.diff(smp.omega) > 0) and smp.omega[0] == 0.0
    for scale in (smp.w_scale, smp.s_scale):
        assert np.log2(scale) == np.round(np.log2(scale))
    np.testing.assert_array_equal(smp.w * smp.w_scale, smp.omega)  # exact
    np.testing.assert_array_equal(smp.s * smp.s_scale, smp.S)
    assert 0.5 < np.exp(np.mean(np.log(smp.w[1:]))) < 2.0
    assert smp.S[0] == 4e-8                      # sorted with its frequency


def test_prepare_samples_drops_a_zero_of_the_spectrum():
    S = gfs.filter_spectrum(1 / (s + 1), W)
    S[10] *= 1e-20                                # 200 dB below its neighbours
    smp = gfs.algorithm.prepare_samples(W, S)
    assert smp.n_zeroed == 1 and smp.s[10] == 0 and smp.S[10] == S[10]
    S[10] *= 1e8                                  # 120 dB: a level, kept
    assert gfs.algorithm.prepare_samples(W, S).n_zeroed == 0


def test_check_options_resolves_auto():
    opts = gfs.algorithm.check_options()
    assert (opts.method, opts.positivity, opts.reduction, opts.refine) == (
        "lstsq", "constrained", "stochastic", "lsq")
    with pytest.raises(ValueError, match="method='dft' needs an FIR basis"):
        gfs.algorithm.check_options(method="dft")


def test_check_lam_default_and_band():
    smp = gfs.algorithm.prepare_samples(W * 8.0, np.ones(W.size))
    assert gfs.algorithm.check_lam(None, smp) * smp.w_scale == pytest.approx(8.0)
    assert gfs.algorithm.check_lam(8.0, smp) == 8.0 / smp.w_scale
    with pytest.raises(ValueError, match="within 6 decades of the band"):
        gfs.algorithm.check_lam(1e-9, smp)


def test_choose_prior_detected_explicit_and_ambiguous():
    smp = gfs.algorithm.prepare_samples(W, gfs.filter_spectrum(1 / (s + 1) ** 2, W))
    pri = gfs.algorithm.choose_prior(smp, "auto", 1.0)
    assert pri.r == 2 and not pri.explicit and not pri.ambiguous
    # S / |W|^2 is flat at the top of the band
    assert abs(np.log10(pri.s_fit[-1] / pri.s_fit[-5])) < 0.01
    chi = gfs.road.convergence_factor(0.3)
    ex = gfs.algorithm.choose_prior(smp, chi, 1.0)
    assert ex.explicit and ex.r == 0
    assert_roots_close(ex.roots.poles * smp.w_scale, [-0.3])
    between = gfs.algorithm.prepare_samples(W, 1 / (1 + W**2) ** 0.7)   # omega^-1.4
    assert [p.r for p in gfs.algorithm.prior_choices(between, "auto", 1.0)] == [0, 1]


def test_choose_basis_default_and_given():
    S, opts, smp, lam, pri, *_ = _pipeline(1 / (s + 1))
    b = gfs.algorithm.choose_basis(smp, pri.s_fit, lam, opts)
    assert len(b) == 16                        # 4 poles per decade
    given = gfs.fir(5)
    assert gfs.algorithm.choose_basis(smp, pri.s_fit, lam,
                            gfs.algorithm.check_options(basis=given)) is given


def test_estimate_lstsq_and_dft():
    G0 = (s + 2) / (s + 1)
    S, opts, smp, lam, pri, est, *_ = _pipeline(G0)
    th = gfs.algorithm.omega_to_theta(smp.w, lam)
    H = gfs.algorithm.spectral_summand(est.basis, est.coefficients)
    np.testing.assert_allclose(gfs.algorithm.summand_spectrum(H, th), pri.s_fit,
                               rtol=1e-3)
    dft = gfs.algorithm.estimate(smp, pri.s_fit, gfs.fir(20), lam,
                       gfs.algorithm.check_options(method="dft", basis=gfs.fir(20)))
    assert dft.method == "dft" and dft.th_ls.size == gfs.algorithm.dft_grid_size(20) + 1


def test_positive_summand_fixes_and_says_so():
    S, opts, smp, lam, pri, est, pr, red, notes = _pipeline(1 / (s + 1))
    assert gfs.algorithm.is_positive_real(pr.H, floor=est.margin)
    w = W
    smp4 = gfs.algorithm.prepare_samples(w, w**4)        # rising: not PR unfixed
    est4 = gfs.algorithm.estimate(smp4, smp4.s, gfs.algorithm.default_basis(smp4.w, 1.0, S=smp4.s),
                        1.0, gfs.algorithm.check_options())
    notes4 = []
    fix = gfs.algorithm.positive_summand(est4, "constrained", notes4)
    assert fix.scheme in ("constrained", "lift") and notes4
    assert gfs.algorithm.spectrum_minimum(fix.H).value > 0
    with pytest.raises(gfs.NotPositiveRealError, match="ω = ∞"):
        gfs.algorithm.positive_summand(est4, "raise", [])


@pytest.mark.parametrize("reduction", ["stochastic", "summand"])
def test_factor_and_reduce_truncations(reduction):
    G0 = 1 / ((s + 0.1) * (s + 3))
    *_, red, _ = _pipeline(G0, reduction=reduction)
    assert red.nmax >= 2
    for n in (1, 2):
        g, H = red.g_hat(n)
        assert g.order == n and g.is_stable_minimum_phase()
        assert gfs.algorithm.is_positive_real(H)


def test_assemble_puts_the_relative_degree_back():
    G0 = 1 / ((s + 0.1) * (s + 3))
    S, opts, smp, lam, pri, est, pr, red, notes = _pipeline(G0)
    scorer = gfs.algorithm.Scorer(smp.w, smp.s)
    out = gfs.algorithm.assemble(lambda m: red.g_hat(m)[0], pri, 2, scorer)
    assert pri.r == 2
    assert len({r.relative_degree for r in out}) == len(out)
    best = min(out, key=lambda r: scorer(r).key)
    assert best.relative_degree == 2 and scorer(best).max_db < 0.05


def test_refine_stage_against_the_samples():
    G0 = (s + 2) / (s + 1)
    S, opts, smp, lam, pri, est, pr, red, notes = _pipeline(G0)
    start = gfs.algorithm.Roots([-1.5], [-0.8], 1.2)
    roots, res, _ = gfs.algorithm.refine_stage(start, smp, pri, opts,
                                     (None, None, None), lambda: ([], []))
    scorer = gfs.algorithm.Scorer(smp.w, smp.s)
    assert scorer(roots).max_db < 1e-6 < scorer(start).max_db
    assert_roots_close(roots.poles * smp.w_scale, [-1.0], rtol=1e-6)


def test_scorer_measures_and_gain():
    w = np.r_[0.0, np.logspace(-1, 1, 20)]
    S = 4 / (1 + w**2)
    scorer = gfs.algorithm.Scorer(w, S)
    sc = scorer(gfs.algorithm.Roots([], [-1.0], 2.0))
    assert sc.max_db < 1e-12 and sc.error_db.shape == w.shape
    off = scorer(gfs.algorithm.Roots([], [-1.0], 2.0 * 10 ** 0.05))   # +1 dB everywhere
    assert off.max_db == pytest.approx(1.0) and off.rms_db == pytest.approx(1.0)
    assert scorer.fit_gain(gfs.algorithm.Roots([], [-1.0], 5.0)).gain == pytest.approx(2.0)
    noisy = gfs.algorithm.Scorer(w, S, noisy=True)
    assert noisy(gfs.algorithm.Roots([], [-1.0], 2.0)).key[0] == sc.rms_db


def test_order_search_stops_at_the_smallest_order_within_tol():
    G0 = 1 / ((s + 0.1) * (s + 3) * (s + 30))
    S, opts, smp, lam, pri, est, pr, red, notes = _pipeline(G0)
    scorer = gfs.algorithm.Scorer(smp.w, smp.s)
    search = OrderSearch(red, smp, pri, opts, scorer, (None, None, None))
    best = search.run()
    assert best.roots.order == 3 and best.score.max_db <= 1.0
    assert search.missed is None
    assert all(search.tol_error(search.at(n)) > 1.0 for n in (1, 2)
               if n in search.tried)


def test_prior_above_the_order_not_searched(monkeypatch):
    # Pierson-Moskowitz falls like omega^-5 at the top of the band: between
    # relative degrees 2 and 3.  An order-2 filter has relative degree 2 at
    # most, so only that prior is searched; at order 4 both are
    w = np.arange(40, 301) / 100
    S = gfs.waves.pierson_moskowitz(w, Hs=4.0, Tp=8.0)
    import gfs_control.fitting as fitting
    priors = []
    search = fitting._search

    def counted(smp, opts, lam_n, pri, *a, **k):
        priors.append(pri.r)
        return search(smp, opts, lam_n, pri, *a, **k)

    monkeypatch.setattr(fitting, "_search", counted)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gfs.FitWarning)
        fit = gfs.fit_spectrum(w, S, order=2)
        assert priors == [2]
        assert any("relative degrees 2 and 3: fitted with 2, the other "
                   "exceeds order 2" in n for n in fit.notes), fit.notes
        assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)
        assert len(fit.G.poles()) - len(fit.G.zeros()) <= 2
        priors.clear()
        fit4 = gfs.fit_spectrum(w, S, order=4)
    assert sorted(priors) == [2, 3]
    assert any("both fitted" in n for n in fit4.notes), fit4.notes


def test_no_generic_start_after_a_refinement_within_generic_db(monkeypatch):
    # IEC 61400-1 Kaimal (class A, 12 m/s at 90 m) at order 8: the refined
    # GFS filter is within GENERIC_DB = 0.01 dB of every sample (but not
    # within GOOD_DB), so the generic start, which could gain at most that,
    # is not refined; with refine='minimax' it is
    from gfs_control.selection import GENERIC_DB
    from gfs_control.pipeline.refine import GOOD_DB
    calls = []
    refined = OrderSearch._refined

    def record(self, cand, starts, target):
        calls.append(starts)
        return refined(self, cand, starts, target)

    monkeypatch.setattr(OrderSearch, "_refined", record)
    w = np.logspace(-3, 1, 100)
    sigma, L = gfs.wind.kaimal_parameters(12.0, z_hub=90.0, I_ref=0.16)
    S = gfs.wind.kaimal(w, sigma=sigma, L=L, V=12.0)
    fit = gfs.fit_spectrum(w, S, order=8)
    assert GOOD_DB < fit.score.max_db <= GENERIC_DB
    assert calls == ["given"]
    calls.clear()
    mm = gfs.fit_spectrum(w, S, order=8, refine="minimax")
    assert "generic" in calls and mm.score.max_db <= fit.score.max_db
