"""The entry point: Algorithm 3 from spectrum samples to a shaping filter.

``fit_spectrum`` runs the steps in order, each in its own module:
``omega -> theta`` (:mod:`.bilinear`), basis (:mod:`.basis`), coefficients
(:mod:`.coefficients`), summand (:mod:`.summand`), balanced truncation
(:mod:`.reduction`), positivity (:mod:`.positivity`), spectral factor
(:mod:`.factor`), and back to continuous time (:mod:`.bilinear`).
"""

import functools
import operator

import numpy as np
import control as ct
from scipy.ndimage import median_filter

from .basis import OrthonormalBasis, fir, takenaka_malmquist
from .bilinear import (omega_to_theta, theta_to_omega, c2d_bilinear,
                       d2c_bilinear, poles_to_discrete, _check_lam)
from .coefficients import (lstsq_coefficients, dft_grid_size, dft_weights,
                           uniform_grid_samples, _dft_of_grid)
from .exceptions import NotPositiveRealError
from .factor import spectral_factor
from .positivity import (PositiveRealFit, enforce_positive_real,
                         is_positive_real, spectrum_minimum)
from .leakage import WINDOWS, dft_bin_width
from .placement import NOISY_DB, default_basis, find_resonances, noise_level
from .prior import (check_prior, decay_prior, relative_degree, _fit_gain,
                    _with_relative_degree)
from .reduction import (hankel_singular_values, _balance, _ct_balance,
                        _project, _stochastic_balance, _truncate_balanced)
from .refine import filter_from_roots, refine_filter
from .response import filter_spectrum, summand_spectrum
from .summand import spectral_summand

__all__ = ["SpectrumFit", "fit_spectrum", "shaping_filter", "paper_recipe",
           "default_lam"]

_METHODS = ("auto", "lstsq", "dft")


def _as_samples(omega, S):
    """Validate and sort the samples; returns (omega, real S)."""
    out = []
    for name, x in (("omega", omega), ("S", S)):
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
        if a.size == 0:
            raise ValueError(f"{name} must not be empty")
        if not np.all(np.isfinite(a)):
            bad = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(
                f"{name} must be finite, found {a[bad]} at index {bad}")
        out.append(a)
    w, s = out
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
    if not np.any(s != 0):
        raise ValueError("S is zero everywhere: there is no spectrum to fit")
    return w, s


def default_lam(omega):
    """Default scaling of the bilinear map: the geometric mean of the band.

    ``lam = sqrt(omega_min * omega_max)`` over the positive frequencies, so
    that ``theta = 2 arctan(omega / lam)`` spreads a log-spaced band
    symmetrically about ``pi/2`` ("in the order of the bandwidth", Section
    III).

    Examples
    --------
    >>> gfs.default_lam([0.01, 1.0, 100.0])
    1.0
    """
    w = np.asarray(omega, dtype=float)
    w = w[w > 0]
    if w.size == 0:
        raise ValueError("omega has no positive frequency to set lam from")
    return float(np.sqrt(w.min() * w.max()))


class SpectrumFit:
    """Result of :func:`fit_spectrum`.

    Attributes
    ----------
    G : control.TransferFunction
        Continuous-time shaping filter, stable and minimum phase;
        ``|G(j omega)|^2`` approximates the data.
    G_ss : control.StateSpace
        The same filter in state-space form (a series of first- and
        second-order sections, better conditioned than `G` at high order).
    Gd : control.StateSpace
        Its discrete-time image under the bilinear map (10).
    H : control.StateSpace
        Full spectral summand (25), ``len(basis)`` states, strictly positive
        real (after the positivity fix, if one was needed).
    H_raw : control.StateSpace
        The summand straight from the coefficient estimator.
    H_reduced : control.StateSpace
        The summand factored: `H` itself with ``reduction='stochastic'``,
        its balanced truncation with ``reduction='summand'``.
    hsv : ndarray
        Hankel singular values of `H`, descending.
    ssv : ndarray or None
        Stochastic singular values of the full-order factor
        (``reduction='stochastic'``).
    coefficients : ndarray
        ``[c_0, ..., c_M]`` of `H`.
    lam : float
        Scaling of the bilinear map.
    basis : OrthonormalBasis
    order : int
        Order of the fitted factor (of `G` unless an explicit prior adds its
        own states).
    method, weighting, reduction : str
        The options used.
    positivity : PositiveRealFit
        Whether and how the factored summand (`H_reduced`) was made strictly
        positive real (``positivity.scheme == 'none'``: it already was),
        and the exact minimum of its spectrum.
    refined : RefinedFilter or None
        The refinement step, with its objective before and after.
    prior : control.StateSpace or None
        The prior factor W divided out of the data (explicit, or
        ``(a/(s+a))^r`` for a detected relative degree r).
    relative_degree : int
        The relative degree detected with ``prior='auto'`` (0 otherwise).
    omega, S : ndarray
        The samples used (sorted; real part of S).
    theta : ndarray
        ``2 arctan(omega / lam)``.
    notes : list of str
        What the fit did beyond the plain algorithm, in words.

    Examples
    --------
    >>> w, S = gfs.road.road_example()
    >>> fit = gfs.fit_spectrum(w, S, order=4)
    >>> isinstance(fit, gfs.SpectrumFit), fit.G_ss.nstates, fit.relative_degree
    (True, 4, 1)
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    @property
    def Gd(self):
        """Discrete-time image of `G` under the bilinear map (10).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> fit.Gd.dt, bool(np.all(np.abs(fit.Gd.poles()) < 1))
        (True, True)
        """
        if "_Gd" not in self.__dict__:
            self._Gd = c2d_bilinear(self.G_ss, self.lam)
        return self._Gd

    @property
    def hsv(self):
        """Hankel singular values of the full summand `H`, descending.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> bool(np.all(np.diff(fit.hsv) <= 0)), fit.hsv.size == len(fit.basis)
        (True, True)
        """
        if self.__dict__.get("_hsv") is None:
            self._hsv = hankel_singular_values(self.H, input_normal=True)
        return self._hsv

    def __repr__(self):
        err = self.error_db()
        return (f"<SpectrumFit order={self.order} lam={self.lam:.4g} "
                f"basis={self.basis!r} method={self.method!r} "
                f"max|err|={np.max(np.abs(err)):.3g} dB over "
                f"{len(self.omega)} samples>")

    def spectrum(self, omega=None):
        """Fitted spectrum ``|G(j omega)|^2`` (default: at the samples).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> bool(abs(fit.spectrum([0.0])[0] - 4.0) < 1e-3)
        True
        """
        return filter_spectrum(self.G_ss, self.omega if omega is None else omega)

    def summand_spectrum(self, omega=None, *, reduced=False):
        """Spectrum ``2 Re H(e^{j theta})`` of the (full or reduced) summand.

        This is the estimate before factorization and reduction, eq. (24),
        times ``|W|^2`` when a prior W was divided out, so that it compares
        with the data.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> S = (4 + w**2) / (1 + w**2)
        >>> fit = gfs.fit_spectrum(w, S, order=1)
        >>> err_db = 10 * np.log10(fit.summand_spectrum() / S)
        >>> bool(np.max(np.abs(err_db)) < 0.1)
        True
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        H = self.H_reduced if reduced else self.H
        out = summand_spectrum(H, omega_to_theta(w, self.lam))
        return out if self.prior is None else out * filter_spectrum(self.prior, w)

    def plot(self, **kwargs):
        """Data and fitted spectrum, error in dB beneath; see :func:`plot_fit`.

        Returns the array of the two Axes.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> axs = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1).plot()
        >>> len(axs)
        2
        """
        from .plot import plot_fit

        return plot_fit(self, **kwargs)

    def error_db(self, omega=None, S=None):
        """Error ``10 log10(|G|^2 / S)`` in dB (default: at the samples).

        Samples with ``S <= 0`` (noise) give NaN.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> bool(np.max(np.abs(fit.error_db())) < 1e-6)
        True
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        s = self.S if S is None else np.asarray(S, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return 10.0 * np.log10(self.spectrum(w) / np.where(s > 0, s, np.nan))


_REDUCTIONS = ("auto", "stochastic", "summand")
_POSITIVITY = ("auto", "constrained", "lift", "raise")
_REFINE = ("auto", "lsq", "minimax", False, None)
_WEIGHTING = ("auto", "relative", "absolute", None)
_LEAKAGE = ("auto", None) + tuple(WINDOWS)
_FLOOR = 0.1      # positivity floor: -10 dB below the data envelope


def _reference(s):
    """Smooth positive version of the samples, for weights and floors."""
    ref = s.copy()
    pos = ref > 0
    if not np.any(pos):
        raise ValueError("S has no positive sample to fit")
    # non-positive (noise) samples take the nearest positive neighbour
    idx = np.flatnonzero(pos)
    near = idx[np.clip(np.searchsorted(idx, np.arange(ref.size)), 0,
                       idx.size - 1)]
    ref = np.where(pos, ref, ref[near])
    if ref.size >= 10:  # running median of 5 in log, against noisy weights
        ref = np.exp(median_filter(np.log(ref), size=5, mode="mirror"))
    return ref


def _floor_function(theta, ref):
    """``floor(t) = _FLOOR * envelope``: the data, interpolated in theta."""
    lr = np.log(ref)

    def floor(t):
        return _FLOOR * np.exp(np.interp(t, theta, lr))

    return floor


def _zpk(G):
    """Zeros, poles and gain of a biproper SISO StateSpace."""
    A, B, C = (np.asarray(m, dtype=float) for m in (G.A, G.B, G.C))
    D = float(np.asarray(G.D).item())
    return (np.linalg.eigvals(A - B @ C / D), np.linalg.eigvals(A), D)


def _mirror(roots):
    r = np.asarray(roots, dtype=complex)
    re = -np.maximum(np.abs(r.real), 1e-12 * np.maximum(np.abs(r), 1e-300))
    return re + 1j * r.imag


def _db_error(G, omega, S_ref):
    return 10.0 * np.log10(filter_spectrum(G, omega) / S_ref)


def fit_spectrum(omega, S, *, order=None, lam=None, basis=None, method="auto",
                 weighting="auto", prior="auto", positivity="auto",
                 reduction="auto", refine="auto", tol_db=1.0, relocate=True,
                 leakage="auto", detrend="constant", n_grid=None,
                 interpolation="linear", s_pi=0.0):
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
    S : array_like, shape (N,)
        Spectrum samples ``S(j omega) = |G(j omega)|^2``.  Complex samples
        are allowed (eq. 7): the imaginary part is treated as noise and only
        the real part is fitted; negative values from noise are allowed.
    order : int, optional
        Order of the filter (of the fitted factor when an explicit `prior`
        is given: ``G = prior * G_hat`` then has ``order + prior order``
        states).  Default: the smallest order whose reduced filter is
        within `tol_db` of the full-order fit over the data band.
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
        until the exact test passes (:func:`enforce_positive_real`); 'lift'
        raises ``c_0``; 'raise' raises :class:`NotPositiveRealError`.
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
        the RMS error, 'minimax' also the largest error; False: none.  On
        noisy samples (:func:`noise_level` above :data:`NOISY_DB` dB) every
        peak or notch of the refined filter spans at least sixteen sample
        spacings (``min_width=16``; a quarter otherwise), so that it fits
        the spectrum and not the bumps of the estimate (16 measured best of
        8, 16 and 32 on Welch estimates of split power-law and ISO 8608
        road profiles), except within a fifth of a decade of a peak or
        notch that stands ten noise levels out of the samples
        (:func:`find_resonances`), where a quarter is kept.
    tol_db : float
        Tolerance of the automatic order (``order=None``).
    relocate : bool
        With the default basis, least squares and ``reduction='stochastic'``,
        when the reduced model is more than `tol_db` from the data:
        add the poles of
        the reduced model to the basis, fit again and keep the new reduced
        model if it is closer to the data (one generalized-orthonormal-basis
        step, the paper's "prior knowledge" taken from a first fit).
    leakage : {'auto', None, 'hann', 'hamming', 'boxcar'}
        What the samples are, for the refinement.  None: values of the
        spectrum.  A window name: an FFT-based estimate (Welch, periodogram)
        with that window on the DFT grid ``omega_k = k d``; its lowest 32
        bins are compared with the estimate's expectation, the filter's
        spectrum seen through the window (:mod:`gfs_control.leakage`),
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
    w, s = _as_samples(omega, S)
    lam = default_lam(w) if lam is None else _check_lam(lam)
    for name, val, allowed in (("method", method, _METHODS),
                               ("weighting", weighting, _WEIGHTING),
                               ("positivity", positivity, _POSITIVITY),
                               ("reduction", reduction, _REDUCTIONS),
                               ("refine", refine, _REFINE),
                               ("leakage", leakage, _LEAKAGE)):
        if not any(val is a or (isinstance(val, str) and val == a)
                   for a in allowed):
            raise ValueError(f"{name} must be one of {allowed}, got {val!r}")
    if not (np.isfinite(tol_db) and tol_db > 0):
        raise ValueError(f"tol_db must be a positive number, got {tol_db=}")
    if detrend not in ("constant", None, False):
        raise ValueError(
            f"detrend must be 'constant' or None, got {detrend=!r}")
    bin_width = dft_bin_width(w)
    if leakage not in ("auto", None) and bin_width is None:
        raise ValueError(
            f"leakage={leakage!r} needs omega on a DFT grid k*d (an FFT "
            "estimate's bins); omega is not evenly spaced from 0")
    if basis is not None and not isinstance(basis, OrthonormalBasis):
        raise ValueError(
            f"basis must be an OrthonormalBasis (gfs.fir, gfs.laguerre, "
            f"gfs.kautz, gfs.takenaka_malmquist), got {type(basis).__name__}")
    if order is not None:
        try:
            order = operator.index(order)
        except TypeError:
            raise ValueError(f"order must be an integer, got {order=!r}") from None
        if order < 1:
            raise ValueError(f"order must be a positive integer, got {order=}")
        if basis is not None and order > len(basis):
            raise ValueError(
                f"order must not exceed the basis size M={len(basis)}, "
                f"got {order=}")
    if method == "dft" and not (basis is not None and basis.is_fir):
        raise ValueError(
            f"method='dft' needs an FIR basis (basis=gfs.fir(M)), got "
            f"basis={basis!r}")
    method = "lstsq" if method == "auto" else method
    if weighting == "auto":
        weighting = "relative"
    positivity = "constrained" if positivity == "auto" else positivity
    reduction = "stochastic" if reduction == "auto" else reduction
    refine = "lsq" if refine == "auto" else refine
    notes = []

    # Known factors: explicit prior, or the relative degree read off the data.
    W, r_auto = None, 0
    if isinstance(prior, str):
        if prior != "auto":
            raise ValueError(f"prior must be 'auto', None or a system, got {prior!r}")
        r_auto, slope = relative_degree(w, s)
        if r_auto:
            W = decay_prior(r_auto, lam)
            notes.append(f"data fall off like omega^{slope:.2f} at the top of "
                         f"the band: fitted with relative degree {r_auto}")
    elif prior is not None:
        W = check_prior(prior)
    s_fit = s if W is None else s / filter_spectrum(W, w)
    ref = _reference(s_fit)

    theta = omega_to_theta(w, lam)
    own_basis = basis is None
    requested = order
    if own_basis:
        basis = default_basis(w, lam, S=s_fit)
        if order is not None and order > len(basis):
            raise ValueError(
                f"order must not exceed the basis size M={len(basis)} "
                f"(set by the {w.size} samples), got {order=}")
    if method == "lstsq":
        if w.size < len(basis) + 1:
            raise ValueError(
                f"least squares needs at least M+1={len(basis) + 1} samples "
                f"for this basis, got {w.size}; use a smaller basis or "
                "method='dft'")
        th_ls, s_ls = theta, s_fit
        wt = 1.0 / ref if weighting == "relative" else None
        c = lstsq_coefficients(basis, th_ls, s_ls, wt)
    else:
        # Section V: the samples on the uniform grid, then eq. (34); the grid
        # values are also the data of a constrained fit, if one is needed.
        K = dft_grid_size(len(basis)) if n_grid is None else int(n_grid)
        s_ls = uniform_grid_samples(theta, s_fit, K, kind=interpolation,
                                    s_pi=s_pi)
        c = _dft_of_grid(s_ls, len(basis))
        th_ls = np.pi * np.arange(K + 1) / K
        wt = dft_weights(K)
    H_raw = spectral_summand(basis, c)
    floor = _floor_function(theta, ref)
    margin = 1e-3 * _FLOOR * ref.min()

    def make_pr(b, c0):
        """Positivity policy applied to the summand of basis b, coefs c0."""
        Hc = spectral_summand(b, c0)
        if is_positive_real(Hc, floor=margin):
            return PositiveRealFit(np.asarray(c0), Hc, None, 0, "none")
        m = spectrum_minimum(Hc)
        where = float(theta_to_omega(m.theta, lam))
        if positivity == "raise":
            raise NotPositiveRealError(
                f"the spectral summand is not strictly positive real: its "
                f"spectrum reaches {m.value:.4g} at theta={m.theta:.6g} rad "
                f"(omega={where:.6g}); use positivity='constrained' or "
                "'lift' to enforce it",
                min_value=m.value, theta=m.theta, omega=where)
        fix = enforce_positive_real(b, th_ls, s_ls, floor, weights=wt,
                                    scheme=positivity, coefficients=c0,
                                    margin=margin)
        notes.append(
            f"summand not strictly positive real (min {m.value:.3g} at "
            f"omega={where:.4g}); fixed by {fix.scheme!r} in {fix.rounds} "
            "round(s)")
        return fix

    ssv = None
    if reduction == "summand":
        # The paper's order: truncate the summand (Step 3), then test and if
        # need be fix positivity of the truncated one only (Step 4).
        H = H_raw
        parts = _balance(H, input_normal=True)
        hsv = parts[0]
        if order is None:
            order = int(max(1, min(20, np.sum(hsv > 1e-3 * hsv[0]))))
            notes.append(f"order {order} chosen from the Hankel singular values")
        rank = int(np.sum(hsv > hsv[0] * 1e3 * np.finfo(float).eps * len(hsv)))
        order = min(order, rank)
        Hr = H if order == len(basis) else _truncate_balanced(H, parts, order)
        pr = PositiveRealFit(None, Hr, None, 0, "none")
        if not is_positive_real(Hr, floor=margin):
            pb = takenaka_malmquist(np.linalg.eigvals(Hr.A))
            notes.append("the truncated summand is not strictly positive "
                         "real: refitted on its own poles")
            pr = make_pr(pb, lstsq_coefficients(pb, th_ls, s_ls, wt))
            Hr = pr.H
        G_hat = d2c_bilinear(spectral_factor(Hr, check=False), lam)
    else:
        def stage(b, c0):
            """Full-order factor of the PR summand, stochastically balanced."""
            pr_ = make_pr(b, c0)
            G_full = d2c_bilinear(spectral_factor(pr_.H, check=False), lam)
            try:
                bal = _stochastic_balance(G_full)
            except (np.linalg.LinAlgError, ValueError):
                # a spectral zero (nearly) on the axis: no stochastic
                # balancing; ordinary balanced truncation keeps stability and
                # mirroring the zeros restores minimum phase (|G| unchanged)
                bal = _ct_balance(G_full)
                notes.append("stochastic balancing failed (spectrum nearly "
                             "zero somewhere): ordinary balanced truncation "
                             "of the factor used")
            nmax = int(np.sum(bal[1] > 1e3 * np.finfo(float).eps * len(bal[1])))
            return pr_, G_full, bal, nmax

        def truncate(G_full, bal, n):
            abcd, sv, Lc, Lo, U, Vt = bal
            return G_full if n >= len(sv) else _project(abcd, Lc, Lo, U, sv,
                                                        Vt, n)

        pr, G_full, bal, nmax = stage(basis, c)
        if order is None:
            S_full = filter_spectrum(G_full, w)
            for n in range(1, nmax + 1):
                err = _db_error(truncate(G_full, bal, n), w, S_full)
                if np.max(np.abs(err)) <= tol_db:
                    break
            order = n
            notes.append(f"order {order}: the smallest within tol_db={tol_db} "
                         "dB of the full-order fit")
        if order > nmax:
            notes.append(f"order {order} lowered to {nmax}, the numerical "
                         "rank of the factor")
            order = nmax
        G_hat = (truncate(G_full, bal, order) if order else
                 ct.ss([], [], [], G_full.D))
        can_relocate = (own_basis and relocate and method == "lstsq"
                        and 0 < order < len(basis))
        e1 = np.abs(_db_error(G_hat, w, ref)).max() if can_relocate else 0.0
        if can_relocate and e1 > tol_db:
            # GOBF step: the reduced model's poles join the basis, refit.
            pz = poles_to_discrete(np.linalg.eigvals(G_hat.A), lam)
            b2 = takenaka_malmquist(np.r_[basis.poles, pz])
            if w.size >= len(b2) + 1 and np.all(np.abs(pz) < 1):
                try:
                    c2 = lstsq_coefficients(b2, th_ls, s_ls, wt)
                    pr2, G2, bal2, nmax2 = stage(b2, c2)
                except (ValueError, np.linalg.LinAlgError):
                    nmax2 = 0
                if nmax2 >= order:
                    G_hat2 = truncate(G2, bal2, order)
                    e2 = np.abs(_db_error(G_hat2, w, ref)).max()
                    if e2 < e1:
                        basis, pr, G_hat, bal = b2, pr2, G_hat2, bal2
                        notes.append(
                            f"basis relocated with the poles of the order-"
                            f"{order} model ({e1:.3g} -> {e2:.3g} dB)")
        H = pr.H
        hsv = None  # computed on first use (SpectrumFit.hsv)
        ssv = bal[1]
        Hr = H

    # Back to one filter: zeros, poles, gain.
    z, p, k = _zpk(G_hat)
    # |G(j omega)| is unchanged by mirroring a root into the left half-plane;
    # truncation can leave one on the axis up to rounding.
    z, p = _mirror(z), _mirror(p)
    if r_auto:
        z, p = _with_relative_degree(z, p, r_auto, requested or order, lam)
        k = _fit_gain(z, p, w, s)
        target = s
    elif W is not None:
        target = s_fit
    else:
        target = s
    refined = None
    if refine:
        pos = target > 0
        noisy = noise_level(w[pos], target[pos]) > NOISY_DB
        if leakage == "auto":
            leakage = ("hann" if noisy and bin_width is not None
                       and (W is None or r_auto) else None)
        if leakage is not None:
            notes.append(f"refined against the expected {leakage!r}-window "
                         f"estimate at its lowest bins (bin width "
                         f"{bin_width:.4g})")
        @functools.cache
        def features():  # peaks and notches, found once
            return (find_resonances(w[pos], target[pos]),
                    find_resonances(w[pos], 1.0 / target[pos]))

        min_width = 0.25
        if noisy:
            # no narrow peak or notch on noise, except at the resonances
            # that stand ten noise levels out of the estimate
            found = np.r_[features()[0], features()[1]]
            min_width = np.full(w.size, 16.0)
            for q in found:
                near = np.abs(np.log(w / abs(q))) <= 0.2 * np.log(10.0)
                min_width[near] = 0.25
            notes.append("noisy samples: peaks and notches of the refined "
                         "filter span at least 16 sample spacings" +
                         (f", except within a fifth of a decade of the "
                          f"{found.size} resonance(s) found" if found.size
                          else ""))

        refined = refine_filter(z, p, k, w, target, objective=refine,
                                features=features, leakage=leakage,
                                bin_width=bin_width, detrend=detrend,
                                min_width=min_width)
        z, p, k = refined.zeros, refined.poles, refined.gain
    if W is not None and not r_auto:
        wz, wp, wk = _zpk_tf(W)
        z, p, k = np.r_[z, wz], np.r_[p, wp], k * wk
    G, G_ss = filter_from_roots(z, p, k)
    if np.any(np.real(p) >= 0) or np.any(np.real(z) >= 0):
        raise RuntimeError(  # cannot happen by construction: never silent
            "internal error: the filter is not stable and minimum phase")
    return SpectrumFit(G=G, G_ss=G_ss, H=H, H_raw=H_raw, H_reduced=Hr,
                       _hsv=hsv, ssv=ssv,
                       coefficients=c if reduction == "summand" else pr.coefficients,
                       lam=lam, basis=basis, order=order, method=method,
                       weighting=weighting, reduction=reduction,
                       positivity=pr, refined=refined, prior=W,
                       relative_degree=r_auto, omega=w, S=s, theta=theta,
                       notes=notes)


def _zpk_tf(W):
    Ws = ct.ss(W)
    z = ct.zeros(Ws)
    p = Ws.poles()
    tf = ct.tf(Ws)
    num, den = np.trim_zeros(tf.num[0][0], "f"), tf.den[0][0]
    return z, p, float(num[0] / den[0])


def paper_recipe():
    """Keyword arguments of the paper's Section V recipe, for :func:`fit_spectrum`.

    ``lam = 0.2``, FIR basis with ``M = 126``, 129/256-point DFT (34) after
    linear interpolation with ``S = 0`` at ``theta = pi``, balanced truncation
    of the summand (Step 3), no prior, no refinement.  Positivity is left to
    the caller (the default fixes it, ``positivity='raise'`` is the bare
    algorithm).

    Examples
    --------
    >>> w, S = gfs.road.road_example()
    >>> fit = gfs.fit_spectrum(w, S, order=8, **gfs.paper_recipe())
    >>> fit.order, fit.method, fit.reduction
    (8, 'dft', 'summand')
    """
    return dict(lam=0.2, basis=fir(126), method="dft", prior=None,
                reduction="summand", refine=False)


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
