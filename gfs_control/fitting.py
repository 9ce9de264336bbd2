"""The entry point: Algorithm 3 from spectrum samples to a shaping filter.

``fit_spectrum`` validates its options, then runs the stages in order, each
a function of plain data (:mod:`.samples`, :mod:`.prior`, :mod:`.stages`):
normalize, priors, basis, coefficients, positive summand, factor and reduce,
then the choice of the order with relocation and refinement
(:class:`OrderSearch`), each candidate scored by one :class:`Scorer`, and
:func:`finish`, which maps the filter back to the user's units, measures it
and builds the :class:`SpectrumFit`.
"""

import warnings
from dataclasses import replace

import numpy as np

from ._blas import single_blas_thread
from .pipeline.band import choose_extrapolation, flat_level_missed
from .pipeline.basis import fir
from .evidence import LikelihoodSearch
from .pipeline.likelihood import dof_from_noise
from .exceptions import FitWarning, NotPositiveRealError
from .pipeline.prior import prior_choices
from .result import SpectrumFit  # noqa: F401 (documented here)
from .pipeline.samples import apply_floor, default_lam, extend_below, prepare_samples
from .pipeline.score import Scorer
from .selection import OrderSearch, _leakage, finish, with_variance_hint
from .pipeline.stages import (
    check_lam,
    check_options,
    choose_basis,
    estimate,
    factor_and_reduce,
    positive_summand,
)

__all__ = ["default_lam", "fit_spectrum", "paper_recipe", "shaping_filter"]


def fit_spectrum(omega, S, *, order=None, lam=None, basis=None, method="auto",
                 weighting="auto", prior="auto", positivity="auto",
                 reduction="auto", refine="auto", tol_db=1.0, relocate=True,
                 leakage="auto", detrend="constant", n_grid=None,
                 interpolation="linear", s_pi=0.0, cycles=False,
                 onesided=True, extrapolation="auto", floor="auto",
                 dof=None, inputs=None, outputs=None, name=None):
    """Fit a stable, minimum-phase shaping filter to power spectrum samples.

    Akcay & Turkay's Algorithm 3: ``theta = 2 arctan(omega/lam)`` (27); the
    coefficients of the spectrum on a rational orthonormal basis by least
    squares (26) or inverse DFT (34); the spectral summand (25); a summand
    made strictly positive real where the fit is not; the Riccati factor
    (30)-(32); a reduction to `order`; and the inverse bilinear map (10).

    With the defaults the fit is made for spectra read on log-log axes:
    poles placed from the data, relative-error least squares, factorization
    at full order followed by balanced stochastic truncation (relative
    error), and a short refinement of the dB error.  The paper's recipe is
    ``lam=0.2, basis=gfs.fir(126), method='dft', prior=None,
    reduction='summand', refine=False`` (see :func:`paper_recipe`).

    Parameters
    ----------
    omega : array_like, shape (N,)
        Angular frequencies (rad per unit), non-negative, distinct.
    S : array_like, shape (N,), (N, p, p) or (N, p)
        Spectrum samples ``S(j omega) = |G(j omega)|^2`` (a row or column,
        shape (1, N) or (N, 1), is the same one spectrum).  A density matrix
        of p > 1 channels (auto- and cross-spectra, Hermitian), or its
        diagonal, is fitted by :func:`fit_matrix_spectrum` with the options
        that apply to it (`cycles`, `onesided` and `extrapolation`
        included; the others must keep their defaults or name what the
        p x p fit does: ``reduction='stochastic'``, ``refine=False``,
        ``relocate=False``, ``floor=None``) and
        gives a
        :class:`MatrixSpectrumFit`, a :class:`SpectrumFit` whose `G` is
        p x p.  Complex samples
        are allowed (eq. 7): the imaginary part is treated as noise and only
        the real part is fitted; negative values from noise are allowed.
    order : int, optional
        Order of the filter (of the fitted factor when an explicit `prior`
        is given: ``G = prior * G_hat`` then has ``order + prior order``
        states).  Default: on samples of a spectrum, the smallest order
        whose returned filter (relative degree, relocation and refinement
        included) is within `tol_db` of the samples; if no order is, the
        best one found, with a :class:`FitWarning`.  On an estimate (see
        `dof`), the order of the smallest BIC of its likelihood, with a
        :class:`FitWarning` if even the largest order tried fails the
        goodness-of-fit test at 1 %; a given order above the smallest BIC
        over the orders up to it is lowered to that order, with a note (a
        higher order would fit the estimate's noise).
    lam : float, optional
        Scaling of the bilinear map; default :func:`default_lam`, the
        geometric mean of the positive frequencies.
    basis : OrthonormalBasis, optional
        Default :func:`default_basis` (data-placed poles).
    method : {'auto', 'lstsq', 'dft'}
        Coefficient estimator; 'auto' is least squares.  'dft' needs an FIR
        basis and follows Section V (uniform grid, see
        :func:`dft_coefficients`).
    weighting : {'auto', 'relative', 'absolute'}
        Least-squares weights: 'relative' (default) weighs sample k by
        ``1/S_k`` (smoothed), so small values count as much as large ones;
        'absolute' is the paper's (26).  Ignored by 'dft'.
    prior : 'auto', None or control.TransferFunction
        'auto': read the decay at the top of the band
        (:func:`relative_degree`); a spectrum falling like
        ``omega^(-2r)`` is fitted as ``S |W_r|^-2`` with
        ``W_r = (lam/(s+lam))^r`` (on the circle this divides out exactly
        the zero of order 2r at ``theta = pi``, ``|W_r|^2 = cos(theta/2)^2r``),
        and the filter gets relative degree r.  None: no prior.  A stable, minimum-phase
        continuous-time W: fit ``S/|W|^2`` and return ``W G_hat``.
    positivity : {'auto', 'constrained', 'lift', 'raise'}
        What to do when the summand is not strictly positive real on the
        whole circle (exact test, :func:`spectrum_minimum`): 'constrained'
        (default) solves the least squares again subject to
        ``S_hat >= 0.1 x`` the data envelope, exchanging constraint points
        until the exact test passes (:func:`enforce_positive_real`), and
        lifts (below) if the exchange does not converge; 'lift' raises
        ``c_0``, which always succeeds; 'raise' raises
        :class:`NotPositiveRealError`.
    reduction : {'auto', 'stochastic', 'summand'}
        'stochastic' (default): factor at full order, then balanced
        stochastic truncation (:func:`stochastic_truncation`), which keeps
        stability and minimum phase and bounds the relative error, so
        positivity is never lost.  'summand': the paper's Step 3, balanced
        truncation of the summand (absolute error); if that loses
        positivity, `positivity` is applied again to the truncated summand
        (its poles as a basis).
    refine : {'auto', 'lsq', 'minimax', False}
        Refinement of the dB error from the GFS estimate
        (:func:`refine_filter`), kept only if it improves: 'lsq' (default)
        the RMS error, 'minimax' also the largest error (Lawson's rounds,
        then linear programs: :func:`chebyshev`); False: none.  On
        noisy samples (:func:`noise_level` above :data:`NOISY_DB` dB) every
        peak or notch of the refined filter spans at least sixteen sample
        spacings, or an eighth of the samples if fewer
        (:func:`noisy_min_width`; a quarter of a
        spacing otherwise), so that it fits the spectrum and not the bumps
        of the estimate (16 measured best of 8, 16 and 32 on Welch
        estimates of split power-law and ISO 8608 road profiles, an eighth
        on short Welch estimates of an AR(2) model), except within a fifth of a decade of a peak or
        notch that stands ten noise levels out of the samples
        (:func:`find_resonances`), where a quarter is kept.
    tol_db : float
        Tolerance of the automatic order (``order=None``), in dB: the
        largest ``|10 log10(|G|^2 / S)|`` over the samples.
    relocate : bool
        With the default basis, least squares and ``reduction='stochastic'``,
        when the reduced model is more than `tol_db` from the data:
        add the poles of
        the reduced model to the basis, fit again and keep the new reduced
        model if it is closer to the data (one generalized-orthonormal-basis
        step, the paper's "prior knowledge" taken from a first fit).  With
        a refinement, only where the refined filter still misses `tol_db`
        (its vector fitting relocates the poles itself).
    leakage : {'auto', None, 'hann', 'hamming', 'boxcar'}
        What the samples are, for the refinement.  None: values of the
        spectrum.  A window name: an FFT-based estimate (Welch, periodogram)
        with that window on the DFT grid ``omega_k = k d``; its lowest 32
        bins are compared with the estimate's expectation, the filter's
        spectrum seen through the window (:mod:`gfs_control.pipeline.leakage`),
        which removes their leakage bias (+2.3 dB at the first bin of the
        benchmark's Welch road estimate).  'auto' (default): 'hann', the
        default window of ``scipy.signal.welch``, when the samples are
        noisy (:func:`noise_level` above :data:`NOISY_DB` dB) and lie on a
        DFT grid, else None.
    detrend : {'constant', None}
        With `leakage`: the estimate's per-segment detrending, 'constant'
        (the default of ``scipy.signal.welch``) or None.  Only bin 1
        depends on it.
    n_grid, interpolation, s_pi
        Options of the DFT estimator (:func:`dft_coefficients`): grid
        half-length, 'linear' or 'cubic', value at ``theta = pi``.
    cycles : bool
        False (default): `omega` in rad per unit and S per rad per unit.
        True: frequencies in cycles per unit (Hz, cycles/m) and S per cycle
        per unit; the filter is fitted as ``|G(j 2 pi f)|^2 = S(f)`` and
        returned in rad per unit, as python-control expects (so
        ``fit.omega`` is ``2 pi`` times the frequencies given).
    extrapolation : {'auto', 'flat', 'free'}
        What the filter does below the lowest positive frequency
        ``omega_min``.  'free': whatever fits the band (a spectrum rising
        to the bottom of the band goes on rising, from a pole far below
        it, and that extrapolation can hold most of the variance).
        'flat': the spectrum is held level, within 3 dB of
        ``S(omega_min)`` down to ``omega_min / 100``, the usual physical
        assumption for road and wind spectra (:func:`extend_below`: the
        samples get a level extension that every decision is scored on).
        'auto' (default): the samples are fitted free; where they rise
        towards the bottom of the band (slope below ``omega^-0.5``, not a
        noisy estimate, not ``method='dft'``) and the free filter leaves
        ``S(omega_min)`` by more than 3 dB below it, they are fitted again
        held level (the free filter polished to hold the level within 3 dB,
        ``gfs_control.pipeline.band.held_below``, at a given order returned
        at once where it costs at most ``max(0.05 dB, 10 %)``; otherwise
        also the search on the extended samples, the better on the data),
        and that fit is returned if its in-band error is at
        most ``max(0.05 dB, 10 %)`` above the free one's; otherwise the free
        fit is returned with a :class:`FitWarning` giving the share of its
        variance below the band (``gfs_control.pipeline.band.choose_extrapolation``).  A
        :class:`FitWarning` also says when more than half of
        :meth:`SpectrumFit.variance` lies outside the band where the filter
        extrapolates freely (:func:`band_check`), when 'flat' misses its
        3 dB, and when the variance over the band is more than 20 % off the
        integral of the samples (``gfs_control.pipeline.band.variance_check``);
        ``fit.notes`` gives the split below, in and above the band.
    floor : 'auto', None or float
        Samples below ``floor`` times the largest one are raised to that
        level, and the filter is fitted, decided and measured above it
        (:func:`apply_floor`); a raised sample counts only where the filter
        stands above the level (the spectrum lies below it): for spectra with exponential cuts
        (Pierson-Moskowitz, JONSWAP) sampled far below their peak, which
        span more dynamic range than a rational filter and its Riccati
        factor can follow.  'auto' (default): ``1e-6`` (60 dB below the
        peak) for samples that span more than 120 dB and fall, below that
        level, more steeply than ``omega^(+-40)`` (an exponential cut),
        else no floor (the level was measured on those spectra; see
        :func:`apply_floor`).  None: no floor.  ``fit.floor`` gives the
        level used and a note says how many samples it raised;
        ``fit.score`` is measured above it.
    dof : float or array_like, optional
        The samples are an estimate (Welch, periodogram) with this many
        equivalent degrees of freedom per sample (one number, or one per
        sample: the DC and Nyquist bins of a Welch estimate have half):
        ``S_k`` is ``S(omega_k) chi2_nu / nu``.  The filter is then fitted
        by maximum likelihood (the Whittle deviance, through the window at
        the lowest bins as `leakage` says), and ``order=None`` is the
        order, and relative degree, of the smallest BIC
        (:mod:`gfs_control.pipeline.likelihood`, :class:`LikelihoodSearch`); a
        spectral line is left out of the fit and named.  Default: on noisy
        samples (:func:`noise_level` above ``NOISY_DB``) ``nu`` is read off
        their scatter (:func:`dof_from_noise`) and the notes say so; on
        samples of a spectrum, None.  :func:`fit_signal` computes ``nu``
        from the window and the overlap.  Only with the default
        refinement and prior (``refine=False`` or an explicit prior keep
        the GFS filter and ``tol_db``).
    inputs, outputs, name : str, optional
        Names of the input signal, the output signal and the system, given
        to ``fit.G`` and ``fit.G_ss`` as python-control's ``ct.tf``/``ct.ss``
        take them (for ``ct.interconnect``); default python-control's.
    onesided : bool
        True (default): S is one-sided, its variance ``integral_0^inf S``;
        False: two-sided, ``integral_-inf^inf S``.  With `cycles`, this sets
        :attr:`SpectrumFit.noise_intensity`, the white-noise intensity that
        reproduces S through ``fit.G``, and :meth:`SpectrumFit.variance`;
        the fit itself is the same.

    Returns
    -------
    SpectrumFit

    Raises
    ------
    ValueError
        For malformed input; the message names the argument.
    NotPositiveRealError
        With ``positivity='raise'``, if the summand is not strictly
        positive real.

    Warns
    -----
    FitWarning
        With ``order=None``, if no order is within `tol_db`; the message
        and ``fit.notes`` give the measured error.  Also if more than half
        of the filter's variance lies below the band where it extrapolates
        freely, or a flat extrapolation is missed (see `extrapolation`).

    Notes
    -----
    The fit runs on normalized samples (:func:`prepare_samples`), so its dB
    error does not depend on the units of `omega` or `S`.  Every decision
    (the order, the relative degree, relocation, keeping the refinement)
    compares the filters that would be returned, by one measure
    (:class:`Scorer`): the largest dB error over the samples, or on noisy
    samples the RMS error.  ``fit.notes`` ends with what the returned
    filter measures.

    See Also
    --------
    shaping_filter, paper_recipe

    Examples
    --------
    A filter ``G0 = (s + 2)/(s + 1)`` recovered from its spectrum:

    >>> w = np.logspace(-2, 2, 50)
    >>> G0 = ct.tf([1, 2], [1, 1])
    >>> fit = gfs.fit_spectrum(w, gfs.filter_spectrum(G0, w), order=1)
    >>> bool(np.allclose(fit.G.poles(), -1.0, rtol=1e-6))
    True
    """
    # small dense problems: one BLAS thread is faster (see _blas)
    with single_blas_thread():
        S = _one_row(S)
        if _is_density_matrix(S):
            return _matrix(omega, S, order=order, lam=lam, basis=basis,
                           method=method, weighting=weighting, prior=prior,
                           positivity=positivity, tol_db=tol_db, n_grid=n_grid,
                           interpolation=interpolation, cycles=cycles,
                           onesided=onesided, inputs=inputs, outputs=outputs,
                           name=name,
                           siso_only=dict(reduction=reduction, refine=refine,
                                          leakage=leakage, detrend=detrend,
                                          s_pi=s_pi, relocate=relocate,
                                          extrapolation=extrapolation,
                                          floor=floor, dof=dof))
        opts = check_options(order=order, lam=lam, basis=basis, method=method,
                             weighting=weighting, prior=prior,
                             positivity=positivity, reduction=reduction,
                             refine=refine, tol_db=tol_db, relocate=relocate,
                             leakage=leakage, detrend=detrend, n_grid=n_grid,
                             interpolation=interpolation, s_pi=s_pi,
                             cycles=cycles, onesided=onesided,
                             extrapolation=extrapolation, floor=floor)
        names = _names(inputs=inputs, outputs=outputs, name=name)
        smp = apply_floor(_with_dof(prepare_samples(
            _radians(omega, opts.cycles), S, dof), opts), opts.floor)
        lam_n = check_lam(opts.lam, smp)
        flat = extend_below(smp, opts.extrapolation, lam_n)
        if opts.extrapolation == "flat":
            fit, warned = _fit_samples(flat, opts, lam_n, names)
        else:
            # (where a fit held level may replace it, the free fit's
            # variance warning names its order only if it is returned)
            fit, warned = _fit_samples(smp, opts, lam_n, names,
                                       hint=not flat.n_below)
            if flat.n_below and flat_level_missed(fit, flat):
                fit, warned = choose_extrapolation(
                    (fit, warned),
                    _fit_samples(flat, opts, lam_n, names, free=fit))
            warned = with_variance_hint(fit, warned)
        for text in warned:
            warnings.warn(text, FitWarning, stacklevel=2)
        return fit


def _with_dof(smp, opts):
    """Noisy samples without `dof`: ``nu`` read off their scatter
    (:func:`dof_from_noise`, with the window `leakage` names or would
    assume), for the likelihood fit."""
    if smp.dof is not None or not smp.noisy or not opts.refine or (
            opts.prior is not None and not isinstance(opts.prior, str)):
        return smp
    window = (opts.leakage if opts.leakage != "auto" else
              "hann" if smp.bin_width is not None else None)
    nu = dof_from_noise(smp.noise_db, window)
    return replace(smp, dof=np.full(smp.w.size, nu), dof_estimated=True)


def _fit_samples(smp, opts, lam_n, names, free=None, hint=True):
    """The stages after the samples: one search per plausible prior, the
    better one finished (:func:`finish`); the fit and its warning texts.
    On samples extended below the band, the `free` fit refined to hold
    their level is a candidate too (:meth:`OrderSearch.hold_level`), or
    with a given order, where it costs little enough, the fit without a
    search (:meth:`OrderSearch.take_held`); of two plausible priors the one
    the free fit kept is searched."""
    # one search per plausible prior (two if the top-of-band slope lies
    # between relative degrees, or on a noisy estimate within two of its
    # standard errors of another), the better returned
    choices = prior_choices(smp, opts.prior, lam_n)
    if _by_likelihood(smp, opts, choices[0]):
        # the likelihood search tries relative degrees 1, 2 and the one
        # read at the top of the band itself
        choices = choices[:1]
    between = choices
    if opts.order is not None and len(choices) > 1:
        # an order-n filter has relative degree n at most: a prior of a
        # higher degree is searched only if no prior is within the order
        # (on the 24 + 6 spectra of benchmarks/cases.py at orders 1-4 such a
        # search never scored better where the other prior was within it)
        choices = [c for c in choices if c.r <= opts.order] or choices
    within = len(choices) == 1 and len(between) > 1
    if free is not None and len(choices) > 1:
        # the level below the band does not change the top of the band:
        # the prior the free fit chose between the two
        choices = [c for c in choices
                   if c.r == free.relative_degree] or choices
    searches, errors = [], []
    shared = {}   # work the priors' searches share (OrderSearch)
    for pri in choices:
        try:
            searches.append(_search(smp, opts, lam_n, pri, shared, run=False))
        except (NotPositiveRealError, np.linalg.LinAlgError) as err:
            if len(choices) == 1:   # no other prior to fall back on
                raise
            errors.append(err)
    if not searches:
        raise errors[0]
    # the free filter held level, where it costs little enough, is returned
    # without the searches (OrderSearch.take_held)
    held = free is not None and searches[0].take_held(free)
    if not held:
        ran = []
        for search in searches:
            search.free = free
            try:
                search.run()
                ran.append(search)
            except (NotPositiveRealError, np.linalg.LinAlgError) as err:
                if len(choices) == 1:
                    raise
                errors.append(err)
        if not ran:
            raise errors[0]
        searches = ran
    search = searches[0] if held else min(searches, key=OrderSearch.rank)
    if len(between) > 1:
        what = (f"fitted with {{}}, the other exceeds order {opts.order}"
                if within
                else "fitted with {}, as the free fit kept" if len(choices) == 1
                else "both fitted, {} kept (the better score)" if not errors
                else "{} kept: the other could not be factored (" +
                " ".join(str(errors[0]).split()) + ")")
        where = ("is noisy: within two standard errors it fits"
                 if smp.noisy else "lies between")
        search.notes.append(
            f"the slope ω^{between[0].slope:.2f} at the top of the band "
            f"{where} relative degrees {between[0].r} and "
            f"{between[1].r}: " + what.format(search.prior.r))
    if free is not None and not held:
        search.hold_level(free)
    return finish(smp, opts, lam_n, search, names, hint=hint)


def _names(**names):
    """Signal and system names for python-control: a str or None each
    (`inputs`/`outputs` may also be a list of one str)."""
    for key, value in names.items():
        ok = value is None or isinstance(value, str) or (
            key != "name" and isinstance(value, (list, tuple))
            and len(value) == 1 and isinstance(value[0], str))
        if not ok:
            raise ValueError(
                f"{key} must be a string (or None), got {key}={value!r}")
    return names


def _radians(omega, cycles):
    """Frequencies in cycles per unit as rad per unit (masks kept)."""
    if not cycles:
        return omega
    if np.ma.isMaskedArray(omega):
        return 2.0 * np.pi * omega
    try:
        return 2.0 * np.pi * np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        return omega       # prepare_samples names what is wrong


_SISO_DEFAULTS = dict(reduction="auto", refine="auto", leakage="auto",
                     detrend="constant", s_pi=0.0, relocate=True,
                     extrapolation="auto", floor="auto", dof=None)
# what a p x p fit also accepts besides the default (its own behaviour)
_MATRIX_ALSO = dict(reduction=("stochastic",), refine=(False,),
                    extrapolation=("flat", "free"), relocate=(False,),
                    floor=(None,))


def _one_row(S):
    """S of shape (1, N) or (N, 1) as the one spectrum it holds, shape (N,)
    (a row or column of a table; masks kept)."""
    shape = np.shape(S)
    if len(shape) == 2 and 1 in shape:
        return np.ma.ravel(S) if np.ma.isMaskedArray(S) else np.ravel(S)
    return S


def _is_density_matrix(S):
    """S of shape (N, p, p), or (N, p) with N, p > 1 (a diagonal density
    matrix); masked samples stay SISO."""
    if np.ma.isMaskedArray(S):
        return False
    shape = np.shape(S)
    return len(shape) >= 3 or (len(shape) == 2 and shape[1] > 1)


def _matrix(omega, S, *, siso_only, **kwargs):
    """A p x p density matrix (S of shape (N, p, p), or (N, p) for a
    diagonal one): :func:`fit_matrix_spectrum`."""
    from .multivariable import fit_matrix_spectrum

    shape = np.shape(S)
    if len(shape) > 3 or (len(shape) == 3 and shape[1] != shape[2]):
        raise ValueError(
            "S must have shape (N,) (a spectrum), (N, p, p) (a density "
            f"matrix per frequency) or (N, p) (its diagonal), got shape {shape}")
    for name, value in siso_only.items():
        default = _SISO_DEFAULTS[name]
        also = _MATRIX_ALSO.get(name, ())
        if not (value is default or (isinstance(value, str) and value == default)
                or (name == "s_pi" and value == default)
                or any(value is a or (isinstance(value, str) and value == a)
                       for a in also)):
            allowed = ", ".join(repr(a) for a in (default,) + also)
            raise ValueError(
                f"{name}={value!r} is not available for p x p spectra (S of "
                f"shape {np.shape(S)}): expected {allowed}")
    if siso_only["relocate"] is False:
        kwargs["relocate"] = 0
    kwargs["extrapolation"] = siso_only["extrapolation"]
    return fit_matrix_spectrum(omega, S, **kwargs)


def _search(smp, opts, lam_n, pri, shared=None, run=True):
    """Basis, coefficients, positive summand, factor, and the decisions
    (:class:`OrderSearch`) for one prior, run unless `run` is False;
    `shared` holds the work the searches of one set of samples share."""
    notes = []
    basis = choose_basis(smp, pri.s_fit, lam_n, opts)
    est = estimate(smp, pri.s_fit, basis, lam_n, opts)
    pr = positive_summand(est, opts.positivity, notes, smp.w_scale,
                          smp.s_scale)
    red = factor_and_reduce(est, pr, opts.reduction, opts.positivity,
                            smp.w_scale, smp.s_scale)
    leak = _leakage(opts, smp, pri)
    by_likelihood = _by_likelihood(smp, opts, pri)
    scorer = Scorer(smp.w, smp.s, noisy=smp.noisy, leakage=leak[0],
                    bin_width=leak[1], detrend=leak[2],
                    dof=smp.dof if by_likelihood else None,
                    floor=smp.floor_level)
    if by_likelihood:
        search = LikelihoodSearch(red, smp, pri, opts, scorer, leak)
    else:
        search = OrderSearch(red, smp, pri, opts, scorer, leak,
                             can_relocate=(opts.basis is None and opts.relocate
                                           and opts.method == "lstsq"
                                           and opts.reduction == "stochastic"),
                             shared=shared)
    if run:
        search.run()
    search.notes = notes
    return search


def _by_likelihood(smp, opts, pri):
    """True if an estimate is fitted by its likelihood (:mod:`.evidence`):
    degrees of freedom known or read off, the default refinement, no
    explicit prior."""
    return smp.dof is not None and bool(opts.refine) and not pri.explicit


def paper_recipe():
    """Keyword arguments of the paper's Section V recipe, for :func:`fit_spectrum`.

    ``lam = 0.2``, FIR basis with ``M = 126``, 129/256-point DFT (34) after
    linear interpolation with ``S = 0`` at ``theta = pi``, balanced truncation
    of the summand (Step 3), no prior, no refinement, no extrapolation.  Positivity is left to
    the caller (the default fixes it, ``positivity='raise'`` is the bare
    algorithm).

    Examples
    --------
    >>> import warnings
    >>> w, S = gfs.road.road_example()
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     fit = gfs.fit_spectrum(w, S, order=8, **gfs.paper_recipe())
    >>> fit.order, fit.method, fit.reduction
    (8, 'dft', 'summand')

    The bare recipe's biproper filter stands far above the top of the band
    (no prior), and the variance check says so:

    >>> print(str(caught[0].message)[:58])
    the filter's variance over the data band, 0.0003655, is 1.
    """
    return dict(lam=0.2, basis=fir(126), method="dft", prior=None,
                reduction="summand", refine=False, extrapolation="free")


def shaping_filter(omega, S, **kwargs):
    """Shaping filter G(s) for spectrum samples: ``fit_spectrum(...).G``.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 40)
    >>> G = gfs.shaping_filter(w, (4 + w**2) / (1 + w**2), order=1)
    >>> isinstance(G, ct.TransferFunction), G.isctime()
    (True, True)
    """
    return fit_spectrum(omega, S, **kwargs).G
