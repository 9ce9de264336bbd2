"""Ocean wave spectra: Pierson-Moskowitz and JONSWAP (DNV-RP-C205).

Wave elevation spectra as **one-sided** densities per rad/s (m^2 s/rad) of
the angular frequency ``omega`` in rad/s, so that the zeroth moment is
``m0 = int_0^inf S(omega) d omega = Hs^2 / 16`` (Hs the significant wave
height, ``Hs = 4 sqrt(m0)``).  With ``cycles=True`` the argument is the
frequency f in Hz and the density is per Hz, ``S_f(f) = 2 pi S(2 pi f)``.

These spectra have an exponential cut ``exp(-5/4 (omega_p/omega)^4)`` below
the peak: no rational filter matches them over many decades, and on a band
reaching far below the peak they span hundreds of dB.
:func:`fossen_filter` is the usual second-order linear approximation, a
reference model near the peak.

The parameters must be finite positive real numbers (a ValueError names the
one that is not), and the spectra are evaluated as :mod:`gfs_control.families.wind`
evaluates its own: as written where Hs, Tp and the widths are within
1e+-30 and the density is a normal float64 on the near side of the
exponential cut, from their logarithm elsewhere, so that no frequency from
0 to the largest float64 gives NaN, an overflow or a numpy warning (0 far
below the peak, a ValueError naming Hs where the density itself exceeds
float64).
"""

import numpy as np
import control as ct
from scipy.optimize import minimize_scalar

from .wind import (_LOG_2PI, _LOG_MAX, _LOG_TINY, _check_coefficients,
                   _density, _flag, _log, _log_omega, _moderate, _positive)

__all__ = ["dnv_gamma", "fossen_filter", "jonswap", "pierson_moskowitz"]

#: JONSWAP is defined through A_gamma = 1 - 0.287 ln(gamma) > 0.
_GAMMA_MAX = float(np.exp(1.0 / 0.287))
#: JONSWAP's mean spectral widths below and above the peak (DNV-RP-C205).
_SIGMA_A, _SIGMA_B = 0.07, 0.09


def _pm(w, Hs, wp):
    """DNV-RP-C205 (3.5.5.1) as written, at angular frequencies w > 0."""
    x = wp / w
    return 5.0 / 16.0 * Hs**2 * x**4 / w * np.exp(-1.25 * x**4)


def _textbook_ok(lw, lS, scalars, Tp):
    """Where the textbook forms of PM and JONSWAP are exact.

    Hs, Tp (and the widths) within 1e+-30, ``1e-30 < y = omega_p / omega <
    560^(1/4)`` (so ``exp(-1.25 y^4) >= 1e-304`` is normal and the other
    factors are within 1e+-240) and a normal density (> 1e-286), so that
    no product loses digits to underflow.
    """
    ly = _LOG_2PI - np.log(Tp) - lw                 # log y, +inf at 0
    return (_moderate(scalars, -ly) & (ly < 0.25 * np.log(560.0))
            & (lS > _LOG_TINY + 50.0))


def _log_pm(lw, Hs, Tp):
    """log of DNV-RP-C205 (3.5.5.1) at log angular frequencies `lw`.

    ``S = (5/16) Hs^2 wp^-1 y^5 exp(-(5/4) y^4)`` with ``y = wp / omega``, in
    logs.  ``log y`` is clipped where ``y^4`` would overflow: the density is
    0 in float64 long before (and -inf at omega = 0 gives exactly 0).
    """
    lwp = _LOG_2PI - np.log(Tp)
    t = np.minimum(lwp - lw, (_LOG_MAX - 1.0) / 4.0)    # log y
    return (np.log(5.0 / 16.0) + 2.0 * np.log(Hs) - lwp + 5.0 * t
            - 1.25 * np.exp(4.0 * t))


def _jonswap(w, Hs, wp, gamma, sigma_a, sigma_b):
    """DNV-RP-C205 (3.5.5.2) as written, at angular frequencies w > 0."""
    sig = np.where(w <= wp, sigma_a, sigma_b)
    r = np.exp(-((w - wp) ** 2) / (2.0 * sig**2 * wp**2))
    return (1.0 - 0.287 * np.log(gamma)) * _pm(w, Hs, wp) * gamma**r


def _log_abs_expm1(rho):
    """``log|exp(rho) - 1|`` for any rho (finite or -inf), no overflow."""
    lo = np.minimum(rho, 1.0)
    hi = np.maximum(rho, 1.0)
    return np.where(rho > 1.0, hi + np.log1p(-np.exp(-hi)),
                    _log(np.abs(np.expm1(lo))))


def _log_jonswap(lw, Hs, Tp, gamma, sigma_a, sigma_b):
    """log of DNV-RP-C205 (3.5.5.2) at log angular frequencies `lw`."""
    rho = lw - (_LOG_2PI - np.log(Tp))              # log(omega / wp)
    lsig = np.where(rho <= 0.0, np.log(sigma_a), np.log(sigma_b))
    # log ((omega - wp) / (sigma wp))^2; where it exceeds _LOG_MAX the peak
    # factor's exponent r is 0 in float64 (clipped: exp cannot overflow).
    lu2 = 2.0 * (_log_abs_expm1(rho) - lsig)
    r = np.exp(-0.5 * np.exp(np.minimum(lu2, _LOG_MAX)))
    lg = np.log(gamma)
    return _log_pm(lw, Hs, Tp) + np.log1p(-0.287 * lg) + r * lg


def _check_gamma(gamma):
    gamma = _positive("gamma", gamma)
    if not 1.0 <= gamma < _GAMMA_MAX:
        raise ValueError(
            f"gamma must be in [1, {_GAMMA_MAX:.4g}) (A_gamma = 1 - 0.287 "
            f"ln(gamma) > 0, no dip at the peak), got {gamma=}")
    return gamma


def pierson_moskowitz(omega, *, Hs, Tp, cycles=False):
    """Pierson-Moskowitz spectrum, DNV-RP-C205 section 3.5.5, one-sided.

    ::

        S(omega) = (5/16) Hs^2 omega_p^4 omega^-5 exp(-(5/4) (omega/omega_p)^-4)

    with ``omega_p = 2 pi / Tp``.  The peak is at omega_p and
    ``m0 = Hs^2 / 16`` exactly.

    Parameters
    ----------
    omega : array_like
        Angular frequency, rad/s, ``>= 0`` (Hz if `cycles`).
    Hs : float
        Significant wave height, m.
    Tp : float
        Peak period, s.
    cycles : bool
        If True, `omega` is f in Hz and the density is per Hz.

    Returns
    -------
    S : ndarray
        One-sided density, m^2 s/rad (m^2/Hz if `cycles`); 0 at 0.

    Raises
    ------
    ValueError
        If `Hs` or `Tp` is not a finite positive number, for negative or
        non-finite frequencies, a `cycles` that is not a bool, or where the
        density exceeds the largest float64 (``Hs = 1e200`` near the peak).

    References
    ----------
    .. [1] DNV-RP-C205, Environmental Conditions and Environmental Loads,
       Det Norske Veritas, 2010, section 3.5.5.1.
    .. [2] W. J. Pierson and L. Moskowitz, "A proposed spectral form for
       fully developed wind seas", J. Geophys. Res. 69 (1964) 5181-5190.

    Examples
    --------
    >>> from scipy.integrate import quad
    >>> S = lambda w: gfs.waves.pierson_moskowitz(w, Hs=4.0, Tp=10.0)
    >>> round(quad(S, 0, np.inf, limit=200)[0], 6)    # Hs^2 / 16
    1.0
    """
    Hs, Tp = _positive("Hs", Hs), _positive("Tp", Tp)
    cycles = _flag("cycles", cycles)
    lw, x = _log_omega(omega, cycles)
    lS = _log_pm(lw, Hs, Tp)
    wp = 2 * np.pi / Tp
    return _density(x, cycles, dict(Hs=Hs, Tp=Tp), lS,
                    _textbook_ok(lw, lS, (Hs, Tp), Tp),
                    lambda w: _pm(w, Hs, wp))


def jonswap(omega, *, Hs, Tp, gamma=3.3, sigma_a=_SIGMA_A, sigma_b=_SIGMA_B,
            cycles=False):
    """JONSWAP spectrum, DNV-RP-C205 section 3.5.5, one-sided.

    ::

        S(omega) = A_gamma S_PM(omega) gamma^exp(-(omega - omega_p)^2
                                                 / (2 sigma^2 omega_p^2))

    with the Pierson-Moskowitz spectrum ``S_PM`` (:func:`pierson_moskowitz`),
    ``sigma = sigma_a`` for ``omega <= omega_p`` and ``sigma_b`` above, and
    the normalizing factor ``A_gamma = 1 - 0.287 ln(gamma)``, which makes
    ``m0`` approximately ``Hs^2 / 16`` (DNV-RP-C205 states no accuracy for
    it; measured by quadrature, ``m0 / (Hs^2/16) - 1`` is within 0.35 % for
    ``1 <= gamma <= 5`` and reaches -1.8 % at ``gamma = 7``, the top of
    the range DNV-RP-C205 gives for gamma; -7 % at 10, -39 % at 20, -86 %
    at 30).  With ``gamma = 1`` it is the Pierson-Moskowitz spectrum.

    Parameters
    ----------
    omega : array_like
        Angular frequency, rad/s, ``>= 0`` (Hz if `cycles`).
    Hs : float
        Significant wave height, m.
    Tp : float
        Peak period, s.
    gamma : float
        Peak enhancement factor, ``1 <= gamma < exp(1/0.287) = 32.6``
        (where A_gamma > 0); 3.3 is the JONSWAP mean, :func:`dnv_gamma`
        gives DNV's value from Hs and Tp.
    sigma_a, sigma_b : float
        Spectral width parameters below and above the peak.
    cycles : bool
        If True, `omega` is f in Hz and the density is per Hz.

    Returns
    -------
    S : ndarray
        One-sided density, m^2 s/rad (m^2/Hz if `cycles`).

    Raises
    ------
    ValueError
        If `Hs`, `Tp`, `sigma_a` or `sigma_b` is not a finite positive
        number, for a `gamma` out of range, negative or non-finite
        frequencies, or where the density exceeds the largest float64.

    References
    ----------
    .. [1] DNV-RP-C205 (2010), section 3.5.5.2.
    .. [2] K. Hasselmann et al., "Measurements of wind-wave growth and swell
       decay during the Joint North Sea Wave Project (JONSWAP)", Dtsch.
       Hydrogr. Z. A8 (1973) 12.

    Examples
    --------
    >>> from scipy.integrate import quad
    >>> S = lambda w: gfs.waves.jonswap(w, Hs=4.0, Tp=10.0)
    >>> wp = 2 * np.pi / 10
    >>> m0 = quad(S, 0, 3 * wp, points=[wp])[0] + quad(S, 3 * wp, np.inf)[0]
    >>> bool(abs(m0 - 1.0) < 0.005)      # Hs^2/16 = 1, to A_gamma's accuracy
    True
    """
    Hs, Tp = _positive("Hs", Hs), _positive("Tp", Tp)
    sigma_a, sigma_b = _positive("sigma_a", sigma_a), _positive("sigma_b", sigma_b)
    gamma = _check_gamma(gamma)
    cycles = _flag("cycles", cycles)
    lw, x = _log_omega(omega, cycles)
    lS = _log_jonswap(lw, Hs, Tp, gamma, sigma_a, sigma_b)
    wp = 2 * np.pi / Tp
    return _density(x, cycles, dict(Hs=Hs, Tp=Tp, gamma=gamma), lS,
                    _textbook_ok(lw, lS, (Hs, Tp, sigma_a, sigma_b), Tp),
                    lambda w: _jonswap(w, Hs, wp, gamma, sigma_a, sigma_b))


def dnv_gamma(Hs, Tp):
    """DNV-RP-C205's peak enhancement factor gamma from Hs and Tp.

    Section 3.5.5.5, with ``r = Tp / sqrt(Hs)`` (Tp in s, Hs in m)::

        gamma = 5                       r <= 3.6
        gamma = exp(5.75 - 1.15 r)      3.6 < r < 5
        gamma = 1                       r >= 5

    Parameters
    ----------
    Hs : float
        Significant wave height, m.
    Tp : float
        Peak period, s.

    Returns
    -------
    gamma : float
        In [1, 5], continuous in Hs and Tp (to the rounding of DNV's
        constants).

    Raises
    ------
    ValueError
        If `Hs` or `Tp` is not a finite positive number.

    References
    ----------
    .. [1] DNV-RP-C205 (2010), section 3.5.5.5.

    Examples
    --------
    >>> gfs.waves.dnv_gamma(4.0, 6.0), gfs.waves.dnv_gamma(4.0, 12.0)
    (5.0, 1.0)
    >>> round(gfs.waves.dnv_gamma(4.0, 8.0), 3)
    3.158
    """
    Hs, Tp = _positive("Hs", Hs), _positive("Tp", Tp)
    if Tp >= 5.0 * np.sqrt(Hs):                     # r >= 5 (r may overflow)
        return 1.0
    r = Tp / np.sqrt(Hs)
    if r <= 3.6:
        return 5.0
    return float(np.exp(5.75 - 1.15 * r))


def fossen_filter(*, Hs, Tp, gamma=1.0, damping=None):
    """Fossen's second-order linear wave model, a reference filter.

    ::

        h(s) = K_w s / (s^2 + 2 lambda omega_0 s + omega_0^2),
        K_w = 2 lambda omega_0 sigma_w,   sigma_w^2 = max S = S(omega_0)

    with ``omega_0 = omega_p = 2 pi / Tp``: ``|h(j omega)|^2`` peaks at
    omega_0 with the spectrum's peak value.  The damping ratio lambda is
    found by curve fitting, as Fossen does: by default the least-squares
    fit of ``|h|^2`` to the JONSWAP spectrum (PM for ``gamma = 1``) on
    ``0 < omega <= 5 omega_p`` (2000 points); it gives lambda = 0.2566
    for Pierson-Moskowitz and 0.1017 for JONSWAP with gamma = 3.3.

    The zero at s = 0 gives ``|h|^2 ~ omega^2`` at low frequency where the
    spectrum has an exponential cut, and ``omega^-2`` at high frequency
    where it falls like ``omega^-5``: a model of the peak only.  It is
    stable but not strictly minimum phase (the zero at the origin).

    Parameters
    ----------
    Hs, Tp : float
        Significant wave height (m) and peak period (s).
    gamma : float
        JONSWAP peak enhancement factor; 1 (default) is Pierson-Moskowitz.
    damping : float, optional
        lambda, in (0, 1]; default fitted.

    Returns
    -------
    h : control.TransferFunction
        Continuous time, s in rad/s; ``|h(j omega)|^2`` approximates the
        one-sided density per rad/s.

    Raises
    ------
    ValueError
        If `Hs` or `Tp` is not a finite positive number, `gamma` is out of
        the range of :func:`jonswap`, `damping` is not in (0, 1], or a
        coefficient of h falls outside the range of normal float64 numbers.

    References
    ----------
    .. [1] T. I. Fossen, Handbook of Marine Craft Hydrodynamics and Motion
       Control, Wiley, 2011, section 8.2.4 (linear state-space wave model).

    Examples
    --------
    >>> h = gfs.waves.fossen_filter(Hs=4.0, Tp=10.0)
    >>> wp = 2 * np.pi / 10.0
    >>> bool(np.isclose(gfs.filter_spectrum(h, [wp])[0],
    ...                 gfs.waves.pierson_moskowitz(wp, Hs=4.0, Tp=10.0)))
    True
    """
    Hs, Tp = _positive("Hs", Hs), _positive("Tp", Tp)
    gamma = _check_gamma(gamma)
    if damping is not None:
        damping = _positive("damping", damping)
        if damping > 1.0:
            raise ValueError(f"damping must be in (0, 1], got {damping=}")
    if damping is None:
        # The spectrum is self-similar: S(omega) / S(omega_p) is a function
        # of nu = omega / omega_p alone, and so is |h|^2 / sigma_w^2.  The
        # fit is made there (the same least-squares problem for every Hs
        # and Tp, and no overflow for extreme ones).
        nu = np.linspace(5.0 / 2000, 5.0, 2000)
        s = (jonswap(nu, Hs=4.0, Tp=2 * np.pi, gamma=gamma)
             / jonswap(1.0, Hs=4.0, Tp=2 * np.pi, gamma=gamma))

        def cost(lam):
            a = (2 * lam * nu) ** 2
            return np.sum((a / ((1 - nu**2) ** 2 + a) - s) ** 2)

        damping = float(minimize_scalar(cost, bounds=(1e-3, 1.0),
                                        method="bounded").x)
    # Coefficients 2 lambda omega_p, omega_p^2 and K_w, in logs first.
    lwp = _LOG_2PI - np.log(Tp)
    l_sigma_w = 0.5 * _log_jonswap(lwp, Hs, Tp, gamma, _SIGMA_A, _SIGMA_B)
    l_2lw = np.log(2 * damping) + lwp
    _check_coefficients(dict(Hs=Hs, Tp=Tp, damping=damping),
                        [l_2lw, 2 * lwp, l_2lw + l_sigma_w])
    wp = 2 * np.pi / Tp
    if _LOG_TINY < 2 * l_sigma_w < _LOG_MAX:      # sigma_w^2 a normal float
        sigma_w = np.sqrt(float(jonswap(wp, Hs=Hs, Tp=Tp, gamma=gamma)))
    else:
        sigma_w = np.exp(l_sigma_w)
    K = 2 * damping * wp * sigma_w
    return ct.tf([K, 0.0], [1.0, 2 * damping * wp, wp**2])
