"""Basis poles placed from the data: the paper's "prior knowledge", automated.

The generalized orthonormal bases of Section IV code prior knowledge of the
spectrum in their poles.  Without prior knowledge, :func:`default_basis`
takes it from the samples: real poles spread over the band, plus a complex
pair at each resonance that :func:`find_resonances` locates.
"""

import numpy as np

from .basis import takenaka_malmquist
from .bilinear import poles_to_discrete

__all__ = ["NOISY_DB", "NOISY_DFT_DB", "default_basis", "find_resonances",
           "noise_level"]

#: Noise level (dB, :func:`noise_level`) above which samples are treated as
#: a noisy estimate rather than values of a spectrum.
NOISY_DB = 0.3
#: The same on a DFT grid ``k d`` (the frequencies of an FFT estimate): a
#: Welch estimate of K averages scatters by about 4.3 / sqrt(K) dB (0.22 dB
#: for 100000 samples at nperseg=1024), while spectra evaluated on such a
#: grid scatter by nothing (the benchmark's wave spectra: 0.0003 dB).
NOISY_DFT_DB = 0.05
#: :func:`find_resonances` also searches a noisy estimate averaged (in dB)
#: over this many samples.
NOISY_SMOOTH = 5


def default_basis(omega, lam, *, S=None, per_decade=4, extend=0.0,
                  max_size=None):
    """Basis with poles placed from the data (the paper's "prior knowledge").

    Real continuous-time poles ``-omega_k`` log-spaced at `per_decade` per
    decade over the band (extended by `extend` decades on each side), plus,
    when `S` is given, a complex pair at each resonance peak found in the
    data (:func:`find_resonances`); all mapped to the disc with
    :func:`poles_to_discrete`.  Real poles this dense approximate the
    power laws of road and wind spectra to a fraction of a dB.

    Parameters
    ----------
    omega : array_like
        Sample frequencies; the band is their positive range.
    lam : float
        Scaling of the bilinear map.
    S : array_like, optional
        Samples, to locate resonances.
    per_decade : float
    extend : float
    max_size : int, optional
        Cap on the number of poles (default: half the number of samples,
        so that least squares stays well determined).

    Returns
    -------
    OrthonormalBasis

    Examples
    --------
    >>> b = gfs.algorithm.default_basis(np.logspace(-1, 1, 60), lam=1.0)
    >>> len(b)
    8
    """
    w = np.asarray(omega, dtype=float)
    w = w[w > 0]
    lo, hi = np.log10(w.min()) - extend, np.log10(w.max()) + extend
    cap = max(1, (w.size - 1) // 2) if max_size is None else int(max_size)
    pairs = [] if S is None else find_resonances(omega, S)
    n_real = int(np.clip(np.ceil(per_decade * (hi - lo)), 1,
                         max(1, cap - 2 * len(pairs))))
    pc = list(-np.logspace(lo, hi, n_real))
    for p in pairs[: max(0, (cap - n_real) // 2)]:
        pc += [p, np.conj(p)]
    return takenaka_malmquist(poles_to_discrete(pc, lam))


def noise_level(omega, S):
    """Robust noise level of spectrum samples, in dB.

    The median absolute second difference of ``10 log10 S`` (in frequency
    order), scaled to the standard deviation of independent Gaussian noise
    (``0.6745 sqrt(6)``).  A smooth spectrum sampled densely gives nearly 0;
    a Welch estimate with ``K`` averages about ``4.3 / sqrt(K)``.

    Examples
    --------
    >>> w = np.linspace(0.1, 10, 500)
    >>> S = gfs.filter_spectrum(ct.tf([1], [1, 1]), w)
    >>> bool(gfs.algorithm.noise_level(w, S) < 0.01)
    True
    >>> noisy = S * np.random.default_rng(0).chisquare(16, w.size) / 16
    >>> 1.0 < gfs.algorithm.noise_level(w, noisy) < 2.0
    True
    """
    w = np.asarray(omega, dtype=float)
    s = np.asarray(S, dtype=float)
    ok = (w > 0) & (s > 0)
    if np.count_nonzero(ok) < 3:
        return 0.0
    w, s = w[ok], s[ok]
    if np.any(np.diff(w) < 0):
        s = s[np.argsort(w)]
    ls = 10 * np.log10(s)
    return float(np.median(np.abs(np.diff(ls, 2))) / (0.6745 * np.sqrt(6.0)))


def find_resonances(omega, S, *, min_db=3.0, averaged=True):
    """Lightly damped peaks in spectrum samples, as continuous-time poles.

    A sample that is a local maximum and lies at least `min_db` above the
    log-log line through the samples a fifth of a decade (and at least two
    samples) away on either side counts as a peak; its half-power width
    gives the damping, ``zeta ~ (w2 - w1) / (2 w0)``.  On noisy samples a
    peak must stand ten noise levels (:func:`noise_level`) above the line,
    if that is more than `min_db` (the bumps of an estimate are not
    resonances, a peak far above its noise is), and only the highest sample
    within a fifth of a decade counts; peaks that the estimate averaged
    (in dB) over ``NOISY_SMOOTH = 5`` samples shows ten of its own, smaller,
    noise levels high are added (unless ``averaged=False``), so that a peak
    a few bins wide on a short estimate is found.
    Notches are the peaks of ``1/S``, searched with ``averaged=False``: the
    dB scatter of an estimate has a long lower tail (the log of a chi-square
    variable), and the averaged ``1/S`` shows the skirts of a sharp peak as
    notches (on the benchmark's resonance-noisy estimate, two a quarter of a
    decade either side of its peak, which let the order-8 refinement fit
    the noise there: 2.61 dB against the truth instead of 1.16).

    Parameters
    ----------
    omega, S : array_like
        Samples; those with ``omega <= 0`` or ``S <= 0`` are ignored.
    min_db : float
        Least height of a peak above the line (dB).
    averaged : bool
        On a noisy estimate, also search its 5-sample average (for peaks;
        False for notches, see above).

    Returns
    -------
    ndarray of complex
        One pole ``-zeta w0 + j w0 sqrt(1 - zeta^2)`` per peak (upper half
        plane), strongest first.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 200)
    >>> S = gfs.filter_spectrum(ct.tf([1], [1, 0.05, 1]), w)
    >>> p = gfs.algorithm.find_resonances(w, S)
    >>> len(p), bool(abs(abs(p[0]) - 1) < 0.02), bool(abs(p[0].real) < 0.05)
    (1, True, True)
    """
    w = np.asarray(omega, dtype=float)
    s = np.asarray(S, dtype=float)
    ok = (w > 0) & (s > 0)
    w, s = w[ok], s[ok]
    if w.size < 5:
        return np.zeros(0, dtype=complex)
    lw, ls = np.log(w), 10 * np.log10(s)
    noise = noise_level(w, s)
    out = _peaks(w, lw, ls, noise, min_db)
    if averaged and noise > NOISY_DB:
        # a short estimate's peak a few bins wide may not stand ten noise
        # levels out of the raw bins; averaged over NOISY_SMOOTH of them the
        # scatter is sqrt(NOISY_SMOOTH) smaller, and a peak found there
        # and not already found is added
        pad = NOISY_SMOOTH // 2
        avg = np.convolve(np.pad(ls, pad, mode="edge"),
                          np.full(NOISY_SMOOTH, 1.0 / NOISY_SMOOTH), "valid")
        span = 0.2 * np.log(10.0)
        for hk, pole in _peaks(w, lw, avg, noise / np.sqrt(NOISY_SMOOTH),
                               min_db, noisy=True):
            if all(abs(np.log(abs(pole) / abs(q))) > span for _, q in out):
                out.append((hk, pole))
    out.sort(key=lambda hp: -hp[0])
    return np.array([p for _, p in out], dtype=complex)


def _peaks(w, lw, ls, noise, min_db, noisy=None):
    """(height, pole) of the peaks of ``ls`` (dB) against its log-log line
    a fifth of a decade away, ten `noise` levels (and `min_db`) high."""
    noisy = noise > NOISY_DB if noisy is None else noisy
    k = np.arange(1, w.size - 1)
    # neighbours a fifth of a decade away (at least two samples)
    span = 0.2 * np.log(10.0)
    lo = np.minimum(np.searchsorted(lw, lw[k] - span, side="right") - 1, k - 2)
    hi = np.maximum(np.searchsorted(lw, lw[k] + span, side="left"), k + 2)
    ok = (lo >= 0) & (hi <= w.size - 1)
    k, lo, hi = k[ok], lo[ok], hi[ok]
    t = (lw[k] - lw[lo]) / (lw[hi] - lw[lo])
    height = ls[k] - (ls[lo] + t * (ls[hi] - ls[lo]))
    # a peak must stand ten noise levels above the line, so noise makes none
    min_db = max(min_db, 10.0 * noise)
    peak = (ls[k] >= ls[k - 1]) & (ls[k] >= ls[k + 1]) & (height >= min_db)
    k, height = k[peak], height[peak]
    if noisy:
        # the bumps on a noisy peak's flanks are local maxima too: keep only
        # the highest sample within the stencil's fifth of a decade
        keep = [i for i in range(k.size)
                if np.all(ls[k[i]] >= ls[k][np.abs(lw[k] - lw[k[i]]) <= span])]
        k, height = k[keep], height[keep]
    out = []
    for k, hk in zip(k, height):
        half = ls[k] - 3.0
        i = k
        while i > 0 and ls[i] > half:
            i -= 1
        j = k
        while j < w.size - 1 and ls[j] > half:
            j += 1
        zeta = float(np.clip((w[j] - w[i]) / (2 * w[k]), 1e-4, 0.7))
        out.append((hk, -zeta * w[k] + 1j * w[k] * np.sqrt(1 - zeta**2)))
    return out
