"""Helpers shared by the tests."""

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
