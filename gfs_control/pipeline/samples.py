"""The first stage of a fit: samples validated, sorted and normalized.

Every later stage works on a normalized problem: frequencies ``omega /
w_scale`` and spectrum ``S / s_scale``, with both scales powers of two near
the geometric means of the positive samples.  Dividing by a power of two is
exact, and a fit of ``S * 10^k`` at ``omega * 10^m`` is the same normalized
problem (up to the rounding of the scaled input), so the dB error of a fit
does not depend on the units of S or omega; the filter is mapped back to
the user's units once, at the end (``G(s) = sqrt(s_scale) G_n(s /
w_scale)``).
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import median_filter

from .leakage import dft_bin_width
from .placement import NOISY_DB, NOISY_DFT_DB, noise_level

__all__ = ["Samples", "apply_floor", "default_lam", "extend_below",
           "prepare_samples"]

#: A sample this many dB below the median of the five around it is a zero of
#: the spectrum to double precision (the DC bin of a detrended periodogram,
#: a sample on a notch), not a level to fit: it is treated like ``S <= 0``.
ZERO_DB = 150.0

#: ``extrapolation='flat'``: the spectrum is held at its level at the bottom
#: of the band from ``omega_min / FLAT_BELOW`` to ``omega_min / 2``
#: (the octave below the band is left to the filter's own corner).
FLAT_BELOW = 100.0
_FLAT_POINTS = 25
#: ``extrapolation='auto'`` is 'flat' when the samples rise towards the
#: bottom of the band more steeply than ``omega^FLAT_SLOPE``.
FLAT_SLOPE = -0.5
#: ``floor='auto'``: samples spanning more than ``FLOOR_SPAN_DB`` are fitted
#: above ``FLOOR_AUTO`` times their peak (see :func:`apply_floor`).
FLOOR_SPAN_DB = 120.0
FLOOR_AUTO = 1e-6
#: ... and fall, somewhere below that floor, more steeply than
#: ``omega^(+-FLOOR_STEEP)`` over a fifth of a decade: an exponential cut, not
#: a rational spectrum (a power spectrum of degree n falls at most like
#: ``omega^-2n`` away from its resonances).
FLOOR_STEEP = 40.0


def _pow2(x):
    """The power of two nearest the geometric mean of positive `x`."""
    return float(2.0 ** np.round(np.mean(np.log2(x))))


def _array(name, x):
    try:
        a = np.asarray(x)
        a = a.astype(complex if np.iscomplexobj(a) else float)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a 1-D array of numbers, got {type(x).__name__}"
        ) from None
    if a.ndim != 1:
        raise ValueError(
            f"{name} must be a 1-D array, got an array of shape {a.shape}")
    return a


def _unmasked(omega, S):
    """Drop the samples masked in either of two masked arrays."""
    mask = np.zeros(np.shape(omega), dtype=bool)
    if np.shape(omega) != np.shape(S):
        return np.ma.getdata(omega), np.ma.getdata(S), mask
    for x in (omega, S):
        if np.ma.isMaskedArray(x):
            mask |= np.ma.getmaskarray(x)
    keep = ~mask
    return (np.asarray(np.ma.getdata(omega))[keep],
            np.asarray(np.ma.getdata(S))[keep], mask)


def _validated(omega, S):
    """Validated, sorted samples: (omega, real part of S)."""
    if np.ma.isMaskedArray(omega) or np.ma.isMaskedArray(S):
        omega, S, _ = _unmasked(omega, S)
    w, s = _array("omega", omega), _array("S", S)
    for name, a in (("omega", w), ("S", s)):
        if a.size == 0:
            raise ValueError(f"{name} must not be empty")
        if not np.all(np.isfinite(a)):
            bad = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(
                f"{name} must be finite, found {a[bad]} at index {bad}")
    if np.iscomplexobj(w):
        raise ValueError("omega must be real (angular frequencies in rad/unit)")
    if w.size != s.size:
        raise ValueError(
            f"omega and S must have the same length, got len(omega)={w.size} "
            f"and len(S)={s.size}")
    if np.any(w < 0):
        bad = int(np.flatnonzero(w < 0)[0])
        raise ValueError(
            f"omega must be non-negative (one-sided frequency samples), found "
            f"omega[{bad}]={w[bad]}")
    order = np.argsort(w, kind="stable")
    w, s = w[order], s[order].real  # eq. (7): the imaginary part is noise
    dup = np.flatnonzero(np.diff(w) == 0)
    if dup.size:
        raise ValueError(
            f"omega must not contain duplicates, found omega={w[dup[0]]} "
            "twice; average the samples first")
    if not np.any(w > 0):
        raise ValueError(
            f"omega must contain a positive frequency, got omega={w}")
    if not np.any(s != 0):
        raise ValueError("S is zero everywhere: there is no spectrum to fit")
    if not np.any(s > 0):
        raise ValueError(
            "S has no positive sample: a power spectrum is >= 0, and all "
            f"{s.size} samples are <= 0")
    return w, s


def default_lam(omega):
    """Default scaling of the bilinear map: the geometric mean of the band.

    ``lam = sqrt(omega_min * omega_max)`` over the positive frequencies, so
    that ``theta = 2 arctan(omega / lam)`` spreads a log-spaced band
    symmetrically about ``pi/2`` ("in the order of the bandwidth", Section
    III).

    Examples
    --------
    >>> gfs.algorithm.default_lam([0.01, 1.0, 100.0])
    1.0
    """
    w = np.asarray(omega, dtype=float)
    w = w[w > 0]
    if w.size == 0:
        raise ValueError("omega has no positive frequency to set lam from")
    # the square root of each, so that 1e-200 * 1e200 does not underflow
    return float(np.sqrt(w.min()) * np.sqrt(w.max()))


@dataclass(frozen=True)
class Samples:
    """Samples of a spectrum, validated, sorted and normalized.

    Attributes
    ----------
    omega, S : ndarray
        The samples in the user's units, sorted by frequency (real part of
        S; masked samples dropped).
    w_scale, s_scale : float
        Powers of two: ``w = omega / w_scale``, ``s = S / s_scale``.
    w, s : ndarray
        The normalized samples every later stage works on.
    noise_db : float
        :func:`noise_level` of the samples.
    n_zeroed : int
        Samples more than :data:`ZERO_DB` below their neighbours, set to 0
        in `s` (they carry no weight, like samples ``<= 0``).
    bin_width : float or None
        Normalized bin width ``d`` if the samples lie on a DFT grid
        ``k d`` (:func:`dft_bin_width`), else None.
    n_below : int
        How many of `w`, `s` are not data but the flat extrapolation below
        the band (:func:`extend_below`), placed before the lowest positive
        frequency; `omega`, `S` are the data only.
    below_level : float or None
        The normalized level of that extrapolation.
    floor_level : float or None
        The normalized level the samples below it were raised to
        (:func:`apply_floor`); None: no floor.
    n_floored : int
        How many samples were raised to it.

    Examples
    --------
    >>> smp = gfs.algorithm.prepare_samples([4.0, 1.0, 2.0], [1e-6, 4e-6, 2e-6])
    >>> smp.omega, smp.w_scale, smp.w
    (array([1., 2., 4.]), 2.0, array([0.5, 1. , 2. ]))
    >>> bool(np.allclose(smp.s * smp.s_scale, smp.S)), smp.noisy
    (True, False)
    """

    omega: np.ndarray
    S: np.ndarray
    w_scale: float
    s_scale: float
    w: np.ndarray
    s: np.ndarray
    noise_db: float
    bin_width: float | None
    n_zeroed: int = 0
    n_below: int = 0
    below_level: float | None = None
    floor_level: float | None = None
    n_floored: int = 0
    dof: np.ndarray | None = None
    dof_estimated: bool = False

    @property
    def noisy(self):
        """True if the samples are an estimate: degrees of freedom given
        (`dof`), or a noise level above ``NOISY_DB`` (``NOISY_DFT_DB`` on a
        DFT grid, ``bin_width``)."""
        return self.dof is not None or self.noise_db > (
            NOISY_DB if self.bin_width is None else NOISY_DFT_DB)

    @property
    def data(self):
        """Mask of `w`, `s` that holds the data (not the extrapolation
        below the band)."""
        mask = np.ones(self.w.size, dtype=bool)
        if self.n_below:
            i = int(np.flatnonzero(self.w > 0)[0])
            mask[i:i + self.n_below] = False
        return mask

    @property
    def scored(self):
        """Mask of `w`, `s` on which the returned filter is measured: the
        data above the floor."""
        mask = self.data
        if self.floor_level is not None:
            mask &= self.s > self.floor_level
        return mask

    @property
    def positive(self):
        """Mask of the samples that carry information (``S > 0``)."""
        return self.s > 0


def prepare_samples(omega, S, dof=None):
    """Validate, sort and normalize spectrum samples (a fit's first stage).

    Parameters
    ----------
    omega : array_like, shape (N,)
        Angular frequencies, non-negative and distinct, at least one
        positive.  A masked array's masked samples are dropped.
    S : array_like, shape (N,)
        Spectrum samples; the real part is used (eq. 7), samples ``<= 0``
        are noise and carry no weight, at least one must be positive.
    dof : float or array_like, optional
        Equivalent degrees of freedom of an estimate: one positive number,
        or one per sample (sorted with them).

    Returns
    -------
    Samples

    Raises
    ------
    ValueError
        Naming `omega` or `S` and what is wrong with it.

    Examples
    --------
    >>> gfs.algorithm.prepare_samples([1.0, 2.0], [1.0])
    Traceback (most recent call last):
    ...
    ValueError: omega and S must have the same length, got len(omega)=2 and len(S)=1
    """
    nu = _dof_sorted(omega, S, dof)
    w, s = _validated(omega, S)
    sp = s > 0
    ls = np.log(s[sp])
    zero = ls < median_filter(ls, size=5, mode="mirror") - ZERO_DB / 10.0 \
        * np.log(10.0)
    keep = np.flatnonzero(sp)[~zero]
    w_scale = _pow2(w[w > 0])
    s_scale = _pow2(s[keep])
    wn, sn = w / w_scale, s / s_scale
    sn[np.flatnonzero(sp)[zero]] = 0.0
    pos = (wn > 0) & (sn > 0)
    return Samples(omega=w, S=s, w_scale=w_scale, s_scale=s_scale, w=wn, s=sn,
                   noise_db=noise_level(wn[pos], sn[pos]),
                   bin_width=dft_bin_width(wn), n_zeroed=int(zero.sum()),
                   dof=nu)


def _dof_sorted(omega, S, dof):
    """`dof` validated, one per sample, in the order `_validated` sorts
    the samples (masked ones dropped); None stays None."""
    if dof is None:
        return None
    n = np.size(omega)
    try:
        nu = np.asarray(dof, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("dof must be a positive number or one per sample, "
                         f"got {dof=!r}") from None
    if isinstance(dof, (bool, np.bool_)) or nu.ndim > 1 or (
            nu.ndim == 1 and nu.size != n):
        raise ValueError(
            "dof must be a positive number or an array of one per sample "
            f"(length {n}), got "
            + (f"{dof=!r}" if nu.ndim == 0 else f"shape {nu.shape}"))
    if not np.all(np.isfinite(nu) & (nu > 0)):
        bad = np.flatnonzero(~(np.isfinite(nu) & (nu > 0)).ravel())[0]
        raise ValueError("dof must be finite and positive, found "
                         f"{nu.ravel()[bad]!r} at index {int(bad)}")
    nu = np.broadcast_to(nu, (n,)).copy()
    if np.ma.isMaskedArray(omega) or np.ma.isMaskedArray(S):
        nu = nu[~_unmasked(omega, S)[2]]
        omega = _unmasked(omega, S)[0]
    order = np.argsort(np.asarray(omega, dtype=float), kind="stable")
    return nu[order]


def _bottom(samples):
    """Level (normalized) and log-log slope of the samples at the bottom of
    the band, from a straight line through the lowest of them (the lowest
    twentieth, at least five): on clean samples the line passes through
    the lowest ones, on a noisy estimate it averages their scatter."""
    w, s = samples.w, samples.s
    ok = np.flatnonzero((w > 0) & (s > 0))
    k = ok[:max(5, ok.size // 20)]
    if k.size < 2:
        return float(s[ok[0]]), 0.0
    x, y = np.log(w[k]), np.log(s[k])
    slope, icpt = np.polyfit(x, y, 1)
    level = s[k[0]] if not samples.noisy else np.exp(icpt + slope * x[0])
    return float(level), float(slope)


def extend_below(samples, extrapolation, lam=None):
    """The samples with the spectrum held flat below the band, if asked.

    Parameters
    ----------
    samples : Samples
        From :func:`prepare_samples`.
    extrapolation : {'flat', 'free', 'auto'}
        'free': nothing is added, the filter extrapolates as it fits.
        'flat': samples at the level ``S(omega_min)`` are added from
        ``omega_min / 100`` to ``omega_min / 2`` (25, log-spaced; on a noisy
        estimate the level is read from a line through its lowest samples),
        so that the filter's spectrum levels off below the band instead of
        rising on.  'auto': 'flat' if the samples rise towards the bottom of
        the band (log-log slope below ``FLAT_SLOPE = -0.5`` over the lowest
        twentieth of them) and are not a noisy estimate, else 'free' (the
        lowest bins of a Welch estimate are its least certain, and biased
        by leakage: a level read from them cost up to 1 dB in the band on
        the benchmark's Welch road estimates, 1.25/1.05/0.98 to
        2.26/1.71/1.67 dB at orders 2/4/8).  Nothing is added when a positive
        sample lies at ``omega = 0``: the data give the level there.
    lam : float, optional
        The (normalized) scaling of the bilinear map: the extension stops
        six decades below it, as the band may (:func:`check_lam`).

    Returns
    -------
    Samples
        With ``n_below`` extrapolated samples in `w` and `s`, below the
        lowest positive frequency (``~samples.data``); ``n_below == 0`` if
        nothing was added.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 30)
    >>> smp = gfs.algorithm.extend_below(gfs.algorithm.prepare_samples(w, 1 / w**2), 'auto')
    >>> smp.n_below, bool(np.all(smp.s[~smp.data] == smp.s[25]))
    (25, True)
    >>> gfs.algorithm.extend_below(gfs.algorithm.prepare_samples(w, w**2), 'auto').n_below
    0
    """
    if extrapolation not in ("flat", "free", "auto"):
        raise ValueError("extrapolation must be 'auto', 'flat' or 'free', "
                         f"got {extrapolation=!r}")
    if extrapolation == "free" or np.any((samples.w == 0) & (samples.s > 0)):
        return samples
    level, slope = _bottom(samples)
    if extrapolation == "auto" and (samples.noisy or not slope < FLAT_SLOPE):
        return samples
    i = int(np.flatnonzero(samples.w > 0)[0])   # after a (zero) DC bin
    w_min = samples.w[i]
    bottom = max(w_min / FLAT_BELOW, 0.0 if lam is None else lam * 1e-6)
    if bottom >= w_min / 2.0:
        return samples
    w_ext = np.geomspace(bottom, w_min / 2.0, _FLAT_POINTS)
    w = np.r_[samples.w[:i], w_ext, samples.w[i:]]
    s = np.r_[samples.s[:i], np.full(w_ext.size, level), samples.s[i:]]
    dof = samples.dof
    if dof is not None:     # the level counts like a median bin
        dof = np.r_[dof[:i], np.full(w_ext.size, np.median(dof)), dof[i:]]
    return replace(samples, w=w, s=s, n_below=int(w_ext.size),
                   below_level=level, dof=dof)


def _steepest(samples, level):
    """Largest ``|d ln S / d ln omega|`` over a fifth of a decade (the whole
    band if narrower) among the stretches that reach below `level`."""
    ok = (samples.w > 0) & (samples.s > 0)
    lw, ls = np.log(samples.w[ok]), np.log(samples.s[ok])
    if lw.size < 2:
        return 0.0
    span = min(0.2 * np.log(10.0), lw[-1] - lw[0])
    j = np.minimum(np.searchsorted(lw, lw + span), lw.size - 1)
    i = np.flatnonzero(j > np.arange(lw.size))
    j = j[i]
    low = (ls[i] < np.log(level)) | (ls[j] < np.log(level))
    if not np.any(low):
        return 0.0
    i, j = i[low], j[low]
    return float(np.max(np.abs(ls[j] - ls[i]) / (lw[j] - lw[i])))


def apply_floor(samples, floor):
    """The samples raised to a floor relative to their peak, if asked.

    A spectrum with an exponential cut (Pierson-Moskowitz, JONSWAP below
    their peak; a Gaussian) has no rational form, and over a wide band it
    spans more dynamic range than a rational fit can follow: sampled from
    0.2 rad/s, the DNV-RP-C205 spectra with ``Hs = 4 m, Tp = 8 s`` span
    1256 dB, and the Riccati factor (30) of their summand does not exist.
    Samples below ``floor`` times the peak are raised to that level and the
    fit follows the spectrum above it; the returned filter is measured
    above the floor only (:attr:`Samples.scored`).

    Parameters
    ----------
    samples : Samples
        From :func:`prepare_samples`.
    floor : 'auto', None or float
        None: nothing is done.  A number in (0, 1): the floor relative to
        the largest sample.  'auto': ``FLOOR_AUTO = 1e-6`` (60 dB below the
        peak) when the samples span more than ``FLOOR_SPAN_DB = 120`` dB
        and, below that floor, fall more steeply than ``omega^(+-40)``
        over a fifth of a decade (``FLOOR_STEEP``: an exponential cut; a
        rational spectrum of degree n falls at most like ``omega^-2n``
        away from its resonances, so ``1/(s+1)^3`` over 4.5 decades, 150
        dB, is left alone), else none.  Measured on the DNV-RP-C205
        Pierson-Moskowitz and JONSWAP spectra (``Hs = 4 m, Tp = 8 s``, ``omega = 0.2 ... 3``) at
        order 8, scored where S exceeds 1e-4 times its peak: floors of
        1e-4, 1e-6, 1e-8, 1e-10 and 1e-12 give 0.02, 0.16, 1.8, 4.9 and
        17 dB (PM) and 0.21, 0.36, 1.1, 3.1 and 10 dB (JONSWAP); and
        without a floor, the same spectra from 0.36 and 0.33 rad/s (about
        100 and 150 dB of range) are 1.8 and 24 dB (PM), 2.1 and 11 dB
        (JONSWAP) off.  A raised sample counts, for the scorer and the
        refinement, only where the filter stands above the floor
        (``Scorer(floor=)``): counted on both sides the floors cost
        0.17, 0.48, 2.5, 6.1 and 16 dB (PM) and 0.37, 0.43, 1.9, 7.0 and
        15 dB (JONSWAP).  No spectrum of the
        benchmark other than these spans more than 100 dB.

    Returns
    -------
    Samples
        Renormalized, with ``floor_level`` and ``n_floored`` set if any
        sample was raised (samples ``<= 0`` stay without weight).

    Examples
    --------
    >>> w = np.linspace(0.2, 3.0, 50)
    >>> S = gfs.waves.pierson_moskowitz(w, Hs=4.0, Tp=8.0)
    >>> smp = gfs.algorithm.apply_floor(gfs.algorithm.prepare_samples(w, S), 'auto')
    >>> smp.n_floored, bool(np.isclose(smp.s.min(), 1e-6 * smp.s.max()))
    (4, True)
    >>> gfs.algorithm.apply_floor(gfs.algorithm.prepare_samples(w, S), None).n_floored
    0
    """
    if floor is None:
        return samples
    pos = samples.s > 0
    peak = float(samples.s[pos].max())
    if isinstance(floor, str):
        if floor != "auto":
            raise ValueError(
                f"floor must be 'auto', None or a number, got {floor=!r}")
        span = 10.0 * np.log10(peak / samples.s[pos].min())
        if span <= FLOOR_SPAN_DB or _steepest(
                samples, FLOOR_AUTO * peak) <= FLOOR_STEEP:
            return samples
        floor = FLOOR_AUTO
    level = floor * peak
    # samples below the floor, also those set to zero for lying far below
    # their neighbours (on an exponential cut they are values, not zeros)
    low = (samples.S > 0) & (samples.S / samples.s_scale < level)
    if not np.any(low):
        return samples
    t = np.where(low, level, samples.s)
    pos = t > 0
    k = _pow2(t[pos])              # renormalize: exact, a power of two
    s = t / k
    q = (samples.w > 0) & pos
    return replace(samples, s=s, s_scale=samples.s_scale * k,
                   floor_level=level / k, n_floored=int(low.sum()),
                   n_zeroed=int(np.count_nonzero(samples.s[~low] == 0)
                                - np.count_nonzero(samples.S[~low] <= 0)),
                   noise_db=noise_level(samples.w[q], s[q]))
