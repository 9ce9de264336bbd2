"""gfs.wind: gust and wind spectra against their closed forms and standards.

Variances by quadrature against sigma^2 (MIL-F-8785C section 3.7.2.1,
MIL-HDBK-1797 appendix A section 4.9.1, IEC 61400-1 ed. 3 Annex B); the
Dryden forms against ``|H(j omega)|^2`` of their rational filters; the
Davenport cross-spectral matrix as a Hermitian PSD matrix with Davenport's
coherence (Davenport, Q. J. R. Meteorol. Soc. 87, 1961).
"""

import re
import warnings
from decimal import Decimal, localcontext
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import gamma as Gamma

import gfs_control as gfs
from gfs_control import wind

COMPONENTS = ["u", "v", "w"]
STANDARDS = ["MIL-F-8785C", "MIL-HDBK-1797"]
# The exact constant of the von Karman forms; 1.339 is its rounding, so the
# spectra integrate to sigma^2 * A_EXACT / 1.339 (both u and v/w forms:
# closed form by Beta integrals).
A_EXACT = Gamma(1 / 3) / (np.sqrt(np.pi) * Gamma(5 / 6))


def _variance(S, scale):
    """int_0^inf S by quadrature, split at the corner `scale`."""
    opts = dict(limit=500, epsabs=0.0, epsrel=1e-11)
    return (quad(S, 0.0, scale, **opts)[0]
            + quad(S, scale, np.inf, **opts)[0])


@pytest.mark.parametrize("standard", STANDARDS)
@pytest.mark.parametrize("component", COMPONENTS)
@pytest.mark.parametrize("V", [60.0, None])
def test_dryden_variance_is_sigma_squared(component, standard, V):
    S = lambda w: wind.dryden(w, sigma=1.7, L=400.0, V=V,  # noqa: E731
                              component=component, standard=standard)
    corner = (1.0 if V is None else V) / 400.0
    assert _variance(S, corner) == pytest.approx(1.7**2, rel=1e-9)


@pytest.mark.parametrize("standard", STANDARDS)
@pytest.mark.parametrize("component", COMPONENTS)
def test_von_karman_variance_is_sigma_squared(component, standard):
    S = lambda w: wind.von_karman(w, sigma=2.0, L=762.0, V=80.0,  # noqa: E731
                                  component=component, standard=standard)
    var = _variance(S, 80.0 / 762.0)
    assert var == pytest.approx(4.0 * A_EXACT / wind.VON_KARMAN_A, rel=1e-8)
    assert var == pytest.approx(4.0, rel=2e-5)   # the standard's rounding


def test_kaimal_variance_and_iec_form():
    sigma, L = wind.kaimal_parameters(12.0, z_hub=90.0, I_ref=0.16)
    # IEC 61400-1 ed. 3: sigma_1 = I_ref (0.75 V_hub + 5.6), L_1 = 8.1 x 42 m.
    assert sigma == pytest.approx(0.16 * (0.75 * 12.0 + 5.6))
    assert L == pytest.approx(8.1 * 42.0)
    S = lambda w: wind.kaimal(w, sigma=sigma, L=L, V=12.0)  # noqa: E731
    assert _variance(S, 12.0 / L) == pytest.approx(sigma**2, rel=1e-9)
    # The standard's own per-Hz form, f S(f) / sigma^2 = 4 fL/V / (1 + 6 fL/V)^(5/3)
    f = np.logspace(-4, 1, 30)
    x = f * L / 12.0
    Sf = wind.kaimal(f, sigma=sigma, L=L, V=12.0, cycles=True)
    np.testing.assert_allclose(f * Sf / sigma**2, 4 * x / (1 + 6 * x) ** (5 / 3),
                               rtol=1e-12)


@pytest.mark.parametrize("component,ratios", [
    ("u", (1.0, 8.1)), ("v", (0.8, 2.7)), ("w", (0.5, 0.66))])
def test_kaimal_parameters_table(component, ratios):
    # Below 60 m, Lambda_1 = 0.7 z_hub (IEC 61400-1 ed. 3, eq. 5).
    s, L = wind.kaimal_parameters(8.0, z_hub=50.0, I_ref=0.12,
                                  component=component)
    assert s == pytest.approx(ratios[0] * 0.12 * (0.75 * 8.0 + 5.6))
    assert L == pytest.approx(ratios[1] * 0.7 * 50.0)


@pytest.mark.parametrize("fn", [wind.dryden, wind.von_karman])
@pytest.mark.parametrize("component", COMPONENTS)
def test_temporal_spatial_and_per_hz_conventions(fn, component):
    kw = dict(sigma=1.2, L=300.0, component=component)
    w = np.logspace(-3, 1, 25)
    S_t = fn(w, V=50.0, **kw)
    # Taylor: omega = V Omega, S(omega) = S(Omega) / V.
    np.testing.assert_allclose(S_t, fn(w / 50.0, V=None, **kw) / 50.0,
                               rtol=1e-13)
    # Per Hz: S_f(f) = 2 pi S(2 pi f), same variance.
    f = w / (2 * np.pi)
    np.testing.assert_allclose(fn(f, V=50.0, cycles=True, **kw),
                               2 * np.pi * S_t, rtol=1e-13)


@pytest.mark.parametrize("fn", [wind.dryden, wind.von_karman])
def test_hdbk_1797_lateral_scale_is_half_of_8785c(fn):
    w = np.logspace(-3, 1, 20)
    a = fn(w, sigma=1.0, L=500.0, V=40.0, component="v")
    b = fn(w, sigma=1.0, L=250.0, V=40.0, component="v",
           standard="MIL-HDBK-1797")
    np.testing.assert_allclose(a, b, rtol=1e-13)
    u = fn(w, sigma=1.0, L=500.0, V=40.0, component="u",
           standard="MIL-HDBK-1797")
    np.testing.assert_allclose(u, fn(w, sigma=1.0, L=500.0, V=40.0), rtol=0)


@pytest.mark.parametrize("standard", STANDARDS)
@pytest.mark.parametrize("component", COMPONENTS)
def test_dryden_is_exactly_its_rational_filter(component, standard):
    kw = dict(sigma=1.3, L=533.0, V=70.0, component=component,
              standard=standard)
    H = wind.dryden_filter(**kw)
    w = np.logspace(-4, 2, 200)
    np.testing.assert_allclose(gfs.filter_spectrum(H, w), wind.dryden(w, **kw),
                               rtol=1e-12)
    # Poles at -V/L (double for v, w), zero at -V/(sqrt(3) L): stable and
    # minimum phase.
    Lf = 533.0 * (2 if component != "u" and standard == "MIL-HDBK-1797" else 1)
    poles = H.poles()
    np.testing.assert_allclose(poles, -70.0 / Lf, rtol=1e-6)
    assert poles.size == (1 if component == "u" else 2)
    if component != "u":
        np.testing.assert_allclose(H.zeros(), -70.0 / (np.sqrt(3) * Lf),
                                   rtol=1e-12)


@pytest.mark.parametrize("standard", STANDARDS)
@pytest.mark.parametrize("component", COMPONENTS)
def test_von_karman_filter_approximates_the_spectrum(component, standard):
    kw = dict(sigma=0.9, L=300.0, V=50.0, component=component,
              standard=standard)
    H = wind.von_karman_filter(**kw)
    assert np.all(H.poles().real < 0) and np.all(H.zeros().real < 0)
    Lf = 300.0 * (2 if component != "u" and standard == "MIL-HDBK-1797" else 1)
    w = np.logspace(-4, 2, 300) * 50.0 / Lf
    err = 10 * np.log10(gfs.filter_spectrum(H, w) / wind.von_karman(w, **kw))
    assert abs(err[0]) < 1e-3                    # same value at omega -> 0
    assert np.max(np.abs(err[w <= 10 * 50.0 / Lf])) < 0.25
    assert np.max(np.abs(err)) < 3.0             # up to 100 V / L


@pytest.mark.parametrize("fn", [wind.von_karman, wind.kaimal])
def test_inertial_range_slope_is_minus_five_thirds(fn):
    w = np.array([1e3, 1e4])
    S = fn(w, sigma=1.0, L=300.0, V=10.0)
    slope = np.diff(np.log10(S))[0]
    assert slope == pytest.approx(-5 / 3, abs=1e-3)


# --- Davenport coherence and the cross-spectral matrix ---

def _kaimal(w):
    return wind.kaimal(w, sigma=1.5, L=340.2, V=10.0)


def test_davenport_matrix_hermitian_psd_with_davenport_coherence():
    w = np.linspace(0.0, 6.0, 61)
    x = np.array([0.0, 5.0, 12.0, 30.0, 31.0])
    Phi = wind.davenport_csd(w, x, _kaimal, V=10.0, decay=8.0)
    assert Phi.shape == (61, 5, 5) and Phi.dtype == float
    np.testing.assert_array_equal(Phi, np.swapaxes(Phi, 1, 2).conj())
    lam = np.linalg.eigvalsh(Phi)
    assert np.all(lam[1:] > 0)                    # distinct points: PD at w > 0
    assert np.all(lam[0] > -1e-12 * lam[0].max())  # rank one at w = 0
    auto = np.diagonal(Phi, axis1=1, axis2=2)
    np.testing.assert_allclose(auto, _kaimal(w)[:, None] * np.ones(5),
                               rtol=1e-14)
    coh = np.abs(Phi) / np.sqrt(auto[:, :, None] * auto[:, None, :])
    f = w / (2 * np.pi)
    d = np.abs(x[:, None] - x[None, :])
    np.testing.assert_allclose(coh[1:], np.exp(-8.0 * f[1:, None, None]
                                               * d / 10.0), rtol=1e-12)
    np.testing.assert_allclose(np.diagonal(coh, axis1=1, axis2=2)[1:], 1.0)


def test_davenport_matrix_along_wind_has_convection_phase():
    w = np.linspace(0.1, 3.0, 30)
    x = np.array([0.0, 4.0, 10.0])
    real = wind.davenport_csd(w, x, _kaimal, V=10.0, decay=8.0)
    Phi = wind.davenport_csd(w, x, _kaimal, V=10.0, decay=8.0, along_wind=True)
    np.testing.assert_allclose(np.abs(Phi), real, rtol=1e-13)
    np.testing.assert_allclose(Phi, np.swapaxes(Phi, 1, 2).conj(), rtol=1e-13)
    assert np.all(np.linalg.eigvalsh(Phi) > 0)
    # Phi_ij = G_i G_j^*, G_j = G_i exp(-s (x_j - x_i) / V): the phase of
    # Phi_01 is omega (x_1 - x_0) / V.
    np.testing.assert_allclose(Phi[:, 0, 1] / real[:, 0, 1],
                               np.exp(1j * w * 4.0 / 10.0), rtol=1e-12)


def test_davenport_matrix_per_point_auto_spectra():
    w = np.logspace(-2, 0, 10)
    S = np.column_stack([_kaimal(w), 4 * _kaimal(w)])
    Phi = wind.davenport_csd(w, [0.0, 10.0], S, V=10.0, decay=10.0)
    np.testing.assert_allclose(Phi[:, 1, 1], 4 * _kaimal(w))
    np.testing.assert_allclose(
        Phi[:, 0, 1], 2 * _kaimal(w)
        * wind.davenport_coherence(w, 10.0, V=10.0, decay=10.0))


# --- bad arguments ---

@pytest.mark.parametrize("fn", [wind.dryden, wind.von_karman])
@pytest.mark.parametrize("kw,match", [
    (dict(sigma=-1.0), "sigma must be a finite positive number.*sigma=-1.0"),
    (dict(L=0.0), "L must be a finite positive number.*L=0.0"),
    (dict(V=-3.0), "V must be a finite positive number.*V=-3.0"),
    (dict(component="x"), r"component must be one of \('u', 'v', 'w'\).*'x'"),
    (dict(standard="MIL-STD"), "standard must be one of.*'MIL-STD'"),
])
def test_gust_spectra_reject_bad_arguments(fn, kw, match):
    args = dict(sigma=1.0, L=100.0, V=30.0) | kw
    with pytest.raises(ValueError, match=match):
        fn([0.1, 1.0], **args)


@pytest.mark.parametrize("omega,match", [
    ([0.1, -1.0], r"omega must hold finite non-negative.*omega\[1\]=-1.0"),
    ([np.nan], r"omega\[0\]=nan"),
    ("abc", "omega must be an array of real frequencies"),
])
def test_spectra_reject_bad_frequencies(omega, match):
    with pytest.raises(ValueError, match=match):
        wind.kaimal(omega, sigma=1.0, L=100.0, V=10.0)


@pytest.mark.parametrize("fn", [wind.dryden_filter, wind.von_karman_filter])
def test_filters_need_a_speed(fn):
    with pytest.raises(ValueError, match="V must be .* got V=None"):
        fn(sigma=1.0, L=100.0, V=None)


def test_kaimal_parameters_reject_bad_arguments():
    with pytest.raises(ValueError, match="z_hub must be a finite positive"):
        wind.kaimal_parameters(10.0, z_hub=-1.0, I_ref=0.16)
    with pytest.raises(ValueError, match="component must be one of"):
        wind.kaimal_parameters(10.0, z_hub=90.0, I_ref=0.16, component="z")


@pytest.mark.parametrize("kw,match", [
    (dict(positions=[[0.0, 1.0]]), "positions must be a non-empty 1-D"),
    (dict(positions=[0.0, np.inf]), "positions must be a non-empty 1-D"),
    (dict(spectrum=np.ones(3)), r"spectrum must give shape \(5,\) or \(5, 2\)"
                                r".*got shape \(3,\)"),
    (dict(spectrum=-np.ones(5)), "spectrum must be finite and non-negative"),
    (dict(decay=0.0), "decay must be a finite positive number"),
    (dict(V=np.nan), "V must be a finite positive number, got V=nan"),
])
def test_davenport_csd_rejects_bad_arguments(kw, match):
    args = dict(positions=[0.0, 1.0], spectrum=np.ones(5), V=10.0,
                decay=7.0) | kw
    with pytest.raises(ValueError, match=match):
        wind.davenport_csd(np.linspace(0, 1, 5), args.pop("positions"),
                           args.pop("spectrum"), **args)


# --- issue 21: parameters, extreme frequencies, float64 limits ---
#
# Reference values at extreme arguments come from the formulas above
# evaluated in decimal arithmetic (50 digits, exponents to 1e+-999999), so
# that nothing in the reference overflows or underflows before it is rounded
# to float64 once.

PI = Decimal("3.14159265358979323846264338327950288419716939937510")


def _dec(x):
    return Decimal(float(x))


def _ref_gust(kind, component, w, sigma, L, V, cycles=False):
    """MIL-F-8785C Dryden / von Karman (8785C scales), one-sided."""
    with localcontext() as ctx:
        ctx.prec = 50
        w, s, L = _dec(w), _dec(sigma), _dec(L)
        if cycles:
            w = 2 * PI * w
        Om, scale = (w, Decimal(1)) if V is None else (w / _dec(V), 1 / _dec(V))
        if kind == "dryden":
            x2 = (L * Om) ** 2
            S = (s**2 * 2 * L / PI / (1 + x2) if component == "u" else
                 s**2 * L / PI * (1 + 3 * x2) / (1 + x2) ** 2)
        else:
            x2 = (Decimal("1.339") * L * Om) ** 2
            S = (s**2 * 2 * L / PI / (1 + x2) ** (Decimal(5) / 6)
                 if component == "u" else
                 s**2 * L / PI * (1 + Decimal(8) / 3 * x2)
                 / (1 + x2) ** (Decimal(11) / 6))
        S = scale * S * (2 * PI if cycles else 1)
        return float(S) if S < Decimal(np.finfo(float).max) else np.inf


def _ref_kaimal(w, sigma, L, V, cycles=False):
    """IEC 61400-1 Kaimal, per rad/s (per Hz if cycles)."""
    with localcontext() as ctx:
        ctx.prec = 50
        w, s, L, V = _dec(w), _dec(sigma), _dec(L), _dec(V)
        if cycles:
            w = 2 * PI * w
        S = s**2 * 2 * L / (PI * V) / (1 + 3 * L * w / (PI * V)) ** (Decimal(5) / 3)
        S = S * (2 * PI if cycles else 1)
        return float(S) if S < Decimal(np.finfo(float).max) else np.inf


def _ref_coherence(w, d, V, decay, cycles=False):
    """Davenport: exp(-decay f |d| / V), f = w / (2 pi) (w itself if cycles)."""
    with localcontext() as ctx:
        ctx.prec = 50
        f = _dec(w) if cycles else _dec(w) / (2 * PI)
        return float((-_dec(decay) * f * abs(_dec(d)) / _dec(V)).exp())


W_EXTREME = [0.0, 1e-300, 1e-80, 1e-3, 1.0, 1e300]
TINY = np.finfo(float).tiny


def _assert_matches(S, ref, rtol):
    """Equal to the reference: relative where it is a normal float, within
    a few units of the last place of the subnormals below."""
    S, ref = np.asarray(S), np.asarray(ref)
    assert np.all(np.isfinite(S)) and np.all(S >= 0)
    normal = ref >= TINY
    np.testing.assert_allclose(S[normal], ref[normal], rtol=rtol, atol=0)
    np.testing.assert_allclose(S[~normal], ref[~normal], rtol=0, atol=1e-321)


#: Each helper with ordinary arguments: (call, its physical parameters).
ORDINARY = {
    "dryden": (lambda **kw: wind.dryden([0.5, 1.0], **kw),
               dict(sigma=1.2, L=300.0, V=50.0)),
    "von_karman": (lambda **kw: wind.von_karman([0.5, 1.0], **kw),
                   dict(sigma=1.2, L=300.0, V=50.0)),
    "kaimal": (lambda **kw: wind.kaimal([0.5, 1.0], **kw),
               dict(sigma=1.2, L=300.0, V=12.0)),
    "dryden_filter": (wind.dryden_filter, dict(sigma=1.2, L=300.0, V=50.0)),
    "von_karman_filter": (wind.von_karman_filter,
                          dict(sigma=1.2, L=300.0, V=50.0)),
    "kaimal_parameters": (lambda V_hub, **kw: wind.kaimal_parameters(V_hub,
                                                                     **kw),
                          dict(V_hub=10.0, z_hub=90.0, I_ref=0.16)),
    "davenport_coherence": (
        lambda **kw: wind.davenport_coherence([0.1, 1.0], 5.0, **kw),
        dict(V=10.0, decay=7.0)),
    "davenport_csd": (
        lambda **kw: wind.davenport_csd([0.1, 1.0], [0.0, 5.0], np.ones(2),
                                        **kw),
        dict(V=10.0, decay=7.0)),
}
CALLS = [(name, p) for name, (_, kw) in ORDINARY.items() for p in kw]


def _call(name, param, value):
    fn, kw = ORDINARY[name]
    return fn(**(kw | {param: value}))


BAD_VALUES = ["3", b"3", True, False, np.True_, 1 + 0j, np.complex128(2.0),
              np.nan, np.inf, -np.inf, 0.0, -0.0, -1.0, -5e-324,
              [1.0], (1.0,), np.array([1.0, 2.0]), np.array([2.0]),
              np.array(True), object()]


@pytest.mark.parametrize("bad", BAD_VALUES, ids=repr)
@pytest.mark.parametrize("name,param", CALLS)
def test_parameters_must_be_finite_positive_real_numbers(name, param, bad):
    # issue 21: "Strings and True are accepted as parameters".
    with pytest.raises(ValueError, match=re.escape(
            f"{param} must be a finite positive number, got {param}={bad!r}")):
        _call(name, param, bad)


@pytest.mark.parametrize("name,param", CALLS)
def test_parameters_beyond_float64_and_none_are_refused(name, param):
    with pytest.raises(ValueError, match=f"{param} must be a finite positive "
                                         r"number \(a float64\)"):
        _call(name, param, 10**400)
    if not (param == "V" and name in ("dryden", "von_karman")):
        with pytest.raises(ValueError, match=f"got {param}=None"):
            _call(name, param, None)
    else:                                  # V=None: the spatial spectrum
        _call(name, param, None)


@pytest.mark.parametrize("value", [np.float64(2.0), np.float32(2.0),
                                   np.int64(2), 2, np.array(2.0),
                                   Fraction(2)], ids=repr)
def test_numpy_scalars_ints_and_0d_arrays_are_numbers(value):
    w = np.logspace(-3, 1, 7)
    for fn in (wind.dryden, wind.von_karman, wind.kaimal):
        np.testing.assert_array_equal(fn(w, sigma=value, L=300.0, V=50.0),
                                      fn(w, sigma=2.0, L=300.0, V=50.0))


@pytest.mark.parametrize("fn,kw", [
    (wind.dryden, dict(sigma=1.0, L=100.0, V=10.0)),
    (wind.von_karman, dict(sigma=1.0, L=100.0, V=10.0)),
    (wind.kaimal, dict(sigma=1.0, L=100.0, V=10.0)),
    (wind.davenport_coherence, dict(separation=1.0, V=10.0, decay=7.0)),
])
@pytest.mark.parametrize("flag", ["yes", 1, 0, None, np.array([True])],
                         ids=repr)
def test_cycles_must_be_a_bool(fn, kw, flag):
    with pytest.raises(ValueError, match=re.escape(
            f"cycles must be True or False, got cycles={flag!r}")):
        fn([0.1], cycles=flag, **kw)


def test_along_wind_must_be_a_bool():
    with pytest.raises(ValueError, match="along_wind must be True or False, "
                                         "got along_wind='no'"):
        wind.davenport_csd([0.1], [0.0, 1.0], np.ones(1), V=10.0, decay=7.0,
                           along_wind="no")


@pytest.mark.parametrize("omega", [["1.0"], [True, False], [1j], [[1.0], [2.0, 3.0]],
                                   [None]], ids=repr)
def test_frequencies_must_be_real_numbers(omega):
    with pytest.raises(ValueError, match="omega must be an array of real "
                                         "frequencies"):
        wind.dryden(omega, sigma=1.0, L=100.0, V=10.0)


@pytest.mark.parametrize("standard", STANDARDS)
@pytest.mark.parametrize("component", COMPONENTS)
@pytest.mark.parametrize("fn", [wind.dryden, wind.von_karman])
def test_gust_spectra_at_extreme_frequencies(fn, component, standard):
    # issue 21: "numpy warnings escape on valid input: Dryden and von Karman
    # at omega = 1e300" (warnings are errors here).  S(0) is the closed form
    # sigma^2 (2 L / pi) / V (u) or sigma^2 (L / pi) / V (v, w); at 1e-300
    # and 1e-80 (L omega / V)^2 < 1e-150 leaves it unchanged in float64; at
    # 1e300 the true value (< 1e-500) underflows to exactly 0.
    kw = dict(sigma=2.0, L=533.0, V=50.0, component=component,
              standard=standard)
    with warnings.catch_warnings():
        warnings.simplefilter("error")      # whatever pytest is told
        S = fn([0.0, 1e-300, 1e-80, 1e300], **kw)
    Lf = 533.0 * (2 if component != "u" and standard == "MIL-HDBK-1797" else 1)
    S0 = 4.0 * (2 if component == "u" else 1) * Lf / np.pi / 50.0
    assert S[0] == pytest.approx(S0, rel=1e-15)
    assert S[1] == S[0] and S[2] == S[0]
    assert S[3] == 0.0
    assert fn(1e300, **kw) == 0.0 and np.ndim(fn(1e300, **kw)) == 0


@pytest.mark.parametrize("cycles", [False, True])
@pytest.mark.parametrize("component", COMPONENTS)
@pytest.mark.parametrize("kind,fn", [("dryden", wind.dryden),
                                     ("vk", wind.von_karman)])
@pytest.mark.parametrize("param,value", [
    (None, None), ("sigma", 1e-300), ("sigma", 1e200), ("L", 1e-300),
    ("L", 1e200), ("V", 1e-300), ("V", 1e200), ("V", None)])
def test_gust_spectra_are_right_at_extreme_arguments(kind, fn, component,
                                                     param, value, cycles):
    # Every omega in W_EXTREME, every parameter at 1e-300 and 1e200: the
    # correctly rounded value (0 where it underflows), or, where it exceeds
    # the largest float64 (sigma^2 = 1e400), a ValueError naming the
    # parameters.
    kw = dict(sigma=2.0, L=300.0, V=50.0)
    if param is not None:
        kw[param] = value
    ref = [_ref_gust(kind, component, w, cycles=cycles, **kw)
           for w in W_EXTREME]
    if np.isinf(ref).any():
        with pytest.raises(ValueError, match=re.escape(
                f"sigma={kw['sigma']!r}, L={kw['L']!r}, V={kw['V']!r} give "
                "a density of about") + ".*overflows float64"):
            fn(W_EXTREME, component=component, cycles=cycles, **kw)
        finite = np.isfinite(ref)
        S = fn(np.array(W_EXTREME)[finite], component=component,
               cycles=cycles, **kw)
        ref = np.array(ref)[finite]
    else:
        S = fn(W_EXTREME, component=component, cycles=cycles, **kw)
    _assert_matches(S, ref, rtol=1e-12)


@pytest.mark.parametrize("cycles", [False, True])
@pytest.mark.parametrize("param,value", [
    (None, None), ("sigma", 1e-300), ("sigma", 1e200), ("L", 1e-300),
    ("L", 1e200), ("V", 1e-300), ("V", 1e200)])
def test_kaimal_is_right_at_extreme_arguments(param, value, cycles):
    kw = dict(sigma=2.0, L=340.2, V=12.0)
    if param is not None:
        kw[param] = value
    ref = np.array([_ref_kaimal(w, cycles=cycles, **kw) for w in W_EXTREME])
    finite = np.isfinite(ref)
    if not finite.all():
        with pytest.raises(ValueError, match="overflows float64"):
            wind.kaimal(W_EXTREME, cycles=cycles, **kw)
    S = wind.kaimal(np.array(W_EXTREME)[finite], cycles=cycles, **kw)
    _assert_matches(S, ref[finite], rtol=1e-12)


def test_gust_spectra_overflow_only_where_the_density_does():
    # issue 21: sigma = 1e200 raised a bare OverflowError.  sigma^2 = 1e400
    # cannot be represented: S(1 rad/s) = sigma^2 (2 L / (pi V)) / (1 +
    # (L / V)^2) = 6.3e398 is refused, naming sigma; far up the tail the same
    # spectrum is a float64 again (at 1e100 rad/s, 2 sigma^2 V / (pi L
    # omega^2) = 6.37e198) and is returned.
    with pytest.raises(ValueError, match=r"sigma=1e\+200, L=100.0, V=10.0 give "
                                         r"a density of about 6.3e\+398 at "
                                         r"omega\[0\]=1.0, which overflows"):
        wind.dryden([1.0], sigma=1e200, L=100.0, V=10.0)
    # From its logarithm (log S = 457.8): to |log S| eps, 1e-13 relative.
    S = wind.dryden(1e100, sigma=1e200, L=100.0, V=10.0)
    assert S == pytest.approx(_ref_gust("dryden", "u", 1e100, 1e200, 100.0,
                                        10.0), rel=2e-13)
    assert S == pytest.approx(2 * 10.0 / (np.pi * 100.0) * 1e200, rel=2e-13)


@pytest.mark.parametrize("fn", [wind.dryden, wind.von_karman, wind.kaimal])
def test_no_floating_point_exception_even_when_numpy_raises(fn):
    # Nothing overflows, divides by zero or is invalid inside (not merely
    # silenced), and the caller's numpy error state is left as it was.
    w = np.array(W_EXTREME)
    with np.errstate(over="raise", divide="raise", invalid="raise"):
        before = np.geterr()
        for kw in (dict(sigma=1e-300, L=1e200, V=1e-300),
                   dict(sigma=2.0, L=1e-300, V=1e200),
                   dict(sigma=1e150, L=1e-300, V=1e-300)):
            fn(w, **kw)
            fn(w, cycles=True, **kw)
        assert np.geterr() == before
        wind.davenport_coherence(w, [[0.0], [1e300]], V=1e-300, decay=1e200)
        wind.davenport_csd(w, [0.0, 1e-300, 1e300], np.ones(w.size), V=1e-300,
                           decay=1e-300, along_wind=True)


@pytest.mark.parametrize("V,decay", [(10.0, 7.0), (1e-300, 7.0), (1e200, 7.0),
                                     (10.0, 1e-300), (10.0, 1e200),
                                     (1e-300, 1e200)])
@pytest.mark.parametrize("cycles", [False, True])
def test_davenport_coherence_at_extreme_arguments(V, decay, cycles):
    d = np.array([0.0, 1e-300, 1.0, 25.0, 1e300])
    w = np.array(W_EXTREME)
    g = wind.davenport_coherence(w[:, None], d[None], V=V, decay=decay,
                                 cycles=cycles)
    assert g.shape == (w.size, d.size)
    ref = np.array([[_ref_coherence(x, s, V, decay, cycles) for s in d]
                    for x in w])
    assert np.all(g[:, 0] == 1.0) and np.all(g[0] == 1.0)   # d = 0, f = 0
    _assert_matches(g, ref, rtol=1e-12)


@pytest.mark.parametrize("V,decay", [(1e-300, 7.0), (1e200, 1e-300),
                                     (1e-300, 1e-300), (1e200, 1e200)])
@pytest.mark.parametrize("along_wind", [False, True])
def test_davenport_csd_at_extreme_arguments(V, decay, along_wind):
    w = np.array(W_EXTREME)
    x = np.array([0.0, 1e-300, 3.0, 1e300])
    S = np.array([1.0, 1e-300, 2.0, 1e300, 3.0, 1e-80])
    Phi = wind.davenport_csd(w, x, S, V=V, decay=decay, along_wind=along_wind)
    assert np.all(np.isfinite(Phi))
    np.testing.assert_array_equal(Phi, np.swapaxes(Phi, 1, 2).conj())
    np.testing.assert_allclose(np.diagonal(Phi, axis1=1, axis2=2),
                               S[:, None] * np.ones(x.size), rtol=1e-15)
    coh = np.abs(Phi) / S[:, None, None]
    ref = np.array([[[_ref_coherence(f, a - b, V, decay) for b in x] for a in x]
                    for f in w])
    np.testing.assert_allclose(coh, ref, rtol=1e-12, atol=1e-300)


def test_davenport_csd_refuses_a_convection_phase_beyond_float64():
    # omega d / V = 1e310 rad cannot be represented, and the coherence there
    # is not 0 (decay f d / V = 8e-15 with decay = 5e-324): say so rather
    # than return NaN.  Where the cross-spectrum is 0, its phase is moot.
    with pytest.raises(ValueError, match=r"convection phase .* overflows "
                                         r"float64 at omega\[1\]=1e\+300"):
        wind.davenport_csd([1.0, 1e300], [0.0, 1.0], np.ones(2), V=1e-10,
                           decay=5e-324, along_wind=True)
    Phi = wind.davenport_csd([1.0, 1e300], [0.0, 1.0], np.ones(2), V=1e-10,
                             decay=7.0, along_wind=True)
    assert Phi[1, 0, 1] == 0.0 and Phi[1, 0, 0] == 1.0


def test_reference_filters_refuse_unrepresentable_coefficients():
    # T = L / V = 1e200 s: T^2 and T^3 (von Karman) exceed float64.  The
    # first-order Dryden u filter has only T and is built.
    H = wind.dryden_filter(sigma=1.0, L=1e200, V=1.0)
    np.testing.assert_array_equal(H.den[0][0], [1e200, 1.0])
    assert H.num[0][0][0] == pytest.approx(np.sqrt(2e200 / np.pi), rel=1e-15)
    for fn, component in [(wind.dryden_filter, "v"),
                          (wind.von_karman_filter, "u"),
                          (wind.von_karman_filter, "w")]:
        with pytest.raises(ValueError, match=r"sigma=1.0, L=1e\+200, V=1.0 "
                                             r"give the filter a coefficient"):
            fn(sigma=1.0, L=1e200, V=1.0, component=component)
    # sigma = 1e200: the density overflows at low frequency, the filter's
    # coefficients (proportional to sigma) do not.
    H = wind.von_karman_filter(sigma=1e200, L=300.0, V=50.0, component="v")
    np.testing.assert_allclose(
        H.num[0][0],
        1e200 * wind.von_karman_filter(sigma=1.0, L=300.0, V=50.0,
                                       component="v").num[0][0], rtol=1e-15)


def test_kaimal_parameters_overflow_is_named():
    with pytest.raises(ValueError, match=r"sigma_1 = I_ref \(0.75 V_hub \+ 5.6\) "
                                         r"overflows float64 for I_ref=1e\+200, "
                                         r"V_hub=1e\+200"):
        wind.kaimal_parameters(1e200, z_hub=90.0, I_ref=1e200)
    s, L = wind.kaimal_parameters(1e200, z_hub=90.0, I_ref=1e-300)
    assert s == pytest.approx(0.75e-100, rel=1e-15) and L == 8.1 * 42.0


@pytest.mark.parametrize("cycles", [False, True], ids=["per-radian", "per-cycle"])
@pytest.mark.parametrize("V", [60.0, None], ids=["temporal", "spatial"])
@pytest.mark.parametrize("standard", STANDARDS)
@pytest.mark.parametrize("component", COMPONENTS)
@pytest.mark.parametrize("fn", [wind.dryden, wind.von_karman])
def test_gust_variance_in_each_documented_unit(fn, component, standard, V,
                                               cycles):
    # The one-sided integral over the helper's own frequency argument (rad/s,
    # Hz, rad/m or cycles/m) is sigma^2 (MIL-F-8785C 3.7.2.1): exactly for
    # Dryden, to the rounding of a = 1.339 for von Karman (A_EXACT / 1.339 =
    # 1 - 1.10e-5).
    sigma, L = 1.7, 400.0
    S = lambda w: fn(w, sigma=sigma, L=L, V=V, component=component,  # noqa: E731
                     standard=standard, cycles=cycles)
    corner = (1.0 if V is None else V) / L / (2 * np.pi if cycles else 1.0)
    exact = 1.0 if fn is wind.dryden else A_EXACT / wind.VON_KARMAN_A
    assert _variance(S, corner) == pytest.approx(sigma**2 * exact, rel=1e-9)


@pytest.mark.parametrize("cycles", [False, True], ids=["per-rad/s", "per-Hz"])
def test_kaimal_variance_in_each_documented_unit(cycles):
    # IEC 61400-1 ed. 3 Annex B: int_0^inf S_k(f) df = sigma_k^2, and the
    # same per rad/s.
    S = lambda w: wind.kaimal(w, sigma=2.3, L=340.2, V=12.0,  # noqa: E731
                              cycles=cycles)
    corner = 12.0 / 340.2 / (2 * np.pi if cycles else 1.0)
    assert _variance(S, corner) == pytest.approx(2.3**2, rel=1e-9)


@pytest.mark.parametrize("cycles", [False, True])
@pytest.mark.parametrize("V", [60.0, None])
@pytest.mark.parametrize("component", COMPONENTS)
@pytest.mark.parametrize("kind,fn", [("dryden", wind.dryden),
                                     ("vk", wind.von_karman)])
def test_ordinary_arguments_are_within_a_few_ulps(kind, fn, component, V,
                                                  cycles):
    # Ordinary parameters are evaluated as the standards write them (the
    # logarithmic form, for extreme ones, would be ~1e-14 off here).
    w = np.logspace(-5, 3, 200)
    S = fn(w, sigma=1.7, L=400.0, V=V, component=component, cycles=cycles)
    ref = [_ref_gust(kind, component, x, 1.7, 400.0, V, cycles) for x in w]
    np.testing.assert_allclose(S, ref, rtol=4e-15, atol=0)
    if kind == "dryden" or component == "u":
        S = wind.kaimal(w, sigma=1.7, L=400.0, V=12.0, cycles=cycles)
        ref = [_ref_kaimal(x, 1.7, 400.0, 12.0, cycles) for x in w]
        np.testing.assert_allclose(S, ref, rtol=4e-15, atol=0)
