"""Plots of a fit: spectrum and error, Bode plot of the filter, Hankel values.

Every helper takes ``ax=`` to draw into existing axes (so several fits can
share a figure) and returns the axes it drew on.

The frequency axis is labelled in the unit of the fit: a
:class:`SpectrumFit` made with ``cycles=True`` is drawn against cycles per
unit (``n = omega / (2 pi)``), one made in rad per unit against ``omega``,
and ``cycles=`` overrides either.  ``units=`` names the independent
variable: ``"s"`` gives "rad/s" (or "Hz"), ``"m"`` "rad/m" (or "cycles/m");
without it the label says "rad/unit" (or "cycles/unit").  Only the axis is
rescaled: the spectrum values drawn are the ones fitted (``|G(j 2 pi n)|^2``
as in the paper's figures).

The title is the filter's name, ``fit.G.name`` when it was named
(``fit_spectrum(..., name=...)``), or "shaping filter" for
python-control's generic names (``sys[5]``).  A title already on axes passed
as ``ax=`` is kept.
"""

import re

import numpy as np
import control as ct

from .pipeline.response import _siso
from .result import PLOTTERS, SpectrumFit


__all__ = ["plot_fit", "bode_filter", "plot_hsv"]

_DEFAULT_TITLE = "shaping filter"
# python-control's generic names: "sys[5]", and derived ones ("sys[5]$sampled")
_GENERIC = re.compile(r"sys\[\d*\]|\$\w+")


def _display_name(sys):
    """The system's name, or "shaping filter" for a generic python-control
    name."""
    name = str(getattr(sys, "name", "") or "")
    if not re.sub(r"[\W_]", "", _GENERIC.sub("", name)):
        return _DEFAULT_TITLE
    return name


def _check_units(units):
    if units is None:
        return "unit"
    if not isinstance(units, str) or not units.strip():
        raise ValueError(
            "units must be a non-empty string naming the independent "
            f"variable's unit (for example 's' or 'm'), got {units=!r}")
    return units.strip()


def _frequency_axis(cycles, units=None):
    """``(scale, label)``: the axis shows ``omega * scale``, in the fit's unit.

    Examples
    --------
    >>> from gfs_control.plotting import _frequency_axis
    >>> _frequency_axis(False, "m")[1], _frequency_axis(True, "m")[1]
    ('$\\\\omega$ [rad/m]', 'n [cycles/m]')
    >>> _frequency_axis(True, "s")
    (0.159..., 'frequency [Hz]')
    """
    u = _check_units(units)
    if cycles:
        return 1.0 / (2 * np.pi), ("frequency [Hz]" if u == "s"
                                   else f"n [cycles/{u}]")
    return 1.0, rf"$\omega$ [rad/{u}]"


def _set_title(ax, title, sys):
    """`title` (a str), none (False), or the name of `sys` if `ax` has none."""
    if title is False:
        return
    if title is not None:
        ax.set_title(str(title))
    elif not ax.get_title():
        ax.set_title(_display_name(sys))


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
             show_data=True, units=None, quantity=None, title=None,
             max_points=500):
    """Data and fitted spectrum on log-log axes, the error in dB beneath.

    Parameters
    ----------
    fit : SpectrumFit
        Result of :func:`fit_spectrum`.  A :class:`MatrixSpectrumFit` is
        drawn as :meth:`MatrixSpectrumFit.plot` draws it.
    ax : pair of matplotlib Axes, optional
        Axes for the spectrum and for the error (for example from
        ``plt.subplots(2, 1, sharex=True)``).  Default: a new figure.
    omega : array_like, optional
        Angular frequencies (rad per unit) at which to draw the fitted
        spectrum.  Default: 400 log-spaced points over the positive sample
        frequencies.
    cycles : bool, optional
        Plot against ``n = omega / (2 pi)`` in cycles per unit instead of
        `omega` in rad per unit.  Default: as the fit was made
        (``fit.cycles``).
    label : str, optional
        Legend label of the fitted curve.  Default ``"order <n>"``.
    show_data : bool
        Draw the samples (positive values only, on log axes).
    units : str, optional
        Unit of the independent variable, for the axis label: ``"s"`` gives
        "rad/s" (or "frequency [Hz]" with `cycles`), ``"m"`` "rad/m" (or
        "cycles/m").  Default ``"unit"``.
    quantity : str, optional
        What S is, for the y label, for example ``"m$^2$/(cycle/m)"``.
    title : str or False, optional
        Title of the spectrum axes.  Default: the filter's name
        (``fit.G.name``, or "shaping filter" if python-control named it),
        unless the axes passed as `ax` have a title.  False: none.
    max_points : int
        With more samples than this the error panel shows the band of the
        error (its range and median in 200 log-spaced bins) instead of
        every sample, which would fill the panel.

    Returns
    -------
    axes : ndarray of 2 Axes
        ``[spectrum axes, error axes]``.  A fit to an estimate (``dof``)
        also shades where the spectrum lies given each sample (95 %, from
        ``chi2_nu``), the filter's noise band
        (:meth:`SpectrumFit.spectrum_band`) and marks spectral lines left
        out of the fit (dotted).  A fit with a floor
        (``fit.floor``) draws it as a dashed line, shows the error above it
        only, and its spectrum axis runs from two decades below the floor to one
        above the largest sample.

    Raises
    ------
    ValueError
        If `ax` is not a pair of Axes or `units` is not a non-empty string.

    See Also
    --------
    SpectrumFit.plot, SpectrumFit.error_db, bode_filter

    Examples
    --------
    >>> w = np.logspace(-1, 1, 30)
    >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1,
    ...                        name="sensor noise")
    >>> axs = gfs.plot_fit(fit, label="first order", units="s")
    >>> axs.shape, axs[1].get_xlabel(), axs[0].get_title()
    ((2,), '$\\\\omega$ [rad/s]', 'sensor noise')

    A fit made in cycles per unit is drawn against them:

    >>> f = np.logspace(-2, 1, 40)                           # Hz
    >>> hz = gfs.fit_spectrum(f, 1 / (1 + (2 * np.pi * f) ** 2), cycles=True,
    ...                       order=1)
    >>> axs = hz.plot(units="s")
    >>> axs[1].get_xlabel(), axs[0].get_title()
    ('frequency [Hz]', 'shaping filter')
    """
    if np.ndim(fit.S) == 3:
        if max_points != 500:
            raise ValueError("max_points is not available for p x p fits")
        return _plot_matrix_fit(fit, ax=ax, omega=omega, cycles=cycles,
                                label=label, show_data=show_data,
                                units=units, quantity=quantity, title=title)
    if cycles is None:
        cycles = bool(getattr(fit, "cycles", False))
    scale, xlabel = _frequency_axis(cycles, units)
    ax_s, ax_e = _axes_pair(ax)
    w = _default_omega(fit.omega) if omega is None else np.asarray(
        omega, dtype=float)
    if label is None:
        label = f"order {fit.order}"

    estimate = fit._likelihood is not None
    if show_data:
        pos = fit.S > 0  # noisy samples may be <= 0: not on a log axis
        ax_s.loglog(fit.omega[pos] * scale, fit.S[pos], "o", ms=3,
                    color="0.4", label="data")
        if estimate:     # where the spectrum lies, 95 %, from each bin
            lo, hi = _chi2_band(fit.S[pos], np.asarray(fit.dof)[pos])
            ax_s.fill_between(fit.omega[pos] * scale, lo, hi, color="0.4",
                              alpha=0.15, lw=0, label="data: 95 % band")
    (line,) = ax_s.loglog(w * scale, fit.spectrum(w), label=label)
    if estimate:
        lo, hi = fit.spectrum_band(w)
        ax_s.fill_between(w * scale, lo, hi, color=line.get_color(),
                          alpha=0.3, lw=0, label=f"{label}: 95 % noise band")
        for f in fit.lines:
            ax_s.axvline(f * scale, color="0.5", ls=":", lw=1.0)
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
    _set_title(ax_s, title, fit.G)
    ax_s.legend()
    for a in (ax_s, ax_e):
        a.grid(True, which="both", alpha=0.3)
    return np.array([ax_s, ax_e], dtype=object)


def _chi2_band(P, dof, level=0.95):
    """Where the spectrum lies, given estimates ``P ~ S chi2_nu / nu``."""
    from scipy.stats import chi2

    a = (1.0 - level) / 2.0
    return P * dof / chi2.isf(a, dof), P * dof / chi2.ppf(a, dof)


def bode_filter(G, omega=None, *, ax=None, data=None, cycles=None,
                units=None, label=None, title=None, **kwargs):
    """Bode plot of a shaping filter through :func:`control.bode_plot`.

    Parameters
    ----------
    G : SpectrumFit, control.TransferFunction or control.StateSpace
        A fit (its filter ``fit.G`` is drawn, with its samples and in its
        frequency unit) or a SISO filter.
    omega : array_like, optional
        Angular frequencies (rad per unit).  Default: 400 log-spaced points
        over the positive frequencies of `data` if given, else
        python-control's choice.
    ax : pair of Axes, optional
        Magnitude and phase axes (as ``ct.bode_plot`` takes them).
        Default: a new figure.
    data : tuple (omega, S) or False, optional
        Spectrum samples, `omega` in rad per unit; ``sqrt(S)``, the
        magnitude they ask of `G`, is drawn as markers on the magnitude
        axes.  Default: the fit's samples when `G` is a fit, none for a
        system.  False: none.
    cycles : bool, optional
        Frequency axis in cycles per unit (python-control's ``Hz=True``).
        Default: ``fit.cycles`` for a fit, False for a system.
    units : str, optional
        Unit of the independent variable, for the axis label: ``"s"`` gives
        "rad/s" (or "frequency [Hz]" with `cycles`), ``"m"`` "rad/m" (or
        "cycles/m").  Default ``"unit"``.
    label : str, optional
        Legend label of `G`.  Default: its name, as the title.
    title : str or False, optional
        Title of the magnitude axes.  Default: the filter's name (``G.name``,
        or "shaping filter" if python-control named it ``sys[N]``), unless
        the axes passed as `ax` have a title.  False: none.
    **kwargs
        Passed to :func:`control.bode_plot` (``dB=``, ``deg=``, ...).

    Returns
    -------
    axes : ndarray of 2 Axes
        ``[magnitude axes, phase axes]`` (one with ``plot_phase=False``).

    Raises
    ------
    ValueError
        If `G` is not a fit or a SISO system with finite coefficients,
        `omega` holds a frequency that is not finite and positive, `data`
        is not a pair of 1-D arrays of the same length with a positive
        frequency, or `units` is not a non-empty string.

    See Also
    --------
    plot_fit

    Examples
    --------
    A bare system is drawn in rad per unit of its independent variable:

    >>> G = ct.tf([1, 2], [1, 1])
    >>> w = np.logspace(-2, 2, 20)
    >>> axs = gfs.bode_filter(G, data=(w, gfs.filter_spectrum(G, w)))
    >>> len(axs), len(axs[0].get_lines()) >= 2
    (2, True)
    >>> axs[1].get_xlabel(), axs[0].get_title()
    ('$\\\\omega$ [rad/unit]', 'shaping filter')

    A fit is drawn with its samples, in its own unit, under its name:

    >>> f = np.logspace(-2, 1, 40)                           # Hz
    >>> fit = gfs.fit_spectrum(f, 1 / (1 + (2 * np.pi * f) ** 2), cycles=True,
    ...                        order=1, name="sensor noise")
    >>> axs = gfs.bode_filter(fit)
    >>> axs[1].get_xlabel(), axs[0].get_title()
    ('n [cycles/unit]', 'sensor noise')
    >>> gfs.bode_filter(fit, units="s")[1].get_xlabel()
    'frequency [Hz]'
    """
    fit = G if isinstance(G, SpectrumFit) else None
    if fit is not None:
        G = fit.G
        if cycles is None:
            cycles = bool(getattr(fit, "cycles", False))
        if data is None:
            data = (fit.omega, fit.S)
    _siso(G, "G")
    cycles = bool(cycles)
    scale, xlabel = _frequency_axis(cycles, units)
    if omega is not None:
        w = np.asarray(omega, dtype=float)
        if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w) & (w > 0)):
            raise ValueError(
                "omega must be a non-empty 1-D array of finite positive "
                f"frequencies, got {omega!r}")
    if data is False:
        data = None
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
        ax = np.asarray(ax, dtype=object).reshape(-1, 1)
    else:   # a new figure (ct.bode_plot would reuse the current one)
        import matplotlib.pyplot as plt

        plt.figure()
    name = _display_name(G)
    cplt = ct.bode_plot(G, omega, ax=ax, Hz=cycles,
                        label=name if label is None else label,
                        title=False, **kwargs)
    axs = np.asarray(cplt.axes, dtype=object)[:, 0]
    if data is not None:
        pos = (Sd > 0) & (wd > 0)
        mag = np.sqrt(Sd[pos])
        if kwargs.get("dB", False):
            mag = 20 * np.log10(mag)
        axs[0].plot(wd[pos] * scale, mag, "o", ms=3, color="0.4",
                    label=r"$\sqrt{S}$ (data)", zorder=1)
        axs[0].legend()
    axs[-1].set_xlabel(xlabel)
    _set_title(axs[0], title, G)
    return axs


def plot_hsv(fit, *, ax=None, which="hankel", title=None):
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
    title : str or False, optional
        Default: the filter's name, as :func:`plot_fit` gives it, unless
        `ax` has a title.  False: none.

    Returns
    -------
    ax : matplotlib Axes

    Raises
    ------
    ValueError
        If `which` is not one of the two, or the fit has no such values.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 30)
    >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
    >>> ax = gfs.plot_hsv(fit)
    >>> ax.get_yscale(), ax.get_xlabel(), ax.get_title()
    ('log', 'index', 'shaping filter')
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
    _set_title(ax, title, fit.G)
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return ax


def _channel_names(G, p):
    """The output names of a p x p filter, or 0 .. p-1 for generic ones."""
    labels = list(getattr(G, "output_labels", []) or [])
    if len(labels) != p or all(re.fullmatch(r"y\[\d+\]", s) for s in labels):
        return [str(i) for i in range(p)]
    return labels


def _plot_matrix_fit(fit, *, fig=None, ax=None, omega=None, cycles=None,
                     label=None, show_data=True, units=None, quantity=None,
                     title=None, min_coherence=1e-3):
    """The p x p grid of :meth:`MatrixSpectrumFit.plot` (documented there)."""
    from .multivariable import coherence_of

    p = fit.S.shape[1]
    if cycles is None:
        cycles = bool(getattr(fit, "cycles", False))
    scale, xlabel = _frequency_axis(cycles, units)
    if ax is not None:
        axs = np.asarray(ax, dtype=object)
        if axs.size != p * p:
            raise ValueError(f"ax must be a {p} x {p} array of Axes, got "
                             f"{axs.size} axes")
        axs = axs.reshape(p, p)
        fig = axs[0, 0].figure
    else:
        if fig is None:
            import matplotlib.pyplot as plt

            fig = plt.figure(figsize=(3.2 * p + 0.6, 2.6 * p + 0.4),
                             layout="constrained")
        axs = np.array(fig.subplots(p, p, squeeze=False, sharex=True),
                       dtype=object)
    w = _default_omega(fit.omega) if omega is None else np.asarray(
        omega, dtype=float)
    if label is None:
        label = f"order {fit.order}"
    x, xw = fit.omega * scale, w * scale
    S, Sh = fit.S, fit.spectrum(w)
    coh, coh_hat = coherence_of(S), coherence_of(Sh)
    chan = _channel_names(fit.G, p)
    data_style = dict(ls="none", marker=".", ms=3, color="k", label="data")

    def phase(P, c):      # undefined where the channels are incoherent
        return np.where(c >= min_coherence, np.degrees(np.angle(P)), np.nan)

    for i in range(p):
        for j in range(p):
            a = axs[i, j]
            if i == j:            # auto-spectrum
                pos = S[:, i, i].real > 0
                if show_data:
                    a.loglog(x[pos], S[pos, i, i].real, **data_style)
                a.loglog(xw, Sh[:, i, i].real, "C0", label=label)
                a.set_title(f"auto-spectrum {chan[i]}", fontsize=9)
                a.set_ylabel("S" if quantity is None else f"S [{quantity}]")
            elif i > j:           # below: magnitude-squared coherence
                if show_data:
                    a.semilogx(x, coh[:, i, j], **data_style)
                a.semilogx(xw, coh_hat[:, i, j], "C1", label=label)
                a.set_ylim(-0.05, 1.05)
                a.set_title(f"coherence {chan[i]}-{chan[j]}", fontsize=9)
                a.set_ylabel(r"$\gamma^2$")
            else:                 # above: phase of the cross-spectrum
                if show_data:
                    a.semilogx(x, phase(S[:, i, j], coh[:, i, j]),
                               **data_style)
                a.semilogx(xw, phase(Sh[:, i, j], coh_hat[:, i, j]), "C2",
                           label=label)
                a.set_ylim(-190, 190)
                a.set_yticks([-180, -90, 0, 90, 180])
                a.set_title(f"phase {chan[i]}-{chan[j]}", fontsize=9)
                a.set_ylabel("phase [deg]")
            a.grid(True, which="both", alpha=0.3)
            if i == p - 1:
                a.set_xlabel(xlabel)
    axs[0, 0].legend(fontsize=8)
    if title is not False:
        if title is not None:
            fig.suptitle(str(title))
        elif not fig.get_suptitle():
            fig.suptitle(_display_name(fit.G))
    return axs


# the results' plot() methods call these (result.py cannot import this module:
# plots stand above the results)
PLOTTERS.update(fit=plot_fit, matrix=_plot_matrix_fit)
