"""Exact noise discretization and road-profile simulation (gfs_control.simulate)."""

import numpy as np
import pytest
import control as ct
import scipy.linalg as sla
import scipy.signal as sig
from scipy.integrate import quad

import gfs_control as gfs

A_OU, B_OU = 0.3, 0.01
G_OU = ct.tf([B_OU], [1, A_OU])  # S(n) = |G(j 2 pi n)|^2, var = b^2/(4a)


def _pairs(re, im):
    return [-re + 1j * im, -re - 1j * im]


# The paper's published 9th-order filter (35), chi(s) G_63(s), s in rad/m.
G35 = ct.zpk(
    [-0.0024, -0.5587] + _pairs(0.0042, 0.0254) + _pairs(0.0032, 0.0516)
    + _pairs(0.0980, 0.0491),
    [-0.3, -0.0023, -0.0214] + _pairs(0.0041, 0.0263) + _pairs(0.0028, 0.0514)
    + _pairs(0.0383, 0.0675),
    0.0084 * 0.3)


def _welch_ratio(prof, nperseg, band):
    f, P = sig.welch(prof.z, fs=1 / prof.spacing, nperseg=nperseg)
    K = 1 + (prof.z.size - nperseg) // (nperseg // 2)  # number of segments
    # Hann window, 50 % overlap: var(P)/P^2 = (1 + 2 rho^2) / K, rho = 0.167
    # (Welch 1967), so each bin's ratio has relative std sigma.
    sigma = np.sqrt((1 + 2 * 0.167**2) / K)
    keep = (f >= band[0]) & (f <= band[1])
    return f[keep], P[keep], sigma


def _batch_se(z, nb=20):
    """Standard error of mean(z^2) from batch means."""
    ms = np.mean(z[: z.size // nb * nb].reshape(nb, -1) ** 2, axis=1)
    return ms.std(ddof=1) / np.sqrt(nb)


# ------------------------------------------------------- discretization
def test_discretize_noise_scalar_closed_form():
    a, q, h = 2.0, 0.7, 0.1
    sysd = gfs.discretize_noise(ct.ss(-a, 1.0, 1.0, 0.0), h, intensity=q,
                                form="states")
    assert sysd.dt == h
    np.testing.assert_allclose(sysd.A, [[np.exp(-a * h)]], rtol=1e-14)
    # Qd = q (1 - e^{-2 a h}) / (2 a)
    Qd = q * (1 - np.exp(-2 * a * h)) / (2 * a)
    np.testing.assert_allclose(sysd.B @ sysd.B.T, [[Qd]], rtol=1e-13)


@pytest.mark.parametrize("h", [0.05, 2.0])
def test_discretize_noise_matches_integral(h):
    sys = ct.ss(ct.tf([1, 0.5], [1, 0.4, 4]) * ct.tf([2], [1, 3]))
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    q = 0.5
    # Gauss-Legendre on [0, h] (smooth integrand: converged at 60 nodes)
    x, w = np.polynomial.legendre.leggauss(60)
    E = sla.expm(A[None] * (h / 2 * (x + 1))[:, None, None])  # batched e^{A t}
    Qd_ref = np.einsum("k,kij,jl,kml->im", w * h / 2, E, q * B @ B.T, E)
    sysd = gfs.discretize_noise(sys, h, intensity=q, form="states")
    np.testing.assert_allclose(sysd.A, sla.expm(A * h), rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(sysd.B @ sysd.B.T, Qd_ref, rtol=1e-8,
                               atol=1e-12 * np.abs(Qd_ref).max())


@pytest.mark.parametrize("h", [0.001, 0.3, 40.0])
def test_discretize_noise_keeps_stationary_covariance(h):
    # P = Ad P Ad^T + Qd for the exact sampled model
    sys = ct.ss(ct.tf([1, 0.5], [1, 0.4, 4]) * ct.tf([2], [1, 3]))
    P = gfs.vehicles.stationary_covariance(sys, 0.5)
    sysd = gfs.discretize_noise(sys, h, intensity=0.5, form="states")
    np.testing.assert_allclose(sysd.A @ P @ sysd.A.T + sysd.B @ sysd.B.T, P,
                               rtol=1e-9, atol=1e-12 * np.abs(P).max())


def test_discretize_noise_stiff_long_step():
    # e^{-A h} would overflow in a one-shot Van Loan exponential
    sys = ct.ss(np.diag([-1000.0, -0.01]), [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    sysd = gfs.discretize_noise(sys, 5.0, form="states")
    Qd = sysd.B @ sysd.B.T
    assert np.all(np.isfinite(Qd))
    assert Qd[0, 0] == pytest.approx(1 / 2000, rel=1e-10)       # fully decorrelated
    assert Qd[1, 1] == pytest.approx((1 - np.exp(-0.1)) / 0.02, rel=1e-10)
    assert Qd[0, 1] == pytest.approx((1 - np.exp(-1000.01 * 5)) / 1000.01, rel=1e-10)


def test_not_zero_order_hold():
    # ZOH treats the noise as piecewise constant: its Qd is wrong at O(h^2)
    a, h = 1.0, 0.5
    sys = ct.ss(-a, 1.0, 1.0, 0.0)
    zoh = ct.sample_system(sys, h, method="zoh")
    Qd_zoh = zoh.B[0, 0] ** 2 / h       # variance of the averaged noise
    Qd = (gfs.discretize_noise(sys, h, form="states").B ** 2).item()
    assert Qd == pytest.approx((1 - np.exp(-2 * a * h)) / (2 * a), rel=1e-12)
    assert abs(Qd_zoh / Qd - 1) > 0.01


def test_discretize_noise_errors():
    with pytest.raises(ValueError, match="sys must be strictly proper"):
        gfs.discretize_noise(ct.ss(-1, 1, 1, 0.5), 0.1)
    with pytest.raises(ValueError, match="dt must be a finite positive .* got dt=0"):
        gfs.discretize_noise(ct.ss(-1, 1, 1, 0), 0)
    with pytest.raises(ValueError, match="sys must be a continuous-time system"):
        gfs.discretize_noise(ct.ss(0.5, 1, 1, 0, dt=True), 0.1)
    with pytest.raises(ValueError, match=r"intensity must be a scalar or a \(1, 1\)"):
        gfs.discretize_noise(ct.ss(-1, 1, 1, 0), 0.1, intensity=np.eye(2))


def test_stationary_covariance_closed_form_and_errors():
    P = gfs.vehicles.stationary_covariance(G_OU, 0.5)
    assert P.shape == (1, 1)
    C = ct.ss(G_OU).C
    assert (C @ P @ C.T).item() == pytest.approx(B_OU**2 / (4 * A_OU), rel=1e-12)
    with pytest.raises(ValueError, match="sys must be stable"):
        gfs.vehicles.stationary_covariance(ct.tf([1], [1, -1]))
    with pytest.raises(ValueError, match="intensity must be finite and non-negative"):
        gfs.vehicles.stationary_covariance(G_OU, -1.0)


# ------------------------------------------------------- white noise response
def test_white_noise_response_lag_covariance():
    a, h = 0.5, 0.2
    resp = gfs.vehicles.white_noise_response(ct.ss(-a, 1.0, 1.0, 0.0), np.arange(200000) * h,
                                    seed=3, return_states=True)
    y = resp.outputs[0]
    assert isinstance(resp, ct.TimeResponseData) and resp.states.shape == (1, y.size)
    np.testing.assert_allclose(resp.states[0], y)
    var = 1 / (2 * a)
    assert y.var() == pytest.approx(var, rel=0.05)
    r1 = np.mean(y[1:] * y[:-1]) / np.mean(y**2)
    assert r1 == pytest.approx(np.exp(-a * h), abs=0.01)


def test_white_noise_response_reproducible_and_block_invariant(monkeypatch):
    G = ct.ss(ct.tf([1], [1, 0.7, 2]))
    t = np.arange(5000) * 0.05
    y1 = gfs.vehicles.white_noise_response(G, t, seed=7).outputs
    y2 = gfs.vehicles.white_noise_response(G, t, seed=7).outputs
    np.testing.assert_array_equal(y1, y2)
    monkeypatch.setattr("gfs_control.simulate._BLOCK", 333)
    np.testing.assert_allclose(gfs.vehicles.white_noise_response(G, t, seed=7).outputs, y1,
                               rtol=1e-9, atol=1e-12)
    assert not np.allclose(gfs.vehicles.white_noise_response(G, t, seed=8).outputs, y1)


def test_white_noise_response_errors():
    G = ct.ss(-1.0, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="T must be increasing and uniformly spaced"):
        gfs.vehicles.white_noise_response(G, [0.0, 1.0, 3.0])
    with pytest.raises(ValueError, match="T must be a 1-D array of at least 2 times"):
        gfs.vehicles.white_noise_response(G, [0.0])
    with pytest.raises(ValueError, match="sys must be stable"):
        gfs.vehicles.white_noise_response(ct.ss(1.0, 1.0, 1.0, 0.0), [0.0, 1.0])


# ------------------------------------------------------- road profiles
def test_profile_welch_matches_target_and_variance():
    h, L = 0.05, 50000.0
    prof = gfs.simulate_profile(G_OU, L, h, seed=11)
    x, z = prof
    assert x.size == z.size == int(L / h) + 1 and x[-1] == pytest.approx(L)
    assert prof.intensity == 0.5 and prof.psd == "one-sided"
    f, P, sigma = _welch_ratio(prof, 4096, (0.02, 0.5))
    r = P / prof.spectrum(f)
    # median and mean over ~100 bins: well inside a few per-bin sigmas
    # (sigma ~ 0.045 here); a factor-2 intensity error would give 0.5 or 2.
    assert abs(np.median(r) - 1) < 3 * sigma / np.sqrt(f.size / 4)
    assert abs(np.mean(r) - 1) < 3 * sigma / np.sqrt(f.size / 4)
    # the scatter itself is the estimator's
    assert 0.7 * sigma < np.std(r) < 1.4 * sigma
    # variance: int_0^inf S dn = b^2/(4a) (numeric integration of the target)
    var = quad(lambda n: prof.spectrum([n])[0], 0, np.inf, limit=200)[0]
    assert prof.variance == pytest.approx(var, rel=1e-8)
    assert var == pytest.approx(B_OU**2 / (4 * A_OU), rel=1e-8)
    rel_sd = np.sqrt(2 / (A_OU * L))  # OU: var of the sample variance
    assert abs(z.var() / var - 1) < 4 * rel_sd


def test_profile_two_sided_convention_doubles_variance():
    prof = gfs.simulate_profile(G_OU, 100.0, 0.1, psd="two-sided", seed=0)
    assert prof.intensity == 1.0
    assert prof.variance == pytest.approx(B_OU**2 / (2 * A_OU), rel=1e-10)


def test_sampled_spectrum_is_folded_target():
    prof = gfs.simulate_profile(G35, 10.0, 1.0, seed=0)
    n = np.array([0.003, 0.05, 0.2, 0.45])
    k = np.arange(-20000, 20001)[:, None]
    folded = prof.spectrum(np.abs(n + k / prof.spacing)).sum(axis=0)
    # truncation of sum_k ~ 1/k^2 at |k| = 20000
    np.testing.assert_allclose(prof.sampled_spectrum(n), folded, rtol=2e-4)
    assert prof.sampled_spectrum([0.003])[0] == pytest.approx(
        prof.spectrum([0.003])[0], rel=1e-4)


def test_profile_from_paper_filter_35():
    # 9 states, poles as slow as 0.0023 rad/m (correlation length ~ 400 m)
    prof = gfs.simulate_profile(G35, 2e5, 1.0, seed=5)
    f, P, sigma = _welch_ratio(prof, 2048, (0.01, 0.45))
    r = P / prof.sampled_spectrum(f)   # up to near Nyquist, aliasing included
    assert abs(np.median(r) - 1) < 3 * sigma / np.sqrt(f.size / 4)
    assert abs(np.mean(r) - 1) < 3 * sigma / np.sqrt(f.size / 4)
    low = f <= 0.05   # well below Nyquist: the sampled PSD is the target
    np.testing.assert_allclose(prof.sampled_spectrum(f[low]), prof.spectrum(f[low]),
                               rtol=0.01)
    assert abs(np.mean(prof.z**2) - prof.variance) < 4 * _batch_se(prof.z)


def test_profile_errors():
    with pytest.raises(ValueError, match="G must be strictly proper .*convergence_fac"):
        gfs.simulate_profile(ct.tf([1, 2], [1, 1]), 10.0, 0.1)
    with pytest.raises(ValueError, match="G must be stable"):
        gfs.simulate_profile(ct.tf([1], [1, 0]), 10.0, 0.1)
    with pytest.raises(ValueError, match="G must be stable"):
        gfs.simulate_profile(ct.ss(np.diag([-1.0, 0.5]), np.eye(2), np.eye(2),
                                   np.zeros((2, 2))), 10.0, 0.1)
    with pytest.raises(ValueError, match="length must be at least one spacing"):
        gfs.simulate_profile(G_OU, 0.05, 0.1)
    with pytest.raises(ValueError, match="spacing must be a finite positive number"):
        gfs.simulate_profile(G_OU, 10.0, -0.1)
    with pytest.raises(ValueError, match="psd must be one of"):
        gfs.simulate_profile(G_OU, 10.0, 0.1, psd="one")


# ------------------------------------------------------- issue 10, item 8
@pytest.mark.parametrize("kwargs, match", [
    (dict(G=5), r"G must be a control.TransferFunction or control.StateSpace, got int"),
    (dict(G=ct.tf([np.nan], [1, 1])), r"G must have finite coefficients, found nan"),
    (dict(spacing=1e-300), r"length=10 with spacing=1e-300 would give 1e\+301 "
                           r"samples .* more than max_samples=1e\+08"),
    (dict(length=1e12), r"length=1e\+12 with spacing=0.1 would give 1e\+13 samples"),
    (dict(length=1e300, spacing=1e-300), r"would give more than 1e308 samples"),
    (dict(length=np.inf), r"length must be a finite positive number, got length=inf"),
    (dict(length="abc"), r"length must be a finite positive number, got length='abc'"),
    (dict(spacing=np.nan), r"spacing must be a finite positive .* spacing=nan"),
    (dict(seed="x"), r"seed must be None, a non-negative integer or a numpy"),
    (dict(seed=-1), r"seed must be None, a non-negative integer"),
    (dict(max_samples=1.5), r"max_samples must be an integer >= 2, got max_.*=1.5"),
    (dict(max_samples=50), r"would give 101 samples .* max_samples=50"),
])
def test_profile_arguments_named(kwargs, match):
    args = dict(G=G_OU, length=10.0, spacing=0.1) | kwargs
    with pytest.raises(ValueError, match=match):
        gfs.simulate_profile(**args)


def test_profile_max_samples_is_the_bound():
    prof = gfs.simulate_profile(G_OU, 10.0, 0.1, max_samples=101, seed=0)
    assert prof.z.size == 101


def test_stationary_covariance_refuses_poles_on_the_axis_in_rounding():
    # decay rate 1e-12 of a pole of magnitude 1: P ~ 1/(2e-12) is rounding
    sys = ct.ss(np.diag([-1e-12, -1.0]), [[1.0], [1.0]], [[1.0, 1.0]], 0.0)
    with pytest.raises(ValueError, match=r"sys has poles too close to the imaginary "
                                         r"axis .*\(ratio 1e-12 < 1e-10\)"):
        gfs.vehicles.stationary_covariance(sys)
    # a slow but representable pole is fine: P = q b^2 / (2 a)
    P = gfs.vehicles.stationary_covariance(ct.ss(np.diag([-1e-9, -1.0]), [[1.0], [1.0]],
                                        [[1.0, 1.0]], 0.0))
    assert P[0, 0] == pytest.approx(1 / 2e-9, rel=1e-9)


@pytest.mark.parametrize("call, match", [
    (lambda: gfs.discretize_noise(5, 0.1), r"sys must be a control.TransferFunction"),
    (lambda: gfs.vehicles.white_noise_response(G_OU, "abc"), r"T must be an array of times"),
    (lambda: gfs.vehicles.white_noise_response(G_OU, [0.0, np.nan]),
     r"T must be increasing and uniformly spaced"),
    (lambda: gfs.vehicles.stationary_covariance(G_OU, [[np.nan]]), r"intensity must be finite"),
    (lambda: gfs.vehicles.stationary_covariance(G_OU, "q"), r"intensity must be a number"),
])
def test_other_simulation_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_discretize_noise_keeps_siso_siso():
    # the innovations form: one input, the sampled output's spectrum exactly
    G = ct.tf([2.0, 1.0], [1.0, 0.6, 4.0, 1.0])
    h, q = 0.05, 0.5
    out = gfs.discretize_noise(G, h, intensity=q)
    states = gfs.discretize_noise(G, h, intensity=q, form="states")
    assert (out.ninputs, out.noutputs, out.nstates) == (1, 1, 3)
    assert np.all(np.abs(out.poles()) < 1) and np.all(np.abs(ct.zeros(out)) < 1)
    th = np.linspace(0.0, np.pi, 7)
    one = gfs.filter_spectrum(out, th / h)          # rad per unit of time
    total = sum(np.abs(gfs.algorithm.ss_response(ct.ss(states.A, states.B[:, [i]],
                                             states.C, 0.0, dt=h),
                                       np.exp(1j * th))) ** 2
                for i in range(states.ninputs))
    np.testing.assert_allclose(one, total, rtol=1e-8)
    # the samples' variance is the continuous output's, q ||G||^2
    assert ct.norm(out, 2) ** 2 == pytest.approx(q * ct.norm(G, 2) ** 2, rel=1e-8)
    with pytest.raises(ValueError, match="form must be"):
        gfs.discretize_noise(G, h, form="zoh")


# ------------------------------------------------------- issue 14: p tracks
def test_profiles_of_a_two_output_filter():
    # G = C (sI - A)^-1 B, two outputs coupled through B: the p profiles
    # have C P C^T as covariance and G G^H (x intensity ratio) as spectra
    A = np.diag([-0.3, -0.8])
    G = ct.ss(A, [[1.0, 0.0], [0.9, 0.4]], 0.01 * np.eye(2), np.zeros((2, 2)))
    prof = gfs.simulate_profile(G, 40000.0, 0.25, seed=7)
    x, z = prof
    assert z.shape == (2, x.size)
    P = sla.solve_continuous_lyapunov(A, -0.5 * G.B @ G.B.T)    # q = 1/2
    np.testing.assert_allclose(prof.covariance, 1e-4 * P, rtol=1e-12)
    np.testing.assert_allclose(prof.variance, np.diag(prof.covariance))
    np.testing.assert_allclose(np.cov(z), prof.covariance, rtol=0.1)
    n = np.array([0.01, 0.1, 0.5])
    Sn = prof.spectrum(n)
    H = np.array([G.C @ np.linalg.solve(2j * np.pi * k * np.eye(2) - A, G.B)
                  for k in n])
    np.testing.assert_allclose(Sn, H @ np.conj(np.swapaxes(H, 1, 2)),
                               rtol=1e-12, atol=1e-18)
    # the samples' exact spectrum (aliasing included) against scipy's csd
    f, Pxy = sig.csd(z[1], z[0], fs=4.0, nperseg=2048)   # Phi_01 convention
    keep = (f > 0.02) & (f < 1.0)
    Ss = prof.sampled_spectrum(f[keep])
    np.testing.assert_allclose(Ss[:, 0, 1], np.conj(Ss[:, 1, 0]), rtol=1e-12)
    r = np.real(Pxy[keep]) / np.real(Ss[:, 0, 1])
    assert abs(np.median(r) - 1) < 0.05


def test_profiles_of_a_matrix_fit_use_its_intensity():
    # a 2 x 2 fit given per cycle: each white noise has intensity 1/2
    n = np.logspace(-2, 0.5, 50)
    A = np.diag([-0.3, -0.8])
    G0 = ct.ss(A, [[1.0, 0.0], [0.9, 0.4]], 0.01 * np.eye(2), np.zeros((2, 2)))
    Phi = gfs.algorithm.matrix_filter_spectrum(G0, 2 * np.pi * n)
    fit = gfs.fit_spectrum(n, Phi, cycles=True, order=2)
    assert isinstance(fit, gfs.SpectrumFit) and fit.noise_intensity == 0.5
    prof = gfs.simulate_profile(fit, 1000.0, 0.5, seed=0)
    assert prof.intensity == 0.5 and prof.psd == "one-sided"
    np.testing.assert_allclose(prof.covariance, fit.variance(), rtol=1e-12)
    # the fit reproduces G0's covariance (intensity 1/2 per cycle)
    P0 = sla.solve_continuous_lyapunov(A, -0.5 * G0.B @ G0.B.T)
    np.testing.assert_allclose(prof.covariance, 1e-4 * P0, rtol=1e-4)
    with pytest.raises(ValueError, match="psd='two-sided' contradicts the fit"):
        gfs.simulate_profile(fit, 10.0, 0.5, psd="two-sided")
