"""Wind and gust spectra: Dryden, von Karman, Kaimal, Davenport coherence.

Conventions
-----------
Every spectrum here is a **one-sided** density: its integral over
``omega >= 0`` is the variance, ``int_0^inf S(omega) d omega = sigma^2``.

- With a speed ``V`` (m/s) the argument is the angular frequency ``omega``
  in rad/s and the density is per rad/s (m^2/s^2 per rad/s).
- With ``V=None`` the gust spectra are spatial, as MIL-F-8785C writes them:
  the argument is the spatial frequency ``Omega`` in rad/m and the density
  is per rad/m.  Taylor's frozen-turbulence hypothesis links the two,
  ``omega = V Omega`` and ``S(omega) = S(Omega) / V``.
- With ``cycles=True`` the argument is in cycles (Hz, or cycles/m when
  ``V=None``) and the density is per cycle: ``S_f(f) = 2 pi S(2 pi f)``
  (:func:`gfs_control.families.road.per_radian_to_per_cycle`).  The variance is the
  same either way.

A density per rad/s is what :func:`gfs_control.fit_spectrum` fits as
``|G(j omega)|^2 = S(omega)``; the shaping filter then reproduces S when
driven by white noise of intensity ``q = pi`` (one-sided, per radian, see
:func:`gfs_control.families.road.white_noise_intensity`).  The reference filters of
this module (:func:`dryden_filter`, :func:`von_karman_filter`) are written,
as in MIL-HDBK-1797, for the same convention: ``|H(j omega)|^2 = S(omega)``.

Multi-point wind: :func:`davenport_csd` builds the p x p cross-spectral
density matrix of points on a line from any auto-spectrum and Davenport's
coherence (:func:`davenport_coherence`).

Arguments and numerics
----------------------
The physical parameters (``sigma``, ``L``, ``V``, ``decay``, ...) must be
finite positive real numbers: strings, booleans, complex numbers, arrays,
NaN, infinities, zero and negative values raise a ValueError that names the
parameter.

Any frequency from 0 to the largest float64 gives the density without a
numpy warning, NaN or overflow: 0 where it underflows, and a ValueError
naming the parameters where the density itself exceeds the largest float64
(``sigma = 1e200`` makes ``sigma^2 = 1e400``).  With the parameters within
1e+-30 and ``L omega / V`` below 1e30 the formulas are evaluated as written
(every intermediate is a normal float64 there); elsewhere from their
logarithm, to about ``|log S|`` units in the last place (1e-13 relative at
worst).  The Davenport coherence is a product, taken in mantissa and
exponent: the textbook's rounding at any magnitude.
"""

import numbers

import numpy as np
import control as ct

from .road import _positive as _finite_positive

__all__ = [
    "VON_KARMAN_A",
    "davenport_coherence",
    "davenport_csd",
    "dryden",
    "dryden_filter",
    "kaimal",
    "kaimal_parameters",
    "von_karman",
    "von_karman_filter",
]

#: The constant 1.339 of the von Karman forms (MIL-F-8785C), rounded from
#: ``Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.33899``, the value that makes
#: the spectra integrate to sigma^2.
VON_KARMAN_A = 1.339

_COMPONENTS = ("u", "v", "w")
_STANDARDS = ("MIL-F-8785C", "MIL-HDBK-1797")


#: exp(x) is finite for x up to here (and log of the largest float64).
_LOG_MAX = float(np.log(np.finfo(float).max))
#: log of the smallest normal float64.
_LOG_TINY = float(np.log(np.finfo(float).tiny))
_LOG_2PI = float(np.log(2.0 * np.pi))
_LOG_PI = float(np.log(np.pi))
_LN10 = float(np.log(10.0))


def _positive(name, value):
    """`value` as a float if it is a finite positive real number.

    Refuses first what :func:`gfs_control.families.road._positive` would convert with
    ``float()``: strings, booleans (``True`` is an ``int``), complex numbers,
    arrays other than 0-d ones and anything that is not a real number; then
    that function checks that the number is finite and positive.
    """
    real = (isinstance(value, numbers.Real)
            or (isinstance(value, np.ndarray) and value.ndim == 0
                and value.dtype.kind in "iuf"))
    if not real or isinstance(value, (bool, np.bool_)):
        raise ValueError(
            f"{name} must be a finite positive number, got {name}={value!r}")
    try:
        return _finite_positive(name, value)
    except OverflowError:                          # an int beyond float64
        raise ValueError(f"{name} must be a finite positive number (a "
                         f"float64), got {name}={value!r}") from None


def _flag(name, value):
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {name}={value!r}")
    return bool(value)


def _choice(name, value, allowed):
    if not (isinstance(value, str) and value in allowed):
        raise ValueError(f"{name} must be one of {allowed}, got {name}={value!r}")
    return value


def _real_array(value):
    """`value` as a float array if it holds real numbers (not str, bool,
    complex or objects), else None."""
    try:
        x = np.asarray(value)
    except ValueError:                              # ragged
        return None
    return x.astype(float) if x.dtype.kind in "iuf" else None


def _frequencies(omega, name="omega"):
    """`omega` as a float array of finite non-negative frequencies."""
    x = _real_array(omega)
    if x is None:
        raise ValueError(f"{name} must be an array of real frequencies, got "
                         f"{name}={omega!r}")
    bad = ~np.isfinite(x) | (x < 0)
    if np.any(bad):
        k = np.flatnonzero(bad.ravel())[0]
        raise ValueError(
            f"{name} must hold finite non-negative frequencies (one-sided "
            f"spectra), found {name}[{k}]={x.ravel()[k]}")
    return x


def _log(x):
    """Natural log of a non-negative array, -inf at 0, without a warning."""
    x = np.asarray(x, dtype=float)
    return np.log(x, out=np.full(x.shape, -np.inf), where=x > 0)


def _log_omega(omega, cycles, name="omega"):
    """(log of the angular frequency, -inf at 0; the validated argument).

    The angular frequency is the argument, or ``2 pi f`` if `cycles` (added
    in logs: ``2 pi f`` may exceed the largest float64).
    """
    x = _frequencies(omega, name)
    lw = _log(x)
    return (lw + _LOG_2PI if cycles else lw), x


def _sci(log_value):
    """A number given by its natural log, as text: ``4.0e+398``."""
    e = np.floor(log_value / _LN10)
    return f"{10.0 ** (log_value / _LN10 - e):.1f}e{int(e):+d}"


def _given(params):
    return ", ".join(f"{n}={v!r}" for n, v in params.items())


#: The textbook expression of a density is evaluated where the parameters
#: are within exp(+-_MODERATE) = 1e(+-30) and the dimensionless frequency
#: below 1e30: there every intermediate of it is a normal float64 or, for
#: a small frequency, a term that underflows beside 1 (each caller says
#: why), so it gives the same, correctly rounded numbers it always gave.
#: Elsewhere the density comes from its logarithm.
_MODERATE = 69.0


def _moderate(scalars, *logs):
    """True where `scalars` are within exp(+-_MODERATE) and every array of
    `logs` (logs of dimensionless quantities, -inf for 0) is below
    _MODERATE (pass ``-log`` as well for a bound from below)."""
    shape = np.broadcast_shapes(*(np.shape(lg) for lg in logs))
    if any(abs(np.log(v)) >= _MODERATE for v in scalars if v is not None):
        return np.zeros(shape, dtype=bool)
    ok = np.ones(shape, dtype=bool)
    for lg in logs:
        ok &= lg < _MODERATE
    return ok


def _scaled_product(first, *ops):
    """``first`` then each ``(op, x)`` of `ops` (op ``"*"`` or ``"/"``), left
    to right, on non-negative finite arrays (positive divisors), as mantissa
    and exponent: ``(m, e)`` with the value ``m 2^e``, ``0.5 <= m < 1`` (or
    m = 0).

    Scaling by powers of 2 is exact, so each step rounds as the plain
    product rounds it wherever that is a normal float (the same bits), and
    no intermediate overflows or underflows anywhere else.
    """
    m, e = np.frexp(first)
    for op, x in ops:
        mx, ex = np.frexp(x)
        m, e = (m * mx, e + ex) if op == "*" else (m / mx, e - ex)
        m, de = np.frexp(m)
        e = e + de
    return m, e


def _from_scaled(m, e):
    """``m 2^e`` as a float, capped at ``m 2^1024`` (>= 2^1023) where it
    would overflow (``e > 1024`` and ``m != 0``); rounded into the
    subnormals or to 0 below."""
    return np.ldexp(m, np.clip(e, -1100, 1024))


def _density(x, cycles, params, log_S, moderate, textbook, name="omega"):
    """The density at the argument `x`, per radian or per cycle (`cycles`).

    ``textbook(omega)`` (the formula as the standard writes it, per radian,
    at angular frequencies) where `moderate`, ``exp(log_S)`` elsewhere.  Per
    cycle, ``S_f(f) = 2 pi S(2 pi f)`` (as
    :func:`gfs_control.families.road.per_radian_to_per_cycle`; in logs where the
    density comes from its log, so that it cannot overflow).  Where the
    density exceeds the largest float64, a ValueError names the parameters
    `params` (a dict) and the frequency.
    """
    if cycles:
        log_S = log_S + _LOG_2PI
    over = log_S > _LOG_MAX
    if np.any(over):
        k = np.flatnonzero(over.ravel())[0]
        raise ValueError(
            f"{_given(params)} give a density of about "
            f"{_sci(log_S.ravel()[k])} at {name}[{k}]={x.ravel()[k]}, which "
            f"overflows float64 (largest {np.finfo(float).max:.4g})")
    S = np.exp(log_S.ravel())
    ok = moderate.ravel()
    if np.any(ok):
        w = x.ravel()[ok]
        if cycles:
            S[ok] = 2.0 * np.pi * textbook(2.0 * np.pi * w)
        else:
            S[ok] = textbook(w)
    S = S.reshape(x.shape)
    return S[()] if S.ndim == 0 else S


def _check_coefficients(params, log_coefficients):
    """ValueError unless every coefficient (given by its log) of a filter is a
    normal float64 number, with room for the constant factors (up to 20)."""
    logs = np.asarray(log_coefficients, dtype=float)
    bad = (logs > _LOG_MAX - 3.0) | (logs < _LOG_TINY + 3.0)
    if np.any(bad):
        k = np.flatnonzero(bad)[0]
        raise ValueError(
            f"{_given(params)} give the filter a coefficient of about "
            f"{_sci(logs[k])}, outside the range of normal float64 numbers "
            f"(the transfer function cannot be represented)")


def _gust_args(sigma, L, V, component, standard, cycles=False):
    """Validated (sigma, length scale of the formula, V or None, cycles,
    the parameters as given, for messages)."""
    sigma, L = _positive("sigma", sigma), _positive("L", L)
    V = None if V is None else _positive("V", V)
    _choice("component", component, _COMPONENTS)
    _choice("standard", standard, _STANDARDS)
    cycles = _flag("cycles", cycles)
    params = dict(sigma=sigma, L=L, V=V)
    # MIL-HDBK-1797 defines the lateral and vertical scales as half those
    # of MIL-F-8785C: its formulas carry 2 L_v, 2 L_w where 8785C has L_v, L_w.
    if component != "u" and standard == "MIL-HDBK-1797":
        L = 2.0 * L
    return sigma, L, V, cycles, params


def _log_spatial(lw, V):
    """(log Omega, log of the density scale): Taylor's ``Omega = omega / V``
    and ``S(omega) = S(Omega) / V``; Omega = omega if V is None."""
    lV = 0.0 if V is None else np.log(V)
    return lw - lV, -lV


def dryden(omega, *, sigma, L, V, component="u", standard="MIL-F-8785C",
           cycles=False):
    """Dryden gust spectrum (MIL-F-8785C, MIL-HDBK-1797), one-sided.

    In spatial frequency Omega (rad/m), MIL-F-8785C section 3.7.2.1::

        S_u(Omega) = sigma^2 (2 L / pi) / (1 + (L Omega)^2)
        S_v(Omega) = sigma^2 (L / pi) (1 + 3 (L Omega)^2) / (1 + (L Omega)^2)^2

    and ``S_w`` as ``S_v``; in time ``S(omega) = S(Omega = omega / V) / V``.
    MIL-HDBK-1797 writes ``2 L`` for the lateral and vertical ``L`` (its
    ``L_v``, ``L_w`` are half of 8785C's); ``standard`` selects which
    definition `L` follows.  The forms are exactly rational:
    :func:`dryden_filter` gives the filter H with ``|H(j omega)|^2 = S``.

    Parameters
    ----------
    omega : array_like
        Angular frequency, rad/s (rad/m if ``V`` is None), ``>= 0``.
    sigma : float
        Turbulence intensity (rms gust velocity), m/s.
    L : float
        Turbulence scale length, m, as defined by `standard`.
    V : float or None
        Airspeed, m/s; None for the spatial spectrum.
    component : {'u', 'v', 'w'}
        Longitudinal, lateral or vertical gust.
    standard : {'MIL-F-8785C', 'MIL-HDBK-1797'}
        Which definition of the lateral and vertical scale length `L` uses.
    cycles : bool
        If True, `omega` is in Hz (cycles/m) and the density is per Hz.

    Returns
    -------
    S : ndarray
        One-sided density, (m/s)^2 per rad/s (per rad/m if ``V`` is None,
        per Hz if `cycles`); ``int_0^inf S d omega = sigma^2``.

    Raises
    ------
    ValueError
        If `sigma`, `L` or `V` (unless None) is not a finite positive
        number, for a negative or non-finite frequency, an unknown
        `component` or `standard`, a `cycles` that is not a bool, or where
        the density exceeds the largest float64.

    See Also
    --------
    dryden_filter, von_karman

    References
    ----------
    .. [1] MIL-F-8785C, Military Specification: Flying Qualities of Piloted
       Airplanes, US DoD, 1980, section 3.7.2.1 (Dryden form).
    .. [2] MIL-HDBK-1797, Flying Qualities of Piloted Aircraft, US DoD,
       1997, appendix A, section 4.9.1.

    Examples
    --------
    The variance is sigma^2:

    >>> from scipy.integrate import quad
    >>> S = lambda w: gfs.wind.dryden(w, sigma=2.0, L=533.0, V=50.0,
    ...                               component="w")
    >>> round(quad(S, 0, np.inf, limit=200)[0], 6)
    4.0
    """
    sigma, L, V, cycles, params = _gust_args(sigma, L, V, component,
                                             standard, cycles)
    lw, x = _log_omega(omega, cycles)
    lOm, lscale = _log_spatial(lw, V)
    lx = np.log(L) + lOm                            # log L Omega
    l1 = np.logaddexp(0.0, 2.0 * lx)                # log (1 + (L Omega)^2)
    lS = 2.0 * np.log(sigma) + np.log(L) - _LOG_PI + lscale
    if component == "u":
        lS = lS + np.log(2.0) - l1
    else:
        lS = lS + np.logaddexp(0.0, np.log(3.0) + 2.0 * lx) - 2.0 * l1

    def textbook(w):
        # sigma, L, V within 1e+-30 and L Omega < 1e30: x2 < 1e60, sigma^2
        # L / pi within 1e+-91, so every intermediate is within 1e+-241 (a
        # small x2 underflows beside 1, harmlessly).
        Om, scale = (w, 1.0) if V is None else (w / V, 1.0 / V)
        x2 = (L * Om) ** 2
        if component == "u":
            S = sigma**2 * (2.0 * L / np.pi) / (1.0 + x2)
        else:
            S = sigma**2 * (L / np.pi) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2
        return scale * S

    return _density(x, cycles, params, lS,
                    _moderate((sigma, L, V), lx), textbook)


def von_karman(omega, *, sigma, L, V, component="u", standard="MIL-F-8785C",
               cycles=False):
    """Von Karman gust spectrum (MIL-F-8785C, MIL-HDBK-1797), one-sided.

    In spatial frequency Omega (rad/m), MIL-F-8785C section 3.7.2.1, with
    ``a = 1.339`` (:data:`VON_KARMAN_A`)::

        S_u(Omega) = sigma^2 (2 L / pi) / (1 + (a L Omega)^2)^(5/6)
        S_v(Omega) = sigma^2 (L / pi) (1 + (8/3) (a L Omega)^2)
                     / (1 + (a L Omega)^2)^(11/6)

    and ``S_w`` as ``S_v``; in time ``S(omega) = S(Omega = omega / V) / V``.
    The spectra fall like ``omega^(-5/3)`` (Kolmogorov's inertial range) and
    have no rational factor; :func:`von_karman_filter` gives the published
    rational approximations.  MIL-HDBK-1797 writes ``2 L`` for the lateral
    and vertical ``L``; ``standard`` selects which definition `L` follows.

    Parameters
    ----------
    omega : array_like
        Angular frequency, rad/s (rad/m if ``V`` is None), ``>= 0``.
    sigma : float
        Turbulence intensity, m/s.
    L : float
        Turbulence scale length, m, as defined by `standard`.
    V : float or None
        Airspeed, m/s; None for the spatial spectrum.
    component : {'u', 'v', 'w'}
    standard : {'MIL-F-8785C', 'MIL-HDBK-1797'}
    cycles : bool
        If True, `omega` is in Hz (cycles/m) and the density is per Hz.

    Returns
    -------
    S : ndarray
        One-sided density per rad/s (see :mod:`gfs_control.families.wind`);
        ``int_0^inf S d omega = sigma^2`` to the rounding of ``a = 1.339``
        (``1 - 1.10e-5`` times sigma^2, in every unit).

    Raises
    ------
    ValueError
        As :func:`dryden`.

    See Also
    --------
    von_karman_filter, dryden, kaimal

    References
    ----------
    .. [1] MIL-F-8785C (1980), section 3.7.2.1 (von Karman form).
    .. [2] MIL-HDBK-1797 (1997), appendix A, section 4.9.1.
    .. [3] T. von Karman, "Progress in the statistical theory of
       turbulence", PNAS 34 (1948) 530-539.

    Examples
    --------
    >>> from scipy.integrate import quad
    >>> S = lambda w: gfs.wind.von_karman(w, sigma=1.5, L=762.0, V=100.0)
    >>> round(quad(S, 0, np.inf, limit=200)[0], 4)
    2.25
    """
    sigma, L, V, cycles, params = _gust_args(sigma, L, V, component,
                                             standard, cycles)
    lw, x = _log_omega(omega, cycles)
    lOm, lscale = _log_spatial(lw, V)
    lx = np.log(L) + lOm                            # log L Omega
    lx2 = 2.0 * (np.log(VON_KARMAN_A) + lx)         # log (a L Omega)^2
    l1 = np.logaddexp(0.0, lx2)
    lS = 2.0 * np.log(sigma) + np.log(L) - _LOG_PI + lscale
    if component == "u":
        lS = lS + np.log(2.0) - 5.0 / 6.0 * l1
    else:
        lS = (lS + np.logaddexp(0.0, np.log(8.0 / 3.0) + lx2)
              - 11.0 / 6.0 * l1)

    def textbook(w):
        # As dryden's: x2 < 2e60, (1 + x2)^(11/6) < 1e111.
        Om, scale = (w, 1.0) if V is None else (w / V, 1.0 / V)
        x2 = (VON_KARMAN_A * L * Om) ** 2
        if component == "u":
            S = sigma**2 * (2.0 * L / np.pi) / (1.0 + x2) ** (5.0 / 6.0)
        else:
            S = (sigma**2 * (L / np.pi) * (1.0 + 8.0 / 3.0 * x2)
                 / (1.0 + x2) ** (11.0 / 6.0))
        return scale * S

    return _density(x, cycles, params, lS,
                    _moderate((sigma, L, V), lx), textbook)


def kaimal(omega, *, sigma, L, V, cycles=False):
    """Kaimal spectrum of IEC 61400-1 (wind turbines), one-sided.

    IEC 61400-1 ed. 3 (2005), Annex B (ed. 4, 2019: Annex C), gives for
    velocity component k at hub height, with f in Hz::

        f S_k(f) / sigma_k^2 = (4 f L_k / V_hub) / (1 + 6 f L_k / V_hub)^(5/3)

    Per rad/s, ``S(omega) = S_k(omega / 2 pi) / (2 pi)``::

        S(omega) = sigma^2 (2 L / (pi V)) / (1 + 3 L omega / (pi V))^(5/3)

    The integral is exactly sigma^2.  :func:`kaimal_parameters` gives the
    standard's sigma_k and L_k.

    Parameters
    ----------
    omega : array_like
        Angular frequency, rad/s, ``>= 0`` (Hz if `cycles`).
    sigma : float
        Standard deviation of the velocity component, m/s.
    L : float
        Integral scale parameter L_k of the component, m.
    V : float
        Mean wind speed at hub height, m/s.
    cycles : bool
        If True, `omega` is in Hz and the density is per Hz (the standard's
        own S_k(f)).

    Returns
    -------
    S : ndarray
        One-sided density, (m/s)^2 per rad/s (per Hz if `cycles`).

    Raises
    ------
    ValueError
        If `sigma`, `L` or `V` is not a finite positive number, for a bad
        frequency or `cycles`, or where the density exceeds the largest
        float64.

    References
    ----------
    .. [1] IEC 61400-1:2005, Wind turbines - Part 1: Design requirements,
       3rd ed., Annex B (Kaimal spectrum and exponential coherence model).
    .. [2] J. C. Kaimal et al., "Spectral characteristics of surface-layer
       turbulence", Q. J. R. Meteorol. Soc. 98 (1972) 563-589.

    Examples
    --------
    Longitudinal turbulence of a class A turbine at 12 m/s, 90 m hub:

    >>> sigma, L = gfs.wind.kaimal_parameters(12.0, z_hub=90.0, I_ref=0.16)
    >>> round(sigma, 3), round(L, 1)
    (2.336, 340.2)
    >>> from scipy.integrate import quad
    >>> S = lambda w: gfs.wind.kaimal(w, sigma=sigma, L=L, V=12.0)
    >>> bool(np.isclose(quad(S, 0, np.inf, limit=200)[0], sigma**2))
    True
    """
    sigma, L, V = (_positive("sigma", sigma), _positive("L", L),
                   _positive("V", V))
    cycles = _flag("cycles", cycles)
    lw, x = _log_omega(omega, cycles)
    lT = np.log(L) - np.log(V)                      # log L / V
    lS = (2.0 * np.log(sigma) + np.log(2.0) - _LOG_PI + lT
          - 5.0 / 3.0 * np.logaddexp(0.0, np.log(3.0) - _LOG_PI + lT + lw))

    def textbook(w):
        # sigma, L, V within 1e+-30, L omega / V < 1e30: L w < 1e60,
        # sigma^2 2 L / (pi V) > 1e-121, the power < 1e51.
        return (sigma**2 * (2.0 * L / (np.pi * V))
                / (1.0 + 3.0 * L * w / (np.pi * V)) ** (5.0 / 3.0))

    return _density(x, cycles, dict(sigma=sigma, L=L, V=V), lS,
                    _moderate((sigma, L, V), lT + lw), textbook)


#: IEC 61400-1 ed. 3, Table B.1: sigma_k / sigma_1 and L_k / Lambda_1.
_IEC_KAIMAL = {"u": (1.0, 8.1), "v": (0.8, 2.7), "w": (0.5, 0.66)}


def kaimal_parameters(V_hub, *, z_hub, I_ref, component="u"):
    """Standard deviation and integral scale of IEC 61400-1's Kaimal model.

    Normal turbulence model of IEC 61400-1 ed. 3: ``sigma_1 = I_ref (0.75
    V_hub + 5.6 m/s)`` (eq. 11), the turbulence scale parameter
    ``Lambda_1 = 0.7 z_hub`` below 60 m and 42 m above (eq. 5), and the
    ratios of Table B.1: ``sigma_2 = 0.8 sigma_1``, ``sigma_3 = 0.5
    sigma_1``; ``L_1 = 8.1``, ``L_2 = 2.7``, ``L_3 = 0.66`` times Lambda_1.

    Parameters
    ----------
    V_hub : float
        Mean wind speed at hub height, m/s.
    z_hub : float
        Hub height, m.
    I_ref : float
        Reference turbulence intensity at 15 m/s (0.16, 0.14, 0.12 for
        classes A, B, C).
    component : {'u', 'v', 'w'}
        Longitudinal, lateral, upward.

    Returns
    -------
    sigma : float
        m/s.
    L : float
        Integral scale parameter L_k, m.

    Raises
    ------
    ValueError
        If `V_hub`, `z_hub` or `I_ref` is not a finite positive number, if
        sigma would overflow float64, or for an unknown `component`.

    Examples
    --------
    >>> gfs.wind.kaimal_parameters(10.0, z_hub=40.0, I_ref=0.14,
    ...                            component="w")
    (0.917, 18.48...)
    """
    V_hub, z_hub, I_ref = (_positive("V_hub", V_hub), _positive("z_hub", z_hub),
                           _positive("I_ref", I_ref))
    ratio_s, ratio_L = _IEC_KAIMAL[_choice("component", component, _COMPONENTS)]
    if np.log(I_ref) + np.log(0.75 * V_hub + 5.6) > _LOG_MAX:
        raise ValueError(
            f"sigma_1 = I_ref (0.75 V_hub + 5.6) overflows float64 for "
            f"{I_ref=}, {V_hub=}")
    sigma1 = I_ref * (0.75 * V_hub + 5.6)
    lam1 = 0.7 * z_hub if z_hub <= 60.0 else 42.0
    return ratio_s * sigma1, ratio_L * lam1


def _log_time_scale_and_gain(sigma, L, V, component):
    """logs of ``T = L / V`` and of the gain ``sigma sqrt(c T / pi)`` of the
    reference filters (c = 2 for u, 1 for v and w)."""
    lT = np.log(L) - np.log(V)
    c = 2.0 if component == "u" else 1.0
    return lT, np.log(sigma) + 0.5 * (np.log(c) - _LOG_PI + lT)


def dryden_filter(*, sigma, L, V, component="u", standard="MIL-F-8785C"):
    """The Dryden shaping filter: ``|H(j omega)|^2 = dryden(omega)`` exactly.

    MIL-F-8785C / MIL-HDBK-1797 (with ``T = L / V``)::

        H_u(s) = sigma sqrt(2 L / (pi V)) / (1 + T s)
        H_v(s) = sigma sqrt(L / (pi V)) (1 + sqrt(3) T s) / (1 + T s)^2

    and ``H_w = H_v``.  Stable and minimum phase; driven by white noise of
    intensity pi it gives the one-sided density :func:`dryden` per rad/s
    (unit-intensity noise gives it as a two-sided density per Hz... see
    :func:`gfs_control.families.road.white_noise_intensity`).

    Parameters
    ----------
    sigma, L, V, component, standard
        As :func:`dryden`; `V` is required (a temporal filter).

    Returns
    -------
    H : control.TransferFunction
        Continuous time, s in rad/s.

    Raises
    ------
    ValueError
        As :func:`dryden`, for ``V=None``, or if a coefficient (powers of
        ``T = L / V`` and their products with the gain) falls outside the
        range of normal float64 numbers.

    References
    ----------
    .. [1] MIL-HDBK-1797 (1997), appendix A, section 4.9.1.
    .. [2] MIL-F-8785C (1980), section 3.7.2.1.

    Examples
    --------
    >>> H = gfs.wind.dryden_filter(sigma=1.0, L=200.0, V=50.0, component="v")
    >>> w = np.array([0.01, 0.3, 5.0])
    >>> bool(np.allclose(gfs.filter_spectrum(H, w),
    ...      gfs.wind.dryden(w, sigma=1.0, L=200.0, V=50.0, component="v")))
    True
    """
    if V is None:
        raise ValueError("V must be a finite positive number for a temporal "
                         "filter, got V=None")
    sigma, L, V, _, params = _gust_args(sigma, L, V, component, standard)
    lT, lk = _log_time_scale_and_gain(sigma, L, V, component)
    if component == "u":
        _check_coefficients(params, [lk, lT])
        T = L / V
        return ct.tf([sigma * np.sqrt(2.0 * T / np.pi)], [T, 1.0])
    _check_coefficients(params, [lk, lk + lT, lT, 2.0 * lT])
    T = L / V
    k = sigma * np.sqrt(T / np.pi)
    return ct.tf([k * np.sqrt(3.0) * T, k], [T * T, 2.0 * T, 1.0])


def von_karman_filter(*, sigma, L, V, component="u", standard="MIL-F-8785C"):
    """MIL-HDBK-1797's rational approximations of the von Karman spectra.

    With ``T = L / V`` (and ``L`` the 8785C scale; MIL-HDBK-1797 writes
    ``2 L_v`` for it)::

        H_u(s) = sigma sqrt(2 L / (pi V)) (1 + 0.25 T s)
                 / (1 + 1.357 T s + 0.1987 T^2 s^2)
        H_v(s) = sigma sqrt(L / (pi V))
                 (1 + 2.7478 T s + 0.3398 T^2 s^2)
                 / (1 + 2.9958 T s + 1.9754 T^2 s^2 + 0.1539 T^3 s^3)

    and ``H_w = H_v``.  They match :func:`von_karman` at low frequency and
    stay within 0.25 dB of it up to ``omega = 10 V / L`` and 2.5 dB up to
    ``100 V / L`` (they fall like ``omega^-2`` where the spectrum falls like
    ``omega^(-5/3)``, so the error grows beyond).  Reference models for
    fits, not exact factors.

    Parameters
    ----------
    sigma, L, V, component, standard
        As :func:`von_karman`; `V` is required.

    Returns
    -------
    H : control.TransferFunction
        Continuous time, stable and minimum phase.

    Raises
    ------
    ValueError
        As :func:`dryden_filter`.

    References
    ----------
    .. [1] MIL-HDBK-1797 (1997), appendix A, section 4.9.1 (von Karman
       transfer-function approximations), as implemented in MathWorks'
       Aerospace Blockset "Von Karman Wind Turbulence Model (Continuous)".

    Examples
    --------
    >>> H = gfs.wind.von_karman_filter(sigma=1.0, L=533.0, V=60.0)
    >>> w = np.logspace(-3, 0, 50)          # up to about 10 V / L
    >>> S = gfs.wind.von_karman(w, sigma=1.0, L=533.0, V=60.0)
    >>> err = 10 * np.log10(gfs.filter_spectrum(H, w) / S)
    >>> bool(np.max(np.abs(err)) < 0.2)
    True
    """
    if V is None:
        raise ValueError("V must be a finite positive number for a temporal "
                         "filter, got V=None")
    sigma, L, V, _, params = _gust_args(sigma, L, V, component, standard)
    lT, lk = _log_time_scale_and_gain(sigma, L, V, component)
    n = 2 if component == "u" else 3                # order of the filter
    _check_coefficients(params, [lk + i * lT for i in range(n)]
                        + [i * lT for i in range(1, n + 1)])
    T = L / V
    if component == "u":
        k = sigma * np.sqrt(2.0 * T / np.pi)
        return ct.tf([k * 0.25 * T, k], [0.1987 * T**2, 1.357 * T, 1.0])
    k = sigma * np.sqrt(T / np.pi)
    return ct.tf([k * 0.3398 * T**2, k * 2.7478 * T, k],
                 [0.1539 * T**3, 1.9754 * T**2, 2.9958 * T, 1.0])


def _separations(separation):
    d = _real_array(separation)
    if d is None or not np.all(np.isfinite(d)):
        raise ValueError(f"separation must be finite real distances, got "
                         f"{separation=}")
    return d


def davenport_coherence(omega, separation, *, V, decay, cycles=False):
    """Davenport's coherence of the wind at two points a distance apart.

    ::

        gamma(omega, d) = exp(-decay f |d| / V),    f = omega / (2 pi) in Hz

    the (real, root-) coherence ``|S_12| / sqrt(S_11 S_22)`` that Davenport
    fitted to measurements.  It is 1 at ``d = 0`` and at ``f = 0``.

    Parameters
    ----------
    omega : array_like
        Angular frequency, rad/s, ``>= 0`` (Hz if `cycles`).
    separation : array_like
        Distance between the points, m (sign ignored); broadcast against
        `omega`.
    V : float
        Mean wind speed, m/s.
    decay : float
        Decay constant (dimensionless, positive).  Measured values depend on
        the direction of the separation and the terrain; about 7-10 for
        vertical and 10-16 for lateral separations are common in the
        literature (Davenport 1961; Simiu & Scanlan).  IEC 61400-1 ed. 3
        uses 12 in its exponential coherence model (with an extra
        length-scale term not included here).
    cycles : bool
        If True, `omega` is f in Hz.

    Returns
    -------
    gamma : ndarray
        In [0, 1]: 1 at ``d = 0`` or ``f = 0``, 0 where it underflows.

    Raises
    ------
    ValueError
        If `V` or `decay` is not a finite positive number, for a negative or
        non-finite frequency or a non-finite separation.

    References
    ----------
    .. [1] A. G. Davenport, "The spectrum of horizontal gustiness near the
       ground in high winds", Q. J. R. Meteorol. Soc. 87 (1961) 194-211.
    .. [2] E. Simiu and R. H. Scanlan, Wind Effects on Structures, 3rd ed.,
       Wiley, 1996, section 2.3.

    Examples
    --------
    Two points 10 m apart in a 10 m/s wind, at 0 and 0.1 Hz:

    >>> g = gfs.wind.davenport_coherence([0.0, 0.2 * np.pi], 10.0, V=10.0,
    ...                                  decay=7.0)
    >>> g.round(4)
    array([1.    , 0.4966])
    """
    V, decay = _positive("V", V), _positive("decay", decay)
    cycles = _flag("cycles", cycles)
    x = _frequencies(omega)
    d = _separations(separation)
    # decay f |d| / V with f = omega / (2 pi), in the textbook's order,
    # scaled so that nothing overflows (from 2^1023 on the coherence is 0).
    to_hz = () if cycles else (("/", 2.0 * np.pi),)
    a = _from_scaled(*_scaled_product(x, *to_hz, ("*", decay),
                                      ("*", np.abs(d)), ("/", V)))
    return np.exp(-a)


def davenport_csd(omega, positions, spectrum, *, V, decay, along_wind=False):
    """Cross-spectral density matrix of the wind at points on a line.

    ::

        Phi_ij(omega) = gamma(omega, x_i - x_j) sqrt(S_i(omega) S_j(omega))
                        [ exp(j omega (x_j - x_i) / V)  if along_wind ]

    with Davenport's coherence gamma (:func:`davenport_coherence`) and the
    auto-spectra S_i of your choice (Kaimal, von Karman, ...).  For points
    across the mean wind (a rotor, a bridge deck, a tower) the cross-spectra
    are real.  For points *along* the mean wind Taylor's frozen turbulence
    adds the convection delay ``(x_j - x_i) / V`` of the downstream point:
    ``u_j(t) = u_i(t - (x_j - x_i)/V)``, so with ``Phi_ij = int E[u_i(t+tau)
    u_j(t)] exp(-j omega tau) d tau`` the phase is ``+omega (x_j - x_i) / V``
    (``= G_i G_j^H`` for filters ``G_j = G_i exp(-s (x_j - x_i)/V)``).  The
    matrix is then ``D^H Gamma D`` with a diagonal unitary D: still
    Hermitian positive semidefinite, with the same coherence.

    The coherence matrix ``exp(-c |x_i - x_j|)`` of points on a line is
    positive definite for distinct points and ``c > 0`` (the exponential
    kernel is a covariance), so Phi is Hermitian positive semidefinite at
    every frequency; at ``omega = 0`` it has rank one.

    Parameters
    ----------
    omega : array_like, shape (N,)
        Angular frequency, rad/s, ``>= 0``.
    positions : array_like, shape (p,)
        Coordinates of the points along the line, m.
    spectrum : callable or array_like
        Auto-spectra: a function ``spectrum(omega) -> (N,)`` used at every
        point, or an array of shape (N,) (the same at every point) or (N, p)
        (one column per point).  Any density convention; Phi carries it.
    V : float
        Mean wind speed, m/s.
    decay : float
        Davenport's decay constant.
    along_wind : bool
        If True, the points lie along the mean wind and the cross-spectra
        get the convection phase; default False (points across the wind,
        real cross-spectra).

    Returns
    -------
    Phi : ndarray, shape (N, p, p)
        Real (complex if `along_wind`), Hermitian positive semidefinite.

    Raises
    ------
    ValueError
        For non-finite `positions`, auto-spectra of the wrong shape or with
        negative or non-finite values, or bad `V`, `decay` or `omega`; if
        `along_wind` and a convection phase ``omega (x_j - x_i) / V`` that
        is needed (a cross-spectrum not 0) overflows float64.

    References
    ----------
    .. [1] A. G. Davenport (1961), see :func:`davenport_coherence`.
    .. [2] G. I. Taylor, "The spectrum of turbulence", Proc. R. Soc. A 164
       (1938) 476-490 (frozen turbulence).

    Examples
    --------
    Three points 20 m apart across a 10 m/s wind, Kaimal auto-spectra:

    >>> w = np.linspace(0.0, 2.0, 5)
    >>> S = lambda w: gfs.wind.kaimal(w, sigma=1.5, L=340.2, V=10.0)
    >>> Phi = gfs.wind.davenport_csd(w, [0.0, 20.0, 40.0], S, V=10.0,
    ...                              decay=10.0)
    >>> Phi.shape
    (5, 3, 3)
    >>> bool(np.all(np.linalg.eigvalsh(Phi) > -1e-12))
    True
    """
    V, decay = _positive("V", V), _positive("decay", decay)
    along_wind = _flag("along_wind", along_wind)
    w = _frequencies(omega)
    if w.ndim != 1:
        raise ValueError(f"omega must be 1-D, got shape {w.shape}")
    x = _real_array(positions)
    if x is None or x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError("positions must be a non-empty 1-D array of finite "
                         f"coordinates, got positions={positions!r}")
    p = x.size
    S = np.asarray(spectrum(w) if callable(spectrum) else spectrum, dtype=float)
    if S.shape == w.shape:
        S = np.repeat(S[:, None], p, axis=1)
    if S.shape != (w.size, p):
        raise ValueError(
            f"spectrum must give shape ({w.size},) or ({w.size}, {p}) for "
            f"{w.size} frequencies and {p} points, got shape {S.shape}")
    if not np.all(np.isfinite(S)) or np.any(S < 0):
        k = np.flatnonzero(~(np.isfinite(S) & (S >= 0)))[0]
        raise ValueError(
            "spectrum must be finite and non-negative (auto-spectra), found "
            f"{S.ravel()[k]} at omega[{k // p}]={w[k // p]}")
    d = x[None, :] - x[:, None]                    # d[i, j] = x_j - x_i
    gamma = davenport_coherence(w[:, None, None], d[None], V=V, decay=decay)
    r = np.sqrt(S)
    Phi = gamma * r[:, :, None] * r[:, None, :]
    if along_wind:
        Phi = Phi * np.exp(1j * _convection_phase(w, d, V, Phi != 0))
    return Phi


def _convection_phase(w, d, V, needed):
    """``omega d / V`` (shape (N, p, p)) without overflow: a ValueError where
    it exceeds the largest float64 and `needed` (Phi is not 0 there)."""
    # 1j w d / V multiplied by 1 / V (complex division by a real); the
    # same where 1 / V is a normal float.
    rV = 1.0 / V
    by_V = ("*", rV) if np.finfo(float).tiny <= rV < np.inf else ("/", V)
    m, e = _scaled_product(w[:, None, None], ("*", np.abs(d)[None]), by_V)
    over = (e > 1024) & (m != 0) & needed
    if np.any(over):
        k = np.flatnonzero(over.any(axis=(1, 2)))[0]
        raise ValueError(
            f"the convection phase omega (x_j - x_i) / V overflows float64 at "
            f"omega[{k}]={w[k]} with {V=}: the cross-spectra's phases cannot "
            f"be represented")
    return np.sign(d)[None] * _from_scaled(m, e)
