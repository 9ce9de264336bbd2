"""Band limits (issue 12 item 2): the extrapolation below the band, the
variance outside it, and the exact band integral behind fit.variance(band)."""

import numpy as np
import pytest
import control as ct
from scipy import integrate

import gfs_control as gfs
from ._util import fit_and_warnings

s = ct.tf("s")


_fit = fit_and_warnings


@pytest.mark.parametrize("G", [
    1 / (s + 1), (s + 2) / ((s + 1) * (s + 5)), 1 / (s**2 + 0.1 * s + 1),
    (s**2 + 0.3 * s + 4) / ((s**2 + 0.02 * s + 1) * (s + 2)), 1 / (s + 1)**3,
    (2 * s + 1) / (s + 3),                                   # biproper
], ids=["first", "lead", "resonance", "notch+peak", "triple", "biproper"])
@pytest.mark.parametrize("band", [(0.0, 1.0), (0.5, 3.0), (0.9, 1.1),
                                  (2.0, np.inf)])
def test_band_power_is_the_integral(G, band):
    A, B, C, D = (np.asarray(m, dtype=float) for m in ct.ssdata(ct.ss(G)))
    lo, hi = band
    got = gfs.algorithm.band_power(A, B, C, D, [lo, hi])[0]
    if np.isinf(hi) and D.item() != 0:
        assert got == np.inf
        return
    def f(w):
        return gfs.filter_spectrum(G, np.atleast_1d(w))[0]
    pts = [p for p in (0.95, 1.0, 1.05) if lo < p < hi]
    truth = integrate.quad(f, lo, hi, limit=500,
                           points=pts if np.isfinite(hi) else None)[0]
    assert got == pytest.approx(truth, rel=1e-7)


def test_band_power_splits_like_separate_bands():
    # one call over several edges gives each band as a call of its own
    G = (s + 2) / ((s + 1) * (s + 5) * (s**2 + 0.1 * s + 1))
    A, B, C, D = (np.asarray(m, dtype=float) for m in ct.ssdata(ct.ss(G)))
    edges = [0.0, 0.5, 0.5, 1.0, 3.0, np.inf]
    split = gfs.algorithm.band_power(A, B, C, D, edges)
    alone = [gfs.algorithm.band_power(A, B, C, D, e)[0] for e in zip(edges, edges[1:])]
    np.testing.assert_allclose(split, alone, rtol=1e-12)
    assert split[1] == 0.0
    np.testing.assert_allclose(split.sum(), np.pi * ct.norm(G, 2) ** 2,
                               rtol=1e-9)


def test_band_power_checks_its_band():
    with pytest.raises(ValueError, match="edges 0 <= e_0 <= e_1"):
        gfs.algorithm.band_power([[-1.0]], [[1.0]], [[1.0]], [[0.0]], [2.0, 1.0])


def test_flat_extrapolation_on_the_road_example():
    # the paper's Section V road (split power law, one-sided per cycle/m),
    # held level on request
    n, S = gfs.road.road_example(cycles=True)
    fit, warned = _fit(n, S, cycles=True, order=8, extrapolation="flat")
    assert fit.extrapolation == "flat" and not warned
    # within 3 dB of S(n_min) from n_min/100 to n_min, and the band fitted
    n_low = np.geomspace(n[0] / 100, n[0], 300)
    low_db = 10 * np.log10(fit.spectrum(2 * np.pi * n_low) / S[0])
    assert np.all(np.abs(low_db) <= 3.0)
    assert np.abs(fit.error_db()).max() < 1.0
    assert fit.score.error_db.size == n.size     # scored on the data
    assert any("held level" in note for note in fit.notes)
    # the variance: finite, and set by the band's level, not by a drift
    band = fit.variance((n[0], n[-1]))
    below = fit.variance((0.0, n[0]))
    assert below < 2 * S[0] * n[0] * 1.01       # at most 3 dB over S(n_min)
    assert fit.variance() < 4 * band
    # a pole near the band, not far below it
    assert np.min(np.abs(fit.G.poles())) > 2 * np.pi * n[0] / 10


@pytest.mark.parametrize("order, free_db", [(2, 1.46), (4, 0.49), (8, 0.04)])
def test_auto_on_the_road_follows_the_in_band_cost(order, free_db):
    # the paper's road with the defaults at or below 1.46/0.49/0.04 dB at
    # r = 2/4/8, the free figures of issue 21.  Holding it level below the
    # band is kept only where that costs at most max(0.05 dB, 10 %) in the
    # band over the free fit; the free filter polished to hold the level
    # within 3 dB (band.held_below) makes that 0.354 against 0.322 dB at
    # r = 4 and 0.038 against 0.026 at r = 8, where the flat search gave
    # 0.445 and 0.072.  Otherwise (r = 2: 1.24 against 1.12) the free fit is
    # returned, with the share of its variance below the band
    n, S = gfs.road.road_example(cycles=True)
    fit, warned = _fit(n, S, cycles=True, order=order)
    free, _ = _fit(n, S, cycles=True, order=order, extrapolation="free")
    flat, _ = _fit(n, S, cycles=True, order=order, extrapolation="flat")
    e_fit, e_free, e_flat = (np.abs(f.error_db()).max()
                             for f in (fit, free, flat))
    assert e_fit <= free_db + 0.005
    allowed = max(0.05, 0.1 * e_free)
    assert e_fit <= e_free + allowed
    if fit.extrapolation == "flat":
        assert not warned and e_fit <= e_flat + 1e-9
        # the promise: within 3 dB of S(n_min) from n_min / 100 to n_min
        g = np.geomspace(n[0] / 100, n[0], 200)
        level = np.full(g.size, S[0])
        assert np.max(np.abs(fit.error_db(g, level))) <= 3.0
        assert "held level below the band" in fit.notes[0]
        return
    assert fit.extrapolation == "free"
    np.testing.assert_allclose(fit.error_db(), free.error_db(), atol=1e-9)
    below = fit.variance((0.0, n[0])) / fit.variance()
    assert len(warned) == 1
    assert "would cost" in warned[0] and f"{below:.0%} of fit.variance()" \
        in warned[0]
    assert fit.notes[0] == warned[0]
    # the level was refused for its cost: the better held candidate (the
    # flat search's or the polished free filter) costs more than allowed
    # (the warning rounds to 3 digits, as these bounds are rounded here)
    cost = float(warned[0].split("would cost ")[1].split(" dB")[0])
    assert float(f"{e_free + allowed:.3g}") <= cost <= float(f"{e_flat:.3g}")


def test_auto_keeps_flat_where_it_costs_nothing():
    # ISO 8608 class C at order 4: level below the band at 0.047 dB in the
    # band against 3e-4 dB free (within max(0.05 dB, 10 %))
    n = np.logspace(-2, 1, 100)
    S = gfs.road.iso8608_psd(n, "C")
    fit, warned = _fit(n, S, cycles=True, order=4)
    free, _ = _fit(n, S, cycles=True, order=4, extrapolation="free")
    assert fit.extrapolation == "flat" and not warned
    cost = np.abs(fit.error_db()).max() - np.abs(free.error_db()).max()
    assert 0 < cost <= max(0.05, 0.1 * np.abs(free.error_db()).max())
    assert "held level below the band" in fit.notes[0]


@pytest.mark.parametrize("G0, w", [
    ((s + 2) / (s + 1), np.linspace(1, 60, 200)),        # rises to the bottom
    (1 / (s**2 + 0.2 * s + 1), np.logspace(-1, 1, 80)),
    (1 / ((s + 0.1) * (s + 1)), np.logspace(-2, 2, 100)),
])
def test_exact_spectra_come_back_exact_with_the_default(G0, w):
    # (4 + w^2)/(1 + w^2) on w = 1..60 lost 0.48 dB to the flat extension
    order = len(ct.ss(G0).A)
    fit, warned = _fit(w, gfs.filter_spectrum(G0, w), order=order)
    assert fit.extrapolation == "free" and not warned
    assert np.abs(fit.error_db()).max() <= 1e-6


def test_free_extrapolation_warns_when_the_variance_lies_below():
    n, S = gfs.road.road_example(cycles=True)
    fit, warned = _fit(n, S, cycles=True, order=8, extrapolation="free")
    assert fit.extrapolation == "free"
    outside = 1 - fit.variance((n[0], n[-1])) / fit.variance()
    assert outside > 0.5
    assert len(warned) == 1 and f"sets {outside:.0%} of fit.variance()" \
        in warned[0]
    assert "fit.variance(band)" in warned[0]
    assert any("lies outside the data band" in note for note in fit.notes)
    # the paper's recipe is left free (its DFT grid is the paper's)
    assert gfs.paper_recipe()["extrapolation"] == "free"


def test_auto_leaves_flat_and_falling_spectra_free():
    w = np.logspace(-1, 1, 60)
    for G in (1 / (s + 1), s / (s**2 + 0.5 * s + 1)):   # flat, zero at 0
        fit, warned = _fit(w, gfs.filter_spectrum(G, w), order=2)
        assert fit.extrapolation == "free" and not warned
    # a positive sample at omega = 0 gives the level there: nothing added
    w0 = np.r_[0.0, w]
    fit, _ = _fit(w0, 1 / w0.clip(0.05)**2, order=2)
    assert fit.extrapolation == "free"


def test_extrapolation_is_checked():
    w = np.logspace(-1, 1, 20)
    with pytest.raises(ValueError, match="extrapolation must be one of"):
        gfs.fit_spectrum(w, 1 / w**2, extrapolation="const")


def test_scale_invariance_with_the_flat_extrapolation():
    n, S = gfs.road.road_example(cycles=True)
    a = gfs.fit_spectrum(n, S, cycles=True, order=4, extrapolation="flat")
    b = gfs.fit_spectrum(n * 1e3, S * 1e-5, cycles=True, order=4,
                         extrapolation="flat")
    assert b.extrapolation == a.extrapolation == "flat"
    # the same fit, to the refinement's stopping tolerance
    np.testing.assert_allclose(b.error_db(), a.error_db(), atol=1e-4)


def test_simulate_profile_and_ride_study_take_the_fit():
    n, S = gfs.road.road_example(cycles=True)
    fit = gfs.fit_spectrum(n, S, cycles=True, order=4, extrapolation="flat")
    prof = gfs.simulate_profile(fit, length=100.0, spacing=0.5, seed=0)
    assert prof.intensity == fit.noise_intensity == 0.5
    assert prof.variance == pytest.approx(fit.variance(), rel=1e-9)
    np.testing.assert_allclose(prof.spectrum(n), fit.spectrum(2 * np.pi * n),
                               rtol=1e-9)
    with pytest.raises(ValueError, match="psd='two-sided' contradicts"):
        gfs.simulate_profile(fit, 100.0, 0.5, psd="two-sided")
    # a fit per rad/m: its own intensity (pi), the same profile statistics
    # as the bare filter of the per-cycle fit with q = 1/2
    rad = gfs.fit_spectrum(2 * np.pi * n, S / (2 * np.pi), order=4,
                           extrapolation="flat")
    assert rad.noise_intensity == np.pi
    study_fit = gfs.ride_study(fit, 20.0)
    study_rad = gfs.ride_study(rad, 20.0)
    study_bare = gfs.ride_study(fit.G, 20.0)
    np.testing.assert_allclose(study_fit.rms, study_bare.rms, rtol=1e-9)
    np.testing.assert_allclose(study_rad.rms, study_fit.rms, rtol=1e-6)


def test_no_unit_hint_on_the_families_own_outputs():
    # correct inputs never get a hint: wave spectra fall like omega^-5 (not
    # an amplitude spectrum), and no peak position tells Hz from rad/s
    w = np.arange(20, 301) / 100
    n = np.logspace(-2, 1, 100)
    wa = np.logspace(-3, 1, 100)
    cases = [(w, gfs.waves.jonswap(w, Hs=3.0, Tp=9.0), {}),
             (w, gfs.waves.pierson_moskowitz(w, Hs=4.0, Tp=8.0), {}),
             (n, gfs.road.iso8608_psd(n, "C"), dict(cycles=True)),
             (*gfs.road.road_example(), {}),
             (wa, gfs.wind.kaimal(wa, sigma=1.0, L=340.2, V=10.0), {})]
    for w_, S_, kw in cases:
        fit, _ = _fit(w_, S_, order=4, **kw)
        assert not any("S**2" in m or "cycles=True" in m or "10**(S/10)" in m
                       for m in fit.notes), fit.notes


def test_level_held_with_the_prior_the_free_fit_kept():
    # Dodds-Robson with waviness 2.5 / 1.5: the slope omega^-1.5 at the top
    # of the band lies between relative degrees 0 and 1, and the road rises
    # towards the bottom of its band.  The search on the samples held level
    # is made with the relative degree the free fit kept (the level below
    # the band does not change the top of it), and says so
    n = np.logspace(-2, 1, 100)
    S = gfs.road.dodds_robson(n, c=1e-6, n0=1 / (2 * np.pi), w1=2.5, w2=1.5)
    fit, _ = _fit(2 * np.pi * n, S, order=8)
    free, _ = _fit(2 * np.pi * n, S, order=8, extrapolation="free")
    assert fit.extrapolation == "flat"
    assert any("between relative degrees" in note and "both fitted" in note
               for note in free.notes)
    kept = [note for note in fit.notes if "as the free fit kept" in note]
    assert len(kept) == 1
    assert f"fitted with {free.relative_degree}," in kept[0]
    assert fit.relative_degree == free.relative_degree
    # and it costs what extrapolation='auto' allows over the free fit
    assert fit.score.max_db <= free.score.max_db + max(0.05, 0.1 * free.score.max_db)


def test_level_held_without_a_search_where_it_costs_little(monkeypatch):
    # the paper's road at r = 8: the free filter polished to hold the level
    # (band.held_below) is within max(0.05 dB, 10 %) of the free fit, so it
    # is returned as it is, and the search on the extended samples is not
    # run (the free fit's searches are the only ones)
    from gfs_control.selection import OrderSearch
    runs = []
    run = OrderSearch.run
    monkeypatch.setattr(OrderSearch, "run",
                        lambda self: runs.append(self.samples.n_below)
                        or run(self))
    n, S = gfs.road.road_example(cycles=True)
    fit, warned = _fit(n, S, cycles=True, order=8)
    assert runs and not any(runs)        # no search on extended samples
    monkeypatch.setattr(OrderSearch, "run", run)
    free, _ = _fit(n, S, cycles=True, order=8, extrapolation="free")
    smp = gfs.algorithm.prepare_samples(2 * np.pi * n, S)
    flat = gfs.algorithm.extend_below(smp, "flat")
    from gfs_control.pipeline.band import held_below
    held = held_below(free._roots, flat, gfs.algorithm.Scorer(smp.w, smp.s),
                      free.score.max_db)
    np.testing.assert_allclose(np.sort_complex(fit._roots.poles),
                               np.sort_complex(held.poles), rtol=1e-12)
    np.testing.assert_allclose(fit._roots.gain, held.gain, rtol=1e-12)
    e, e0 = fit.score.max_db, free.score.max_db
    assert e0 < e <= e0 + max(0.05, 0.1 * e0) and not warned
    assert any("no search on the extended samples" in note
               for note in fit.notes)
    # with order=None the search runs: the order is decided on its samples
    runs.clear()
    monkeypatch.setattr(OrderSearch, "run",
                        lambda self: runs.append(self.samples.n_below)
                        or run(self))
    _fit(n, S, cycles=True)
    assert any(runs)


def test_held_filter_is_not_called_relocated():
    # the paper's road without the refinement, order=None: the search on the
    # samples held level keeps the filter of a relocated basis (order 4),
    # which the free filter polished to hold the level then replaces; the
    # notes name the polished filter, and no relocation
    n, S = gfs.road.road_example(cycles=True)
    fit, _ = _fit(n, S, cycles=True, refine=False)
    assert fit.extrapolation == "flat" and fit.order == 4
    assert any("the free filter, polished on the data" in note
               for note in fit.notes)
    assert not any("basis relocated" in note for note in fit.notes)


def test_free_fit_returned_names_the_order_for_its_variance():
    # Dodds-Robson 2.5 / 1.5 at order 1: the level held below the band costs
    # too much, the free fit is returned, and its variance over the band is
    # more than 20 % off the samples' integral.  The order its warning names
    # is searched only once the free fit is the one returned (a fit held
    # level may replace it), and that order's fit is within 20 %: no warning
    n = np.logspace(-2, 1, 100)
    S = gfs.road.dodds_robson(n, c=1e-6, n0=1 / (2 * np.pi), w1=2.5, w2=1.5)
    fit, warned = _fit(2 * np.pi * n, S, order=1)
    assert fit.extrapolation == "free" and not hasattr(fit, "_pending_hint")
    text = [t for t in warned if "integral of the samples" in t]
    assert len(text) == 1 and "would bring them within 20%" in text[0]
    hint = int(text[0].split("; order ")[1].split()[0])
    assert hint > 1
    better, warned_n = _fit(2 * np.pi * n, S, order=hint)
    assert not [t for t in warned_n if "integral of the samples" in t]


def test_no_generic_start_beside_the_free_fit_held_level(monkeypatch):
    # Dodds-Robson 3 / 2 at r = 4 rises towards the bottom of its band: the
    # search on the samples extended below it runs beside the free fit, whose
    # filter held level competes with it and had the generic start on the
    # data; that search makes none.  With extrapolation='flat' (no free fit)
    # or refine='minimax' it does
    from gfs_control.selection import OrderSearch
    calls = []
    refined = OrderSearch._refined

    def record(self, cand, starts, target):
        calls.append((self.samples.n_below > 0, starts))
        return refined(self, cand, starts, target)

    monkeypatch.setattr(OrderSearch, "_refined", record)
    n = np.logspace(-2, 1, 100)
    S = gfs.road.dodds_robson(n, c=1e-6, n0=1 / (2 * np.pi), w1=3.0, w2=2.0)
    _fit(n, S, cycles=True, order=4)
    assert (True, "given") in calls and (False, "generic") in calls
    assert (True, "generic") not in calls
    for kw in (dict(extrapolation="flat"), dict(refine="minimax")):
        calls.clear()
        _fit(n, S, cycles=True, order=4, **kw)
        assert (True, "generic") in calls, kw
