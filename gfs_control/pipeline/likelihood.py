"""The statistics of a spectrum estimate: Whittle's likelihood and its uses.

A Welch (or periodogram) estimate ``P_k`` of a spectrum ``S`` is, bin by
bin, ``S_k chi2_nu / nu`` to a good approximation, with ``nu`` the
equivalent degrees of freedom of the averaging (Welch 1967; Percival &
Walden 1993, sec. 6.17 and 7.4).  Its negative log likelihood, up to what
does not depend on the model ``E_k`` (the estimate's expectation: the
filter's spectrum, seen through the window at the lowest bins), gives the
Whittle deviance

``D = sum_k nu_k (u_k - ln u_k - 1)``,  ``u_k = P_k / E_k``,

which is 0 for a model through every sample, and about ``N`` for the true
spectrum.  Neighbouring bins of a tapered estimate are correlated, so that
``D`` carries ``gamma`` times less information than ``N`` independent bins
would: ``gamma = 1 + 2 sum_k |rho_k|^2`` (:func:`bin_correlation`), 1.944
for the Hann window.

This module gives the deviance as least-squares residuals for the
refinement (:class:`Whittle`), the evidence of an order (:func:`bic`), a
goodness-of-fit test (:func:`goodness_of_fit`), spectral lines that no
continuous spectrum explains (:func:`spectral_lines`), ``nu`` read off the
scatter of an estimate (:func:`dof_from_noise`) and the noise band of a
fitted spectrum (:func:`log_spectrum_sd`).

Examples
--------
>>> from gfs_control.pipeline.likelihood import Whittle
>>> r, drdv = Whittle(np.log([2.0, 1.0]), 10.0)(np.zeros(2))
>>> bool(r[1] == 0), bool(r[0] > 0), round(float(r @ r), 6)   # 10 (2 - ln 2 - 1)
(True, True, 3.068528)
"""

import numpy as np
from scipy.special import digamma, polygamma
from scipy.stats import chi2

__all__ = ["Whittle", "whittle_deviance", "whittle_level", "bin_correlation",
           "bic",
           "goodness_of_fit", "spectral_lines", "dof_from_noise",
           "log_spectrum_sd"]


def _dof(dof, n):
    nu = np.broadcast_to(np.asarray(dof, dtype=float), (n,))
    return np.array(nu)


class Whittle:
    """Whittle deviance residuals of a log model against log estimates.

    ``r_k = sign(u_k - 1) sqrt(nu_k (u_k - ln u_k - 1))`` with
    ``u_k = exp(log_samples_k - v_k)``: ``sum r_k^2`` is the deviance, so
    that least squares on `r` is maximum likelihood.

    Parameters
    ----------
    log_samples : array_like
        ``ln P_k``.
    dof : float or array_like
        ``nu_k``; a bin with ``nu_k = 0`` carries no weight.

    Attributes
    ----------
    log_samples, dof : ndarray
    """

    def __init__(self, log_samples, dof):
        self.log_samples = np.asarray(log_samples, dtype=float)
        self.dof = _dof(dof, self.log_samples.size)

    def __call__(self, v):
        """Residuals at the log model `v` and their derivative in `v`."""
        with np.errstate(over="ignore"):
            u = np.exp(np.minimum(self.log_samples - v, 700.0))
        g = np.maximum(u - (self.log_samples - v) - 1.0, 0.0)
        nu = self.dof
        root = np.sqrt(nu * g)
        r = np.copysign(root, u - 1.0)
        # d r / d v = nu (1 - u) sign(u - 1) / (2 root) = -nu |u - 1| / (2 root)
        # -> -sqrt(nu / 2) u at u = 1 (g ~ (u - 1)^2 / 2)
        small = (np.abs(u - 1.0) < 1e-6) | (root == 0.0)
        drdv = np.where(small, -np.sqrt(nu / 2.0) * u,
                        -nu * np.abs(u - 1.0) / (2.0 * np.where(small, 1.0,
                                                                 root)))
        return r, drdv


def whittle_deviance(log_samples, v, dof):
    """``sum nu_k (u_k - ln u_k - 1)``, ``u_k = exp(log_samples_k - v_k)``.

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import whittle_deviance
    >>> whittle_deviance(np.zeros(3), np.zeros(3), 8.0)
    0.0
    """
    d = np.asarray(log_samples, dtype=float) - np.asarray(v, dtype=float)
    with np.errstate(over="ignore"):
        g = np.exp(np.minimum(d, 700.0)) - d - 1.0
    return float(np.sum(_dof(dof, d.size) * np.maximum(g, 0.0)))


def _power_correlations(window, nperseg):
    """``|rho_k|^2``, k = 1, 2, ...: the correlation of the powers of an
    estimate's bins k apart, for white noise and this taper."""
    import scipy.signal as sig

    if window is None:
        return np.zeros(1)
    w = (np.asarray(window, dtype=float) if not isinstance(window, (str, tuple))
         else sig.get_window(window, nperseg))
    w2 = w * w
    rho = np.fft.fft(w2) / w2.sum()
    return np.abs(rho[1:rho.size // 2]) ** 2


def whittle_level(log_ratio, dof):
    """``ln c`` of the level ``c`` that maximizes the likelihood of the
    model ``c E_k``, from ``log_ratio = ln(P_k / E_k)``:
    ``c = sum nu_k u_k / sum nu_k`` with ``u_k = P_k / E_k`` (a gain shifts
    every log value alike).

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import whittle_level
    >>> round(whittle_level(np.log([2.0, 4.0]), 1.0), 6)
    1.098612
    """
    d = np.asarray(log_ratio, dtype=float)
    nu = _dof(dof, d.size)
    return float(np.log(np.sum(nu * np.exp(d)) / np.sum(nu)))


def bin_correlation(window="hann", nperseg=1024):
    """``gamma = 1 + 2 sum_k |rho_k|^2``: how many bins of an estimate with
    this window carry the information of one independent bin.

    ``rho_k`` is the correlation of the DFT at bins ``k`` apart for white
    noise, ``sum_n w_n^2 exp(-2 pi i k n / L) / sum_n w_n^2``; ``|rho_k|^2``
    is the correlation of the powers.

    Parameters
    ----------
    window : str, tuple or array_like
        As ``scipy.signal.get_window`` takes it, or the taper itself; None
        is the boxcar (periodogram bins are independent, gamma = 1).
    nperseg : int

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import bin_correlation
    >>> round(bin_correlation("hann"), 4), round(bin_correlation("boxcar"), 4)
    (1.9444, 1.0)
    """
    return float(1.0 + 2.0 * np.sum(_power_correlations(window, nperseg)))


def bic(deviance, n_params, n_bins, gamma=1.0):
    """Bayesian information criterion of a fit to an estimate.

    ``deviance / gamma + n_params ln(n_bins / gamma)``: the deviance and the
    number of bins as that many independent ones (:func:`bin_correlation`).
    The order with the smallest value is the one the evidence supports.

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import bic
    >>> bool(bic(100.0, 3, 500, 2.0) < bic(100.0, 4, 500, 2.0))
    True
    """
    return float(deviance / gamma + n_params * np.log(n_bins / gamma))


def _log_chi2_moments(dof):
    """Mean and standard deviation of ``ln(chi2_nu / nu)``."""
    h = np.asarray(dof, dtype=float) / 2.0
    return digamma(h) - np.log(h), np.sqrt(polygamma(1, h))


def goodness_of_fit(log_samples, v, dof, gamma=1.0, bands=16):
    """p-value of a banded chi-square test of an estimate against a model.

    The log residuals ``ln P_k - v_k``, less the mean of ``ln chi2_nu/nu``
    and over its standard deviation, are summed over `bands` contiguous
    bands (fewer for short estimates, at least 4 bins a band); each band sum
    over ``sqrt(n_b gamma)`` is standard normal if the model is the
    spectrum, and the sum of their squares is ``chi2`` with as many degrees
    of freedom as bands.  A small p-value says the model does not explain
    the estimate (for instance a spectral line, or too low an order).

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import goodness_of_fit
    >>> rng = np.random.default_rng(1)
    >>> P = rng.chisquare(20, 400) / 20
    >>> bool(goodness_of_fit(np.log(P), np.zeros(400), 20) > 0.01)
    True
    >>> bool(goodness_of_fit(np.log(P), np.linspace(-1, 1, 400), 20) < 1e-6)
    True
    """
    ls = np.asarray(log_samples, dtype=float)
    nu = _dof(dof, ls.size)
    use = nu > 0
    mean, sd = _log_chi2_moments(nu[use])
    e = (ls[use] - np.asarray(v, dtype=float)[use] - mean) / sd
    n_bands = int(min(bands, max(1, e.size // 4)))
    parts = np.array_split(e, n_bands)
    T = float(sum(p.sum() ** 2 / (p.size * gamma) for p in parts))
    return float(chi2.sf(T, n_bands))


#: A bin is a line candidate if its estimate stands this improbably far
#: above its neighbours (the chi2 upper tail, divided by the number of bins:
#: a family-wise 1e-3) and at least LINE_DB above them.
LINE_ALPHA = 1e-3
LINE_DB = 10.0


def spectral_lines(log_samples, dof, omega=None, *, lobe=2, reach=12):
    """Bins of spectral lines: narrow peaks far above their neighbours.

    The level around bin k is read from the bins ``lobe + 1`` to `reach`
    away on either side (the window's main lobe left out): the line
    between the median ``ln P`` of each side, in ``ln omega`` (default: the
    bin number), corrected by the median of ``ln(chi2_nu / nu)``.  Bin k is a
    line bin if ``P_k`` over that level lies beyond the ``chi2_nu / nu``
    quantile of ``1 - LINE_ALPHA / N`` and at least ``LINE_DB`` dB up.
    Neighbouring line bins form one line, widened by the main lobe
    (`lobe` bins either side).  A bin needs three neighbours on each side
    (none at the ends of the band).  Whether a line is a periodic component or a
    resonance narrower than a bin, the estimate cannot tell; the fit
    decides by the evidence (:class:`LikelihoodSearch`).

    Returns
    -------
    list of ndarray
        For each line, the indices of its bins, strongest line first.

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import spectral_lines
    >>> P = np.random.default_rng(2).chisquare(30, 300) / 30
    >>> P[100] *= 200.0
    >>> [(int(b[0]), int(b[-1])) for b in spectral_lines(np.log(P), 30)]
    [(98, 102)]
    """
    ls = np.asarray(log_samples, dtype=float)
    nu = _dof(dof, ls.size)
    n = ls.size
    lx = np.log(np.arange(1, n + 1) if omega is None
                else np.asarray(omega, dtype=float))
    level = np.full(n, np.nan)
    for k in range(n):
        left = np.arange(k - reach, k - lobe)
        right = np.arange(k + lobe + 1, k + reach + 1)
        left = left[(left >= 0) & (nu[np.maximum(left, 0)] > 0)]
        right = right[(right < n) & (nu[np.minimum(right, n - 1)] > 0)]
        # neighbours on both sides: not at the ends of the band, where the
        # window's leakage and the detrending bias the first bins
        if left.size >= 3 and right.size >= 3:
            # the median level of each side, on the line between them in
            # log frequency (a steep spectrum is no line)
            ml, mr = np.median(ls[left]), np.median(ls[right])
            xl, xr = np.median(lx[left]), np.median(lx[right])
            near = np.r_[left, right]
            level[k] = ml + (mr - ml) * (lx[k] - xl) / (xr - xl) - np.log(
                chi2.median(nu[near].mean()) / nu[near].mean())
    excess = ls - level
    with np.errstate(invalid="ignore"):
        q = np.log(chi2.isf(LINE_ALPHA / n, np.maximum(nu, 1e-3))
                   / np.maximum(nu, 1e-3))
        hit = ((nu > 0) & (excess > q)
               & (excess > LINE_DB * np.log(10.0) / 10.0))
    k = np.flatnonzero(hit)
    if not k.size:
        return []
    runs = np.split(k, np.flatnonzero(np.diff(k) > 2 * lobe + 1) + 1)
    out = [np.arange(max(r[0] - lobe, 0), min(r[-1] + lobe + 1, n))
           for r in runs]
    out.sort(key=lambda b: -float(np.nanmax(excess[b])))
    return out


def dof_from_noise(noise_db, window="hann"):
    """``nu`` of an estimate from its scatter (:func:`noise_level`, dB).

    ``noise_level`` measures the standard deviation of ``10 log10 P`` from
    second differences.  For ``P = S chi2_nu / nu`` with the powers of bins
    one and two apart correlated by ``c1``, ``c2`` (the window's,
    :func:`bin_correlation`), the second difference has the variance
    ``(6 - 8 c1 + 2 c2) sd^2`` with ``sd = 10 / ln 10 sqrt(psi'(nu / 2))``;
    solved for ``nu``.  On simulated Hann-window Welch estimates of white
    noise with 2 to 128 segments the ratio of the measured scatter to the
    formula's was 0.94-1.02.  Between 0.5 and 1e4 (a scatter of 0.06 dB).

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import dof_from_noise
    >>> round(dof_from_noise(10 / np.log(10) * np.sqrt(2 / 32), None), -1)
    30.0
    """
    from scipy.optimize import brentq

    c = np.r_[_power_correlations(window, 1024), 0.0, 0.0]
    shrink = np.sqrt(max(6.0 - 8.0 * c[0] + 2.0 * c[1], 0.6) / 6.0)
    sd = float(noise_db) / (10.0 / np.log(10.0)) / shrink

    def f(lnu):
        return np.sqrt(polygamma(1, np.exp(lnu) / 2.0)) - sd

    lo, hi = np.log(0.5), np.log(1e4)
    if f(hi) >= 0:
        return 1e4
    if f(lo) <= 0:
        return 0.5
    return float(np.exp(brentq(f, lo, hi, xtol=1e-6)))


def log_spectrum_sd(jacobian_data, dof, jacobian_eval, gamma=1.0):
    """Standard deviation of ``ln |G(j omega)|^2`` from the Fisher
    information of the Whittle likelihood.

    The information of the parameters is ``sum_k (nu_k / 2) j_k j_k^T``
    (``j_k`` the gradient of the model's log expectation at bin k), divided
    by `gamma` for correlated bins; the variance at a frequency is
    ``j^T I^+ j`` with the gradient there.

    Parameters
    ----------
    jacobian_data : ndarray, shape (N, p)
        ``d ln E_k / d x`` at the bins.
    dof : float or array_like
    jacobian_eval : ndarray, shape (M, p)
        ``d ln |G|^2 / d x`` where the band is wanted.

    Examples
    --------
    >>> from gfs_control.pipeline.likelihood import log_spectrum_sd
    >>> J = np.ones((100, 1))          # a level fitted to 100 bins, nu = 2
    >>> round(float(log_spectrum_sd(J, 2.0, np.ones((1, 1)))[0]), 3)
    0.1
    """
    J = np.asarray(jacobian_data, dtype=float)
    nu = _dof(dof, J.shape[0])
    info = (J * (nu / 2.0)[:, None]).T @ J / gamma
    cov = np.linalg.pinv(info, hermitian=True)
    Je = np.asarray(jacobian_eval, dtype=float)
    return np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", Je, cov, Je), 0.0))
