"""The refinement's least-squares solver (:mod:`gfs_control._trf`) against
``scipy.optimize.least_squares(method='trf', x_scale='jac')``, of which it
is a transcription: same iterates, same result, same evaluation count."""

import numpy as np
import pytest
from scipy.optimize import least_squares

import gfs_control as gfs
from gfs_control import refine as refine_mod
from gfs_control._trf import least_squares_trf


def _scipy(fun, jac, x0, lb, ub, max_nfev):
    return least_squares(fun, x0, jac=jac, bounds=(lb, ub), method="trf",
                         x_scale="jac", max_nfev=max_nfev)


def _exp_fit(seed):
    """A sum of two decaying exponentials with noise: 4 parameters."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 4.0, 60)
    y = 3.0 * np.exp(-0.7 * t) + 1.0 * np.exp(-4.0 * t)
    y = y + 0.01 * rng.standard_normal(t.size)

    def fun(x):
        return x[0] * np.exp(-x[1] * t) + x[2] * np.exp(-x[3] * t) - y

    def jac(x):
        e1, e3 = np.exp(-x[1] * t), np.exp(-x[3] * t)
        return np.c_[e1, -x[0] * t * e1, e3, -x[2] * t * e3]

    return fun, jac


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("bounds", ["inactive", "active", "half-open"])
def test_same_path_as_scipy(seed, bounds):
    fun, jac = _exp_fit(seed)
    x0 = np.array([1.0, 0.3, 0.5, 2.0])
    if bounds == "inactive":
        lb, ub = np.full(4, -10.0), np.full(4, 10.0)
    elif bounds == "active":        # the fast rate may not exceed 2.5
        lb, ub = np.zeros(4), np.array([10.0, 10.0, 10.0, 2.5])
    else:
        lb, ub = np.array([0.0, 0.0, 0.0, 0.0]), np.full(4, np.inf)
    ref = _scipy(fun, jac, x0, lb, ub, 200)
    out = least_squares_trf(fun, jac, x0, lb, ub, 200)
    np.testing.assert_allclose(out.x, ref.x, rtol=1e-10, atol=1e-12)
    assert out.nfev == ref.nfev and out.njev == ref.njev
    assert out.status == ref.status
    np.testing.assert_allclose(out.cost, ref.cost, rtol=1e-10)
    if bounds == "active":
        assert out.x[3] == pytest.approx(2.5, abs=1e-6)


def test_max_nfev_stops_where_scipy_stops():
    fun, jac = _exp_fit(0)
    x0 = np.array([1.0, 0.3, 0.5, 2.0])
    lb, ub = np.full(4, -10.0), np.full(4, 10.0)
    for cap in (3, 7):
        ref = _scipy(fun, jac, x0, lb, ub, cap)
        out = least_squares_trf(fun, jac, x0, lb, ub, cap)
        assert out.status == ref.status == 0
        assert out.nfev == ref.nfev == cap
        np.testing.assert_allclose(out.x, ref.x, rtol=1e-12)


def test_nonfinite_start_is_a_clear_error():
    with pytest.raises(ValueError, match="not finite in the initial point"):
        least_squares_trf(lambda x: np.array([np.nan, 1.0]),
                          lambda x: np.eye(2), np.zeros(2), -np.ones(2),
                          np.ones(2), 10)


def test_refine_filter_same_as_with_scipy(monkeypatch):
    """A refinement (bounded log-parameters, change of variables for the
    damping) takes the same path with scipy's solver in its place."""
    w = np.logspace(-1, 1, 50)
    import control as ct
    s = ct.tf("s")
    S = gfs.filter_spectrum((s + 2) / ((s + 0.5) * (s**2 + 0.4 * s + 1)), w)
    z0, p0, k0 = [-1.5], [-0.8, -0.3 + 1.2j, -0.3 - 1.2j], 1.3
    ours = gfs.refine_filter(z0, p0, k0, w, S, starts="given", restart=False)

    def scipy_trf(fun, jac, x0, lb, ub, max_nfev):
        return _scipy(fun, jac, x0, lb, ub, max_nfev)

    monkeypatch.setattr(refine_mod, "least_squares_trf", scipy_trf)
    theirs = gfs.refine_filter(z0, p0, k0, w, S, starts="given",
                               restart=False)
    assert ours.nfev == theirs.nfev
    np.testing.assert_allclose(np.sort_complex(ours.poles),
                               np.sort_complex(theirs.poles), rtol=1e-9)
    assert ours.after == pytest.approx(theirs.after, rel=1e-9, abs=1e-12)
    assert ours.after < 1e-3     # the start is recovered, from 1 dB off
