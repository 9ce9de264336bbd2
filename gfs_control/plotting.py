"""Plots of a fit: spectrum and error, Bode plot of the filter, Hankel values.

Every helper takes ``ax=`` to draw into existing axes (so several fits can
share a figure) and returns the axes it drew on.  Frequencies are angular
(rad per unit); ``cycles=True`` puts ``n = omega / (2 pi)`` on the x axis, as
road engineers read a spectrum.  Only the axis is rescaled: the plotted
spectrum values are the ones fitted, ``|G(j 2 pi n)|^2`` as in the paper's
figures.
"""

import numpy as np
import control as ct

from .response import _siso


__all__ = ["plot_fit", "bode_filter", "plot_hsv"]


def _xscale(cycles):
    return (1.0 / (2 * np.pi), "n [cycles/unit]") if cycles else (
        1.0, r"$\omega$ [rad/unit]")


def _new_axes(nrows, **kwargs):
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(nrows, 1, squeeze=False, **kwargs)
    return axs[:, 0]


def _axes_pair(ax):
    if ax is None:
        return _new_axes(2, sharex=True, height_ratios=[3, 1],
                         figsize=(6.4, 5.6))
    axs = np.asarray(ax, dtype=object).ravel()
    if axs.size != 2:
        raise ValueError(
            f"ax must be a pair of Axes (spectrum, error), got {axs.size} "
            "axes")
    return axs


def _default_omega(omega):
    w = np.asarray(omega, dtype=float)
    w = w[w > 0]
    return np.logspace(np.log10(w.min()), np.log10(w.max()), 400)


def _error_band(x, err, n_bins=200):
    """Min, median and max of the error in log-spaced bins of x."""
    ok = np.isfinite(err) & (x > 0)
    x, err = x[ok], err[ok]
    edges = np.geomspace(x.min(), x.max() * (1 + 1e-12), n_bins + 1)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, n_bins - 1)
    out = []
    for k in np.unique(idx):
        e = err[idx == k]
        out.append((np.exp(np.mean(np.log(x[idx == k]))), e.min(),
                    np.median(e), e.max()))
    return np.array(out).T


def plot_fit(fit, *, ax=None, omega=None, cycles=None, label=None,
             show_data=True, units=None, quantity=None, max_points=500):
    """Data and fitted spectrum on log-log axes, the error in dB beneath.

    Parameters
    ----------
    fit : SpectrumFit
        Result of :func:`fit_spectrum`.
    ax : pair of matplotlib Axes, optional
        Axes for the spectrum and for the error (for example from
        ``plt.subplots(2, 1, sharex=True)``).  Default: a new figure.
    omega : array_like, optional
        Angular frequencies at which to draw the fitted spectrum.  Default:
        400 log-spaced points over the positive sample frequencies.
    cycles : bool, optional
        Plot against ``n = omega / (2 pi)`` instead of `omega`.  Default:
        as the fit was made (``fit_spectrum(..., cycles=...)``).
    label : str, optional
        Legend label of the fitted curve.  Default ``"order <n>"``.
    show_data : bool
        Draw the samples (positive values only, on log axes).
    units : str, optional
        Unit of the independent variable, for the axis label: ``"s"`` gives
        "rad/s" (or "Hz" with `cycles`), ``"m"`` "rad/m" (or "cycles/m").
        Default ``"unit"``.
    quantity : str, optional
        What S is, for the y label, for example ``"m$^2$/(cycle/m)"``.
    max_points : int
        With more samples than this the error panel shows the band of the
        error (its range and median in 200 log-spaced bins) instead of
        every sample, which would fill the panel.

    Returns
    -------
    axes : ndarray of 2 Axes
        ``[spectrum axes, error axes]``.  A fit with a floor
        (``fit.floor``) draws it as a dashed line, shows the error above it
        only, and its spectrum axis runs from two decades below the floor to one
        above the largest sample.

    See Also
    --------
    SpectrumFit.plot, SpectrumFit.error_db

    Examples
    --------
    >>> w = np.logspace(-1, 1, 30)
    >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
    >>> axs = gfs.plot_fit(fit, label="first order", units="s")
    >>> axs.shape, axs[1].get_ylabel(), "[rad/s]" in axs[1].get_xlabel()
    ((2,), 'error [dB]', True)
    """
    ax_s, ax_e = _axes_pair(ax)
    if cycles is None:
        cycles = bool(getattr(fit, "cycles", False))
    u = "unit" if units is None else str(units)
    if cycles:
        scale = 1.0 / (2 * np.pi)
        xlabel = "frequency [Hz]" if u == "s" else f"n [cycles/{u}]"
    else:
        scale, xlabel = 1.0, rf"$\omega$ [rad/{u}]"
    w = _default_omega(fit.omega) if omega is None else np.asarray(
        omega, dtype=float)
    if label is None:
        label = f"order {fit.order}"

    if show_data:
        pos = fit.S > 0  # noisy samples may be <= 0: not on a log axis
        ax_s.loglog(fit.omega[pos] * scale, fit.S[pos], "o", ms=3,
                    color="0.4", label="data")
    (line,) = ax_s.loglog(w * scale, fit.spectrum(w), label=label)
    err = fit.error_db()
    floor = getattr(fit, "floor", None)
    if floor is not None:       # fitted and measured above it only
        err = np.where(fit.S > floor, err, np.nan)
        ax_s.axhline(floor, color="0.6", ls="--", lw=0.8, label="floor")
        ax_s.set_ylim(floor / 100.0, 10.0 * np.max(fit.S))
    x = fit.omega * scale
    if np.count_nonzero(np.isfinite(err)) > max_points:
        xb, lo, med, hi = _error_band(x, err)
        ax_e.fill_between(xb, lo, hi, color=line.get_color(), alpha=0.3,
                          lw=0, label=f"{label}: range")
        ax_e.semilogx(xb, med, "-", color=line.get_color(),
                      label=f"{label}: median")
    else:
        ax_e.semilogx(x, err, ".-", color=line.get_color(), label=label)
    ax_e.axhline(0.0, color="0.6", lw=0.8)
    ax_s.set_ylabel("spectrum" + ("" if quantity is None else
                                  f" [{quantity}]"))
    ax_e.set_ylabel("error [dB]")
    ax_e.set_xlabel(xlabel)
    ax_s.legend()
    for a in (ax_s, ax_e):
        a.grid(True, which="both", alpha=0.3)
    return np.array([ax_s, ax_e], dtype=object)


def bode_filter(G, omega=None, *, ax=None, data=None, cycles=False,
                label=None, **kwargs):
    """Bode plot of a shaping filter through :func:`control.bode_plot`.

    Parameters
    ----------
    G : control.TransferFunction or control.StateSpace
        SISO filter.
    omega : array_like, optional
        Angular frequencies.  Default: the sample frequencies of `data` if
        given, else python-control's choice.
    ax : pair of Axes, optional
        Magnitude and phase axes (as ``ct.bode_plot`` takes them).
    data : tuple (omega, S), optional
        Spectrum samples; ``sqrt(S)``, the magnitude they ask of `G`, is
        drawn as markers on the magnitude axes.
    cycles : bool
        Frequency axis in cycles per unit (python-control's ``Hz=True``).
    label : str, optional
        Legend label of `G`.
    **kwargs
        Passed to :func:`control.bode_plot` (``dB=``, ``deg=``, ...).

    Returns
    -------
    axes : ndarray of 2 Axes
        ``[magnitude axes, phase axes]``.

    Raises
    ------
    ValueError
        If `G` is not a SISO system with finite coefficients, `omega` holds
        a frequency that is not finite and positive, or `data` is not a pair
        of 1-D arrays of the same length with a positive frequency.

    Examples
    --------
    >>> G = ct.tf([1, 2], [1, 1])
    >>> w = np.logspace(-2, 2, 20)
    >>> axs = gfs.bode_filter(G, data=(w, gfs.filter_spectrum(G, w)))
    >>> len(axs), len(axs[0].get_lines()) >= 2
    (2, True)
    """
    _siso(G, "G")
    if omega is not None:
        w = np.asarray(omega, dtype=float)
        if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w) & (w > 0)):
            raise ValueError(
                "omega must be a non-empty 1-D array of finite positive "
                f"frequencies, got {omega!r}")
    if data is not None:
        try:
            wd, Sd = (np.asarray(x, dtype=float) for x in data)
        except (TypeError, ValueError):
            raise ValueError("data must be a pair (omega, S) of arrays of "
                             "numbers") from None
        if wd.shape != Sd.shape or wd.ndim != 1:
            raise ValueError(
                "data must be a pair (omega, S) of 1-D arrays of the same "
                f"length, got shapes {wd.shape} and {Sd.shape}")
        if omega is None:
            if not np.any(np.isfinite(wd) & (wd > 0)):
                raise ValueError(
                    "data must hold a finite positive frequency to choose "
                    "omega from, got none")
            omega = _default_omega(wd[np.isfinite(wd)])
    if ax is not None:
        ax = np.asarray(ax, dtype=object).reshape(2, 1)
    cplt = ct.bode_plot(G, omega, ax=ax, Hz=cycles, label=label, **kwargs)
    axs = np.asarray(cplt.axes, dtype=object)[:, 0]
    if data is not None:
        pos = (Sd > 0) & (wd > 0)
        scale = _xscale(cycles)[0]
        mag = np.sqrt(Sd[pos])
        if kwargs.get("dB", False):
            mag = 20 * np.log10(mag)
        axs[0].plot(wd[pos] * scale, mag, "o", ms=3, color="0.4",
                    label=r"$\sqrt{S}$ (data)", zorder=1)
        axs[0].legend()
    return axs


def plot_hsv(fit, *, ax=None, which="hankel"):
    """Singular values that guide the order, log scale, chosen order marked.

    Parameters
    ----------
    fit : SpectrumFit
    ax : Axes, optional
    which : {'hankel', 'stochastic'}
        Hankel singular values of the summand (``fit.hsv``, step 3 of
        Algorithm 3), or the stochastic singular values of the full-order
        factor (``fit.ssv``, when the fit used balanced stochastic
        truncation).

    Returns
    -------
    ax : matplotlib Axes

    Examples
    --------
    >>> w = np.logspace(-1, 1, 30)
    >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
    >>> ax = gfs.plot_hsv(fit)
    >>> ax.get_yscale()
    'log'
    """
    names = {"hankel": ("hsv", "Hankel singular values"),
             "stochastic": ("ssv", "stochastic singular values")}
    if which not in names:
        raise ValueError(f"which must be one of {tuple(names)}, got {which=!r}")
    attr, label = names[which]
    sv = getattr(fit, attr, None)
    if sv is None:
        raise ValueError(f"this fit has no {label} (fit.{attr} is None)")
    if ax is None:
        ax = _new_axes(1)[0]
    sv = np.asarray(sv, dtype=float)
    k = np.arange(1, sv.size + 1)
    pos = sv > 0
    ax.semilogy(k[pos], sv[pos], "o", ms=4, label=label)
    ax.vlines(k[pos], sv[pos].min() / 10, sv[pos], lw=0.8, alpha=0.5)
    ax.axvline(fit.order + 0.5, color="C3", ls="--",
               label=f"order {fit.order}")
    ax.set_xlabel("index")
    ax.set_ylabel(r"$\sigma_k$")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax
