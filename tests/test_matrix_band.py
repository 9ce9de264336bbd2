"""p x p fits outside the data band (issue 24, Build item 2): variance(band=),
extrapolation='flat', and the out-of-band note and warning, as for p = 1."""

import warnings

import numpy as np
import pytest
import control as ct

import gfs_control as gfs

mfs = gfs.algorithm.matrix_filter_spectrum


def _trapezoid_band(fit, lo, hi, points=40001):
    """``(q / pi) integral_lo^hi Re Phi_hat d omega`` (rad/unit) by the
    trapezoid rule in ``ln omega`` on a fine grid: the reference."""
    w = np.geomspace(lo, hi, points)
    Ph = np.real(fit.spectrum(w)) * w[:, None, None]
    return fit.noise_intensity / np.pi * np.trapezoid(Ph, np.log(w), axis=0)


@pytest.fixture(scope="module")
def coupled():
    # a 2 x 2 factor with cross-coupling, its poles inside the band
    w = np.logspace(-2, 2, 80)
    G0 = ct.ss([[-1.0, 0.0], [0.0, -3.0]], np.eye(2),
               [[1.0, 0.5], [0.0, 2.0]], np.zeros((2, 2)))
    return w, G0, gfs.fit_matrix_spectrum(w, mfs(G0, w), order=2)


def test_band_variance_against_trapezoid(coupled):
    w, G0, fit = coupled
    for lo, hi in [(0.1, 2.0), (0.01, 100.0), (1.0, 1.0 + 1e-3), (3.0, 50.0)]:
        got = fit.variance(band=(lo, hi))
        ref = _trapezoid_band(fit, lo, hi)
        assert got.shape == (2, 2) and np.array_equal(got, got.T)
        np.testing.assert_allclose(got, ref, rtol=1e-7,
                                   atol=1e-12 * np.abs(ref).max())
    # the whole axis is variance()
    np.testing.assert_allclose(fit.variance(band=(0, np.inf)), fit.variance(),
                               rtol=1e-12)
    # bands add up
    parts = [fit.variance(band=b) for b in ((0, 0.5), (0.5, 5), (5, np.inf))]
    np.testing.assert_allclose(sum(parts), fit.variance(), rtol=1e-12)


def test_band_variance_analytic_diagonal():
    # G0 = diag(1/(s + 1), 2/(s + 3)): integral_lo^hi of 1/(1 + w^2) is
    # arctan(hi) - arctan(lo), of 4/(9 + w^2) (4/3)(arctan(hi/3) - arctan(lo/3))
    w = np.logspace(-2, 2, 60)
    G0 = ct.ss(np.diag([-1.0, -3.0]), np.eye(2), np.diag([1.0, 2.0]),
               np.zeros((2, 2)))
    fit = gfs.fit_matrix_spectrum(w, mfs(G0, w), order=2)
    for lo, hi in [(0.0, 1.0), (0.5, 3.0), (2.0, np.inf)]:
        ref = np.diag([np.arctan(hi) - np.arctan(lo),
                       4 / 3 * (np.arctan(hi / 3) - np.arctan(lo / 3))])
        # to the fit's own accuracy (relative Frobenius error 2e-7)
        assert fit.relative_error() < 1e-6
        np.testing.assert_allclose(fit.variance(band=(lo, hi)), ref,
                                   rtol=1e-6, atol=1e-12)


def test_band_variance_cycles_and_two_sided():
    # cycles=True: the band in Hz, integral_lo^hi Phi(f) df; a two-sided
    # density (onesided=False) has twice the intensity and twice the power
    f = np.logspace(-3, 1, 60)
    G0 = ct.ss(-np.eye(2), [[1.0, 0.0], [0.5, 1.0]], np.eye(2), np.zeros((2, 2)))
    Phi = mfs(G0, 2 * np.pi * f)
    fit = gfs.fit_matrix_spectrum(f, Phi, order=2, cycles=True)
    ff = np.geomspace(0.01, 0.3, 40001)
    ref = np.trapezoid(Phi_f := mfs(G0, 2 * np.pi * ff).real, ff, axis=0)
    assert Phi_f.shape == (ff.size, 2, 2)
    np.testing.assert_allclose(fit.variance(band=(0.01, 0.3)), ref, rtol=1e-6)
    two = gfs.fit_matrix_spectrum(f, Phi, order=2, cycles=True, onesided=False)
    np.testing.assert_allclose(two.variance(band=(0.01, 0.3)), 2 * ref,
                               rtol=1e-6)


def test_band_variance_p1_agrees_with_scalar():
    # a 1 x 1 density matrix: the scalar fit's variance(band) as a 1 x 1 matrix
    w = np.logspace(-2, 2, 60)
    S = (4 + w ** 2) / ((1 + w ** 2) * (9 + w ** 2))
    one = gfs.fit_matrix_spectrum(w, S[:, None, None], order=2)
    siso = gfs.fit_spectrum(w, S, order=2)
    for band in [(0.0, 1.0), (0.1, 10.0), (0.3, np.inf)]:
        got = one.variance(band=band)
        assert got.shape == (1, 1)
        np.testing.assert_allclose(got[0, 0], siso.variance(band=band),
                                   rtol=1e-6)


def test_band_variance_biproper_and_unequal_channels():
    # D = diag(1, 1e-3): whole-axis rows infinite, a finite band finite;
    # channels 1e6 apart in power keep their cross term (polarization on
    # rows scaled to unit power)
    w = np.logspace(-2, 2, 80)
    G0 = ct.ss([[-1.0, 0.0], [0.0, -3.0]], np.eye(2),
               [[1.0, 0.5], [1e-3, 2e-3]], np.diag([1.0, 1e-3]))
    fit = gfs.fit_matrix_spectrum(w, mfs(G0, w), order=2)
    assert np.all(np.isinf(fit.variance(band=(1.0, np.inf))))
    got = fit.variance(band=(0.1, 10.0))
    ref = _trapezoid_band(fit, 0.1, 10.0)
    np.testing.assert_allclose(got, ref, rtol=1e-7)


@pytest.mark.parametrize("band", [(1.0,), (2.0, 1.0), (True, 1.0), "ab",
                                  (-1.0, 1.0), (np.inf, np.inf), (0, "1")])
def test_band_is_validated_as_for_p1(coupled, band):
    _, _, fit = coupled
    with pytest.raises(ValueError, match=r"band must be a pair .*band="):
        fit.variance(band=band)


def test_extrapolation_option_is_validated():
    w = np.logspace(-1, 1, 20)
    with pytest.raises(ValueError, match="extrapolation must be one of"):
        gfs.fit_matrix_spectrum(w, np.ones((20, 2)), extrapolation="level")
    with pytest.raises(ValueError, match="extrapolation='level' is not "
                       "available for p x p spectra"):
        gfs.fit_spectrum(w, np.ones((20, 2)), extrapolation="level")


@pytest.fixture(scope="module")
def road():
    n = np.logspace(-2, 1, 63)
    Phi = gfs.road.two_track_spectrum(
        n, gfs.road.split_power_law,
        lambda n: gfs.road.isotropic_coherence(n, 1.5))
    with warnings.catch_warnings(record=True) as free_w:
        warnings.simplefilter("always")
        free = gfs.fit_spectrum(n, Phi, order=12, cycles=True)
    with warnings.catch_warnings(record=True) as flat_w:
        warnings.simplefilter("always")
        flat = gfs.fit_spectrum(n, Phi, order=12, cycles=True,
                                extrapolation="flat")
    return n, Phi, (free, free_w), (flat, flat_w)


def test_two_track_road_free_warns_below_the_band(road):
    # the split law rises below 0.01 cycles/m and nothing holds the filter
    # there: most of the summed variance is set by its extrapolation
    n, Phi, (fit, caught), _ = road
    assert fit.extrapolation == "free"
    tot = np.trace(fit.variance())
    below = np.trace(fit.variance(band=(0, n[0]))) / tot
    above = np.trace(fit.variance(band=(n[-1], np.inf))) / tot
    assert below > 0.8 and above < 0.01
    texts = [str(c.message) for c in caught if c.category is gfs.FitWarning]
    assert len(texts) == 1
    assert texts[0].startswith(
        f"the filter's extrapolation sets {below + above:.0%} of "
        f"trace(fit.variance()): that share lies outside the data band "
        f"[0.01, 10] cycles/unit ({below:.0%} below it")
    assert any(x.startswith(f"{below + above:.0%} of trace(fit.variance()) "
                            "lies outside the data band") for x in fit.notes)
    # the power in the band is the samples' (trapezoid in ln n, 63 samples)
    data = np.trapezoid(np.real(Phi) * n[:, None, None], np.log(n), axis=0)
    np.testing.assert_allclose(fit.variance(band=(n[0], n[-1])), data,
                               rtol=0.03)


def test_two_track_road_flat_holds_the_level(road):
    n, Phi, _, (fit, caught) = road
    assert fit.extrapolation == "flat"
    assert not [c for c in caught if c.category is gfs.FitWarning]
    note = next(x for x in fit.notes if x.startswith("below the band"))
    assert "diag Phi = [0.0511, 0.0511] from 0.0001 to 0.01 cycles/unit" in note
    # the auto-spectra within 3 dB of Phi(n_min) two decades below the band,
    # and the coherence of the level held there
    g = 2 * np.pi * np.geomspace(1e-4, 1e-2, 30)
    err = fit.error_db(g, np.broadcast_to(Phi[0], (g.size, 2, 2)))
    assert np.max(np.abs(err)) < 3.0
    assert np.max(np.abs(fit.coherence(g)[:, 0, 1]
                         - gfs.algorithm.coherence_of(Phi[:1])[0, 0, 1])) < 0.05
    # the data band is fitted as well as free (issue 14's figures)
    assert np.nanmax(np.abs(fit.error_db())) <= 1.0
    assert np.max(fit.coherence_error()) <= 0.05
    assert fit.omega.size == n.size and fit.theta.size == n.size
    # the variance below the band is the level's: no more than it held
    # from n = 0 (trace 2 * 0.0511 * 0.01)
    held = 2 * Phi[0, 0, 0].real * n[0]
    assert 0.5 * held < np.trace(fit.variance(band=(0, n[0]))) < 1.5 * held


def test_mostly_in_band_does_not_warn(coupled):
    # poles well inside [0.01, 100]: under 1% outside, no note, no warning
    # (the pytest configuration turns any warning into an error)
    w, G0, fit = coupled
    again = gfs.fit_spectrum(w, mfs(G0, w), order=2)
    assert not [x for x in again.notes if "outside the data band" in x]
    # [1, 100]: about 30% outside, said in a note, no warning (free or
    # held level below)
    w = np.logspace(0, 2, 60)
    for ex in ("free", "flat"):
        f = gfs.fit_spectrum(w, mfs(G0, w), order=2, extrapolation=ex)
        assert f.extrapolation == ex
        [note] = [x for x in f.notes if "outside the data band" in x]
        share = int(note.split("%")[0])
        assert 20 <= share <= 40 and note.endswith("1% above it")
        assert note.startswith(f"{share}% of trace(fit.variance()) lies "
                               "outside the data band [1, 100] rad/unit")


def test_p1_note_as_the_scalar_one():
    # 13% of 1/(1 + w^2) lies outside [0.1, 10]: said by both, neither warns
    w = np.logspace(-1, 1, 40)
    S = 1 / (1 + w ** 2)
    one = gfs.fit_matrix_spectrum(w, S[:, None, None], order=1)
    siso = gfs.fit_spectrum(w, S, order=1)
    [a] = [x for x in one.notes if "outside the data band" in x]
    [b] = [x for x in siso.notes if "outside the data band" in x]
    assert a == b.replace("fit.variance()", "trace(fit.variance())")
