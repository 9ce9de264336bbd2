"""Spectral leakage of FFT-based spectrum estimates (Welch, periodogram).

A Welch estimate with window ``w`` of length ``L`` does not sample ``S``: its
expectation at the bin frequency ``f_k = k df`` (``df = fs / L``) is ``S``
seen through the window's spectral kernel,

::

    E[P(f_k)] = integral K(u) S(|f_k + u df|) du,
    K(u) = |W(u)|^2 / integral |W|^2,

with ``u`` in bins.  For a cosine window ``w[n] = a0 - a1 cos(2 pi n / L)``
(Hann: ``a0 = a1 = 1/2``; Hamming: 0.54, 0.46; boxcar: 1, 0) and large ``L``,
``W(u) = a0 sinc(u) + (a1 / 2) (sinc(u - 1) + sinc(u + 1))``.  Where ``S``
falls steeply towards the top of its first bins (a road spectrum near DC)
the lowest bins are biased upwards by several dB: the benchmark's Welch road
case has +2.3, +1.2 and +0.7 dB at its first three bins, on average over 100
profiles, which this kernel reproduces to 0.1 dB.  Fitting the expected
estimate instead of ``S`` removes that bias; this is the idea of the
debiased Whittle likelihood (A. M. Sykulski, S. C. Olhede, A. P. Guillaumin,
J. M. Lilly and J. J. Early, "The debiased Whittle likelihood", Biometrika
106(2):251-266, 2019).
"""

import numpy as np

__all__ = ["WINDOWS", "LeakageOperator", "dft_bin_width", "window_kernel"]

#: Cosine windows ``a0 - a1 cos(2 pi n / L)`` by name, as ``(a0, a1)``.
#: 'hann' is the default window of ``scipy.signal.welch``.
WINDOWS = {"hann": (0.5, 0.5), "hamming": (0.54, 0.46), "boxcar": (1.0, 0.0)}


def _window(window):
    if isinstance(window, str) and window in WINDOWS:
        return WINDOWS[window]
    raise ValueError(f"window must be one of {sorted(WINDOWS)}, got "
                     f"{window=!r}")


def window_kernel(u, window="hann"):
    """Spectral kernel ``K(u)`` of a window, `u` in bins, unit area.

    Parameters
    ----------
    u : array_like
        Offset from the bin centre, in bins.
    window : {'hann', 'hamming', 'boxcar'}

    Returns
    -------
    ndarray
        ``|W(u)|^2 / integral |W|^2`` (the large-``L`` limit).

    Examples
    --------
    >>> u = np.linspace(-400, 400, 800001)
    >>> round(float(np.trapezoid(gfs.algorithm.window_kernel(u), u)), 6)
    1.0
    >>> float(gfs.algorithm.window_kernel(2.0))  # Hann: zero at whole bins beyond 1
    0.0
    """
    a0, a1 = _window(window)
    W = _amplitude(u, a0, a1)
    return W * W / (a0 * a0 + 0.5 * a1 * a1)


def _amplitude(u, a0, a1):
    """``W(u) / L`` of the cosine window (a0, a1), up to its phase."""
    u = np.asarray(u, dtype=float)
    return a0 * np.sinc(u) + 0.5 * a1 * (np.sinc(u - 1.0) + np.sinc(u + 1.0))


def dft_bin_width(omega, rtol=1e-6):
    """The bin width if `omega` lies on a DFT grid ``k d``, else None.

    The positive frequencies must be whole multiples of their smallest
    spacing (to `rtol`); bins may be missing, and ``omega = 0`` is allowed.

    Examples
    --------
    >>> gfs.algorithm.dft_bin_width(0.5 * np.arange(3, 40))
    0.5
    >>> gfs.algorithm.dft_bin_width(np.logspace(-1, 1, 20)) is None
    True
    """
    w = np.asarray(omega, dtype=float)
    if w.ndim != 1 or np.any(w < 0):
        return None
    w = w[w > 0]
    if np.any(np.diff(w) < 0):
        w = np.sort(w)
    if w.size < 3:
        return None
    d = np.min(np.diff(w))
    if not d > 0:
        return None
    k = w[:8] / d  # cheap rejection first (a logarithmic grid fails here)
    if np.any(np.abs(k - np.round(k)) > rtol * k):
        return None
    k = w / d
    if np.any(np.abs(k - np.round(k)) > rtol * k):
        return None
    # refine the width from the last sample (least rounding), recheck
    d = w[-1] / np.round(k[-1])
    k = w / d
    return float(d) if np.all(np.abs(k - np.round(k)) <= rtol * k) else None


class LeakageOperator:
    """Expected FFT estimate of a spectrum at its lowest bins, by quadrature.

    ``E[P(omega_i)] = sum_j K_ij S(nu_j)`` for the samples ``omega_i`` at or
    below `k_max` bins that lie on the grid ``k d``.  The nodes ``nu_j`` run from 0 to ``k_max + 16``
    bins, geometric from 1e-3 to 1 bin (a model pole far below the first
    bin is resolved) and every 1/8 bin above; the kernel's mirror image
    about 0 is included (a one-sided estimate sees ``S(|f|)``), and each row
    is divided by the kernel's mass on the nodes (its mass beyond them is
    given to them).  Above `k_max` bins ``E[P] = S`` is used: for a power law
    ``n^-p`` the bias there is about ``p (p + 1) / (4 k^2)``, below 0.02 dB
    for ``p <= 3.2`` and ``k > 32``.

    Parameters
    ----------
    omega : array_like
        Sample frequencies, increasing.
    bin_width : float
        ``d``, the estimate's bin width in the units of `omega`.
    window : {'hann', 'hamming', 'boxcar'}
    k_max : int
    detrend : {'constant', None}
        The estimate's per-segment detrending: 'constant' (the default of
        ``scipy.signal.welch``) removes each segment's mean, which changes
        bin 1 only (the window's DFT vanishes at the other bins): its kernel
        is ``(A(u) - (a1/2) sinc(nu))^2`` with ``A`` the window's amplitude
        and ``nu`` the frequency in bins.

    Attributes
    ----------
    index : ndarray of int
        Samples corrected (those on the grid at or below `k_max` bins).
    nodes : ndarray
        Quadrature frequencies.
    K : ndarray
        ``(index.size, nodes.size)`` weights, rows summing to 1 (bin 1 less,
        with detrending).

    Examples
    --------
    >>> d = 0.01
    >>> op = gfs.algorithm.LeakageOperator(d * np.arange(3, 200), d)
    >>> flat = op.apply(np.ones(op.nodes.size), np.ones(197))
    >>> bool(np.allclose(flat, 1.0))  # a flat spectrum is unbiased
    True
    >>> S = lambda f: 1.0 / (f * f + (0.5 * d) ** 2) ** 2  # steep below bin 1
    >>> E = op.apply(S(op.nodes), S(d * np.arange(3, 200)))
    >>> [round(float(10 * np.log10(E[i] / S(d * (3 + i)))), 2) for i in range(3)]
    [2.01, 1.09, 0.68]
    """

    def __init__(self, omega, bin_width, window="hann", k_max=32,
                 detrend="constant"):
        w = np.asarray(omega, dtype=float)
        d = float(bin_width)
        if not d > 0:
            raise ValueError(f"bin_width must be positive, got {bin_width=!r}")
        a0, a1 = _window(window)
        if detrend not in ("constant", None, False):
            raise ValueError("detrend must be 'constant' or None, got "
                             f"{detrend=!r}")
        self.window = window
        self.detrend = detrend or None
        self.bin_width = d
        # only samples on the grid k d are estimates of a bin (an
        # extrapolation below bin 1 is a value of the spectrum)
        on_grid = np.abs(w / d - np.round(w / d)) < 1e-6
        self.index = np.flatnonzero((w <= k_max * d) & on_grid)
        u = np.unique(np.r_[0.0, np.geomspace(1e-3, 1.0, 40),
                            np.arange(1.0, k_max + 16.0 + 1e-9, 0.125)])
        self.nodes = u * d
        # trapezoid weights on the non-uniform nodes
        wq = 0.5 * np.r_[u[1] - u[0], u[2:] - u[:-2], u[-1] - u[-2]]
        if self.index.size:
            k = w[self.index, None] / d
            K = (window_kernel(u[None, :] - k, window)
                 + window_kernel(u[None, :] + k, window)) * wq
            mass = K.sum(axis=1, keepdims=True)
            one = np.flatnonzero(np.abs(k[:, 0] - 1.0) < 0.5)
            if self.detrend and one.size:
                # the segment mean removed: bin 1 sees W(u) - W(1) D(nu)/L,
                # whose amplitude is A(u) - (a1/2) sinc(nu) (zero beyond bin 1)
                norm = a0 * a0 + 0.5 * a1 * a1
                kd = k[one]
                K[one] = ((_amplitude(u - kd, a0, a1) - 0.5 * a1 * np.sinc(u)) ** 2
                          + (_amplitude(-u - kd, a0, a1)
                             - 0.5 * a1 * np.sinc(-u)) ** 2) / norm * wq
            self.K = K / mass  # the kernel's mass beyond the nodes
        else:
            self.K = np.zeros((0, u.size))

    def apply(self, S_nodes, S_samples):
        """``E[P]`` at the samples, from ``S`` at the nodes and samples."""
        out = np.array(S_samples, dtype=float, copy=True)
        out[self.index] = self.K @ S_nodes
        return out
