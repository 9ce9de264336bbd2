"""The stages of :func:`fit_spectrum` between the samples and the result.

Each stage is a function of plain data with one decision to make:

===========================  ===============================================
:func:`check_options`        the options, validated (no numerics)
:func:`choose_basis`         the default basis or the user's
:func:`estimate`             coefficients on the basis: least squares or DFT
:func:`positive_summand`     a strictly positive-real summand (and which fix)
:func:`factor_and_reduce`    the Riccati factor and its truncations
:func:`assemble`             the filters of a given order, prior put back
:func:`refine_stage`         the dB refinement of one candidate
===========================  ===============================================

All of them work in normalized units (:mod:`.samples`); candidates travel as
:class:`Roots`, and every comparison between candidates is made by one
:class:`Scorer` on the filter that would be returned.
"""

import operator
from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import median_filter

from .basis import OrthonormalBasis, takenaka_malmquist
from .bilinear import (
    _check_lam,
    d2c_bilinear,
    omega_to_theta,
    poles_to_discrete,
    theta_to_omega,
)
from .coefficients import (
    _dft_of_grid,
    dft_grid_size,
    dft_weights,
    lstsq_coefficients,
    uniform_grid_samples,
)
from ..exceptions import NotPositiveRealError
from .factor import spectral_factor
from .leakage import WINDOWS
from .placement import default_basis, find_resonances
from .positivity import (
    PositiveRealFit,
    enforce_positive_real,
    is_positive_real,
    spectrum_minimum,
)
from .prior import _with_relative_degree
from .reduction import (
    _balance,
    _ct_balance,
    _project_arrays,
    _stochastic_balance,
    _truncate_balanced,
)
from .refine import refine_filter
from .score import Roots

__all__ = [
    "Estimate",
    "FitOptions",
    "Reduced",
    "assemble",
    "check_lam",
    "check_options",
    "choose_basis",
    "estimate",
    "factor_and_reduce",
    "format_omega",
    "noisy_min_width",
    "positive_summand",
    "refine_stage",
]

_METHODS = ("auto", "lstsq", "dft")
_REDUCTIONS = ("auto", "stochastic", "summand")
_POSITIVITY = ("auto", "constrained", "lift", "raise")
_REFINE = ("auto", "lsq", "minimax", False, None)
_WEIGHTING = ("auto", "relative", "absolute", None)
_LEAKAGE = ("auto", None) + tuple(WINDOWS)
_INTERPOLATION = ("linear", "cubic")
_FLOOR = 0.1      # positivity floor: -10 dB below the data envelope
_LAM_DECADES = 6  # how far lam may lie from the band


@dataclass(frozen=True)
class FitOptions:
    """The options of :func:`fit_spectrum`, validated, 'auto' resolved where
    it does not depend on the data."""

    order: int | None
    lam: float | None
    basis: OrthonormalBasis | None
    method: str
    weighting: str | None
    prior: object
    positivity: str
    reduction: str
    refine: str | bool
    tol_db: float
    relocate: bool
    leakage: str | None
    detrend: str | None
    n_grid: int | None
    interpolation: str
    s_pi: float | None
    cycles: bool = False
    onesided: bool = True
    extrapolation: str = "auto"
    floor: object = "auto"


def _one_of(name, val, allowed):
    if not any(val is a or (isinstance(val, str) and val == a)
               for a in allowed):
        raise ValueError(f"{name} must be one of {allowed}, got {name}={val!r}")


def _integer(name, value, low):
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be an integer, got {name}={value!r}")
    try:
        value = operator.index(value)
    except TypeError:
        raise ValueError(
            f"{name} must be an integer, got {name}={value!r}") from None
    if value < low:
        what = "a positive integer" if low == 1 else f"an integer >= {low}"
        raise ValueError(f"{name} must be {what}, got {name}={value}")
    return value


def _real(name, value):
    if isinstance(value, (bool, np.bool_, str, bytes)) or np.ndim(value) != 0 \
            or np.iscomplexobj(value):
        raise ValueError(f"{name} must be a real number, got {name}={value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a real number, got {name}={value!r}") from None


def check_options(*, order=None, lam=None, basis=None, method="auto",
                  weighting="auto", prior="auto", positivity="auto",
                  reduction="auto", refine="auto", tol_db=1.0, relocate=True,
                  leakage="auto", detrend="constant", n_grid=None,
                  interpolation="linear", s_pi=0.0, cycles=False,
                  onesided=True, extrapolation="auto", floor="auto"):
    """Validate the options of :func:`fit_spectrum` (no look at the data).

    Returns
    -------
    FitOptions

    Raises
    ------
    ValueError
        Naming the option, what was expected and what was found.

    Examples
    --------
    >>> gfs.algorithm.check_options(order=True)
    Traceback (most recent call last):
    ...
    ValueError: order must be an integer, got order=True
    >>> gfs.algorithm.check_options().method
    'lstsq'
    """
    for name, val, allowed in (("method", method, _METHODS),
                               ("weighting", weighting, _WEIGHTING),
                               ("positivity", positivity, _POSITIVITY),
                               ("reduction", reduction, _REDUCTIONS),
                               ("refine", refine, _REFINE),
                               ("leakage", leakage, _LEAKAGE),
                               ("interpolation", interpolation,
                                _INTERPOLATION),
                               ("extrapolation", extrapolation,
                                ("auto", "flat", "free"))):
        _one_of(name, val, allowed)
    if detrend not in ("constant", None, False):
        raise ValueError(
            f"detrend must be 'constant' or None, got {detrend=!r}")
    tol = _real("tol_db", tol_db)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol_db must be a positive number, got {tol_db=!r}")
    for name, flag in (("relocate", relocate), ("cycles", cycles),
                       ("onesided", onesided)):
        if not isinstance(flag, (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {name}={flag!r}")
    if lam is not None:
        lam = _check_lam(lam)
    if basis is not None and not isinstance(basis, OrthonormalBasis):
        raise ValueError(
            f"basis must be an OrthonormalBasis (gfs.fir, gfs.laguerre, "
            f"gfs.kautz, gfs.takenaka_malmquist), got {type(basis).__name__}")
    if order is not None:
        order = _integer("order", order, 1)
        if basis is not None and order > len(basis):
            raise ValueError(
                f"order must not exceed the basis size M={len(basis)}, "
                f"got {order=}")
    if method == "dft" and not (basis is not None and basis.is_fir):
        raise ValueError(
            f"method='dft' needs an FIR basis (basis=gfs.fir(M)), got "
            f"basis={basis!r}")
    if n_grid is not None:
        n_grid = _integer("n_grid", n_grid, 2)
        if basis is not None and n_grid < len(basis) + 1:
            raise ValueError(
                f"n_grid must be at least M + 1 = {len(basis) + 1}, got "
                f"{n_grid=}")
    if s_pi is not None:
        s_pi = _real("s_pi", s_pi)
        if not (np.isfinite(s_pi) and s_pi >= 0):
            raise ValueError(
                f"s_pi must be a finite number >= 0 (a spectrum value) or "
                f"None, got {s_pi=!r}")
    if not (floor is None or (isinstance(floor, str) and floor == "auto")):
        value = _real("floor", floor) if not isinstance(floor, str) else None
        if value is None or not 0 < value < 1:
            raise ValueError(
                "floor must be 'auto', None or a number in (0, 1) (relative "
                f"to the peak of S), got {floor=!r}")
        floor = value
    return FitOptions(
        order=order, lam=lam, basis=basis,
        method="lstsq" if method == "auto" else method,
        weighting="relative" if weighting == "auto" else weighting,
        prior=prior,
        positivity="constrained" if positivity == "auto" else positivity,
        reduction="stochastic" if reduction == "auto" else reduction,
        refine="lsq" if refine == "auto" else refine,
        tol_db=tol, relocate=bool(relocate), leakage=leakage,
        detrend=detrend or None, n_grid=n_grid, interpolation=interpolation,
        s_pi=s_pi, cycles=bool(cycles), onesided=bool(onesided),
        extrapolation=("free" if extrapolation == "auto" and method == "dft"
                       else extrapolation),
        floor=floor)


def check_lam(lam, samples):
    """The normalized `lam`: default the band's geometric mean, else the
    user's, which must lie within six decades of the band.

    Examples
    --------
    >>> smp = gfs.algorithm.prepare_samples(np.logspace(-1, 1, 9), np.ones(9))
    >>> gfs.algorithm.check_lam(None, smp), gfs.algorithm.check_lam(2.0, smp)
    (1.0, 2.0)
    """
    w = samples.w[samples.w > 0]
    if lam is None:
        return float(np.sqrt(w[0]) * np.sqrt(w[-1]))
    lam_n = lam / samples.w_scale
    lo, hi = w[0] * 10.0 ** -_LAM_DECADES, w[-1] * 10.0 ** _LAM_DECADES
    if not lo <= lam_n <= hi:
        band = (w[0] * samples.w_scale, w[-1] * samples.w_scale)
        raise ValueError(
            f"lam must lie within {_LAM_DECADES} decades of the band "
            f"[{band[0]:.4g}, {band[1]:.4g}] rad/unit (the bilinear map would "
            f"squeeze every sample to theta near {'0' if lam_n > hi else 'pi'}"
            f"), got {lam=!r}; the default is sqrt(omega_min omega_max)")
    return lam_n


def choose_basis(samples, s_fit, lam, opts):
    """The user's basis, or :func:`default_basis` placed from the data.

    The default has 4 real poles per decade of band; a requested order
    above that (a narrow band) gets denser poles, ``order + 2`` over the
    band, as far as the samples allow (half their number).

    Examples
    --------
    >>> w = np.arange(40, 301) / 100               # less than a decade
    >>> smp = gfs.algorithm.prepare_samples(w, 1 / (1 + w**2))
    >>> len(gfs.algorithm.choose_basis(smp, smp.s, 1.0, gfs.algorithm.check_options(order=8)))
    10
    """
    if opts.basis is not None:
        return opts.basis
    basis = default_basis(samples.w, lam, S=s_fit)
    if opts.order is not None and opts.order + 2 > len(basis):
        w = samples.w[samples.w > 0]
        decades = max(np.log10(w[-1] / w[0]), 1e-3)
        basis = default_basis(samples.w, lam, S=s_fit,
                              per_decade=(opts.order + 2) / decades)
    if opts.order is not None and opts.order > len(basis):
        raise ValueError(
            f"order must not exceed the basis size M={len(basis)}, half the "
            f"{samples.w.size} samples, got order={opts.order}")
    return basis


def _reference(s):
    """Smooth positive version of the samples, for weights and floors."""
    ref = s.copy()
    pos = ref > 0
    # non-positive (noise) samples take the nearest positive neighbour
    idx = np.flatnonzero(pos)
    near = idx[np.clip(np.searchsorted(idx, np.arange(ref.size)), 0,
                       idx.size - 1)]
    ref = np.where(pos, ref, ref[near])
    if ref.size >= 10:  # running median of 5 in log, against noisy weights
        ref = np.exp(median_filter(np.log(ref), size=5, mode="mirror"))
    return ref


@dataclass(frozen=True)
class Estimate:
    """Coefficients of the spectrum on a basis, and the problem they solve.

    Attributes
    ----------
    basis : OrthonormalBasis
    coefficients : ndarray
    theta : ndarray
        Angles of the samples.
    th_ls, s_ls, weights : ndarray
        The least-squares problem (samples, or the DFT grid).
    ref : ndarray
        Smooth positive version of the fitted samples (floors, weights).
    lam : float
        Normalized scaling of the bilinear map.
    method : str
    """

    basis: OrthonormalBasis
    coefficients: np.ndarray
    theta: np.ndarray
    th_ls: np.ndarray
    s_ls: np.ndarray
    weights: np.ndarray | None
    ref: np.ndarray
    lam: float
    method: str

    def floor(self, t):
        """``_FLOOR x`` the data envelope, interpolated in theta."""
        return _FLOOR * np.exp(np.interp(t, self.theta, np.log(self.ref)))

    @property
    def margin(self):
        return 1e-3 * _FLOOR * float(self.ref.min())

    def on_basis(self, basis):
        """The same least-squares problem on another basis."""
        c = lstsq_coefficients(basis, self.th_ls, self.s_ls, self.weights)
        return replace(self, basis=basis, coefficients=c)


def estimate(samples, s_fit, basis, lam, opts):
    """The coefficients stage: least squares (26) or the inverse DFT (34)."""
    theta = omega_to_theta(samples.w, lam)
    ref = _reference(s_fit)
    M = len(basis)
    if opts.method == "lstsq":
        if s_fit.size < M + 1:
            raise ValueError(
                f"least squares needs at least M+1={M + 1} samples for this "
                f"basis, got {s_fit.size}; use a smaller basis or "
                "method='dft'")
        wt = 1.0 / ref if opts.weighting == "relative" else None
        c = lstsq_coefficients(basis, theta, s_fit, wt)
        return Estimate(basis, c, theta, theta, s_fit, wt, ref, lam, "lstsq")
    # Section V: the samples on the uniform grid, then eq. (34); the grid
    # values are also the data of a constrained fit, if one is needed.
    K = dft_grid_size(M) if opts.n_grid is None else opts.n_grid
    if K < M + 1:
        raise ValueError(f"n_grid must be at least M + 1 = {M + 1}, got n_grid={K}")
    s_pi = None if opts.s_pi is None else opts.s_pi / samples.s_scale
    s_ls = uniform_grid_samples(theta, s_fit, K, kind=opts.interpolation,
                                s_pi=s_pi)
    c = _dft_of_grid(s_ls, M)
    th_ls = np.pi * np.arange(K + 1) / K
    return Estimate(basis, c, theta, th_ls, s_ls, dft_weights(K), ref, lam,
                    "dft")


def format_omega(theta, lam, w_scale=1.0):
    """A point of the circle as a frequency for notes: ``'omega = 3.2
    rad/unit'``, or ``'omega = inf'`` at ``theta = pi``.

    Examples
    --------
    >>> gfs.algorithm.format_omega(np.pi, 1.0), gfs.algorithm.format_omega(np.pi / 2, 2.0)
    ('ω = ∞', 'ω = 2 rad/unit')
    """
    if theta >= np.pi * (1.0 - 1e-9):
        return "ω = ∞"
    return f"ω = {float(theta_to_omega(theta, lam)) * w_scale:.4g} rad/unit"


def positive_summand(est, positivity, notes, w_scale=1.0, s_scale=1.0,
                     context=""):
    """The positivity stage: a strictly positive-real summand.

    'constrained' falls back to 'lift' (which always succeeds) when the
    exchange finds no positive-real summand; 'raise' raises.
    """
    from .summand import spectral_summand

    basis, c = est.basis, est.coefficients
    H = spectral_summand(basis, c)
    margin = est.margin
    if is_positive_real(H, floor=margin):
        return PositiveRealFit(np.asarray(c), H, None, 0, "none")
    m = spectrum_minimum(H)
    where = format_omega(m.theta, est.lam, w_scale)
    if positivity == "raise":
        low = m.value * s_scale   # in the units of S
        what = (f"reaches {low:.4g}" if m.value <= 0 else
                f"falls to {low:.4g}, below the margin "
                f"{margin * s_scale:.3g} that keeps Riccati (30) well "
                "conditioned,")
        raise NotPositiveRealError(
            f"the spectral summand is not strictly positive real: its "
            f"spectrum {what} at theta={m.theta:.6g} rad ({where}); use "
            "positivity='constrained' (the default) or 'lift' to enforce "
            "it, or a denser basis (per_decade of gfs.algorithm.default_basis)",
            min_value=low, theta=m.theta,
            omega=float(theta_to_omega(m.theta, est.lam)) * w_scale)
    how = ""
    try:
        fix = enforce_positive_real(basis, est.th_ls, est.s_ls, est.floor,
                                    weights=est.weights, scheme=positivity,
                                    coefficients=c, margin=margin)
    except (NotPositiveRealError, ValueError):
        fix = enforce_positive_real(basis, est.th_ls, est.s_ls, est.floor,
                                    weights=est.weights, scheme="lift",
                                    coefficients=c, margin=margin)
        how = f" ({positivity!r} did not converge)"
    notes.append(
        f"{context}summand not strictly positive real (its spectrum reaches "
        f"{m.value * s_scale:.3g} at {where}); fixed by {fix.scheme!r}{how}")
    return fix


class Reduced:
    """The factor-and-reduce stage: the Riccati factor and its truncations.

    ``reduction='stochastic'``: the factor of the full summand (30)-(32),
    mapped to continuous time, then balanced stochastic truncation to any
    order (:meth:`g_hat`).  ``'summand'``: the paper's Step 3, the summand
    truncated first, made positive real again if needed, then factored.

    Attributes
    ----------
    estimate : Estimate
    pr : PositiveRealFit
        The factored full summand (stochastic) or the full summand
        (summand), positive real.
    nmax : int
        The largest order available (numerical rank).
    ssv : ndarray or None
        Stochastic singular values (stochastic reduction).
    notes : list of str
    """

    def __init__(self, est, pr, reduction, positivity, w_scale=1.0,
                 s_scale=1.0):
        self.estimate, self.pr, self.reduction = est, pr, reduction
        self.positivity, self.w_scale = positivity, w_scale
        self.s_scale = s_scale
        self.notes, self._cache = [], {}
        self.ssv = None
        eps = 1e3 * np.finfo(float).eps
        if reduction == "summand":
            self._parts = _balance(pr.H, input_normal=True)
            hsv = self._parts[0]
            self.nmax = max(1, int(np.sum(hsv > hsv[0] * eps * len(hsv))))
            self.hsv = hsv
            return
        self.hsv = None
        Gd = None
        for lift in (0.0, 1e1, 1e3, 1e5):
            if lift:
                # positive real by the exact test, yet Riccati (30) fails
                # (a summand at the edge of conditioning): lift it clear
                pr = enforce_positive_real(
                    est.basis, est.th_ls, est.s_ls, est.floor,
                    weights=est.weights, scheme="lift",
                    coefficients=self.pr.coefficients,
                    margin=lift * est.margin)
            try:
                Gd = spectral_factor(pr.H, check=False)
                break
            except NotPositiveRealError:
                continue
        if Gd is None:
            raise NotPositiveRealError(
                "Riccati equation (30) has no stabilizing solution for the "
                "summand, even lifted 1e5 times the margin (its coefficients "
                f"reach {np.max(np.abs(self.pr.coefficients)):.3g} × the data "
                "scale: an ill-conditioned fit); if S spans a very wide range, "
                "fit it above a floor relative to its peak, e.g. floor=1e-6")
        if pr is not self.pr:
            self.pr = pr
            self.notes.append("Riccati (30) failed on the positive-real "
                              "summand: lifted it (scheme 'lift')")
        G_full = d2c_bilinear(Gd, est.lam)
        try:
            self._bal = _stochastic_balance(G_full)
        except (np.linalg.LinAlgError, ValueError):
            # a spectral zero (nearly) on the axis: ordinary balanced
            # truncation keeps stability, mirroring restores minimum phase
            self._bal = _ct_balance(G_full)
            self.notes.append("stochastic balancing failed (spectrum nearly "
                              "zero somewhere): ordinary balanced truncation "
                              "of the factor used")
        self.G_full = G_full
        sv = self._bal[1]
        self.ssv = sv
        self.nmax = int(np.sum(sv > eps * len(sv)))

    def g_hat(self, n):
        """The order-n factor ``G_hat`` as normalized continuous-time Roots,
        with the summand that was factored (positive real)."""
        n = int(min(n, self.nmax))
        if n not in self._cache:
            self._cache[n] = (self._summand_path(n) if self.reduction ==
                              "summand" else self._stochastic_path(n))
        return self._cache[n]

    def _stochastic_path(self, n):
        abcd, sv, Lc, Lo, U, Vt = self._bal
        if n >= len(sv):
            A, B, C, D = abcd
        else:
            A, B, C, D = _project_arrays(abcd, Lc, Lo, U, sv, Vt, n)
        return _roots_of(A, B, C, D), self.pr.H

    def _summand_path(self, n):
        est, H = self.estimate, self.pr.H
        Hr = H if n >= H.nstates else _truncate_balanced(H, self._parts, n)
        if not is_positive_real(Hr, floor=est.margin):
            pb = takenaka_malmquist(np.linalg.eigvals(Hr.A))
            self.notes.append(
                "the truncated summand is not strictly positive real: "
                "refitted on its own poles")
            pr = positive_summand(est.on_basis(pb), self.positivity,
                                  self.notes, self.w_scale, self.s_scale,
                                  "truncated ")
            Hr = pr.H
        Gd = spectral_factor(Hr, check=False)
        G = d2c_bilinear(Gd, est.lam)
        return _roots_of(G.A, G.B, G.C, G.D), Hr


def _mirror(roots):
    """Roots mirrored into the open left half-plane (|G(j omega)| is
    unchanged); truncation can leave one on the axis up to rounding."""
    r = np.asarray(roots, dtype=complex)
    re = -np.maximum(np.abs(r.real), 1e-12 * np.maximum(np.abs(r), 1e-300))
    return re + 1j * r.imag


def _roots_of(A, B, C, D):
    """Roots of a biproper SISO realization (D != 0)."""
    A, B, C = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C))
    d = float(np.asarray(D).item())
    if A.size == 0:
        return Roots([], [], abs(d))
    return Roots(_mirror(np.linalg.eigvals(A - B @ C / d)),
                 _mirror(np.linalg.eigvals(A)), abs(d))


def factor_and_reduce(est, pr, reduction, positivity, w_scale=1.0,
                      s_scale=1.0):
    """The factor-and-reduce stage; see :class:`Reduced`."""
    return Reduced(est, pr, reduction, positivity, w_scale, s_scale)


def relocated(reduced, g_hat, samples, positivity):
    """One generalized-orthonormal-basis step: the poles of an order-n
    ``G_hat`` join the basis and the fit is made again (None if it cannot
    be)."""
    est = reduced.estimate
    pz = poles_to_discrete(g_hat.poles, est.lam)
    if not np.all(np.abs(pz) < 1):
        return None
    b2 = takenaka_malmquist(np.r_[est.basis.poles, pz])
    if samples.w.size < len(b2) + 1:
        return None
    try:
        est2 = est.on_basis(b2)
        notes = []
        pr2 = positive_summand(est2, positivity, notes, reduced.w_scale,
                               reduced.s_scale, "relocated basis: ")
        red2 = factor_and_reduce(est2, pr2, reduced.reduction, positivity,
                                 reduced.w_scale, reduced.s_scale)
    except (ValueError, np.linalg.LinAlgError):
        return None
    red2.notes[:0] = notes
    return red2 if red2.nmax >= g_hat.order else None


def assemble(g_hat, prior, n, scorer):
    """The filters of order n from ``G_hat``: the prior put back.

    With a detected relative degree r, the constructions are scored:
    ``G_hat``'s r zeros nearest ``-lam`` removed (they were needed only
    because of the division), the same with ``r - 1`` or ``r + 1`` zeros
    (the slope at the top of the band may not be final), or ``G_hat`` of
    order ``n - r`` times the prior.  Pole-zero pairs that cancel are
    removed.  ``g_hat(m)`` returns the order-m ``G_hat`` Roots.

    Returns
    -------
    list of Roots
        Normalized, of the whole filter: the plain construction (the
        detected relative degree by removing zeros) first, then the best of
        each relative degree, best first.
    """
    if prior.roots is None:
        out = [g_hat(n)]
    elif prior.explicit:  # W G_hat, n states besides W's
        g = g_hat(n)
        out = [Roots(np.r_[g.zeros, prior.roots.zeros],
                     np.r_[g.poles, prior.roots.poles],
                     g.gain * prior.roots.gain)]
    else:
        lam = -prior.roots.poles[0].real
        g = g_hat(n)
        out = []
        for r in sorted({max(prior.r - 1, 0), prior.r, prior.r + 1}):
            z, p = _with_relative_degree(g.zeros, g.poles, r, n, lam)
            out.append(scorer.fit_gain(Roots(z, p, g.gain)))
        if n >= prior.r:
            g2 = g_hat(n - prior.r) if n > prior.r else Roots([], [], 1.0)
            out.append(scorer.fit_gain(Roots(
                g2.zeros, np.r_[g2.poles, prior.roots.poles],
                g2.gain * prior.roots.gain)))
    out = [r.without_cancelling_pairs() for r in out]
    plain = out[min(1, len(out) - 1) if prior.r and not prior.explicit
                else 0]
    keys = [scorer(r).key for r in out]
    best = {}
    for i in sorted(range(len(out)), key=lambda i: (keys[i], i)):
        best.setdefault(out[i].relative_degree, out[i])
    return [plain] + [r for r in best.values() if r is not plain]


def refine_stage(start, samples, prior, opts, leakage, features, *,
                 starts="both", target_db=None):
    """The refinement stage: :func:`refine_filter` of one candidate.

    With an explicit prior, ``G_hat`` is refined against ``S / |W|^2`` and
    the prior put back; otherwise the whole filter against S.  `starts` and
    `target_db` are :func:`refine_filter`'s.  Returns the refined Roots
    (normalized), the :class:`RefinedFilter` and notes.
    """
    w = samples.w
    if prior.explicit:
        nz, npol = prior.roots.zeros.size, prior.roots.poles.size
        z0 = start.zeros[: start.zeros.size - nz]
        p0 = start.poles[: start.poles.size - npol]
        target = prior.s_fit
        k0 = start.gain / prior.roots.gain
    else:
        z0, p0, k0, target = start.zeros, start.poles, start.gain, samples.s
    pos = target > 0
    min_width = 0.25
    notes = []
    if samples.noisy:
        min_width, note = noisy_widths(w, pos, features)
        notes.append(note)
    window, bin_width, detrend = leakage
    # the start at the peaks and notches (`features`) changed no error of
    # the benchmark's default fits (measured with the trust-region engine of
    # c248204): only the minimax refinement tries it (without it
    # resonance-noisy r=4 went from 1.06 to 1.13 dB there)
    res = refine_filter(z0, p0, k0, w[pos], target[pos],
                        objective=opts.refine,
                        features=features if opts.refine == "minimax" else None,
                        leakage=window, bin_width=bin_width, detrend=detrend,
                        min_width=(min_width if np.ndim(min_width) == 0
                                   else min_width[pos]),
                        starts=starts, target_db=target_db,
                        floor=None if prior.explicit else samples.floor_level)
    z, p, k = res.zeros, res.poles, res.gain
    if prior.explicit:
        z, p = np.r_[z, prior.roots.zeros], np.r_[p, prior.roots.poles]
        k = k * prior.roots.gain
    return Roots(z, p, k), res, notes


#: On noisy samples no peak or notch of the refined filter is narrower than
#: this many sample spacings, or an eighth of the samples if fewer.
NOISY_MIN_WIDTH = 16.0


def noisy_min_width(n):
    """Sample spacings a peak or notch must span on `n` noisy samples:
    ``min(16, n / 8)``.

    Sixteen was measured best (of 8, 16 and 32) on Welch estimates of
    road profiles with about 2000 bins; on a short estimate it would forbid
    the spectrum's own peaks (on 64 bins, anything narrower than a quarter
    of the band).  Over ten 64-bin Welch estimates of Yule's sunspot AR(2)
    model (``benchmarks/cases.py``, seeds 0-9), the mean error at the peak
    at orders 2/4/8 was 2.87/1.73/1.10 dB with 16 spacings, 1.39/1.08/0.98
    with 8 (``n / 8``), 1.43/1.13/1.05 with 4 and 1.43/1.08/1.52 with 2.

    Examples
    --------
    >>> gfs.algorithm.noisy_min_width(2046), gfs.algorithm.noisy_min_width(64)
    (16.0, 8.0)
    """
    return float(min(NOISY_MIN_WIDTH, n / 8.0))


def noisy_widths(w, pos, features):
    """Narrowest peak or notch, in sample spacings, at each of the noisy
    samples `w` (``pos``: those that count), and a note saying so.

    No narrow peak or notch on noise (:func:`noisy_min_width`), except
    within a fifth of a decade of the resonances that stand ten noise
    levels out of the estimate (``features()``, :func:`resonance_finder`),
    where a quarter of a spacing is allowed.
    """
    found = np.r_[features()[0], features()[1]]
    width = noisy_min_width(int(np.count_nonzero(pos & (w > 0))))
    min_width = np.full(w.size, width)
    for q in found:
        near = np.abs(np.log(np.where(w > 0, w, 1.0) / abs(q))) \
            <= 0.2 * np.log(10.0)
        min_width[near & (w > 0)] = 0.25
    return min_width, ("noisy samples: peaks and notches of the refined "
                       f"filter span at least {width:g} sample spacings" +
                       (f", except within a fifth of a decade of the "
                        f"{found.size} resonance(s) found" if found.size
                        else ""))


def resonance_finder(w, target):
    """Peaks and notches of the target, found once, on first use."""
    cache = []

    def features():
        if not cache:
            pos = target > 0
            cache.append((find_resonances(w[pos], target[pos]),
                          find_resonances(w[pos], 1.0 / target[pos],
                                          averaged=False)))
        return cache[0]

    return features
