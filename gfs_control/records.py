"""A fit straight from a time series: Welch's estimate and its statistics.

``fit_signal(x, fs)`` estimates the one-sided density of a record by
``scipy.signal.welch`` (of a p-channel record, the p x p density matrix by
``scipy.signal.csd``), attaches to every bin its equivalent degrees of
freedom (:func:`welch_dof`, exact for the window and the overlap) and fits
the estimate with :func:`fit_spectrum`.  :func:`welch_estimate` gives the
estimate alone, as an :class:`WelchEstimate` with its chi-squared band.

Convention: ``Phi[k, i, j] = scipy.signal.csd(x[j], x[i])[1][k]``
(``csd(x, y)`` averages ``conj(X) Y``), so ``Phi_ij = sum_k G_ik conj(G_jk)``
as in :func:`fit_matrix_spectrum`.
"""

import operator
from dataclasses import dataclass

import numpy as np
import scipy.signal as sig
from scipy.stats import chi2

from .fitting import fit_spectrum
from .pipeline.leakage import WINDOWS
from .pipeline.stages import _integer

__all__ = ["WelchEstimate", "welch_dof", "welch_bin_dof", "welch_estimate",
           "fit_signal"]

_DETRENDS = ("constant", "linear", None)
# fit_signal sets these itself
_SET_BY_FIT_SIGNAL = ("cycles", "onesided", "dof")


def welch_dof(window, nperseg, noverlap, n_segments):
    """Equivalent degrees of freedom of a Welch average, exact for the window.

    ``nu = 2 K / (1 + 2 sum_{j=1}^{K-1} (1 - j/K) rho_j^2)``, with
    ``rho_j = sum_n w[n] w[n + j D] / sum_n w[n]^2`` the correlation of the
    window with itself shifted by ``j D`` samples, ``D = nperseg - noverlap``
    and ``K = n_segments`` (Welch 1967; Percival & Walden 1993, Sec. 6.17).
    A bin of the estimate is then distributed as ``S chi2_nu / nu`` (except
    at DC and Nyquist, see :func:`welch_bin_dof`).

    Parameters
    ----------
    window : str, tuple or array_like
        What ``scipy.signal.get_window`` takes (periodic, as ``welch`` uses
        it), or the window itself, of length `nperseg`.
    nperseg, noverlap, n_segments : int
        Segment length, overlap (``0 <= noverlap < nperseg``) and number of
        segments averaged.

    Returns
    -------
    float

    Examples
    --------
    Hann at 50 % overlap: ``rho_1 = 1/6``, so ``nu = 36 K^2 / (19 K - 1)``:

    >>> nu = gfs.algorithm.welch_dof("hann", 256, 128, 10)
    >>> round(nu, 4), round(36 * 100 / 189, 4)
    (19.0476, 19.0476)
    >>> gfs.algorithm.welch_dof("boxcar", 256, 0, 10)       # independent segments
    20.0
    """
    nperseg, noverlap = _segments(nperseg, noverlap)
    K = _integer("n_segments", n_segments, 1)
    w = _window(window, nperseg)
    D = nperseg - noverlap
    j = np.arange(1, K)
    j = j[j * D < nperseg]
    rho = np.array([np.dot(w[:nperseg - i * D], w[i * D:]) for i in j])
    rho = rho / np.dot(w, w)
    return float(2.0 * K / (1.0 + 2.0 * np.sum((1.0 - j / K) * rho**2)))


def welch_bin_dof(frequency, fs, dof):
    """Degrees of freedom of each bin: `dof`, halved at DC and Nyquist.

    The DFT of a real segment is real at ``f = 0`` and ``f = fs/2``, so
    each segment contributes chi-squared with 1 degree of freedom there
    instead of 2.

    Examples
    --------
    >>> gfs.algorithm.welch_bin_dof([0.0, 0.25, 0.5], 1.0, 19.0)
    array([ 9.5, 19. ,  9.5])
    """
    f = np.asarray(frequency, dtype=float)
    nu = np.full(f.shape, float(dof))
    edge = np.isclose(f, 0.0, rtol=0.0, atol=1e-12 * fs) | np.isclose(f, fs / 2)
    nu[edge] /= 2.0
    return nu


@dataclass(frozen=True, eq=False, repr=False)
class WelchEstimate:
    """A Welch estimate of a record's density, with its statistics.

    Returned by :func:`welch_estimate`.

    Attributes
    ----------
    frequency : ndarray, shape (N,)
        Bin frequencies in cycles per unit of ``1/fs`` (Hz for ``fs`` in
        samples per second), ``k fs / nperseg``, DC dropped (constant
        detrending biases it to zero).
    values : ndarray, shape (N,) or (N, p, p)
        One-sided density per cycle per unit (``scipy.signal.welch``,
        ``scaling='density'``, with its Nyquist bin doubled to make it
        one-sided too); for p channels the Hermitian matrices
        ``Phi[k, i, j] = csd(x[j], x[i])``, complex.
    dof : ndarray, shape (N,)
        Equivalent degrees of freedom of each bin (:func:`welch_dof`, halved
        at Nyquist).
    window : str, tuple or ndarray
        The window as given.
    nperseg, noverlap, n_segments : int
        Segment length, overlap and number of segments averaged.
    detrend : {'constant', 'linear', None}
        Per-segment detrending.
    fs : float
        Sampling frequency.
    variance : float or ndarray, shape (p, p)
        Variance of the record about its mean (``np.var``); for p channels
        the covariance matrix (``np.cov(x, bias=True)``).

    Examples
    --------
    >>> x = np.random.default_rng(0).standard_normal(4096)
    >>> est = gfs.welch_estimate(x, nperseg=256)
    >>> est.frequency[:2], est.n_segments, round(float(est.dof[0]), 2)
    (array([0.00390625, 0.0078125 ]), 31, 58.84)
    >>> lower, upper = est.band(0.95)     # white noise: the truth is S = 2
    >>> float(np.mean((lower < 2) & (2 < upper)))
    0.9765625
    """

    frequency: np.ndarray
    values: np.ndarray
    dof: np.ndarray
    window: object
    nperseg: int
    noverlap: int
    detrend: object
    fs: float
    n_segments: int
    variance: object

    def band(self, level=0.95):
        """Confidence interval of the true density at every bin.

        ``values nu / chi2_nu(1 - a/2)`` to ``values nu / chi2_nu(a/2)``
        with ``a = 1 - level`` and ``nu`` = ``dof``: the interval that
        holds the true density with probability `level` if the bin is
        ``S chi2_nu / nu``.  For p channels, of the auto-spectra (the
        diagonal), shape (N, p).

        Returns
        -------
        lower, upper : ndarray

        Examples
        --------
        >>> x = np.random.default_rng(1).standard_normal(20000)
        >>> lo, hi = gfs.welch_estimate(x, nperseg=256).band()
        >>> bool(np.mean((lo < 2.0) & (2.0 < hi)) > 0.9)   # white: S = 2
        True
        """
        level = float(level)
        if not 0.0 < level < 1.0:
            raise ValueError(f"level must lie in (0, 1), got {level=!r}")
        v = self.values
        nu = self.dof
        if v.ndim == 3:
            v = np.real(np.diagonal(v, axis1=1, axis2=2))
            nu = nu[:, None]
        a = 1.0 - level
        return (v * nu / chi2.ppf(1.0 - a / 2.0, nu),
                v * nu / chi2.ppf(a / 2.0, nu))

    def __repr__(self):
        shape = "x".join(map(str, self.values.shape[1:])) or "1"
        return (f"<WelchEstimate {shape} {self.window!r} window, "
                f"nperseg={self.nperseg}, noverlap={self.noverlap}, "
                f"{self.n_segments} segments, {self.frequency.size} bins, "
                f"nu={self.dof[0]:.4g}>")


def welch_estimate(x, fs=1.0, *, nperseg=None, window="hann", noverlap=None,
                   detrend="constant"):
    """Welch estimate of the one-sided density of a record, with its dof.

    ``scipy.signal.welch`` (``scaling='density'``, one-sided, mean of the
    segments) of a record of shape (T,); of a p-channel record, shape
    (p, T), the p x p density matrix from ``scipy.signal.csd`` of every
    pair.  The DC bin is dropped, and the Nyquist bin (even `nperseg`) is
    doubled: scipy gives it two-sided, half the one-sided density there.

    Parameters
    ----------
    x : array_like, shape (T,) or (p, T)
        The record, real and finite; channels in rows (shape (1, T) is the
        one record).
    fs : float
        Sampling frequency (samples per unit).
    nperseg : int, optional
        Segment length; default 256, or T if shorter (as scipy); with an
        array `window`, its length.
    window : str, tuple or array_like
        As ``scipy.signal.welch``; default 'hann'.
    noverlap : int, optional
        Default ``nperseg // 2``.
    detrend : {'constant', 'linear', None}
        Per-segment detrending (None or False: none).

    Returns
    -------
    WelchEstimate

    Raises
    ------
    ValueError
        For malformed input; the message names the argument.

    Examples
    --------
    A first-order record ``x[n] = 0.9 x[n-1] + e[n]``, whose density per
    cycle per sample is ``2 / |1 - 0.9 exp(-2 pi j f)|^2``:

    >>> rng = np.random.default_rng(0)
    >>> from scipy.signal import lfilter
    >>> x = lfilter([1.0], [1.0, -0.9], rng.standard_normal(50000))
    >>> est = gfs.welch_estimate(x, nperseg=256)
    >>> S = 2 / np.abs(1 - 0.9 * np.exp(-2j * np.pi * est.frequency))**2
    >>> bool(np.median(np.abs(10 * np.log10(est.values / S))) < 0.2)
    True
    """
    x = _record(x)
    fs = _fs(fs)
    T = x.shape[-1]
    if nperseg is None:
        nperseg = (len(window) if _is_array(window) else min(256, T))
    nperseg, noverlap = _segments(nperseg, noverlap)
    if nperseg > T:
        raise ValueError(f"nperseg must be at most the length of x ({T}), "
                         f"got {nperseg=!r}")
    if detrend is False:
        detrend = None
    if not (detrend is None or (isinstance(detrend, str) and detrend in _DETRENDS)):
        raise ValueError("detrend must be 'constant', 'linear' or None, got "
                         f"{detrend=!r}")
    w = _window(window, nperseg)
    opts = dict(fs=fs, window=w, nperseg=nperseg, noverlap=noverlap,
                detrend=detrend or False, scaling="density",
                return_onesided=True, average="mean")
    if x.ndim == 1:
        f, values = sig.welch(x, **opts)
        values, variance = values[1:], float(np.var(x))
    else:
        p = x.shape[0]
        f = np.fft.rfftfreq(nperseg, 1.0 / fs)
        values = np.empty((f.size, p, p), dtype=complex)
        for i in range(p):
            for j in range(i, p):
                # Phi_ij = E[X_i conj(X_j)] = csd(x_j, x_i)
                values[:, i, j] = sig.csd(x[j], x[i], **opts)[1]
                values[:, j, i] = np.conj(values[:, i, j])
            values[:, i, i] = values[:, i, i].real
        values, variance = values[1:], np.cov(x, bias=True)
    if nperseg % 2 == 0:
        # scipy leaves the Nyquist bin two-sided (its share of the variance
        # is half a bin): as a one-sided density it is twice that
        values[-1] *= 2.0
    K = (T - noverlap) // (nperseg - noverlap)
    dof = welch_bin_dof(f[1:], fs, welch_dof(w, nperseg, noverlap, K))
    return WelchEstimate(frequency=f[1:], values=values, dof=dof, window=window,
                    nperseg=nperseg, noverlap=noverlap, detrend=detrend, fs=fs,
                    n_segments=K, variance=variance)


def fit_signal(x, fs=1.0, *, nperseg=None, window="hann", noverlap=None,
               detrend="constant", **fit_kwargs):
    """Fit a shaping filter to a record: Welch's estimate, then its fit.

    The estimate is :func:`welch_estimate`; it is fitted by
    :func:`fit_spectrum` with ``cycles=True, onesided=True``, and, for one
    channel, as an estimate: ``dof=`` its degrees of freedom per bin and
    ``leakage=`` the window (if it is one of 'hann', 'hamming', 'boxcar',
    else None) with `detrend` ('linear' is not modelled: ``leakage=None``).
    A p-channel record gives a p x p fit of the density matrix.

    Parameters
    ----------
    x : array_like, shape (T,) or (p, T)
        The record (channels in rows).
    fs : float
        Sampling frequency; the filter is in rad per unit of ``1/fs``.
    nperseg, window, noverlap, detrend
        Options of the estimate, as :func:`welch_estimate`.
    **fit_kwargs
        Options of :func:`fit_spectrum` (`order`, `tol_db`, `leakage`...),
        except `cycles`, `onesided` and `dof`, which are set here.

    Returns
    -------
    SpectrumFit or MatrixSpectrumFit
        With two more attributes: ``estimate`` (the :class:`WelchEstimate`) and
        ``record_variance`` (its variance, to compare with
        ``fit.variance()``); a note in ``fit.notes`` describes the estimate.

    Raises
    ------
    ValueError
        For malformed input, or `cycles`, `onesided` or `dof` in
        `fit_kwargs`; the message names the argument.

    Examples
    --------
    A record of 2000 s at 10 Hz of ``G(s) = 1/(s + 1)`` driven by white
    noise, its one-sided density per Hz ``2/(1 + (2 pi f)^2)``, drawn by
    spectral synthesis (exact, no aliasing):

    >>> rng = np.random.default_rng(0)
    >>> M, fs = 2**18, 10.0
    >>> f = np.fft.fftfreq(M, 1 / fs)
    >>> S = 2 / (1 + (2 * np.pi * f)**2)
    >>> z = rng.standard_normal(M) + 1j * rng.standard_normal(M)
    >>> x = np.fft.fft(np.sqrt(S * fs / M / 2) * z).real[:20000]
    >>> fit = gfs.fit_signal(x, fs, nperseg=256)
    >>> fit.order, np.round(fit.G.poles().real, 1)
    (1, array([-1.]))
    >>> bool(abs(fit.variance() / fit.record_variance - 1) < 0.05)
    True
    """
    for name in _SET_BY_FIT_SIGNAL:
        if name in fit_kwargs:
            raise ValueError(f"{name} is set by fit_signal, got "
                             f"{name}={fit_kwargs[name]!r}")
    est = welch_estimate(x, fs, nperseg=nperseg, window=window,
                         noverlap=noverlap, detrend=detrend)
    if est.values.ndim == 1:
        modelled = (isinstance(window, str) and window in WINDOWS
                    and est.detrend != "linear")
        kwargs = dict(leakage=window if modelled else None,
                      detrend=est.detrend if modelled else None)
        kwargs.update(fit_kwargs)
        fit = fit_spectrum(est.frequency, est.values, cycles=True,
                           onesided=True, dof=est.dof, **kwargs)
    else:
        fit = fit_spectrum(est.frequency, est.values, cycles=True,
                           onesided=True, **fit_kwargs)
    fit.estimate = est
    fit.record_variance = est.variance
    fit.notes.append(_note(est))
    return fit


def _note(est):
    """What the estimate is, in words, for ``fit.notes``."""
    how = ("scipy.signal.welch" if est.values.ndim == 1 else
           f"scipy.signal.csd of every pair of {est.values.shape[1]} channels")
    window = "a given" if _is_array(est.window) else repr(est.window)
    nyquist = (", Nyquist bin ν/2"
               if np.isclose(est.frequency[-1], est.fs / 2) else "")
    var = np.asarray(est.variance)
    var = (f"{float(var):.4g}" if var.ndim == 0 else
           "diag " + np.array2string(np.diag(var), precision=4))
    return (f"estimate: {how}, {window} window, nperseg={est.nperseg}, "
            f"noverlap={est.noverlap}, detrend={est.detrend!r}, "
            f"{est.n_segments} segments, ν = {est.dof[0]:.1f} per bin "
            f"(DC dropped{nyquist}); record variance {var}")


def _is_array(window):
    return not isinstance(window, (str, tuple))


def _record(x):
    """`x` as a float array of shape (T,) or (p, T)."""
    if np.iscomplexobj(x):
        raise ValueError("x must be real, got a complex array")
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("x must be an array of numbers, got one of dtype "
                         f"{np.asarray(x).dtype}") from None
    if x.ndim == 2 and x.shape[0] == 1:
        x = x[0]
    if x.ndim not in (1, 2) or (x.ndim == 2 and x.shape[0] > x.shape[1]):
        raise ValueError("x must have shape (T,) or (p, T) (channels in rows, "
                         f"p <= T), got shape {x.shape}")
    if x.shape[-1] < 2:
        raise ValueError(f"x must hold at least 2 samples, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x must be finite, got "
                         f"{np.count_nonzero(~np.isfinite(x))} NaN or inf")
    return x


def _fs(fs):
    try:
        value = float(fs)
    except (TypeError, ValueError):
        value = np.nan
    if isinstance(fs, bool) or not (np.isfinite(value) and value > 0):
        raise ValueError(f"fs must be a positive number, got {fs=!r}")
    return value


def _segments(nperseg, noverlap):
    """(nperseg, noverlap) checked: ``2 <= nperseg``, ``0 <= noverlap <
    nperseg``, default ``nperseg // 2``."""
    nperseg = _integer("nperseg", nperseg, 1)
    if nperseg < 2:
        raise ValueError(f"nperseg must be at least 2, got {nperseg=!r}")
    if noverlap is None:
        return nperseg, nperseg // 2
    try:
        noverlap = operator.index(noverlap)
    except TypeError:
        raise ValueError(
            f"noverlap must be an integer, got {noverlap=!r}") from None
    if not 0 <= noverlap < nperseg:
        raise ValueError(f"noverlap must satisfy 0 <= noverlap < {nperseg=}, "
                         f"got {noverlap=!r}")
    return nperseg, noverlap


def _window(window, nperseg):
    """The window's samples, length `nperseg` (periodic, as ``welch``)."""
    if not _is_array(window):
        try:
            return sig.get_window(window, nperseg)
        except (TypeError, ValueError) as err:
            raise ValueError(f"window: {err} (got {window=!r})") from None
    w = np.asarray(window)
    if (np.iscomplexobj(w) or w.shape != (nperseg,)
            or not np.all(np.isfinite(w.astype(float)))):
        raise ValueError(f"window must be a window name or a real, finite "
                         f"array of length {nperseg=}, got shape {w.shape}")
    return w.astype(float)
