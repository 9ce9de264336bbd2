"""Helpers shared by the tests."""

import warnings

import numpy as np


def assert_roots_close(actual, desired, rtol=1e-6, atol=0.0):
    """Same multiset of roots, each matched to its nearest partner."""
    a = list(np.asarray(actual, dtype=complex).ravel())
    d = np.asarray(desired, dtype=complex).ravel()
    assert len(a) == d.size, f"{len(a)} roots, expected {d.size}: {a} vs {d}"
    for r in d:
        k = int(np.argmin([abs(x - r) for x in a]))
        err = abs(a[k] - r)
        assert err <= atol + rtol * abs(r), f"root {r} matched by {a[k]} (err {err:.3g})"
        a.pop(k)


def sb10yd_filter(omega, S, order):
    """SLICOT SB10YD's fit of sqrt(S) (zero phase; stable, minimum phase),
    the peer the accuracy tests compare with, as a continuous StateSpace."""
    import control as ct
    import slycot
    w = np.asarray(omega, dtype=float)
    mag = np.sqrt(np.asarray(S, dtype=float))
    n, A, B, C, D = slycot.sb10yd(0, 1, w.size, mag, np.zeros_like(mag), w,
                                  int(order), 0.0)
    return ct.ss(A[:n, :n], B[:n], C[:, :n], D)


def max_db_error(G, omega, S):
    """max |10 log10(|G(j omega)|^2 / S)|, with python-control's response."""
    r = G.frequency_response(np.asarray(omega, dtype=float))
    return float(np.max(np.abs(10 * np.log10(np.abs(r.complex.ravel()) ** 2
                                             / np.asarray(S)))))


def fit_and_warnings(*args, **kwargs):
    """gfs.fit_spectrum, and the texts of the FitWarnings it raised."""
    import gfs_control as gfs

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit = gfs.fit_spectrum(*args, **kwargs)
    return fit, [str(c.message) for c in caught
                 if issubclass(c.category, gfs.FitWarning)]
