"""Issue 10, as properties (hypothesis): scale invariance, the automatic
order meets ``tol_db``, the refinement never makes a fit worse, and no
warning escapes.  The reproducers themselves are in ``test_trust.py``."""

import warnings

import numpy as np
import pytest
import control as ct
from hypothesis import HealthCheck, given, settings, strategies as st

import gfs_control as gfs
from ._util import fit_and_warnings, max_db_error
from .test_properties import filters

# road spectra fitted with the defaults: the free fit is kept where holding
# the level below the band costs in-band error, and says how much of its
# variance lies below the band (tests/test_band.py checks those warnings)
pytestmark = pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning",
)


OMEGA = np.logspace(-2, 2, 120)
SETTINGS = dict(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])


def rational():
    """An exact rational spectrum's factor: stable, minimum-phase G0 of
    degree 1-6 and relative degree 0-4, roots over three decades."""
    return filters(max_order=6, max_relative_degree=4, decades=1.5,
                   gain_decades=3.0)


def _quiet(fn, *args, **kwargs):
    """fn(...), asserting that no warning escapes it."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn(*args, **kwargs)
    assert not caught, [f"{w.category.__name__}: {w.message}" for w in caught]
    return out


_ROAD = gfs.road.road_example()


@settings(max_examples=12, **SETTINGS)
@given(k=st.integers(-100, 100), m=st.integers(-12, 12))
def test_scale_invariance(k, m):
    """S * 10^k and omega * 10^m give the same fit (dB error), to the
    refinement's stopping tolerance."""
    w, S = _ROAD
    ref, ref_warned = fit_and_warnings(w, S, order=4)
    fit, warned = fit_and_warnings(w * 10.0**m, S * 10.0**k, order=4)
    # the same decisions (at order 4 the level held below the band, by the
    # free filter polished to hold it: band.held_below), the same warnings ...
    assert fit.extrapolation == ref.extrapolation == "flat"
    assert [t.split(":")[0] for t in warned] == [
        t.split(":")[0] for t in ref_warned]
    # ... and the same filter
    np.testing.assert_allclose(fit.error_db(), ref.error_db(), atol=1e-4)
    np.testing.assert_allclose(np.sort(np.abs(fit.G_ss.poles())),
                               np.sort(np.abs(ref.G_ss.poles())) * 10.0**m,
                               rtol=1e-3)


@settings(max_examples=12, **SETTINGS)
@given(G0=rational(), k=st.integers(-60, 60), m=st.integers(-6, 6))
def test_scale_invariance_of_exact_spectra(G0, k, m):
    S = gfs.filter_spectrum(G0, OMEGA)
    n = len(ct.poles(G0))
    ref = gfs.fit_spectrum(OMEGA, S, order=n)
    fit = _quiet(gfs.fit_spectrum, OMEGA * 10.0**m, S * 10.0**k, order=n)
    assert abs(fit.score.max_db - ref.score.max_db) < 1e-4 + 1e-3 * ref.score.max_db


@settings(max_examples=15, **SETTINGS)
@given(G0=rational())
def test_auto_order_meets_tol_db(G0):
    S = gfs.filter_spectrum(G0, OMEGA)
    fit = _quiet(gfs.fit_spectrum, OMEGA, S)       # no FitWarning either
    assert max_db_error(fit.G_ss, OMEGA, S) <= 1.0
    assert fit.score.max_db <= 1.0
    assert np.all(fit.G_ss.poles().real < 0)
    assert np.all(ct.zeros(fit.G_ss).real < 0)


# an order too low for G0 may leave a slow pole below the band, and say so
# (any other warning is an error, by the test configuration)
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning",
    # an order too low, or a dB fit of chi-square scatter, misses the variance
    "ignore:the filter's variance over the data band:gfs_control.FitWarning")
@settings(max_examples=15, **SETTINGS)
@given(G0=rational(), r=st.integers(1, 6))
def test_defaults_never_worse_than_refine_false(G0, r):
    S = gfs.filter_spectrum(G0, OMEGA)
    plain = gfs.fit_spectrum(OMEGA, S, order=r, refine=False)
    fit = gfs.fit_spectrum(OMEGA, S, order=r)
    assert max_db_error(fit.G_ss, OMEGA, S) <= (
        max_db_error(plain.G_ss, OMEGA, S) + 0.01)
