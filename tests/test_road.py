"""Road spectra, converters and conventions (gfs_control.families.road)."""

import warnings

import numpy as np
import pytest
import control as ct
from scipy.integrate import quad

import gfs_control as gfs
from gfs_control import road

# Section V of Akcay & Turkay
KAPPA, N0, D1, D2 = 0.76e-5, 0.15708, 1.6, 1.1


def _slope(f, n, h=1e-6):
    """d log S / d log n by central differences."""
    return (np.log(f(n * np.exp(h))) - np.log(f(n * np.exp(-h)))) / (2 * h)


# ---------------------------------------------------------------- ISO 8608
# Gd(n0) at n0 = 0.1 cycles/m, geometric mean of each class, 1e-6 m^3
# (ISO 8608:1995/2016 road classification).
ISO_MEAN = dict(zip("ABCDEFGH", [16, 64, 256, 1024, 4096, 16384, 65536, 262144]))


@pytest.mark.parametrize("cls", sorted(ISO_MEAN))
def test_iso8608_class_values(cls):
    mean = ISO_MEAN[cls] * 1e-6
    for c in (cls, cls.lower()):
        assert road.iso8608_psd(0.1, c) == pytest.approx(mean, rel=1e-14)
        assert road.iso8608_psd(0.1, c, "lower") == pytest.approx(mean / 2, rel=1e-14)
        assert road.iso8608_psd(0.1, c, "upper") == pytest.approx(2 * mean, rel=1e-14)


def test_iso8608_class_c_pinned():
    assert road.iso8608_psd(0.1, "C") == pytest.approx(256e-6, rel=1e-14)
    assert road.iso8608_psd(0.1, "C", level="lower") == pytest.approx(128e-6, rel=1e-14)
    assert road.iso8608_psd(0.1, "C", level="upper") == pytest.approx(512e-6, rel=1e-14)
    # Gd(n) = Gd(n0) (n/n0)^-2
    assert road.iso8608_psd(1.0, "C") == pytest.approx(256e-8, rel=1e-14)
    np.testing.assert_allclose(road.iso8608_psd([0.05, 0.2], "C"),
                               [4 * 256e-6, 256e-6 / 4], rtol=1e-14)


@pytest.mark.parametrize("n", [0.011, 0.1, 1.0, 2.83])
def test_iso8608_slope(n):
    assert _slope(lambda x: road.iso8608_psd(x, "D"), n) == pytest.approx(-2, abs=1e-6)
    assert _slope(lambda x: road.iso8608_psd(x, "D", waviness=2.5), n) == \
        pytest.approx(-2.5, abs=1e-6)


def test_iso8608_per_radian_reference():
    # ISO 8608 also states the classes at Omega0 = 1 rad/m: class A mean
    # Gd(Omega0) ~ 1e-6 m^3 (exactly 16e-6 * (2 pi 0.1)^2 / (2 pi)).
    n0 = 1 / (2 * np.pi)
    w, Sw = road.per_cycle_to_per_radian([n0], [road.iso8608_psd(n0, "A")])
    assert w[0] == pytest.approx(1.0)
    exact = 16e-6 * (2 * np.pi * 0.1) ** 2 / (2 * np.pi)
    assert Sw[0] == pytest.approx(exact, rel=1e-12)
    assert Sw[0] == pytest.approx(1e-6, rel=0.01)


@pytest.mark.parametrize("cls", ["I", "AB", "", 3, None])
def test_iso8608_bad_class(cls):
    with pytest.raises(ValueError, match="road_class must be one of 'A'...'H'"):
        road.iso8608_psd(0.1, cls)


def test_iso8608_bad_level_and_waviness():
    with pytest.raises(ValueError, match=r"level must be one of \('lower', 'mean', "
                                         r"'upper'\), got level='median'"):
        road.iso8608_psd(0.1, "A", level="median")
    with pytest.raises(ValueError, match="waviness must be a finite positive number"):
        road.iso8608_psd(0.1, "A", waviness=0)


# ------------------------------------------------------- split power law
@pytest.mark.parametrize("n", [0.01, 0.05, 0.15, 0.15708, 0.3, 1.0, 10.0])
def test_split_power_law_matches_paper_formula(n):
    delta = D1 if n < N0 else D2
    expected = KAPPA * abs(n / N0) ** (-2 * delta)
    assert road.split_power_law(n) == pytest.approx(expected, rel=1e-13)
    assert road.split_power_law(-n) == pytest.approx(expected, rel=1e-13)  # |n|


def test_split_power_law_reference_values():
    # kappa at n0; the band of the paper's Fig. 1 spans ~5e-2 .. 1e-9
    assert road.split_power_law(N0) == pytest.approx(KAPPA, rel=1e-15)
    assert road.split_power_law(0.01) == pytest.approx(0.0511, rel=1e-3)
    assert road.split_power_law(10.0) == pytest.approx(8.171e-10, rel=1e-3)
    assert road.split_power_law(0.0) == np.inf


def test_split_power_law_continuous_at_n0_with_two_slopes():
    left = road.split_power_law(N0 * (1 - 1e-10))
    assert left == pytest.approx(KAPPA, rel=1e-8)
    assert _slope(road.split_power_law, 0.05) == pytest.approx(-2 * D1, abs=1e-6)
    assert _slope(road.split_power_law, 1.0) == pytest.approx(-2 * D2, abs=1e-6)


def test_split_power_law_is_dodds_robson_with_w_2delta():
    n = np.logspace(-2, 1, 40)
    np.testing.assert_allclose(road.split_power_law(n),
                               road.dodds_robson(n, KAPPA, N0, 2 * D1, 2 * D2),
                               rtol=1e-14)


def test_dodds_robson_formula():
    n0 = 1 / (2 * np.pi)  # Dodds & Robson's reference wavenumber
    c, w1, w2 = 3e-6, 3.0, 2.0
    assert road.dodds_robson(n0 / 2, c, n0, w1, w2) == pytest.approx(c * 2**3)
    assert road.dodds_robson(2 * n0, c, n0, w1, w2) == pytest.approx(c / 2**2)
    assert road.dodds_robson(n0, c, n0, w1, w2) == pytest.approx(c)
    with pytest.raises(ValueError, match="c must be a finite positive .* got c=-1"):
        road.dodds_robson(0.1, -1, n0, w1, w2)
    with pytest.raises(ValueError, match="w1 must be finite"):
        road.dodds_robson(0.1, c, n0, np.nan, w2)


def test_integrated_white_noise_eq33():
    for n in (0.01, 0.15708, 2.0):
        assert road.integrated_white_noise(n) == pytest.approx(KAPPA * (N0 / n) ** 2,
                                                               rel=1e-13)
    assert _slope(road.integrated_white_noise, 0.3) == pytest.approx(-2, abs=1e-6)
    # both approximations match the data at n0 (Section V)
    assert road.integrated_white_noise(N0) == pytest.approx(road.split_power_law(N0))


@pytest.mark.parametrize("kw, msg", [
    (dict(kappa=0), "kappa must be a finite positive number, got kappa=0.0"),
    (dict(n0=-1), "n0 must be a finite positive number, got n0=-1.0"),
    (dict(kappa="x"), "kappa must be a finite positive number, got kappa='x'"),
])
def test_power_law_parameters_validated(kw, msg):
    with pytest.raises(ValueError, match=msg):
        road.split_power_law(0.1, **kw)


def test_road_example():
    omega, S = road.road_example()
    assert omega.shape == S.shape == (63,)
    n = omega / (2 * np.pi)
    assert n[0] == pytest.approx(0.01) and n[-1] == pytest.approx(10.0)
    ratios = n[1:] / n[:-1]
    np.testing.assert_allclose(ratios, 10 ** (3 / 62), rtol=1e-12)  # log-spaced
    # one unit system: S per rad/m beside omega in rad/m (Section V's
    # S per cycle/m divided by 2 pi), and per cycle/m beside cycles/m
    np.testing.assert_allclose(S, road.split_power_law(n) / (2 * np.pi),
                               rtol=1e-15)
    n_c, S_c = road.road_example(cycles=True)
    np.testing.assert_allclose(n_c, n, rtol=1e-15)
    np.testing.assert_allclose(S_c, road.split_power_law(n_c), rtol=1e-15)


def test_road_example_variance_is_the_roads():
    # the quickstart: fitted as given, the filter's variance is the road's,
    # the cycles=True figure (7.75e-4 m^2 on the paper's 63 samples)
    # the filter of either route, whatever its extrapolation
    for kw in (dict(extrapolation="flat"), {}):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", gfs.FitWarning)
            fit = gfs.fit_spectrum(*road.road_example(), order=8, **kw)
            fit_c = gfs.fit_spectrum(*road.road_example(cycles=True),
                                     order=8, cycles=True, **kw)
        assert fit.noise_intensity == pytest.approx(np.pi)
        assert fit.variance() == pytest.approx(fit_c.variance(), rel=0.01)
        assert fit.variance((0.02 * np.pi, 20 * np.pi)) == pytest.approx(
            fit_c.variance((0.01, 10.0)), rel=0.01)
        if kw:   # held level below the band as the paper's data were:
            # the road's variance under that convention is S(n_min) n_min
            # plus the band's integral, 7.47e-4 m^2 (the filter of c248204
            # had 7.75e-4, this one 7.85e-4: a filter holds the level to
            # within 3 dB, not exactly)
            n, S = road.road_example(cycles=True)
            held = S[0] * n[0] + np.trapezoid(S, n)
            assert fit_c.variance() == pytest.approx(held, rel=0.1)
            assert fit_c.variance((n[0], n[-1])) == pytest.approx(
                np.trapezoid(S, n), rel=0.02)


# ------------------------------------------------------- convergence factor
@pytest.mark.parametrize("a", [0.3, 2.0])
def test_convergence_factor(a):
    chi = road.convergence_factor(a)
    assert isinstance(chi, ct.TransferFunction) and chi.isctime(strict=True)
    np.testing.assert_allclose(chi.poles(), [-a])
    assert chi.zeros().size == 0
    assert float(np.real(chi.dcgain())) == pytest.approx(1.0)
    assert abs(chi(1j * a)) ** 2 == pytest.approx(0.5)  # corner at a rad/unit


def test_convergence_factor_default_is_paper_chi():
    np.testing.assert_allclose(road.convergence_factor().poles(), [-0.3])
    with pytest.raises(ValueError, match="a must be a finite positive number, got a=0"):
        road.convergence_factor(0)


# ------------------------------------------------------- conventions
G_TEST = ct.tf([0.01], [1, 0.3])


def _S(n):
    return gfs.filter_spectrum(G_TEST, 2 * np.pi * np.asarray(n, dtype=float))


def test_white_noise_intensity_table():
    assert road.white_noise_intensity() == 0.5
    assert road.white_noise_intensity("two-sided") == 1.0
    assert road.white_noise_intensity("one-sided", per="radian") == pytest.approx(np.pi)
    assert road.white_noise_intensity("two-sided", "radian") == pytest.approx(2 * np.pi)
    with pytest.raises(ValueError, match="psd must be one of"):
        road.white_noise_intensity("both")
    with pytest.raises(ValueError, match="per must be one of"):
        road.white_noise_intensity(per="hertz")


def test_half_intensity_gives_one_sided_variance():
    # |G(j 2 pi n)|^2 = S(n) one-sided; noise of intensity 1/2 -> variance int_0^inf S
    var_S = quad(_S, 0, np.inf, limit=200)[0]
    assert var_S == pytest.approx(0.01**2 / (4 * 0.3), rel=1e-8)  # b^2/(4a)
    P = gfs.vehicles.stationary_covariance(G_TEST, road.white_noise_intensity())
    C = ct.ss(G_TEST).C
    assert (C @ P @ C.T).item() == pytest.approx(var_S, rel=1e-8)
    # per radian, one-sided: int_0^inf S_omega d omega with q = pi
    var_w = quad(lambda w: gfs.filter_spectrum(G_TEST, [w])[0], 0, np.inf)[0]
    P = gfs.vehicles.stationary_covariance(G_TEST, road.white_noise_intensity(per="radian"))
    assert (C @ P @ C.T).item() == pytest.approx(var_w, rel=1e-8)


# ------------------------------------------------------- converters
N = np.concatenate([[0.0], np.logspace(-5, 4, 20001)])
VAR = 0.01**2 / (4 * 0.3)


def test_spectrum_grid_integrates_to_variance():
    assert np.trapezoid(_S(N), N) == pytest.approx(VAR, rel=1e-4)


@pytest.mark.parametrize("v", [5.0, 27.8])
def test_spatial_temporal_preserve_variance(v):
    f, Sf = road.spatial_to_temporal(N, _S(N), v)
    np.testing.assert_allclose(f, v * N)
    np.testing.assert_allclose(Sf, _S(N) / v)
    assert np.trapezoid(Sf, f) == pytest.approx(VAR, rel=1e-4)
    assert quad(lambda x: _S(x / v)[()] / v, 0, np.inf, limit=200)[0] == \
        pytest.approx(VAR, rel=1e-8)
    n, S = road.temporal_to_spatial(f, Sf, v)
    np.testing.assert_allclose(n, N, rtol=1e-14)
    np.testing.assert_allclose(S, _S(N), rtol=1e-14)


def test_one_two_sided_preserve_variance():
    n2, S2 = road.one_sided_to_two_sided(N, _S(N), mirror=True)
    assert n2.size == 2 * N.size - 1 and np.all(np.diff(n2) > 0)
    np.testing.assert_allclose(S2[N.size - 1:], _S(N) / 2)
    np.testing.assert_allclose(S2, S2[::-1])  # even
    assert np.trapezoid(S2, n2) == pytest.approx(VAR, rel=1e-4)
    assert np.trapezoid(S2, n2) == pytest.approx(np.trapezoid(_S(N), N), rel=1e-12)
    # back: folding the whole line, and from the n >= 0 half
    n1, S1 = road.two_sided_to_one_sided(n2, S2)
    np.testing.assert_allclose(n1, N)
    np.testing.assert_allclose(S1, _S(N), rtol=1e-14)
    nh, Sh = road.one_sided_to_two_sided(N, _S(N))
    np.testing.assert_allclose(road.two_sided_to_one_sided(nh, Sh)[1], _S(N))


def test_fold_uneven_two_sided():
    n = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    S = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    n1, S1 = road.two_sided_to_one_sided(n, S)
    np.testing.assert_allclose(n1, [0, 1, 2])
    np.testing.assert_allclose(S1, [6, 6, 6])
    assert np.trapezoid(S1, n1) == pytest.approx(np.trapezoid(S, n))


def test_per_cycle_per_radian_preserve_variance():
    w, Sw = road.per_cycle_to_per_radian(N, _S(N))
    np.testing.assert_allclose(w, 2 * np.pi * N)
    np.testing.assert_allclose(Sw, _S(N) / (2 * np.pi))
    assert np.trapezoid(Sw, w) == pytest.approx(VAR, rel=1e-4)
    n, S = road.per_radian_to_per_cycle(w, Sw)
    np.testing.assert_allclose(n, N, rtol=1e-14)
    np.testing.assert_allclose(S, _S(N), rtol=1e-14)


def test_converter_errors():
    with pytest.raises(ValueError, match=r"n and S must have the same shape, got "
                                         r"n.shape=\(2,\) and S.shape=\(3,\)"):
        road.spatial_to_temporal([1, 2], [1, 2, 3], 10.0)
    with pytest.raises(ValueError, match="v must be a finite positive number, got v=0"):
        road.spatial_to_temporal([1], [1], 0)
    with pytest.raises(ValueError, match=r"n must be non-negative .* n\[1\]=-1.0"):
        road.one_sided_to_two_sided([0.0, -1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="n must be symmetric about 0"):
        road.two_sided_to_one_sided([-1.0, 0.0, 2.0], [1.0, 1.0, 1.0])


# ------------------------------------------------------- filter in time
@pytest.mark.parametrize("v", [1.0, 20.0])
def test_temporal_filter_reproduces_temporal_psd(v):
    G = G_TEST * road.convergence_factor(2.0) + 0.001  # biproper on purpose
    Gt = road.spatial_to_temporal_filter(G, v)
    assert Gt.isctime(strict=True)
    f = np.logspace(-3, 2, 50)
    q = road.white_noise_intensity()
    S = gfs.filter_spectrum(G, 2 * np.pi * f / v)  # one-sided S(n) at n = f/v
    _, Sf = road.spatial_to_temporal(f / v, S, v)
    # one-sided temporal PSD of Gt under intensity q is 2 q |Gt(j 2 pi f)|^2
    np.testing.assert_allclose(2 * q * gfs.filter_spectrum(Gt, 2 * np.pi * f), Sf,
                               rtol=1e-10)
    np.testing.assert_allclose(np.sort(Gt.poles().real),
                               np.sort(v * ct.poles(G).real))


def test_temporal_filter_keeps_state_covariance():
    G = ct.ss(G_TEST * road.convergence_factor())
    Gt = road.spatial_to_temporal_filter(G, 13.0)
    np.testing.assert_allclose(gfs.vehicles.stationary_covariance(Gt, 0.5),
                               gfs.vehicles.stationary_covariance(G, 0.5), rtol=1e-10,
                               atol=1e-14)


def test_temporal_filter_errors():
    with pytest.raises(ValueError, match="G must be a continuous-time system"):
        road.spatial_to_temporal_filter(ct.ss(0.5, 1, 1, 0, dt=True), 10.0)
    with pytest.raises(ValueError, match="v must be a finite positive number"):
        road.spatial_to_temporal_filter(G_TEST, -3)
