"""The last stage of a fit: what the filter does outside the data band.

White noise through ``fit.G`` has the variance :meth:`SpectrumFit.variance`,
over the whole axis, while the data only cover ``[omega_min, omega_max]``.
:func:`band_check` measures how much of that variance lies below and above
the band, how level the spectrum stays below it with
``extrapolation='flat'``, and whether the frequencies look like Hz passed
as rad per unit, and says so in notes and, where the filter's own
extrapolation decides the variance, in a :class:`FitWarning`.
"""

import numpy as np

from .placement import find_resonances
from .samples import _bottom
from .score import log_spectrum

__all__ = ["band_check"]

#: ``extrapolation='flat'`` promises the spectrum within this many dB of
#: ``S(omega_min)`` from ``omega_min / 100`` to ``omega_min``.
FLAT_DB = 3.0


def _round(x, rtol=0.01):
    """True if `x` is within `rtol` of a number with one significant digit."""
    r = 10.0 ** np.floor(np.log10(x))
    return bool(abs(x / r - np.round(x / r)) < rtol * x / r)


def _hz_hint(fit):
    """A note if the strongest peak sits at a round frequency in rad per
    unit that is not round in cycles per unit (Hz passed as rad/s?)."""
    if fit.cycles:
        return None
    peaks = find_resonances(fit.omega, fit.S)
    if not peaks.size:
        return None
    w0 = float(abs(peaks[0]))
    # as round as one sample spacing there can tell: 2 pi / 8 s = 0.785 rad/s
    # on a 0.01 rad/s grid is not 0.8
    k = int(np.clip(np.searchsorted(fit.omega, w0), 1, fit.omega.size - 1))
    step = (fit.omega[k] - fit.omega[k - 1]) / w0
    rtol = max(0.01, step)
    if _round(w0, rtol) and not _round(w0 / (2 * np.pi), rtol):
        return (f"the strongest peak lies at ω = {w0:.3g} rad/unit, near a "
                f"round number, and at {w0 / (2 * np.pi):.3g} cycles/unit: "
                "if omega is in Hz or cycles per unit, pass cycles=True (the "
                "filter's poles would be 2π higher)")
    return None


def band_check(fit, samples):
    """Notes, and a warning text, on the filter outside the data band.

    Parameters
    ----------
    fit : SpectrumFit
        The returned fit.
    samples : Samples
        The samples it was fitted to, with the flat extrapolation of
        :func:`extend_below` if there is one (``samples.n_below``).

    Returns
    -------
    notes : list of str
    warning : str or None
        Set when more than half of ``fit.variance()`` lies below the band
        with ``'free'``, and more than twice what a spectrum held at the
        level of the lowest samples would put there (a filter that levels
        off by itself is not news), or when the flat extrapolation is more
        than ``FLAT_DB = 3`` dB off ``S(omega_min)``.  Above the band the
        relative degree read from the top samples sets the fall-off; its
        share is in the notes only.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 40)
    >>> S = 1 / (1 + w**2)            # integral_0.1^10 S = 87 % of pi/2
    >>> fit = gfs.fit_spectrum(w, S, order=1)
    >>> notes, warning = gfs.band_check(fit, gfs.prepare_samples(w, S))
    >>> notes[0][:43], warning is None
    ('13% of fit.variance() lies outside the data', True)
    """
    notes, warn = [], []
    unit = "cycles/unit" if fit.cycles else "rad/unit"
    c = 2 * np.pi if fit.cycles else 1.0
    w = fit.omega[fit.omega > 0]
    lo, hi = w[0] / c, w[-1] / c
    free = not samples.n_below
    if not free:
        ws, ss = samples.w_scale, samples.s_scale
        grid = np.geomspace(w[0] / 100.0, w[0], 200) / ws
        dev = np.abs(10.0 / np.log(10.0) * (
            log_spectrum(fit._roots, grid) - np.log(samples.below_level)))
        notes.append(
            f"below the band the spectrum is held level (extrapolation="
            f"'flat'): the filter is within {dev.max():.2g} dB of "
            f"S = {samples.below_level * ss:.4g} from {lo / 100:.4g} to "
            f"{lo:.4g} {unit}; the order and the other decisions were "
            "scored on the samples and this extension")
        if dev.max() > FLAT_DB:
            warn.append(f"the flat extrapolation is {dev.max():.2g} dB off "
                        f"S(omega_min), more than {FLAT_DB:g} dB")
    hint = _hz_hint(fit)
    if hint:
        notes.append(hint)
    parts = fit._powers([0.0, lo, hi, np.inf])   # below, in, above
    total = float(parts.sum())
    if not np.isfinite(total) or total <= 0:
        if not np.isfinite(total):
            notes.append("the filter is biproper: white noise through it has "
                         "no finite variance; fit.variance(band) gives the "
                         "power in a band")
        return notes, (" ".join(warn) or None)
    below, above = parts[0] / total, parts[2] / total
    if below + above > 0.1:
        notes.append(
            f"{below + above:.0%} of fit.variance() lies outside the data "
            f"band [{lo:.4g}, {hi:.4g}] {unit}: {below:.0%} below it, "
            f"{above:.0%} above it")
    # the variance a spectrum held at its level at the bottom of the band
    # would have below it: the free extrapolation is only news beyond it
    level = _bottom(samples)[0] * samples.s_scale
    level_var = fit.noise_intensity / np.pi * level * w[0]
    if free and below > 0.5 and below * total > 2.0 * level_var:
        warn.append(
            f"{below:.0%} of fit.variance() lies below the band, where the "
            "filter extrapolates freely and rises above the level of the "
            "lowest samples (extrapolation='flat' holds it there); "
            "fit.variance(band) gives the power in the data band")
    return notes, (" ".join(warn) or None)
