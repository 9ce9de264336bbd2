"""The last stage of a fit: what the filter does outside the data band.

White noise through ``fit.G`` has the variance :meth:`SpectrumFit.variance`,
over the whole axis, while the data only cover ``[omega_min, omega_max]``.

* ``gfs_control.pipeline.band.flat_level_missed`` and ``gfs_control.pipeline.band.choose_extrapolation``
  decide, on the returned filters, whether the spectrum is held level below the band
  (``extrapolation='auto'``): the samples are fitted free, and the flat
  extension is kept only where the free filter leaves ``S(omega_min)`` by
  more than ``FLAT_DB`` below the band and holding it costs at most
  ``max(0.05 dB, 10 %)`` of in-band error.
* :func:`band_check` measures how much of the variance lies below and above
  the band, and how level the spectrum stays below it with
  ``extrapolation='flat'``.  (It makes no guess at Hz passed as rad per
  unit: a peak at a round frequency is as likely in either unit.)
* ``gfs_control.pipeline.band.variance_check`` compares the filter's variance over the band with
  the integral of the samples.

Each says so in notes and, where a figure a user takes from the filter is
not the data's, in a :class:`FitWarning`.
"""

import numpy as np

from .objective import ToleratedError
from .refine import _section_arrays, refine_filter
from .response import band_power
from .score import Roots, log_spectrum

# the stage's other steps stay in this module (gfs_control.pipeline.band)
__all__ = ["band_check"]

#: ``extrapolation='flat'`` promises the spectrum within this many dB of
#: ``S(omega_min)`` from ``omega_min / 100`` to ``omega_min``.
FLAT_DB = 3.0
#: The in-band error the flat extrapolation may add to the free fit's:
#: ``max(FLAT_COST_DB, FLAT_COST_REL * free)`` dB.
FLAT_COST_DB, FLAT_COST_REL = 0.05, 0.10
#: :func:`variance_check` warns when the filter's variance over the band and
#: the integral of the samples differ by more than this fraction ...
VARIANCE_RTOL = 0.2
#: :func:`held_below`: the level's tolerance in the refinement (dB), and the
#: free fit's error up to which it counts as exact (and is kept as it is).
HELD_TOL_DB, EXACT_DB = FLAT_DB / 3, 1e-6

#: Most Levenberg-Marquardt steps of the polish that holds the level: the
#: L4 loss of ``ToleratedError`` converges slowly.  At 80 steps (the
#: refinement's default) the paper's road at order 8 stops at the cap,
#: 0.044 dB, with OpenBLAS's Haswell and Zen kernels (``OPENBLAS_CORETYPE``),
#: and converges in 58-60 steps to 0.038 dB with its SkylakeX and Sandybridge
#: ones; at 200 it converges with all four (158 steps, 0.039 dB, on the
#: first two).
HELD_STEPS = 200
_DB = 10.0 / np.log(10.0)   # dB per neper of power
#: ... and when more than this fraction of ``fit.variance()`` lies outside
#: the band.
OUTSIDE_SHARE = 0.5


def _below_deviation(fit, samples):
    """Largest dB distance of `fit` (:meth:`SpectrumFit.error_db`) from the
    flat level of `samples` (:func:`extend_below`), from the bottom of its
    extension up to ``omega_min``; for a p x p fit, of its auto-spectra
    from the diagonal of the level matrix."""
    grid = _level_grid(samples) * samples.w_scale
    level = np.asarray(samples.below_level) * samples.s_scale
    return float(np.nanmax(np.abs(fit.error_db(
        grid, np.broadcast_to(level, grid.shape + level.shape)))))


def _level_grid(samples):
    """Normalized frequencies from the bottom of the extension of
    `samples` up to ``omega_min``."""
    w = samples.w[samples.w > 0]
    return np.geomspace(w[0], w[samples.n_below], 200)


def held_below(roots, samples, data, error_db):
    """The free filter refined to hold the level below the band.

    With ``extrapolation='auto'``, besides the flat fit (the whole search on
    the extended samples, every sample weighted alike), the free filter is
    polished on the extended samples by :class:`ToleratedError`: errors on
    the data in units of the free fit's largest one, on the extension in
    ``HELD_TOL_DB`` (a third of ``FLAT_DB``).  The level is a promise to
    ``FLAT_DB``, not a datum: what the extension need not be held to, the
    data get.  On the paper's road at order 8 this is 0.038-0.039 dB in the
    band (the flat fit 0.072 dB, the free one 0.026 dB but, rising below the
    band, with 186 times the flat fit's variance).

    Parameters
    ----------
    roots : Roots
        The free filter, normalized.
    samples : Samples
        The extended samples (:func:`extend_below`, ``n_below > 0``).
    data : Scorer
        The measure of the data alone: it sets the gain.
    error_db : float
        The free fit's largest error over the data (dB).

    Returns
    -------
    Roots or None
        None if the free fit is exact (within ``EXACT_DB``, kept as it is),
        if the polish fails, or if the result leaves the level by more than
        ``FLAT_DB`` between the bottom of the extension and ``omega_min``.

    Examples
    --------
    The paper's road at order 8 (free: 0.026 dB in the band):

    >>> import warnings
    >>> from gfs_control.pipeline.band import held_below
    >>> w, S = gfs.road.road_example()
    >>> smp = gfs.algorithm.prepare_samples(w, S)
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", gfs.FitWarning)  # 99 % below
    ...     free = gfs.fit_spectrum(w, S, order=8, extrapolation="free")
    >>> data = gfs.algorithm.Scorer(smp.w, smp.s)
    >>> held = held_below(free._roots, gfs.algorithm.extend_below(smp, "flat"),
    ...                   data, free.score.max_db)
    >>> bool(free.score.max_db < data(held).max_db < 0.04)
    True
    """
    if not error_db > EXACT_DB:
        return None
    ok = samples.s > 0
    tol = np.where(samples.data, error_db, HELD_TOL_DB)[ok]
    loss = ToleratedError(np.log(samples.s[ok]), tol)
    try:
        res = refine_filter(roots.zeros, roots.poles, roots.gain,
                            samples.w[ok], samples.s[ok], loss=loss,
                            starts="given", max_points=int(np.sum(ok)),
                            max_steps=HELD_STEPS)
    except (ValueError, np.linalg.LinAlgError):
        return None
    held = data.fit_gain(Roots(res.zeros, res.poles, res.gain))
    grid = _level_grid(samples)
    dev = np.max(np.abs(log_spectrum(held, grid) - np.log(samples.below_level)))
    return held if _DB * dev <= FLAT_DB else None


def flat_level_missed(fit, flat):
    """True if the free `fit` leaves the flat level of the extended samples
    `flat` by more than ``FLAT_DB`` below the band.

    Examples
    --------
    A free filter of ``1 / omega^2`` has its pole far below the band, so
    its spectrum goes on rising there (and says so in a warning):

    >>> import warnings
    >>> w = np.logspace(-1, 1, 30)
    >>> from gfs_control.pipeline.band import flat_level_missed
    >>> smp = gfs.algorithm.prepare_samples(w, 1 / w**2)
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", gfs.FitWarning)
    ...     fit = gfs.fit_spectrum(w, 1 / w**2, order=1, extrapolation="free")
    >>> flat_level_missed(fit, gfs.algorithm.extend_below(smp, "flat"))
    True
    """
    return _below_deviation(fit, flat) > FLAT_DB


def _outside_shares(fit):
    """The fractions of ``fit.variance()`` below and above the data band
    (NaN where the variance is not finite); of its trace, the summed
    variance of the outputs, for a p x p fit."""
    c = 2 * np.pi if fit.cycles else 1.0
    w = fit.omega[fit.omega > 0]
    parts = fit._powers([0.0, w[0] / c, w[-1] / c, np.inf])
    if parts.ndim == 3:         # (band, p, p)
        parts = np.trace(parts, axis1=1, axis2=2)
    total = float(parts.sum())
    if not (np.isfinite(total) and total > 0):
        return float("nan"), float("nan")
    return float(parts[0] / total), float(parts[2] / total)


def flat_cost_ok(e_flat, e_free):
    """True if holding the level below the band costs at most what
    ``extrapolation='auto'`` allows: an error over the data `e_flat` (dB)
    at most ``max(FLAT_COST_DB, FLAT_COST_REL * e_free)`` above the free
    fit's `e_free`.

    Examples
    --------
    >>> from gfs_control.pipeline.band import flat_cost_ok
    >>> flat_cost_ok(0.04, 0.0), flat_cost_ok(1.2, 1.12), flat_cost_ok(1.24, 1.12)
    (True, True, False)
    """
    return bool(e_flat <= e_free + max(FLAT_COST_DB, FLAT_COST_REL * e_free))


def choose_extrapolation(free, flat):
    """The fit to return with ``extrapolation='auto'``, given the free fit
    and the fit with the flat extension, each ``(fit, warning texts)``.

    The flat one is kept if its error over the data is at most
    ``max(0.05 dB, 10 %)`` above the free one's; otherwise the free one is
    returned, with a note and a warning giving the share of its variance
    below the band.
    """
    (f0, w0), (f1, w1) = free, flat
    e0, e1 = f0.score.max_db, f1.score.max_db
    if flat_cost_ok(e1, e0):
        f1.notes.insert(0, (
            f"extrapolation='auto': the spectrum is held level below the band "
            f"(the free filter left S(omega_min) by more than {FLAT_DB:g} dB "
            f"there), at {e1:.3g} dB in the band against {e0:.3g} dB free"))
        return f1, w1
    below = _outside_shares(f0)[0]
    share = ("" if not np.isfinite(below) else
             f"; {below:.0%} of fit.variance() lies below the band, where the "
             "filter extrapolates freely (fit.variance(band) gives the power "
             "in the data band)")
    text = (f"extrapolation='auto': holding the spectrum level below the band "
            f"would cost {e1:.3g} dB in the band against {e0:.3g} dB free "
            f"(more than max({FLAT_COST_DB:g} dB, {FLAT_COST_REL:.0%})): the "
            f"free fit is returned, and it leaves S(omega_min) by more than "
            f"{FLAT_DB:g} dB below the band" + share)
    f0.notes.insert(0, text)
    return f0, [t for t in w0 if not t.startswith(_OUTSIDE)] + [text]


_OUTSIDE = "the filter's extrapolation sets"


def band_check(fit, samples):
    """Notes, and a warning text, on the filter outside the data band.

    Parameters
    ----------
    fit : SpectrumFit or MatrixSpectrumFit
        The returned fit.  For a p x p fit the shares are those of the
        trace of ``fit.variance()`` (the summed variance of the outputs),
        and the flat extrapolation is measured on the auto-spectra.
    samples : Samples
        The samples it was fitted to, with the flat extrapolation of
        :func:`extend_below` if there is one (``samples.n_below``); for a
        p x p fit, the samples of the trace of Phi with the level matrix
        ``Phi(omega_min)`` (normalized) as `below_level`.

    Returns
    -------
    notes : list of str
    warning : str or None
        Set when more than half (``OUTSIDE_SHARE``) of ``fit.variance()``
        lies outside the band where the filter's extrapolation and not
        the data sets it (above the band, or below it without a flat
        extension), or when the flat extrapolation is more than
        ``FLAT_DB = 3`` dB off ``S(omega_min)``.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 40)
    >>> S = 1 / (1 + w**2)            # integral_0.1^10 S = 87 % of pi/2
    >>> fit = gfs.fit_spectrum(w, S, order=1)
    >>> notes, warning = gfs.algorithm.band_check(fit, gfs.algorithm.prepare_samples(w, S))
    >>> notes[0][:43], warning is None
    ('13% of fit.variance() lies outside the data', True)
    """
    notes, warn = [], []
    # a p x p fit: the shares are of the summed variance of the outputs
    var = "fit.variance()" if fit.S.ndim == 1 else "trace(fit.variance())"
    unit = "cycles/unit" if fit.cycles else "rad/unit"
    c = 2 * np.pi if fit.cycles else 1.0
    w = fit.omega[fit.omega > 0]
    lo, hi = w[0] / c, w[-1] / c
    if samples.n_below:
        dev = _below_deviation(fit, samples)
        bottom = samples.w[samples.w > 0][0] * samples.w_scale / c
        level = np.asarray(samples.below_level) * samples.s_scale
        held = (f"S = {float(level):.4g}" if level.ndim == 0 else
                "diag Phi = [" + ", ".join(
                    f"{x:.4g}" for x in np.real(np.diag(level))) + "]")
        notes.append(
            f"below the band the spectrum is held level (extrapolation="
            f"'flat'): the filter is within {dev:.2g} dB of {held} from "
            f"{bottom:.4g} to {lo:.4g} {unit}; the order and the other "
            "decisions were scored on the samples and this extension")
        if dev > FLAT_DB:
            warn.append(f"the flat extrapolation is {dev:.2g} dB off "
                        f"S(omega_min), more than {FLAT_DB:g} dB")
    below, above = _outside_shares(fit)
    if not np.isfinite(below):
        if not np.all(np.isfinite(fit.variance())):
            notes.append("the filter is biproper: white noise through it has "
                         "no finite variance; fit.variance(band) gives the "
                         "power in a band")
        return notes, (" ".join(warn) or None)
    if below + above > 0.1:
        notes.append(
            f"{below + above:.0%} of {var} lies outside the data "
            f"band [{lo:.4g}, {hi:.4g}] {unit}: {below:.0%} below it, "
            f"{above:.0%} above it")
    # below a flat extension the share is the level it holds, not news
    free = above + (0.0 if samples.n_below else below)
    if free > OUTSIDE_SHARE:
        warn.insert(0, (
            f"{_OUTSIDE} {free:.0%} of {var}: that share lies "
            f"outside the data band [{lo:.4g}, {hi:.4g}] {unit} "
            f"({below:.0%} below it, {above:.0%} above it); "
            "fit.variance(band) gives the power in the data band"))
    return notes, (" ".join(warn) or None)


def variance_check(fit, samples, search, hint=True):
    """A note, and a warning text, comparing the filter's variance over
    the data band with the integral of the samples.

    The integral of the samples is the trapezoid rule in ``log omega`` over
    the positive frequencies, ``integral S omega d(ln omega)``.  A filter
    within ``tol_db`` of every (clean) sample is compared under the same
    rule, applied to its spectrum at the same frequencies, so that a grid
    too coarse for a sharp peak (where the rule itself is off) does not
    count against an exact filter.  A filter that misses ``tol_db``
    somewhere is not to be trusted between the samples either, and its
    exact figure, ``fit.variance(band)`` (:func:`band_power`), is compared
    (JONSWAP at order 4: a resonance between two samples, 17 dB above the
    data, holds 1.4 times the samples' integral while the same rule finds
    1.1).  The warning states ``fit.variance(band)`` beside the samples'
    integral.

    Parameters
    ----------
    fit : SpectrumFit
    samples : Samples
    search : OrderSearch or LikelihoodSearch
        Asked, when the two differ by more than ``VARIANCE_RTOL = 20 %``
        (on an estimate of known degrees of freedom, or three standard
        errors of its integral if more),
        for the smallest higher order, up to twice the fit's and two more,
        whose filter (as ``order=n`` would return it) brings them within
        it, among the orders whose unrefined filter is within twice that.
    hint : bool
        Name that order in the warning; False leaves the search for it
        out (for a fit that may not be returned).

    Returns
    -------
    note : str or None
    warning : str or None

    Examples
    --------
    >>> w = np.arange(20, 301) / 100                 # 0.2-3 rad/s
    >>> S = gfs.waves.jonswap(w, Hs=3.0, Tp=9.0)
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     fit = gfs.fit_spectrum(w, S, order=2)
    >>> print(next(str(c.message) for c in caught
    ...            if "integral of the samples" in str(c.message)))
    the filter's variance over the data band, ..., is ... times the
    integral of the samples, 0.5625 (more than 20% off); order ... would
    bring them within 20%
    """
    ws, ss = samples.w_scale, samples.s_scale
    # the data only (no flat extension), as the scorer sees them: through
    # the window at the lowest bins of an estimate whose leakage is modelled
    scorer = (search.scorer if not samples.n_below
              else search.scorer.restricted(samples.data))
    if search.lines:    # the continuous spectrum only (evidence.py)
        keep = np.ones(samples.w.size, dtype=bool)
        keep[search.line_samples()] = False
        scorer = search.scorer.restricted(samples.data & keep)
    keep = scorer.omega[scorer.ok] > 0
    w_n, s_n = scorer.omega[scorer.ok][keep], scorer.S[scorer.ok][keep]
    if w_n.size < 2:
        return None, None
    lw = np.log(w_n)

    def integral(s):
        return float(np.trapezoid(s * w_n, lw))

    data = integral(s_n)
    if not data > 0:
        return None, None

    def ratio(roots):   # the filter's spectrum under the same rule
        with np.errstate(over="ignore", under="ignore"):
            return integral(np.exp(scorer.model(roots)[keep])) / data

    def exact_ratio(roots):   # its exact power over the band
        sections = _section_arrays(roots.zeros, roots.poles, roots.gain)
        return float(band_power(*sections, [w_n[0], w_n[-1]])[0]) / data

    to_user = fit.noise_intensity / np.pi * ws * ss
    exact = float(band_power(*fit._sections, [w_n[0], w_n[-1]])[0]) * to_user
    # a filter that misses tol_db on clean samples: its exact figure
    missed = (scorer.dof is None and not samples.noisy
              and fit.score.max_db > search.opts.tol_db)
    measure = exact_ratio if missed else ratio
    off = measure(fit._roots)
    note = (f"variance over the data band {exact:.4g} (fit.variance(band)), "
            f"integral of the samples {data * to_user:.4g}"
            + (" without the lines' bins" if search.lines else ""))
    # an estimate's integral is itself uncertain: its standard error, from
    # the filter's expectation E_k with chi2_nu scatter (correlated bins
    # counted gamma times), sqrt(gamma sum (c_k E_k)^2 2 / nu_k)
    rtol = VARIANCE_RTOL
    if scorer.dof is not None:
        c = np.gradient(lw) * w_n if w_n.size > 1 else w_n
        with np.errstate(over="ignore", under="ignore"):
            E = np.exp(scorer.model(fit._roots)[keep])
        nu = scorer.dof[keep]
        sd = np.sqrt(search.gamma * np.sum((c * E) ** 2 * 2.0 / nu)) / data
        rtol = max(rtol, 3.0 * float(sd))
        note += f" (±{sd:.0%}, one standard error of the estimate's)"
    if not np.isfinite(off) or abs(off - 1.0) <= rtol:
        return note, None
    # orders up to twice the fit's (and two more) are tried; those whose
    # unrefined filter is within twice the tolerance are the candidates (a
    # refinement moves the variance less than that on the benchmark's wave
    # spectra), and the first whose fit, as order=n would return it, is
    # within the tolerance is named
    named = ""
    if hint:
        top = min(search.max_order(), 2 * fit.order + 2)
        named = f"; no order up to {top} brings them within {rtol:.0%}"
        for n in range(fit.order + 1, top + 1):
            if abs(measure(search.unrefined(n).roots) - 1.0) > 2 * rtol:
                continue
            if abs(measure(search.at(n).roots) - 1.0) <= rtol:
                named = f"; order {n} would bring them within {rtol:.0%}"
                break
    return note, (f"the filter's variance over the data band, {exact:.4g}, "
                  f"is {exact / (data * to_user):.3g} times the integral of "
                  f"the samples, {data * to_user:.4g} (more than "
                  f"{rtol:.0%} off)" + named)
