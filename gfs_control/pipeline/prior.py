"""Known factors of the spectrum: priors and the relative degree at infinity.

A strictly proper shaping filter (every physical one) has ``S(inf) = 0``: the
discrete spectrum then vanishes at ``theta = pi`` and Riccati (30) becomes
singular (``E - C P C^T -> 0``).  Two ways around it, both on purpose:

* ``prior=W``: a known stable, minimum-phase factor (the paper's convergence
  factor ``chi(s) = 0.3/(s + 0.3)`` is one).  ``S / |W|^2`` is fitted and
  ``W G_hat`` returned.
* automatic: :func:`relative_degree` reads the slope of the data at the top
  of the band; a spectrum falling like ``omega^(-2r)`` is divided by
  ``|W_r|^2`` with ``W_r = (lam/(s+lam))^r`` for the fit, and the final
  filter gets relative degree r.  Under the bilinear map
  ``|W_r(j omega)|^2 = cos(theta/2)^(2r)``: the division removes exactly the
  zero of order 2r that the discrete spectrum has at ``theta = pi``.
"""

import numpy as np
import control as ct

from .response import _siso


__all__ = ["relative_degree", "top_slope", "decay_prior", "check_prior",
           "choose_prior", "prior_choices", "PriorChoice"]


def relative_degree(omega, S, *, top=0.15, max_degree=4):
    """Relative degree r suggested by the decay of S at the top of the band.

    The log-log slope of the positive samples in the top `top` fraction of
    the band (in decades, at least 4 samples) is fitted by least squares; a
    slope ``<= -(2r - 0.5)`` gives r (so ``omega^-2`` and ``omega^-2.2`` give 1,
    ``omega^-4`` gives 2, a flat or slowly falling spectrum 0).

    Parameters
    ----------
    omega, S : array_like
        Samples, omega > 0 used.
    top : float
        Fraction of the band (in log frequency) used.
    max_degree : int
        Upper bound on r.

    Returns
    -------
    r : int
    slope : float
        The fitted slope ``d log S / d log omega``.

    Examples
    --------
    >>> w = np.logspace(-1, 2, 40)
    >>> gfs.algorithm.relative_degree(w, 1 / (1 + w**2))[0]
    1
    >>> gfs.algorithm.relative_degree(w, (4 + w**2) / (1 + w**2))[0]
    0
    """
    slope = top_slope(omega, S, top=top)[0]
    return _degree(slope, max_degree), slope


def _degree(slope, max_degree=4):
    return int(np.clip(np.floor((0.5 - slope) / 2.0), 0, max_degree))


def top_slope(omega, S, *, top=0.15):
    """Log-log slope of the samples at the top of the band, and its
    standard error.

    The least-squares line through ``log S`` against ``log omega`` over the
    top `top` fraction of the band (in decades, at least 4 samples), as
    :func:`relative_degree` reads it; the standard error is that of the
    slope of a regression with independent residuals.

    Returns
    -------
    slope, stderr : float

    Examples
    --------
    >>> w = np.logspace(-1, 2, 40)
    >>> slope, se = gfs.algorithm.top_slope(w, 1 / w**4)
    >>> round(slope, 6), bool(se < 1e-9)
    (-4.0, True)
    """
    w = np.asarray(omega, dtype=float)
    s = np.asarray(S, dtype=float)
    ok = (w > 0) & (s > 0)
    w, s = np.log10(w[ok]), np.log10(s[ok])
    if w.size < 4:
        return 0.0, 0.0
    sel = w >= w.max() - top * (w.max() - w.min())
    if sel.sum() < 4:
        sel = np.zeros_like(sel)
        sel[-4:] = True
    x, y = w[sel], s[sel]
    coef = np.polyfit(x, y, 1)
    res = y - np.polyval(coef, x)
    sxx = float(np.sum((x - x.mean()) ** 2))
    se = float(np.sqrt(np.sum(res**2) / max(x.size - 2, 1) / sxx)) \
        if sxx > 0 else 0.0
    return float(coef[0]), se


def decay_prior(r, a):
    """``W(s) = (a / (s + a))^r``, unit DC gain, relative degree r.

    Examples
    --------
    >>> W = gfs.algorithm.decay_prior(2, 10.0)
    >>> W.poles(), float(W.dcgain())
    (array([-10.+0.j, -10.+0.j]), 1.0)
    """
    r = int(r)
    # the products python-control's multiplication forms, built once
    num = np.prod(np.full(r, float(a))) if r else 1.0
    return ct.tf([num], np.poly(np.full(r, -float(a))) if r else [1.0])


def check_prior(W):
    """Validate a prior factor: continuous-time, SISO, stable, minimum phase.

    Returns it as a StateSpace.  The messages name the argument
    ``prior`` of :func:`fit_spectrum`.

    A prior must be proper with finite coefficients and have at least one
    pole: a static gain is refused, because dividing S by a constant and
    multiplying the filter back changes nothing the fit does not already
    scale (use ``prior=None``), and a gain given where a filter was meant
    is a mistake worth reporting.  It must not be identically zero.

    Raises
    ------
    ValueError
        If `W` is not a TransferFunction or StateSpace, has a non-finite
        coefficient, is improper, static, zero, not SISO, not continuous
        time, unstable or not minimum phase.

    Examples
    --------
    >>> gfs.algorithm.check_prior(ct.tf([0.3], [1, 0.3])).nstates
    1
    >>> gfs.algorithm.check_prior(ct.tf([1, -1], [1, 2]))
    Traceback (most recent call last):
    ...
    ValueError: prior must be minimum phase (zeros in the open left half-plane), found zeros [1.]
    >>> gfs.algorithm.check_prior(ct.tf([2.0], [1.0]))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: prior must have at least one pole (a filter), got the static gain 2; ...
    """
    Ws = _siso(W, "prior")
    A, B, C = (np.asarray(m, dtype=float) for m in (Ws.A, Ws.B, Ws.C))
    markov, v = [float(np.asarray(Ws.D).item())], B
    for _ in range(Ws.nstates):  # W = 0 iff D and every C A^k B vanish
        markov.append(float((C @ v).item()))
        v = A @ v
        v = v / max(np.max(np.abs(v)), np.finfo(float).tiny)  # no overflow
    if not np.any(markov):
        raise ValueError("prior must not be zero, got a transfer function "
                         "that is zero everywhere")
    if Ws.nstates == 0:
        raise ValueError(
            f"prior must have at least one pole (a filter), got the static "
            f"gain {markov[0]:.6g}; a constant factor needs no prior: use "
            "prior=None")
    Ws = _siso(Ws, "prior", "continuous")
    p = Ws.poles()
    if np.any(p.real >= 0):
        raise ValueError(
            f"prior must be stable (poles in the open left half-plane), "
            f"found poles {p}")
    z = ct.zeros(Ws)
    if np.any(z.real >= 0):
        raise ValueError(
            f"prior must be minimum phase (zeros in the open left "
            f"half-plane), found zeros {np.real_if_close(z)}")
    return Ws


def _with_relative_degree(zeros, poles, r, order, a):
    """Zeros and poles of an order-`order` filter of relative degree r.

    ``G_hat`` was fitted to ``S |W_r|^2`` with ``W_r = (a/(s+a))^r``.  The
    filter is ``W_r G_hat`` with, where that exceeds `order`, the zeros of
    ``G_hat`` nearest ``-a`` (log distance; a complex pair counts as one real
    zero) cancelled against poles of ``W_r``: they are the ones that
    ``G_hat`` needed only because of the division.
    """
    z = list(np.asarray(zeros, dtype=complex))
    r = min(r, order)
    drop = int(np.clip(len(np.atleast_1d(poles)) + r - order, 0, len(z)))
    for _ in range(drop):
        d = [abs(np.log(abs(q) / a)) + abs(np.angle(-q)) for q in z]
        q = z.pop(int(np.argmin(d)))
        if abs(q.imag) > 1e-9 * abs(q):  # replace the pair by one real zero
            z.pop(int(np.argmin([abs(x - np.conj(q)) for x in z])))
            z.append(complex(-abs(q)))
    extra = [complex(-a)] * (r - drop)
    return np.array(z, dtype=complex), np.r_[np.asarray(poles, complex), extra]


def _fit_gain(zeros, poles, omega, S):
    """Gain minimizing the RMS dB error for fixed zeros and poles."""
    ok = S > 0
    jw = 1j * omega[ok]
    lg = (np.sum(np.log(np.abs(jw[:, None] - zeros[None, :]) ** 2), axis=1)
          - np.sum(np.log(np.abs(jw[:, None] - poles[None, :]) ** 2), axis=1))
    return float(np.exp(np.mean(np.log(S[ok]) - lg) / 2.0))


class PriorChoice:
    """The known factor of a fit (the priors stage of :func:`fit_spectrum`).

    Attributes
    ----------
    W : control.StateSpace or None
        The prior in the user's units: the explicit one, or
        ``(lam/(s+lam))^r`` for a detected relative degree r.
    roots : Roots or None
        The same factor in normalized units, unit gain where explicit.
    r : int
        The relative degree detected with ``prior='auto'`` (0 otherwise).
    slope : float or None
        The fitted top-of-band slope behind `r`.
    s_fit : ndarray
        The normalized samples divided by ``|W|^2``: what the basis fits.
    """

    def __init__(self, W, roots, r, slope, s_fit):
        self.W, self.roots, self.r, self.slope = W, roots, r, slope
        self.s_fit = s_fit

    @property
    def explicit(self):
        """True for a prior the user gave."""
        return self.W is not None and not self.r

    @property
    def ambiguous(self):
        """True if the top-of-band slope lies between two relative degrees
        (``-slope / 2`` more than 0.2 from an integer)."""
        if self.slope is None or self.explicit:
            return False
        x = -self.slope / 2.0
        return bool(x > 0.2 and abs(x - round(x)) > 0.2)


def _prior_roots(W):
    """Zeros, poles and leading gain of a checked prior, as Roots."""
    from .score import Roots

    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (W.A, W.B, W.C, W.D))
    p = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
    z = ct.zeros(W) if A.size else np.zeros(0, complex)
    z = np.asarray(z, dtype=complex)
    z = z[np.isfinite(z)]
    # the leading coefficient: the first nonzero Markov parameter
    d = float(D.item())
    k, Ak = d, np.eye(A.shape[0])
    for _ in range(p.size):
        if k != 0.0:
            break
        k = float((C @ Ak @ B).item())
        Ak = Ak @ A
    return Roots(z, p, abs(k))


def choose_prior(samples, prior, lam, *, degree=None, slope=None):
    """The priors stage: which known factor is divided out of the samples.

    Parameters
    ----------
    samples : Samples
    prior : 'auto', None or system
        As in :func:`fit_spectrum`.
    lam : float
        The normalized scaling of the bilinear map.
    degree, slope : int, float, optional
        With ``prior='auto'``: this relative degree (and the slope behind
        it) instead of the one :func:`relative_degree` reads.

    Returns
    -------
    PriorChoice

    Examples
    --------
    >>> w = np.logspace(-1, 2, 40)
    >>> smp = gfs.algorithm.prepare_samples(w, 1 / (1 + w**2) ** 2)
    >>> pc = gfs.algorithm.choose_prior(smp, "auto", 1.0)
    >>> pc.r, pc.roots.poles
    (2, array([-1.+0.j, -1.+0.j]))
    """
    from .score import Roots, log_spectrum

    w, s = samples.w, samples.s
    if isinstance(prior, str):
        if prior != "auto":
            raise ValueError(
                f"prior must be 'auto', None or a system, got {prior=!r}")
        r, slope = relative_degree(w, s) if degree is None else (degree,
                                                                 slope)
        if not r:
            return PriorChoice(None, None, 0, slope, s)
        roots = Roots([], [-lam] * r, lam ** r)
        W = decay_prior(r, lam * samples.w_scale)
    elif prior is None:
        return PriorChoice(None, None, 0, None, s)
    else:
        W = check_prior(prior)
        raw = _prior_roots(W)
        roots = Roots(raw.zeros / samples.w_scale, raw.poles / samples.w_scale,
                      1.0)
        r, slope = 0, None
    s_fit = s / np.exp(log_spectrum(roots, w))
    return PriorChoice(W, roots, r, slope, s_fit)


#: On a noisy estimate, the relative degrees within this many standard
#: errors of the top-of-band slope (:func:`top_slope`) are both fitted.
NOISY_SLOPE_SE = 2.0


def prior_choices(samples, prior, lam):
    """The priors a fit tries: one, or with ``prior='auto'`` two: on samples
    of a spectrum when the slope lies between two relative degrees
    (:attr:`PriorChoice.ambiguous`), on a noisy estimate when
    ``NOISY_SLOPE_SE = 2`` standard errors of the slope reach another
    degree (the shallower one if both do).  The fit keeps the better
    score.

    On ten 64-bin Welch estimates of Yule's sunspot AR(2) model
    (``benchmarks/cases.py``, whose top-of-band slope is ``omega^-2.04``)
    the slopes read from the estimates ranged from -0.8 to -4.5; a degree
    of 1 for all of them instead of the one read gave a lower mean RMS
    error against the data (2.57 against 2.65 dB) and 0.92 instead of 1.41
    dB mean error at the peak at order 2.

    Examples
    --------
    >>> w = np.logspace(-1, 2, 40)
    >>> smp = gfs.algorithm.prepare_samples(w, 1 / (1 + w**2) ** 0.7)  # omega^-1.4
    >>> [pc.r for pc in gfs.algorithm.prior_choices(smp, "auto", 1.0)]
    [0, 1]
    """
    first = choose_prior(samples, prior, lam)
    if first.slope is None or first.explicit:
        return [first]
    if samples.noisy:
        # a noisy slope is evidence only to within its error: where two
        # standard errors reach another relative degree, fit that one too
        se = top_slope(samples.w, samples.s)[1]
        near = [_degree(first.slope + NOISY_SLOPE_SE * se),
                _degree(first.slope - NOISY_SLOPE_SE * se)]
        other = next((d for d in near if d != first.r), first.r)
    elif not first.ambiguous:
        return [first]
    else:
        x = -first.slope / 2.0
        other = (int(np.ceil(x)) if first.r == int(np.floor(x))
                 else int(np.floor(x)))
        other = int(np.clip(other, 0, 4))
    if other == first.r:
        return [first]
    return [first, choose_prior(samples, prior, lam, degree=other,
                                slope=first.slope)]
