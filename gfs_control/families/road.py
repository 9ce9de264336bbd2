"""Road-roughness spectra, unit converters and the paper's Section V data.

Spectra of a road profile z(x) (x in m) are given here as functions of the
spatial frequency n in cycles/m and, unless a function says otherwise, as
**one-sided** densities in m^2/(cycle/m) = m^3, so that the profile variance
is ``sigma^2 = int_0^inf S(n) dn``.  This is the convention of ISO 8608, of
Dodds & Robson (1973) and of the paper's Fig. 1.

Which convention ``fit_spectrum`` needs
---------------------------------------
:func:`gfs_control.fit_spectrum` fits ``|G(j omega)|^2 = S`` to the samples
exactly as given.  The paper (and :func:`road_example`) hands it
``omega = 2 pi n`` in rad/m together with the one-sided, per-cycle ``S(n)``,
so the fitted filter satisfies ``|G(j 2 pi n)|^2 = S(n)``; its s is in rad/m.

White noise ``w`` of intensity ``q`` (two-sided spectral density q, i.e.
``E[w(x) w(x')] = q delta(x - x')``) through G gives a profile with the
two-sided per-cycle PSD ``q |G(j 2 pi n)|^2`` and variance
``(q / 2 pi) int |G(j omega)|^2 d omega``.  Hence:

- **unit-intensity** white noise reproduces S as a *two-sided* PSD (variance
  ``2 int_0^inf S dn``, twice the target);
- to simulate a profile whose *one-sided* PSD is S (the usual case), drive G
  with white noise of intensity **q = 1/2** (equivalently, unit intensity
  through ``G / sqrt(2)``).  In a Lyapunov equation this is
  ``A P + P A^T + q B B^T = 0``; for samples at spacing h it is the noise
  covariance of :func:`gfs_control.discretize_noise`.

:func:`white_noise_intensity` returns q for each convention; the simulation
(:func:`gfs_control.simulate_profile`) and the ride study
(:func:`gfs_control.ride_study`) use it.

Converters
----------
Each converter keeps the variance (the integral of the density over its own
frequency axis) unchanged:

- spatial <-> temporal at speed v: ``f = v n``, ``S_f(f) = S(n) / v``;
- one-sided <-> two-sided: ``S_two(+-n) = S_one(n) / 2`` for n >= 0;
- per cycle <-> per radian: ``omega = 2 pi n``, ``S_omega = S_n / (2 pi)``.

A spatial filter becomes a temporal one with :func:`spatial_to_temporal_filter`.
"""

import numpy as np
import control as ct
from scipy.special import gamma as _gamma, kv as _kv

from ..pipeline.response import _check_system

__all__ = [
    "split_power_law",
    "integrated_white_noise",
    "dodds_robson",
    "iso8608_psd",
    "ISO8608_CLASSES",
    "road_example",
    "fft_profile",
    "convergence_factor",
    "white_noise_intensity",
    "spatial_to_temporal",
    "temporal_to_spatial",
    "one_sided_to_two_sided",
    "two_sided_to_one_sided",
    "per_cycle_to_per_radian",
    "per_radian_to_per_cycle",
    "spatial_to_temporal_filter",
    "two_track_spectrum",
    "isotropic_coherence",
    "rational_coherence",
]

#: Section V of Akcay & Turkay: kappa (m^3), n0 (cycles/m), delta1, delta2.
PAPER_KAPPA = 0.76e-5
PAPER_N0 = 0.15708
PAPER_DELTA1 = 1.6
PAPER_DELTA2 = 1.1

#: ISO 8608 road classes, A (smoothest) to H.
ISO8608_CLASSES = "ABCDEFGH"
_ISO_N0 = 0.1            # cycles/m
_ISO_A_MEAN = 16e-6      # m^3, Gd(n0) of class A, geometric mean of its range
_ISO_LEVELS = {"lower": 0.5, "mean": 1.0, "upper": 2.0}


def _positive(name, value):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a finite positive number, got {name}={value!r}"
        ) from None
    if not np.isfinite(x) or x <= 0:
        raise ValueError(f"{name} must be a finite positive number, got {name}={x}")
    return x


def _finite(name, value):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {name}={value!r}"
                         ) from None
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {name}={x}")
    return x


def _power_law(n, n0, w_low, w_high):
    """(|n|/n0)^(-w_low) below n0, (|n|/n0)^(-w_high) from n0 on; inf at 0."""
    r = np.abs(np.asarray(n, dtype=float)) / n0
    with np.errstate(divide="ignore"):
        out = np.where(r < 1, r ** -w_low, r ** -w_high)
    return out[()] if out.ndim == 0 else out


def split_power_law(n, kappa=PAPER_KAPPA, n0=PAPER_N0, delta1=PAPER_DELTA1,
                    delta2=PAPER_DELTA2):
    """Split power-law road spectrum, Section V of Akcay & Turkay.

    ::

        S(n) = kappa |n/n0|^(-2 delta1),   0 < |n| < n0,
        S(n) = kappa |n/n0|^(-2 delta2),   n0 <= |n|.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m.  ``S(0)`` is ``inf``.
    kappa : float
        Level at ``n0``, m^2/(cycle/m).  Default 0.76e-5, the paper's value.
    n0 : float
        Break frequency, cycles/m.  Default 0.15708, the paper's value.
    delta1, delta2 : float
        Half the slopes (on log-log axes) below and above `n0`.  Defaults
        1.6 and 1.1, the paper's values "obtained by trial and error".

    Returns
    -------
    S : ndarray or float
        One-sided PSD in m^2/(cycle/m), as in the paper's Fig. 1.

    See Also
    --------
    dodds_robson : the same law written with the slopes ``w = 2 delta``.
    integrated_white_noise, road_example

    References
    ----------
    .. [1] H. Akcay and S. Turkay, "Identification of continuous-time power
       spectra by generalized Fourier series", Section V.
    .. [2] C. J. Dodds and J. D. Robson, "The description of road surface
       roughness", J. Sound Vib. 31:175-183, 1973.

    Examples
    --------
    >>> float(gfs.road.split_power_law(0.15708))
    7.6e-06
    >>> S = gfs.road.split_power_law([0.01, 10.0])
    >>> bool(0.04 < S[0] < 0.06 and 5e-10 < S[1] < 1e-9)
    True
    """
    kappa = _positive("kappa", kappa)
    n0 = _positive("n0", n0)
    delta1 = _finite("delta1", delta1)
    delta2 = _finite("delta2", delta2)
    return kappa * _power_law(n, n0, 2.0 * delta1, 2.0 * delta2)


def integrated_white_noise(n, kappa=PAPER_KAPPA, n0=PAPER_N0):
    """Integrated white-noise road spectrum, eq. (33): ``kappa (n0/n)^2``.

    The spectrum of the integral of white noise, a road model of Chalasani
    (the paper's ref. [8]); Section V matches it to the data at `n0`.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m (``inf`` at 0).
    kappa, n0 : float
        Level at `n0` (m^2/(cycle/m)) and the matching frequency (cycles/m);
        defaults as in :func:`split_power_law`.

    Returns
    -------
    S : ndarray or float
        One-sided PSD in m^2/(cycle/m).

    Examples
    --------
    >>> float(gfs.road.integrated_white_noise(2 * 0.15708))
    1.9e-06
    """
    kappa = _positive("kappa", kappa)
    n0 = _positive("n0", n0)
    return kappa * _power_law(n, n0, 2.0, 2.0)


def dodds_robson(n, c, n0, w1, w2):
    """Dodds & Robson's two-slope road spectrum.

    ::

        S(n) = c (|n|/n0)^(-w1),   |n| < n0,
        S(n) = c (|n|/n0)^(-w2),   |n| >= n0.

    Dodds & Robson take ``n0 = 1/(2 pi)`` cycles/m and typical slopes
    ``w1`` about 3, ``w2`` about 2; ``c`` is the roughness coefficient.
    :func:`split_power_law` is this law with ``w = 2 delta``.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m (``inf`` at 0).
    c : float
        Level at `n0`, m^2/(cycle/m).
    n0 : float
        Break frequency, cycles/m.
    w1, w2 : float
        Waviness (negative log-log slopes) below and above `n0`.

    Returns
    -------
    S : ndarray or float
        One-sided PSD in m^2/(cycle/m).

    References
    ----------
    .. [1] C. J. Dodds and J. D. Robson, "The description of road surface
       roughness", J. Sound Vib. 31(2):175-183, 1973.

    Examples
    --------
    >>> n0 = 1 / (2 * np.pi)
    >>> float(gfs.road.dodds_robson(2 * n0, c=1e-6, n0=n0, w1=3.0, w2=2.0))
    2.5e-07
    """
    c = _positive("c", c)
    n0 = _positive("n0", n0)
    w1 = _finite("w1", w1)
    w2 = _finite("w2", w2)
    return c * _power_law(n, n0, w1, w2)


def iso8608_psd(n, road_class, level="mean", waviness=2.0):
    """ISO 8608 displacement PSD of a road class.

    ::

        Gd(n) = Gd(n0) (|n|/n0)^(-w),   n0 = 0.1 cycles/m,

    with ``Gd(n0) = 16e-6 * 4**k`` m^3 for class k = 0 (A), 1 (B), ..., 7 (H)
    at the geometric mean of the class, and half / twice that at its lower /
    upper limit (class C: 128e-6, 256e-6, 512e-6 m^3).  ISO 8608 gives no
    lower limit for class A; ``level="lower"`` uses 8e-6 m^3 there.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m (``inf`` at 0).  ISO 8608 defines the
        classes over 0.011 <= n <= 2.83 cycles/m.
    road_class : str
        One of ``"A"`` ... ``"H"``, case-insensitive.
    level : {"lower", "mean", "upper"}
        Position in the class.
    waviness : float
        ``w``, 2 in ISO 8608.

    Returns
    -------
    Gd : ndarray or float
        One-sided PSD in m^3 = m^2/(cycle/m).

    Raises
    ------
    ValueError
        For an unknown `road_class` or `level`, or a non-positive `waviness`.

    References
    ----------
    .. [1] ISO 8608:1995 and ISO 8608:2016, "Mechanical vibration - Road
       surface profiles - Reporting of measured data": the road classes by
       ``Gd(n0)`` at ``n0 = 0.1`` cycles/m, fitted law with ``w = 2``.

    Examples
    --------
    >>> float(gfs.road.iso8608_psd(0.1, "C"))
    0.000256
    >>> [float(gfs.road.iso8608_psd(0.1, "c", level)) for level in
    ...  ("lower", "upper")]
    [0.000128, 0.000512]
    """
    if not isinstance(road_class, str) or road_class.upper() not in set(
            ISO8608_CLASSES) or len(road_class) != 1:
        raise ValueError(
            f"road_class must be one of 'A'...'H' (ISO 8608), got {road_class=}")
    if level not in _ISO_LEVELS:
        raise ValueError(
            f"level must be one of {tuple(_ISO_LEVELS)}, got {level=}")
    waviness = _positive("waviness", waviness)
    k = ISO8608_CLASSES.index(road_class.upper())
    g0 = _ISO_A_MEAN * 4.0 ** k * _ISO_LEVELS[level]
    return g0 * _power_law(n, _ISO_N0, waviness, waviness)


def road_example(cycles=False):
    """The paper's Section V data: 63 samples of the split power law.

    ``n`` is 63 log-spaced points in [0.01, 10] cycles/m and
    ``S_n = split_power_law(n)`` with the paper's constants, in
    m^2/(cycle/m).  The pair comes in one unit system, so that a fit of it
    with its documented flags has the road's variance:

    * by default ``omega = 2 pi n`` in rad/m with ``S = S_n / (2 pi)`` in
      m^2/(rad/m) (:func:`per_cycle_to_per_radian`), for
      ``gfs.fit_spectrum(omega, S)`` (``fit.noise_intensity == pi``);
    * with ``cycles=True``, ``n`` in cycles/m with ``S_n`` in m^2/(cycle/m),
      as the paper fits them (``|G(j 2 pi n)|^2 = S_n(n)``), for
      ``gfs.fit_spectrum(n, S_n, cycles=True)`` (``fit.noise_intensity ==
      0.5``).

    Both fits give the same variance, and filters that differ by the
    constant factor ``sqrt(2 pi)``.

    Parameters
    ----------
    cycles : bool
        Return ``n`` in cycles/m with S per cycle/m instead of ``omega`` in
        rad/m with S per rad/m.

    Returns
    -------
    omega : ndarray, shape (63,)
        rad/m (cycles/m with ``cycles=True``).
    S : ndarray, shape (63,)
        One-sided PSD in m^2/(rad/m) (m^2/(cycle/m) with ``cycles=True``).

    Examples
    --------
    >>> omega, S = gfs.road.road_example()
    >>> omega.shape, bool(np.isclose(omega[0], 2 * np.pi * 0.01))
    ((63,), True)
    >>> fit = gfs.fit_spectrum(omega, S, order=4, extrapolation="flat")
    >>> n, S_n = gfs.road.road_example(cycles=True)
    >>> fit_n = gfs.fit_spectrum(n, S_n, cycles=True, order=4,
    ...                          extrapolation="flat")
    >>> fit.noise_intensity, fit_n.noise_intensity
    (3.14159..., 0.5)
    >>> bool(np.isclose(fit.variance(), fit_n.variance(), rtol=1e-6))
    True
    """
    n = np.logspace(-2, 1, 63)
    S_n = split_power_law(n)
    return (n, S_n) if cycles else per_cycle_to_per_radian(n, S_n)


def fft_profile(psd, n_points, spacing, rng=None):
    """Gaussian profile with a one-sided PSD, by FFT synthesis.

    Unit-variance white noise at `spacing` has the one-sided PSD
    ``2 spacing``; its DFT is shaped by ``sqrt(psd(n) / (2 spacing))`` at the
    DFT frequencies ``n = k / (n_points spacing)``, ``k >= 1`` (no mean), so
    the profile is a periodic Gaussian process whose spectral lines carry
    ``psd(n)`` per cycle/m.  Unlike :func:`gfs_control.simulate_profile` it
    needs no filter, only the PSD (the benchmark's Welch cases use it).

    Parameters
    ----------
    psd : callable
        One-sided PSD ``psd(n)``, m^2/(cycle/m), for ``n > 0`` cycles/m.
    n_points : int
    spacing : float
        Sample spacing, m.
    rng : numpy.random.Generator, optional

    Returns
    -------
    z : ndarray, shape (n_points,)
        Heights, m.

    Examples
    --------
    >>> psd = lambda n: gfs.road.iso8608_psd(n, "C")
    >>> z = gfs.road.fft_profile(psd, 2**16, 0.05, np.random.default_rng(0))
    >>> n = np.fft.rfftfreq(2**16, 0.05)[1:]
    >>> variance = np.sum(psd(n)) / (2**16 * 0.05)  # sum of the lines
    >>> bool(abs(z.var() / variance - 1) < 0.3)
    True
    """
    n_points = int(n_points)
    if n_points < 2:
        raise ValueError(f"n_points must be at least 2, got {n_points=}")
    spacing = _positive("spacing", spacing)
    rng = np.random.default_rng() if rng is None else rng
    w = rng.standard_normal(n_points)
    n = np.fft.rfftfreq(n_points, spacing)
    gain = np.zeros_like(n)
    gain[1:] = np.sqrt(np.asarray(psd(n[1:]), dtype=float) / (2.0 * spacing))
    return np.fft.irfft(np.fft.rfft(w) * gain, n_points)


def convergence_factor(a=0.3):
    """The paper's convergence factor ``chi(s) = a / (s + a)``, Section V.

    Unit DC gain and a pole at ``s = -a``; it rolls the fitted spectral factor
    off at high frequencies (the paper plots ``chi * G_N`` with a = 0.3) and
    makes it strictly proper, as a profile simulation needs.

    Parameters
    ----------
    a : float
        Corner, in rad per unit of s (rad/m for road filters:
        ``a / (2 pi)`` cycles/m).

    Returns
    -------
    chi : control.TransferFunction
        Continuous time.

    Examples
    --------
    >>> chi = gfs.road.convergence_factor()
    >>> chi.poles(), float(chi.dcgain())
    (array([-0.3+0.j]), 1.0)
    """
    a = _positive("a", a)
    return ct.tf([a], [1.0, a])


def white_noise_intensity(psd="one-sided", per="cycle"):
    """Intensity q of the white noise that makes ``G`` reproduce its data.

    For a filter fitted with ``|G(j omega)|^2 = S`` (``omega = 2 pi n``),
    white noise of intensity q gives the spectrum S in the stated convention:

    ============  =========  ==========
    psd            per        q
    ============  =========  ==========
    one-sided      cycle      1/2
    two-sided      cycle      1
    one-sided      radian     pi
    two-sided      radian     2 pi
    ============  =========  ==========

    Parameters
    ----------
    psd : {"one-sided", "two-sided"}
        Whether the fitted S integrates to the variance over n >= 0 only or
        over the whole line.
    per : {"cycle", "radian"}
        Whether S is a density per cycle/m (``int S dn``) or per rad/m
        (``int S d omega``).

    Returns
    -------
    q : float

    Examples
    --------
    >>> gfs.road.white_noise_intensity()
    0.5
    """
    sides = {"one-sided": 0.5, "two-sided": 1.0}
    units = {"cycle": 1.0, "radian": 2.0 * np.pi}
    if psd not in sides:
        raise ValueError(f"psd must be one of {tuple(sides)}, got {psd=}")
    if per not in units:
        raise ValueError(f"per must be one of {tuple(units)}, got {per=}")
    return sides[psd] * units[per]


def _pair(name_x, x, name_s, S):
    x = np.asarray(x, dtype=float)
    S = np.asarray(S, dtype=float)
    if x.shape != S.shape:
        raise ValueError(
            f"{name_x} and {name_s} must have the same shape, got "
            f"{name_x}.shape={x.shape} and {name_s}.shape={S.shape}")
    return x, S


def spatial_to_temporal(n, S, v):
    """Spatial PSD to temporal PSD at speed v: ``f = v n``, ``S_f = S / v``.

    A profile z(x) traversed at constant speed v (m/s) is the signal
    z(v t); ``int S_f df = int S dn``, the variance is unchanged.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m.
    S : array_like
        PSD in m^2/(cycle/m) (one- or two-sided, kept as is).
    v : float
        Speed, m/s, ``v > 0``.

    Returns
    -------
    f : ndarray
        Frequency in Hz.
    S_f : ndarray
        PSD in m^2/Hz.

    Examples
    --------
    >>> f, Sf = gfs.road.spatial_to_temporal([0.1], [256e-6], v=20.0)
    >>> float(f[0]), float(Sf[0])
    (2.0, 1.28e-05)
    """
    n, S = _pair("n", n, "S", S)
    v = _positive("v", v)
    return v * n, S / v


def temporal_to_spatial(f, S_f, v):
    """Temporal PSD to spatial PSD at speed v: ``n = f / v``, ``S = v S_f``.

    Inverse of :func:`spatial_to_temporal`; preserves the variance.

    Examples
    --------
    >>> n, S = gfs.road.temporal_to_spatial([2.0], [1.28e-5], v=20.0)
    >>> float(n[0]), float(S[0])
    (0.1, 0.000256)
    """
    f, S_f = _pair("f", f, "S_f", S_f)
    v = _positive("v", v)
    return f / v, v * S_f


def one_sided_to_two_sided(n, S, *, mirror=False):
    """One-sided PSD (n >= 0) to the even two-sided PSD: ``S_two = S / 2``.

    ``int_-inf^inf S_two dn = int_0^inf S dn``.

    Parameters
    ----------
    n : array_like
        Non-negative frequencies (any unit).
    S : array_like
        One-sided PSD at `n`.
    mirror : bool
        If True, return the two-sided PSD on the whole line: the frequencies
        ``-n`` and ``n``, sorted (0 once).  Default False: the values at the
        given ``n >= 0``, understood as those at ``+-n``.

    Returns
    -------
    n : ndarray
    S_two : ndarray

    Examples
    --------
    >>> gfs.road.one_sided_to_two_sided([0.0, 1.0], [4.0, 2.0], mirror=True)
    (array([-1.,  0.,  1.]), array([1., 2., 1.]))
    """
    n, S = _pair("n", n, "S", S)
    if np.any(n < 0):
        bad = int(np.flatnonzero(n < 0)[0])
        raise ValueError(
            f"n must be non-negative for a one-sided PSD, found n[{bad}]={n[bad]}")
    S2 = S / 2.0
    if not mirror:
        return n, S2
    order = np.argsort(n.ravel(), kind="stable")
    n, S2 = n.ravel()[order], S2.ravel()[order]
    keep = n > 0
    return (np.concatenate([-n[keep][::-1], n]),
            np.concatenate([S2[keep][::-1], S2]))


def two_sided_to_one_sided(n, S):
    """Two-sided PSD to the one-sided PSD on n >= 0.

    If all ``n >= 0``, the PSD is taken as even: ``S_one = 2 S``.  If `n`
    holds negative frequencies too, it must be symmetric about 0 and the two
    halves are folded: ``S_one(n) = S(n) + S(-n)`` (which is ``2 S(n)`` for an
    even S).  ``int_0^inf S_one dn = int_-inf^inf S dn``.

    Parameters
    ----------
    n : array_like, 1-D
    S : array_like, 1-D
        Two-sided PSD at `n`.

    Returns
    -------
    n : ndarray
        The frequencies ``n >= 0``, sorted when folded.
    S_one : ndarray

    Raises
    ------
    ValueError
        If `n` has negative values but is not symmetric about 0.

    Examples
    --------
    >>> gfs.road.two_sided_to_one_sided([-1.0, 0.0, 1.0], [1.0, 2.0, 1.0])
    (array([0., 1.]), array([4., 2.]))
    """
    n, S = _pair("n", n, "S", S)
    if not np.any(n < 0):
        return n, 2.0 * S
    if n.ndim != 1:
        raise ValueError(f"n must be 1-D to fold a two-sided PSD, got {n.shape=}")
    order = np.argsort(n, kind="stable")
    n, S = n[order], S[order]
    if not np.allclose(n, -n[::-1], rtol=1e-12, atol=0.0):
        raise ValueError(
            "n must be symmetric about 0 to fold a two-sided PSD (or all n >= 0),"
            f" got n from {n[0]} to {n[-1]}")
    pos = n >= 0
    return n[pos], S[pos] + S[::-1][pos]


def per_cycle_to_per_radian(n, S):
    """PSD per cycle to PSD per radian: ``omega = 2 pi n``, ``S_omega = S / (2 pi)``.

    ``int S_omega d omega = int S dn``.  Note that :func:`gfs_control.fit_spectrum`
    does not need this: the paper fits the per-cycle S at ``omega = 2 pi n``.

    Parameters
    ----------
    n : array_like
        Frequency in cycles per unit.
    S : array_like
        PSD per cycle per unit (e.g. m^2/(cycle/m)).

    Returns
    -------
    omega : ndarray
        rad per unit.
    S_omega : ndarray
        PSD per rad per unit (e.g. m^2/(rad/m)).

    Examples
    --------
    ISO 8608's class A at ``Omega0 = 1`` rad/m is about 1e-6 m^3:

    >>> n0 = 1 / (2 * np.pi)
    >>> w, Sw = gfs.road.per_cycle_to_per_radian(
    ...     [n0], [gfs.road.iso8608_psd(n0, "A")])
    >>> float(w[0]), round(float(Sw[0]) * 1e6, 3)
    (1.0, 1.005)
    """
    n, S = _pair("n", n, "S", S)
    return 2.0 * np.pi * n, S / (2.0 * np.pi)


def per_radian_to_per_cycle(omega, S_omega):
    """PSD per radian to PSD per cycle: ``n = omega / (2 pi)``, ``S = 2 pi S_omega``.

    Inverse of :func:`per_cycle_to_per_radian`; preserves the variance.

    Examples
    --------
    >>> n, S = gfs.road.per_radian_to_per_cycle([2 * np.pi], [1.0])
    >>> float(n[0]), round(float(S[0]), 6)
    (1.0, 6.283185)
    """
    omega, S_omega = _pair("omega", omega, "S_omega", S_omega)
    return omega / (2.0 * np.pi), 2.0 * np.pi * S_omega


def spatial_to_temporal_filter(G, v):
    """Shaping filter in time from a spatial one, at speed v.

    If the spatial filter G (s in rad/m) driven by white noise of intensity q
    in space gives the profile z(x), then ``z(v t)`` is the output of

    ::

        G_t(s) = G(s / v) / sqrt(v),

    driven by white noise of the same intensity q in time.  Derivation: with
    ``dx/dxi = A x + B w(xi)`` and ``xi = v t``, ``dx/dt = v A x + v B w(v t)``;
    ``w(v t)`` is white in t with intensity ``q / v``, i.e. ``sqrt(v) B``
    times white noise of intensity q.  In state space
    ``(A_t, B_t, C_t, D_t) = (v A, sqrt(v) B, C, D / sqrt(v))``: the states are
    the same (the stationary covariance P is unchanged, ``A_t P + P A_t^T +
    q B_t B_t^T = v (A P + P A^T + q B B^T)``) and the temporal PSD is
    ``q |G_t(j 2 pi f)|^2 = q |G(j 2 pi f / v)|^2 / v``, the factor ``1/v`` of
    :func:`spatial_to_temporal`.

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Continuous-time SISO spatial filter, s in rad/m.
    v : float
        Speed, m/s.

    Returns
    -------
    G_t : control.StateSpace
        Continuous-time filter, s in rad/s.

    Raises
    ------
    ValueError
        If `G` is not a continuous-time system with finite coefficients,
        or `v` is not positive or makes the temporal filter overflow.

    Examples
    --------
    >>> Gt = gfs.road.spatial_to_temporal_filter(ct.tf([0.01], [1, 0.3]), 20.0)
    >>> Gt.poles(), round(float(Gt.dcgain()), 6)
    (array([-6.+0.j]), 0.007454)
    """
    v = _positive("v", v)
    sys = _check_system(G, "G", time="continuous", siso=False)
    r = np.sqrt(v)
    with np.errstate(over="ignore", under="ignore"):
        abcd = (v * sys.A, r * sys.B, sys.C, sys.D / r)
    if not all(np.all(np.isfinite(m)) for m in abcd):
        raise ValueError(
            f"v={v:g} m/s is out of range for G: the temporal filter "
            "(v A, sqrt(v) B, C, D / sqrt(v)) overflows")
    return ct.ss(*abcd)


def _values(name, f, n):
    v = np.asarray(f(n) if callable(f) else f, dtype=float)
    if v.shape != n.shape:
        v = np.broadcast_to(v, n.shape) if v.ndim == 0 else v
    if v.shape != n.shape:
        raise ValueError(
            f"{name} must be a callable of n or an array of the shape of n "
            f"{n.shape}, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite at every n")
    return v


def two_track_spectrum(n, S, coherence):
    """Density matrix of the left and right wheel tracks of a road, (N, 2, 2).

    ::

        Phi(n) = S(n) [[1,             sqrt(coh(n))],
                       [sqrt(coh(n)),  1           ]]

    Both tracks have the PSD S; their cross-spectrum is real and
    non-negative (no phase between the tracks: a surface that is
    statistically symmetric left to right, as an isotropic one is) with
    magnitude-squared coherence ``coh = |S_LR|^2 / (S_L S_R)``, the
    definition of ``scipy.signal.coherence``.  Hand ``2 pi n`` and the
    result to :func:`gfs_control.fit_matrix_spectrum`; the filter then
    reproduces Phi with unit white noises as a one-sided PSD per cycle/m
    when driven with intensity 1/2 (:func:`white_noise_intensity`).

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m.
    S : callable or array_like
        One-sided PSD of each track, ``S(n)``, m^2/(cycle/m) (e.g.
        :func:`split_power_law`), or its values at n.
    coherence : callable or array_like
        Magnitude-squared coherence ``coh(n)`` in [0, 1] (e.g.
        ``lambda n: isotropic_coherence(n, 1.5)``), or its values.

    Returns
    -------
    Phi : ndarray, shape (N, 2, 2)

    Raises
    ------
    ValueError
        If S is negative or the coherence leaves [0, 1].

    Examples
    --------
    >>> n = np.logspace(-2, 1, 5)
    >>> Phi = gfs.road.two_track_spectrum(
    ...     n, gfs.road.split_power_law,
    ...     lambda n: gfs.road.isotropic_coherence(n, 1.5))
    >>> Phi.shape, bool(np.allclose(Phi[:, 0, 0], gfs.road.split_power_law(n)))
    ((5, 2, 2), True)
    >>> coh = Phi[:, 0, 1] ** 2 / (Phi[:, 0, 0] * Phi[:, 1, 1])
    >>> bool(coh[0] > 0.97 and coh[-1] < 1e-6)
    True
    """
    n = np.atleast_1d(np.asarray(n, dtype=float))
    if n.ndim != 1:
        raise ValueError(f"n must be a 1-D array, got shape {n.shape}")
    s = _values("S", S, n)
    coh = _values("coherence", coherence, n)
    if np.any(s < 0):
        k = int(np.argmax(s < 0))
        raise ValueError(f"S must be non-negative, got S={s[k]} at n={n[k]}")
    if np.any((coh < 0) | (coh > 1)):
        k = int(np.argmax((coh < 0) | (coh > 1)))
        raise ValueError(
            f"coherence must lie in [0, 1] (magnitude-squared), got "
            f"{coh[k]} at n={n[k]}")
    Phi = np.empty((n.size, 2, 2))
    Phi[:, 0, 0] = Phi[:, 1, 1] = s
    Phi[:, 0, 1] = Phi[:, 1, 0] = s * np.sqrt(coh)
    return Phi


def isotropic_coherence(n, track_width, waviness=2.0):
    """Left/right coherence of an isotropic road surface with a power-law PSD.

    For a homogeneous, isotropic surface whose profile PSD along any line is
    ``S(n) ~ |n|^-w`` (two-dimensional PSD ``~ |k|^-(w+1)``), the
    cross-spectrum of two parallel tracks a distance b apart is real and,
    with ``x = 2 pi n b`` and ``nu = w/2``,

    ::

        S_LR(n) / S(n) = 2^(1-nu) / Gamma(nu) x^nu K_nu(x)

    (``K_nu`` the modified Bessel function of the second kind; ``x K_1(x)``
    for ISO 8608's ``w = 2``), from the integral of the two-dimensional
    spectrum along the lateral wavenumber (a cosine transform of
    ``(k^2 + t^2)^(-(w+1)/2)``, tested here against the numerical
    integral).  The isotropy hypothesis, and the coherence of parallel
    tracks it implies for a given profile PSD, are Kamash & Robson's [1]_;
    the closed form above is derived for the power-law PSD, not copied
    from their paper.  The coherence falls from 1 at long wavelengths to 0
    at wavelengths much shorter than b.

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m.
    track_width : float
        Distance b between the wheel tracks, m.
    waviness : float
        ``w > 0``, the negative log-log slope of the profile PSD.

    Returns
    -------
    coh : ndarray
        Magnitude-squared coherence ``(S_LR / S)^2`` in [0, 1].

    References
    ----------
    .. [1] K. M. A. Kamash and J. D. Robson, "The application of isotropy in
       road surface modelling", J. Sound Vib. 57(1):89-100, 1978.
    .. [2] D. Cebon, "Handbook of Vehicle-Road Interaction", Swets &
       Zeitlinger, 1999, ch. 3.

    Examples
    --------
    >>> coh = gfs.road.isotropic_coherence([1e-3, 0.1, 1.0], track_width=1.5)
    >>> np.round(coh, 4)
    array([0.9995, 0.3924, 0.    ])
    """
    b = _positive("track_width", track_width)
    nu = _positive("waviness", waviness) / 2.0
    x = 2.0 * np.pi * np.abs(np.asarray(n, dtype=float)) * b
    with np.errstate(invalid="ignore", over="ignore"):
        g = np.where(x > 0, 2.0 ** (1 - nu) / _gamma(nu) * x ** nu
                     * _kv(nu, np.where(x > 0, x, 1.0)), 1.0)
    g = np.nan_to_num(g, nan=0.0)  # x**nu K_nu(x) underflows to 0 * inf
    return np.clip(g, 0.0, 1.0) ** 2


def rational_coherence(n, n_c, a=2.0, b=1.0):
    """Rational-power left/right coherence ``(1 + (n/n_c)^a)^(-b)``.

    A parametric form for measured track coherences: 1 at long
    wavelengths, ``1/2^b`` at ``n_c``, falling like ``n^(-a b)`` above.
    Kropac & Mucka [1]_ fitted eleven analytical models to the mean
    coherence of 3492 measured road records and found the model of Ammon
    and Bormann and a rational function best, markedly better than the
    isotropic, exponential and quadratic ones (their abstract).  This
    function is *not* claimed to be either of those published forms: the
    exact expressions of Ammon & Bormann's model, of Kropac & Mucka's
    rational function and of Bogsjö's coherence model could not be
    verified from the sources available when it was written.  It is a
    rational form of the kind they describe, and no published parameter
    values are built in: fit `n_c`, `a`, `b` to your data (or take them
    from a source you have checked).

    Parameters
    ----------
    n : array_like
        Spatial frequency, cycles/m.
    n_c : float
        Frequency where the coherence is ``2^-b``, cycles/m.
    a, b : float
        Positive exponents.

    Returns
    -------
    coh : ndarray
        Magnitude-squared coherence in [0, 1].

    References
    ----------
    .. [1] O. Kropac and P. Mucka, "Model of coherence function of road
       unevenness in parallel tracks for vehicle simulation", Vehicle
       System Dynamics (2009); title and abstract checked, not the
       formulas inside.

    Examples
    --------
    >>> gfs.road.rational_coherence([0.0, 0.2, 2.0], n_c=0.2)
    array([1.        , 0.5       , 0.00990099])
    """
    n_c = _positive("n_c", n_c)
    a = _positive("a", a)
    b = _positive("b", b)
    r = np.abs(np.asarray(n, dtype=float)) / n_c
    return (1.0 + r ** a) ** (-b)
