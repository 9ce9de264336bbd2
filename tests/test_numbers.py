"""The numbers a user takes from a correct filter: variances in the data's
units, the variance check, the band's shares, and the input checks that
guard them (issue "Right numbers by default")."""


import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from ._util import fit_and_warnings

s = ct.tf("s")


_fit = fit_and_warnings


# --------------------------------------------- one unit system per helper
_N = np.logspace(-2, 1, 100)                 # cycles/m
_W_SEA = np.arange(20, 301) / 100            # rad/s
_W_AIR = np.logspace(-3, 1, 100)             # rad/s
_GUST = dict(sigma=1.5, L=533.4, V=100.0)


def _helper_pairs():
    """(name, frequencies, density, flags) for every helper of road, wind
    and waves, each in its documented unit system."""
    n = _N
    yield "road_example", *gfs.road.road_example(), {}
    yield ("road_example(cycles=True)", *gfs.road.road_example(cycles=True),
           dict(cycles=True))
    yield "split_power_law", n, gfs.road.split_power_law(n), dict(cycles=True)
    yield ("integrated_white_noise", n, gfs.road.integrated_white_noise(n),
           dict(cycles=True))
    yield ("dodds_robson", n, gfs.road.dodds_robson(n, c=1e-6, n0=0.159,
                                                    w1=3.0, w2=2.0),
           dict(cycles=True))
    yield "iso8608_psd", n, gfs.road.iso8608_psd(n, "C"), dict(cycles=True)
    yield ("per_cycle_to_per_radian",
           *gfs.road.per_cycle_to_per_radian(n, gfs.road.iso8608_psd(n, "B")),
           {})
    yield ("spatial_to_temporal",
           *gfs.road.spatial_to_temporal(n, gfs.road.iso8608_psd(n, "B"), 20.0),
           dict(cycles=True))
    for comp in ("u", "w"):
        yield (f"dryden {comp}", _W_AIR,
               gfs.wind.dryden(_W_AIR, component=comp, **_GUST), {})
        yield (f"von_karman {comp}", _W_AIR,
               gfs.wind.von_karman(_W_AIR, component=comp, **_GUST), {})
    yield ("kaimal", _W_AIR, gfs.wind.kaimal(_W_AIR, sigma=1.0, L=340.2,
                                              V=10.0), {})
    f = _W_AIR / (2 * np.pi)
    yield ("kaimal(cycles=True)", f,
           gfs.wind.kaimal(f, sigma=1.0, L=340.2, V=10.0, cycles=True),
           dict(cycles=True))
    yield ("pierson_moskowitz", _W_SEA,
           gfs.waves.pierson_moskowitz(_W_SEA, Hs=4.0, Tp=8.0), {})
    yield "jonswap", _W_SEA, gfs.waves.jonswap(_W_SEA, Hs=4.0, Tp=8.0), {}


@pytest.mark.parametrize("name, x, S, flags", list(_helper_pairs()),
                         ids=[p[0] for p in _helper_pairs()])
def test_every_helper_pair_gives_its_variance_in_band(name, x, S, flags):
    # fitted with the documented flags, the filter's power over the band is
    # the trapezoid integral of S over it, in the helper's own units
    fit, _ = _fit(x, S, order=8, **flags)
    band = (float(x[0]), float(x[-1]))
    assert fit.variance(band) == pytest.approx(np.trapezoid(S, x), rel=0.02)


def test_the_quickstart_and_the_ride_study_in_the_right_units():
    # 7.75e-4 m^2 was 4.87e-3 (2 pi too large) when road_example() gave
    # omega in rad/m beside S per cycle/m; ride_study(fit, 20) was 1.163
    # m/s^2 against 0.464 for the bare per-cycle filter
    rad, _ = _fit(*gfs.road.road_example(), order=8)
    cyc, _ = _fit(*gfs.road.road_example(cycles=True), order=8, cycles=True)
    assert rad.variance() == pytest.approx(cyc.variance(), rel=0.01)
    band = rad.variance((2 * np.pi * 0.01, 2 * np.pi * 10.0))
    assert band == pytest.approx(cyc.variance((0.01, 10.0)), rel=0.01)
    np.testing.assert_allclose(gfs.ride_study(rad, 20.0).rms,
                               gfs.ride_study(cyc.G, 20.0).rms, rtol=1e-3)


# ------------------------------------------------------ the variance check
@pytest.mark.parametrize("order", [2, 4])
def test_jonswap_at_low_order_says_its_variance_is_off(order):
    # Hs = 3 m: m0 = Hs^2/16 = 0.5625 m^2 (DNV-RP-C205 3.5.5).  Both
    # filters miss tol_db (errors of 21 and 15 dB), so their exact power
    # over the band is compared with the samples' integral: the order-2
    # filter holds 0.72 times it, the order-4 one 1.4 times (a resonance
    # between two samples, 17 dB above the data, that the trapezoid rule on
    # the samples would not see: under that rule it is 1.1), and both warn
    # with both figures (issue 21)
    S = gfs.waves.jonswap(_W_SEA, Hs=3.0, Tp=9.0)
    fit, warned = _fit(_W_SEA, S, order=order)
    band = fit.variance((0.2, 3.0))
    data = np.trapezoid(S, _W_SEA)
    assert np.abs(fit.error_db()).max() > 1.0
    assert abs(band / data - 1) > 0.2
    text = [t for t in warned if "integral of the samples" in t]
    assert len(text) == 1
    assert f"{band:.4g}" in text[0] and f"{data:.4g}" in text[0]
    hint = int(text[0].split("; order ")[1].split()[0])
    assert hint > order
    # that order does bring them within 20 %
    better, _ = _fit(_W_SEA, S, order=hint)
    assert abs(better.variance((0.2, 3.0)) / data - 1) <= 0.2


def test_no_variance_warning_where_the_variances_agree():
    # an exact filter on a grid too coarse for its peak: the trapezoid rule
    # misses 23 % of the peak's power, the filter does not
    G0 = (s + 3) / (s**2 + 0.06 * s + 1)
    w = np.logspace(-2, 2, 100)
    fit, warned = _fit(w, gfs.filter_spectrum(G0, w), order=2)
    assert np.abs(fit.error_db()).max() < 1e-6 and not warned
    assert any("integral of the samples" in n for n in fit.notes)


def test_most_of_the_variance_outside_the_band_is_a_warning():
    # a spectrum rising into the bottom of its band, fitted free: the pole
    # lies far below and sets nearly all of fit.variance()
    w = np.logspace(-1, 1, 40)
    fit, warned = _fit(w, 1 / (1e-4 + w**2), order=1, extrapolation="free")
    below = fit.variance((0, 0.1)) / fit.variance()
    assert below > 0.5
    assert any(f"sets {below:.0%} of fit.variance()" in t for t in warned)


# -------------------------------------------------------------- inputs
def test_a_row_or_a_column_is_one_spectrum():
    w = np.logspace(-1, 1, 30)
    S = (4 + w**2) / (1 + w**2)
    ref = gfs.fit_spectrum(w, S, order=1)
    for shaped in (S[None, :], S[:, None]):
        fit = gfs.fit_spectrum(w, shaped, order=1)
        assert isinstance(fit, gfs.SpectrumFit) and fit.G_ss.ninputs == 1
        np.testing.assert_array_equal(fit.spectrum(), ref.spectrum())


def test_negative_samples_are_named_in_the_notes():
    w = np.logspace(-1, 1, 30)
    S = (4 + w**2) / (1 + w**2)
    S[7] = -0.25
    fit = gfs.fit_spectrum(w, S, order=1)
    note = [n for n in fit.notes if "negative" in n]
    assert len(note) == 1
    assert "1 sample(s)" in note[0] and "S = -0.25" in note[0]
    assert f"omega = {w[7]:.4g}" in note[0]
    assert np.isnan(fit.error_db()[7])


@pytest.mark.parametrize("band, found", [
    ((True, 2), "(True, 2)"), ({0.1, 1.0}, "{"), ("0.1 1", "'0.1 1'"),
    ((1.0,), "(1.0,)"), ((2.0, 1.0), "(2.0, 1.0)"), ((-1, 1), "(-1, 1)"),
    ((np.nan, 1), "nan"), ((0.1, "1"), "'1'"),
])
def test_variance_band_is_checked_and_named(band, found):
    w = np.logspace(-1, 1, 30)
    fit = gfs.fit_spectrum(w, 1 / (1 + w**2), order=1)
    with pytest.raises(ValueError, match=r"band must be a pair \(lo, hi\)") \
            as err:
        fit.variance(band=band)
    assert f"band={band!r}"[:12] in str(err.value) and found in str(err.value)


@pytest.mark.parametrize("scale", [1e300, 1e-300])
def test_no_numpy_warning_at_extreme_scales(scale):
    # pytest turns every warning into an error here
    w = np.logspace(-1, 1, 40)
    fit = gfs.fit_spectrum(w, scale * (4 + w**2) / (1 + w**2), order=1)
    assert np.abs(fit.error_db()).max() < 1e-6
    assert fit.variance((0.1, 1.0)) > 0 and "SpectrumFit" in repr(fit)


def test_no_numpy_warning_on_a_wave_spectrum_from_omega_zero():
    w = np.linspace(0.0, 3.0, 301)
    S = gfs.waves.pierson_moskowitz(w, Hs=4.0, Tp=8.0)
    fit, _ = _fit(w, S, order=4)
    assert np.all(fit.G.poles().real < 0)


@pytest.mark.parametrize("N", [100, 300, 1500, 5000])
def test_a_sharp_resonance_is_recovered_at_any_sampling(N):
    # damping 7.5e-4: at N = 1500 the samples near the peak lie 4.6e-3
    # apart, wider than its half-power width 3e-3 (was 0.52 dB off)
    G0 = 2 / (s**2 + 3e-3 * s + 4)
    w = np.logspace(-0.5, 1, N)
    fit = gfs.fit_spectrum(w, gfs.filter_spectrum(G0, w), order=2)
    assert np.abs(fit.error_db()).max() <= 1e-3
    np.testing.assert_allclose(np.sort_complex(fit.G.poles()),
                               np.sort_complex(G0.poles()), rtol=1e-6)
    dense = np.linspace(1.99, 2.01, 2001)      # between the samples too
    np.testing.assert_allclose(fit.spectrum(dense),
                               gfs.filter_spectrum(G0, dense), rtol=1e-3)


@pytest.mark.parametrize("G0", [
    (s + 0.5) / ((s + 0.1) * (s**2 + 0.01 * s + 1)),
    (s**2 + 0.002 * s + 0.25) / ((s**2 + 0.02 * s + 1) * (s + 2)),
])
def test_rational_start_recovers_poles_and_zeros(G0):
    from gfs_control.pipeline._rational import rational_start
    w = np.logspace(-2, 2, 400)
    S = gfs.filter_spectrum(G0, w)
    n = len(G0.poles())
    r = rational_start(w, S, n, n - len(G0.zeros()))
    assert r is not None and r.is_stable_minimum_phase()
    np.testing.assert_allclose(np.sort_complex(r.poles),
                               np.sort_complex(G0.poles()), rtol=1e-6)
    np.testing.assert_allclose(np.sort_complex(r.zeros),
                               np.sort_complex(G0.zeros()), rtol=1e-6)


def test_a_floor_about_to_level_the_spectrum_off_is_recovered():
    # 1/(w^2 + a^2) + 1e-4 on a linear grid to 50 rad/s: the top slope
    # (omega^-1.75) reads relative degree 1, the spectrum is biproper
    w = np.linspace(0, 50, 512)[1:]
    S = 1 / (w**2 + 4.0) + 1e-4
    fit = gfs.fit_spectrum(w, S)
    assert fit.order == 1 and np.abs(fit.error_db()).max() <= 1e-6
    np.testing.assert_allclose(fit.G.poles(), [-2.0], rtol=1e-6)
