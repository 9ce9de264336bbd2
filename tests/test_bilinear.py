"""Bilinear map (10), (27): round trip, frequency response, invariants."""

import numpy as np
import pytest
import control as ct

import gfs_control as gfs


def _random_stable(n, seed):
    rng = np.random.default_rng(seed)
    np.random.seed(seed)  # ct.rss draws from numpy's global generator
    G = ct.rss(n, 1, 1, strictly_proper=False)
    # rss can return poles close to 0; keep them in a decade of interest
    return ct.ss(G.A - 0.05 * np.eye(n), G.B, G.C, G.D + rng.uniform(0.5, 1))


@pytest.mark.parametrize("n", [1, 3, 6])
@pytest.mark.parametrize("lam", [0.2, 1.0, 30.0])
def test_round_trip_is_exact(n, lam):
    G = _random_stable(n, n)
    G2 = gfs.algorithm.d2c_bilinear(gfs.algorithm.c2d_bilinear(G, lam), lam)
    for X, Y in zip((G.A, G.B, G.C, G.D), (G2.A, G2.B, G2.C, G2.D)):
        np.testing.assert_allclose(Y, X, rtol=1e-10, atol=1e-10 * np.abs(X).max())
    assert G2.dt == 0


@pytest.mark.parametrize("lam", [0.2, 5.0])
def test_frequency_response_maps_circle_to_axis(lam):
    G = _random_stable(4, 1)
    Gd = gfs.algorithm.c2d_bilinear(G, lam)
    assert Gd.dt is True
    theta = np.linspace(0.01, 3.1, 50)
    omega = gfs.algorithm.theta_to_omega(theta, lam)
    # python-control's own evaluation on both sides
    np.testing.assert_allclose(Gd(np.exp(1j * theta)), G(1j * omega), rtol=1e-10)
    np.testing.assert_allclose(gfs.algorithm.omega_to_theta(omega, lam), theta)


def test_stability_and_minimum_phase_preserved():
    G = ct.ss(ct.tf([1, 0.5, 4], [1, 0.2, 2]) * ct.tf([1, 3], [1, 1]))
    Gd = gfs.algorithm.c2d_bilinear(G, 2.0)
    assert np.all(np.abs(Gd.poles()) < 1) and np.all(np.abs(Gd.zeros()) < 1)
    np.testing.assert_allclose(np.sort_complex(Gd.poles()),
                               np.sort_complex(gfs.algorithm.poles_to_discrete(G.poles(), 2.0)))
    # a non-minimum-phase zero stays outside
    Gn = ct.ss(ct.tf([1, -3], [1, 1]))
    assert np.all(np.abs(gfs.algorithm.c2d_bilinear(Gn, 2.0).zeros()) > 1)
    back = gfs.algorithm.poles_to_continuous(gfs.algorithm.poles_to_discrete(G.poles(), 2.0), 2.0)
    np.testing.assert_allclose(np.sort_complex(back), np.sort_complex(G.poles()))


def test_hankel_singular_values_invariant():
    G = _random_stable(5, 3)
    for lam in (0.3, 3.0):
        hsv_d = gfs.algorithm.hankel_singular_values(gfs.algorithm.c2d_bilinear(G, lam))
        hsv_c = ct.hsvd(G)
        np.testing.assert_allclose(hsv_d, hsv_c, rtol=1e-7, atol=1e-9 * hsv_c[0])


def test_wrong_time_domain_rejected():
    with pytest.raises(ValueError, match="sys must be a continuous-time"):
        gfs.algorithm.c2d_bilinear(ct.ss(0.5, 1, 1, 0, dt=True), 1.0)
    with pytest.raises(ValueError, match="sysd must be a discrete-time"):
        gfs.algorithm.d2c_bilinear(ct.ss(-1, 1, 1, 0), 1.0)
    with pytest.raises(ValueError, match="pole at z = -1"):
        gfs.algorithm.d2c_bilinear(ct.ss(-1, 1, 1, 0, dt=True), 1.0)


@pytest.mark.parametrize("lam", [0, -1, np.nan, np.inf])
def test_bad_lam(lam):
    with pytest.raises(ValueError, match="lam must be a finite positive"):
        gfs.algorithm.omega_to_theta([1.0], lam)
