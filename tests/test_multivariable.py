"""Multivariable spectra (issue 14): p x p density matrices to p x p filters.

Truth: known square factors G0 (their spectra ``G0 G0^H`` are the data, their
McMillan degree is the order asked for); python-control's own frequency
responses; the numerical 2-D integral behind the isotropic coherence.
"""

import numpy as np
import pytest
import control as ct
from scipy.integrate import quad
from scipy.stats import ortho_group

import gfs_control as gfs
from gfs_control.pipeline.response import _transmission_zeros

W = np.logspace(-2, 2, 100)


def _first_order():
    return ct.ss(ct.tf([[[1, 2], [0.5]], [[0.3], [2, 1]]],
                       [[[1, 1], [1, 3]], [[1, 0.5], [1, 4]]]))


def _resonance():  # entry (1, 1): zeta = 0.1 peak at 1 rad/s, notch at 1.41
    return ct.ss(ct.tf([[[1, 2], [0.5]], [[0.3], [1, 0.1, 2]]],
                       [[[1, 1], [1, 3]], [[1, 0.5], [1, 0.2, 1]]]))


def _strictly_proper_channel():  # row 1 strictly proper: Phi(inf) singular
    return ct.ss(ct.tf([[[1, 2], [0.5]], [[0.3], [1]]],
                       [[[1, 1], [1, 3]], [[1, 0.5], [1, 4]]]))


def _three():
    A = np.diag([-0.3, -1.0, -4.0])
    B = np.array([[1, 0.2, 0], [0, 1, 0.5], [0.3, 0, 1.0]])
    C = np.array([[1, 0, 0.4], [0.2, 1, 0], [0, 0.5, 1.0]])
    D = np.array([[1, 0.1, 0], [0, 0.8, 0.2], [0.1, 0, 1.2]])
    return ct.ss(A, B, C, D)


FACTORS = {"first-order": _first_order, "resonance": _resonance,
           "strictly-proper-channel": _strictly_proper_channel,
           "3x3": _three}


def _check_filter(G):
    assert ct.isctime(G, strict=True)
    assert np.all(np.linalg.eigvals(G.A).real < 0)
    z = _transmission_zeros(G)
    assert np.all(z.real < 0), z
    # independent: python-control's transmission zeros
    assert np.all(np.asarray(ct.zeros(G)).real < 0)


@pytest.mark.parametrize("name", FACTORS)
def test_known_factor_recovered_at_its_mcmillan_degree(name):
    G0 = FACTORS[name]()
    n0 = ct.minreal(G0, verbose=False).nstates
    Phi = gfs.algorithm.matrix_filter_spectrum(G0, W)
    fit = gfs.fit_matrix_spectrum(W, Phi, order=n0)
    assert fit.order == fit.G_ss.nstates == n0
    assert ct.minreal(fit.G_ss, verbose=False).nstates == n0
    assert fit.relative_error() <= 1e-4
    _check_filter(fit.G_ss)
    # off the samples too, against python-control's frequency response
    w = np.logspace(-2.5, 2.5, 57)
    F = ct.frequency_response(fit.G, w).complex       # (p, p, N)
    Ph = np.einsum("ikn,jkn->nij", F, np.conj(F))
    P0 = gfs.algorithm.matrix_filter_spectrum(G0, w)
    rel = np.linalg.norm(Ph - P0, axis=(1, 2)) / np.linalg.norm(P0, axis=(1, 2))
    assert rel.max() <= 1e-3
    # poles of G0 recovered
    assert np.allclose(np.sort_complex(fit.G_ss.poles()),
                       np.sort_complex(ct.minreal(G0, verbose=False).poles()),
                       rtol=1e-3, atol=1e-6)


def test_factor_is_g0_up_to_a_constant_unitary_right_factor():
    G0 = _first_order()
    fit = gfs.fit_matrix_spectrum(W, gfs.algorithm.matrix_filter_spectrum(G0, W), order=4)
    s = np.array([0.3j, 2j, 1.0 + 0.5j])
    V = np.linalg.solve(gfs.algorithm.ss_response(fit.G_ss, s),
                        gfs.algorithm.ss_response(G0, s))   # G^{-1} G0
    for Vk in V:
        assert np.allclose(Vk, V[0], atol=1e-6)
        assert np.allclose(Vk @ Vk.conj().T, np.eye(2), atol=1e-6)


def test_unitary_right_factor_changes_nothing():
    G0 = _three()
    U = ortho_group.rvs(3, random_state=np.random.default_rng(1))
    G0U = G0 * ct.ss([], [], [], U)
    P1 = gfs.algorithm.matrix_filter_spectrum(G0, W)
    P2 = gfs.algorithm.matrix_filter_spectrum(G0U, W)
    assert np.allclose(P1, P2, rtol=1e-12, atol=1e-14)
    f1 = gfs.fit_matrix_spectrum(W, P1, order=3)
    f2 = gfs.fit_matrix_spectrum(W, P2, order=3)
    assert np.allclose(f1.spectrum(), f2.spectrum(), rtol=1e-8, atol=1e-12)
    assert f2.relative_error() <= 1e-4


def test_complex_cross_spectrum_convention():
    # Phi_12 = G_1 conj(G_2) is complex; the fit must reproduce it, not its
    # conjugate (a sign slip in the imaginary regressor would)
    G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [-2.0]], [[1.0, 0.0], [0.0, 1.0]])
    Phi = gfs.algorithm.matrix_filter_spectrum(G0, W)
    assert np.max(np.abs(Phi[:, 0, 1].imag)) > 0.1
    fit = gfs.fit_matrix_spectrum(W, Phi, order=1)
    Ph = fit.spectrum()
    assert np.allclose(Ph[:, 0, 1], Phi[:, 0, 1], atol=1e-6)
    assert not np.allclose(Ph[:, 0, 1], np.conj(Phi[:, 0, 1]), atol=1e-2)
    # scipy's csd(x_j, x_i) is Phi_ij: checked on the white-noise response
    F = gfs.algorithm.ss_response(G0, [1j])[0]
    assert np.isclose((F @ F.conj().T)[0, 1], F[0, 0] * np.conj(F[1, 0]))


def test_diagonal_phi_of_shape_n_p():
    s1 = gfs.filter_spectrum(ct.tf([1, 2], [1, 1]), W)
    s2 = gfs.filter_spectrum(ct.tf([1, 0.5], [1, 3]), W)
    fit = gfs.fit_matrix_spectrum(W, np.stack([s1, s2], axis=1), order=2)
    assert fit.S.shape == (W.size, 2, 2)
    assert np.max(np.abs(fit.error_db())) < 1e-4
    assert np.max(fit.coherence()[:, 0, 1]) < 1e-8


def test_automatic_order_and_result_methods():
    G0 = _first_order()
    fit = gfs.fit_matrix_spectrum(W, gfs.algorithm.matrix_filter_spectrum(G0, W))
    assert 1 <= fit.order <= 4
    assert np.max(np.abs(fit.error_db())) <= 1.0
    assert np.max(fit.coherence_error()) <= 0.05
    assert fit.spectrum().shape == (W.size, 2, 2)
    assert fit.coherence().shape == (W.size, 2, 2)
    assert isinstance(fit.G, ct.TransferFunction)
    assert isinstance(fit.G_ss, ct.StateSpace)
    assert any("order" in n for n in fit.notes)
    axs = fit.plot()
    assert axs.shape == (2, 2) and axs[1, 0].get_visible()
    # the upper triangle shows the cross-spectrum's phase: no empty panel
    assert axs[0, 1].get_visible() and axs[0, 1].lines


def test_positivity_raise_and_lift():
    G0 = _resonance()
    Phi = gfs.algorithm.matrix_filter_spectrum(G0, W)
    b = gfs.algorithm.default_basis(W, 1.0, per_decade=8)
    with pytest.raises(gfs.NotPositiveRealError, match="not strictly positive"):
        gfs.fit_matrix_spectrum(W, Phi, order=5, basis=b, positivity="raise")
    fit = gfs.fit_matrix_spectrum(W, Phi, order=5, basis=b, positivity="lift")
    assert fit.positivity.scheme == "lift" and fit.positivity.lift > 0
    assert any("lift" in n for n in fit.notes)
    _check_filter(fit.G_ss)


def test_exact_pencil_finds_a_narrow_dip():
    # eigenvalues 1 + 0.3 cos(theta) +- ... with a dip between grid points:
    # the level set of the pencil is exact
    rng = np.random.default_rng(3)
    for _ in range(5):
        c = rng.normal(size=(5, 2, 2)) * 0.3
        c[0] = 2 * np.eye(2)
        H = gfs.algorithm.spectral_summand(gfs.fir(4), c)
        m = gfs.algorithm.spectrum_minimum(H)
        th = np.linspace(0, np.pi, 20001)
        ev = np.linalg.eigvalsh(gfs.algorithm.summand_spectrum(H, th))[:, 0]
        assert m.value <= ev.min() + 1e-9
        assert abs(m.value - ev.min()) < 1e-6
        assert gfs.algorithm.is_positive_real(H) == (ev.min() > 0)


def test_riccati_factor_of_a_matrix_summand():
    rng = np.random.default_rng(0)
    c = rng.normal(size=(4, 3, 3)) * 0.2
    c[0] = 3 * np.eye(3)
    H = gfs.algorithm.spectral_summand(gfs.fir(3), c)
    Gd = gfs.algorithm.spectral_factor(H)
    th = np.linspace(0, np.pi, 50)
    F = gfs.algorithm.ss_response(Gd, np.exp(1j * th))
    assert np.allclose(F @ np.conj(np.swapaxes(F, 1, 2)),
                       gfs.algorithm.summand_spectrum(H, th), atol=1e-10)
    D = np.asarray(Gd.D)
    zeros = np.linalg.eigvals(Gd.A - Gd.B @ np.linalg.solve(D, Gd.C))
    assert np.all(np.abs(zeros) < 1) and np.all(np.abs(Gd.poles()) < 1)


def test_stochastic_truncation_square_keeps_minimum_phase():
    G = ct.rss(8, 2, 2, strictly_proper=True)
    G = ct.ss(G.A - 0.5 * np.eye(8), G.B, G.C, np.eye(2))
    if np.any(_transmission_zeros(G).real >= 0):  # mirror: make it min phase
        G = gfs.algorithm.d2c_bilinear(gfs.algorithm.spectral_factor(
            _summand_of(gfs.algorithm.c2d_bilinear(G, 1.0))), 1.0)
    Gr = gfs.algorithm.stochastic_truncation(G, 3)
    assert Gr.nstates == 3
    _check_filter(Gr)


def _summand_of(Gd):
    """Causal part of Gd Gd~ (a p x p summand) from the Lyapunov equation."""
    A, B, C, D = (np.asarray(m) for m in (Gd.A, Gd.B, Gd.C, Gd.D))
    import scipy.linalg as sla
    P = sla.solve_discrete_lyapunov(A, B @ B.T)
    F = A @ P @ C.T + B @ D.T
    E = C @ P @ C.T + D @ D.T
    return ct.ss(A, F, C, E / 2, dt=True)


@pytest.mark.parametrize("bad, match", [
    (lambda P: P + np.array([[0, 1e-3], [0, 0]]), r"Hermitian.*sample 0"),
    (lambda P: np.where(np.arange(W.size)[:, None, None] == 7,
                        np.array([[1.0, 2.0], [2.0, 1.0]]), P),
     r"positive semidefinite.*sample 7"),
    (lambda P: P[:, :, :1], r"shape \(N, p, p\)"),
    (lambda P: P[:, None], r"shape \(N, p, p\)"),
    (lambda P: P[:-1], r"same number of samples"),
])
def test_bad_phi_rejected(bad, match):
    Phi = gfs.algorithm.matrix_filter_spectrum(_first_order(), W)
    with pytest.raises(ValueError, match=match):
        gfs.fit_matrix_spectrum(W, bad(Phi))


def test_bad_arguments_rejected():
    Phi = gfs.algorithm.matrix_filter_spectrum(_first_order(), W)
    for kw, match in [({"order": 0}, "order"), ({"positivity": "x"}, "positivity"),
                      ({"method": "dft"}, "FIR basis"), ({"lam": -1}, "lam"),
                      ({"prior": [None]}, "prior"), ({"tol_coherence": 0},
                                                     "tol_coherence")]:
        with pytest.raises(ValueError, match=match):
            gfs.fit_matrix_spectrum(W, Phi, **kw)


def test_dft_method_with_fir_basis():
    G0 = _three()
    fit = gfs.fit_matrix_spectrum(W, gfs.algorithm.matrix_filter_spectrum(G0, W), order=3,
                                  basis=gfs.fir(60), method="dft", lam=1.0)
    assert fit.order == 3
    _check_filter(fit.G_ss)
    assert np.max(np.abs(fit.error_db())) < 1.0


def test_isotropic_coherence_against_the_2d_integral():
    b, w = 1.5, 2.6
    for n in (0.01, 0.07, 0.2):
        k1 = 2 * np.pi * n

        def f(t):
            return (k1 ** 2 + t ** 2) ** (-(w + 1) / 2)

        S = quad(f, 0, np.inf, limit=400)[0]
        SLR = quad(f, 0, np.inf, weight="cos", wvar=b)[0]
        assert np.isclose(gfs.road.isotropic_coherence(n, b, w), (SLR / S) ** 2,
                          rtol=1e-7)


def test_two_track_spectrum_validation():
    n = np.logspace(-2, 1, 5)
    with pytest.raises(ValueError, match="coherence must lie in"):
        gfs.road.two_track_spectrum(n, gfs.road.split_power_law, 1.5)
    with pytest.raises(ValueError, match="S must be non-negative"):
        gfs.road.two_track_spectrum(n, -np.ones(5), 0.5)
    with pytest.raises(ValueError, match="shape"):
        gfs.road.two_track_spectrum(n, np.ones(4), 0.5)


@pytest.mark.parametrize("coherence", [
    lambda n: gfs.road.isotropic_coherence(n, 1.5, 2.2),
    lambda n: gfs.road.rational_coherence(n, 0.2, 2.0, 1.0),
], ids=["isotropic", "rational"])
def test_two_track_road_split_law(coherence):
    # issue 14's must-show: the paper's split law on both tracks, a
    # coherence from 1 to 0 over the band, McMillan degree <= 12: autos
    # within 1 dB, magnitude-squared coherence within 0.05
    n = np.logspace(-2, 1, 63)
    c = coherence(n)
    assert c[0] > 0.97 and c[-1] < 1e-3        # from 1 to 0 over the band
    Phi = gfs.road.two_track_spectrum(n, gfs.road.split_power_law, coherence)
    # free below the band, the rising law puts most variance there (and
    # says so: tests/test_matrix_band.py)
    with pytest.warns(gfs.FitWarning, match=r"sets \d+% of trace\(fit.variance\(\)\)"):
        fit = gfs.fit_spectrum(n, Phi, order=12, cycles=True)
    assert fit.order == fit.G_ss.nstates == 12
    assert np.nanmax(np.abs(fit.error_db())) <= 1.0
    assert np.max(fit.coherence_error()) <= 0.05
    _check_filter(fit.G_ss)
    # strictly proper (relative degree 1 per track, read off the data): the
    # profiles have a finite variance; each white noise has intensity 1/2
    assert np.all(np.asarray(fit.G_ss.D) == 0)
    assert fit.noise_intensity == 0.5
    # off the samples, python-control's response agrees with the fit's
    n2 = np.sqrt(n[:-1] * n[1:])
    Gv = np.array([fit.G(2j * np.pi * x) for x in n2])
    Ph = Gv @ np.conj(np.swapaxes(Gv, 1, 2))
    np.testing.assert_allclose(Ph, fit.spectrum(2 * np.pi * n2), rtol=1e-6,
                               atol=1e-12 * np.abs(Ph).max())


def test_siso_results_unchanged_by_the_generalizations():
    # summand, factor and stochastic truncation keep their SISO arrays
    b = gfs.laguerre(0.5, 4)
    H = gfs.algorithm.spectral_summand(b, [2.0, 0.3, 0.1, 0.05, 0.01])
    assert H.ninputs == 1 and np.array_equal(H.D, [[1.0]])
    Gd = gfs.algorithm.spectral_factor(H)
    th = np.linspace(0, np.pi, 30)
    assert np.allclose(gfs.filter_spectrum(Gd, th), gfs.algorithm.summand_spectrum(H, th))
    w, S = gfs.road.road_example()
    with pytest.warns(gfs.FitWarning, match="of fit.variance"):  # free below
        fit = gfs.fit_spectrum(w, S, order=4, extrapolation="free")
    assert fit.G_ss.nstates == 4 and np.max(np.abs(fit.error_db())) < 0.6


def test_fit_spectrum_dispatches_density_matrices():
    # S of shape (N, p, p) goes to fit_matrix_spectrum through fit_spectrum
    w = np.logspace(-1, 1, 40)
    G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
    Phi = gfs.algorithm.matrix_filter_spectrum(G0, w)
    fit = gfs.fit_spectrum(w, Phi)
    assert isinstance(fit, gfs.MatrixSpectrumFit)
    assert isinstance(fit, gfs.SpectrumFit)
    assert fit.G_ss.ninputs == fit.G_ss.noutputs == 2 and fit.order == 1
    assert fit.G.ninputs == fit.G.noutputs == 2 and ct.isctime(fit.G, strict=True)
    err = np.abs(fit.spectrum() - Phi).max() / np.abs(Phi).max()
    assert err < 1e-6
    # the SISO conventions: per rad, one-sided -> q = pi
    assert (fit.cycles, fit.onesided, fit.noise_intensity) == (False, True,
                                                               np.pi)
    # cycles: the same filter from frequencies in cycles, q = 1/2 per cycle
    fc = gfs.fit_spectrum(w / (2 * np.pi), Phi, cycles=True, onesided=False)
    np.testing.assert_allclose(fc.omega, w)
    assert fc.noise_intensity == 1.0
    np.testing.assert_allclose(fc.spectrum(w), Phi, rtol=1e-6, atol=1e-12)
    # output covariance: q C P C^T, against the known factor's (D = I: inf)
    assert np.all(np.isinf(fit.variance()))
    # diagonal Phi as (N, p): two independent channels, diag(1/(s + 0.5),
    # 2/(s + 2)) recovered at its McMillan degree.  (Not a pole at -lam = -1:
    # there the rows W_i G_hat_i have no exact form on G_hat's states, see
    # _rows_with_prior, and which candidate wins turns on rounding.)
    d = np.stack([1 / (0.25 + w ** 2), 4 / (4 + w ** 2)], axis=1)
    fd = gfs.fit_spectrum(w, d, order=2)
    assert fd.G_ss.noutputs == 2 and fd.G_ss.nstates == 2
    np.testing.assert_allclose(np.diagonal(fd.spectrum(), axis1=1, axis2=2).real,
                               d, rtol=1e-6)
    # the summand's spectrum in the data's units
    np.testing.assert_allclose(fit.summand_spectrum(), Phi, rtol=1e-6,
                               atol=1e-9)
    # names as python-control takes them
    fn = gfs.fit_spectrum(w, Phi, inputs="w", outputs=["L", "R"], name="road")
    assert fn.G_ss.input_labels == ["w[0]", "w[1]"]
    assert fn.G.output_labels == ["L", "R"] and fn.G_ss.name == "road"
    with pytest.raises(ValueError, match="outputs must be a string or a list "
                       "of p=2 strings"):
        gfs.fit_spectrum(w, Phi, outputs=["L"])
    # options without a p x p meaning are refused by name, not ignored
    for kw in (dict(refine="lsq"), dict(leakage="hann"), dict(s_pi=1.0),
               dict(reduction="summand"), dict(detrend=None),
               dict(floor=1e-6)):
        key = next(iter(kw))
        with pytest.raises(ValueError, match=f"{key}=.* is not available for "
                           r"p x p spectra"):
            gfs.fit_spectrum(w, Phi, **kw)
    # what the p x p fit does anyway is accepted
    f2 = gfs.fit_spectrum(w, Phi, refine=False, reduction="stochastic",
                          extrapolation="free", relocate=False, floor=None)
    assert f2.order == 1 and f2.refined is None


def test_siso_shapes_stay_siso():
    # (N,), (N, 1) and (1, N) are one spectrum: SISO fits, not p x p
    w = np.logspace(-1, 1, 40)
    S = 1 / (1 + w ** 2)
    a = gfs.fit_spectrum(w, S, order=1)
    assert type(a) is gfs.SpectrumFit
    for shaped in (S[:, None], S[None, :]):
        b = gfs.fit_spectrum(w, shaped, order=1)
        assert type(b) is gfs.SpectrumFit
        np.testing.assert_array_equal(b.spectrum(), a.spectrum())
    with pytest.raises(ValueError, match=r"S must have shape .*\(40, 2, 3\)"):
        gfs.fit_spectrum(w, np.ones((40, 2, 3)))


def test_multi_point_wind_davenport_kaimal():
    # issue 14, item 6: gfs.wind.davenport_csd with issue 8's Kaimal autos
    # (IEC 61400-1 parameters at hub height 90 m, I_ref 0.14)
    V = 10.0
    sigma, L = gfs.wind.kaimal_parameters(V, z_hub=90.0, I_ref=0.14)
    w = 2 * np.pi * np.logspace(np.log10(0.005), np.log10(2.0), 40)

    def S(w):
        return gfs.wind.kaimal(w, sigma=sigma, L=L, V=V)

    x = [0.0, 10.0]
    Phi = gfs.wind.davenport_csd(w, x, S, V=V, decay=7.0)
    assert Phi.shape == (40, 2, 2)
    np.testing.assert_allclose(Phi, np.conj(np.swapaxes(Phi, 1, 2)), atol=0)
    assert np.all(np.linalg.eigvalsh(Phi)[:, 0] >= -1e-12 * Phi[:, 0, 0].real)
    np.testing.assert_allclose(Phi[:, 0, 0], S(w), rtol=1e-14)
    np.testing.assert_allclose(Phi[:, 1, 1], S(w), rtol=1e-14)
    # magnitude-squared coherence = Davenport's exp(-c f d / V), squared
    f = w / (2 * np.pi)
    np.testing.assert_allclose(gfs.algorithm.coherence_of(Phi)[:, 0, 1],
                               np.exp(-7.0 * f * 10.0 / V) ** 2, rtol=1e-12)
    # the fit: per rad/s, one-sided (q = pi, as the wind module's densities)
    fit = gfs.fit_spectrum(w, Phi, order=9)
    assert fit.order <= 9 and fit.noise_intensity == np.pi
    assert np.nanmax(np.abs(fit.error_db())) <= 1.0
    assert np.max(fit.coherence_error()) <= 0.05
    _check_filter(fit.G_ss)
    # the variance of each point: sigma^2 of the Kaimal spectrum up to the
    # part outside the band (int_0^inf S = sigma^2 exactly)
    inband = np.trapezoid(S(np.logspace(np.log10(w[0]), np.log10(w[-1]),
                                        4000)),
                          np.logspace(np.log10(w[0]), np.log10(w[-1]), 4000))
    var = np.diag(fit.variance())
    assert np.all(var > 0.9 * inband) and np.all(var < 1.1 * sigma ** 2)


def test_every_fit_spectrum_option_has_a_p_x_p_answer():
    # each option of fit_spectrum is either passed on to the p x p fit or
    # checked by fitting._matrix against its default (never ignored)
    import inspect
    from gfs_control import fitting

    passed = {"omega", "S", "order", "lam", "basis", "method", "weighting",
              "prior", "positivity", "tol_db", "n_grid", "interpolation",
              "cycles", "onesided", "inputs", "outputs", "name"}
    params = set(inspect.signature(gfs.fit_spectrum).parameters)
    assert params - passed == set(fitting._SISO_DEFAULTS)
    for key, default in fitting._SISO_DEFAULTS.items():
        assert inspect.signature(gfs.fit_spectrum).parameters[key].default == default
