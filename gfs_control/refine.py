"""Optional refinement of the log-spectral error of a shaping filter.

Started from the GFS estimate, a bounded local search on
``e_k = 10 log10(|G(j omega_k)|^2 / S_k)`` (dB), over a parametrization in
which every iterate is stable and minimum phase: G is a gain times
second-order sections ``s^2 + a_1 s + a_0`` (and at most one first-order
section ``s + c``) in numerator and denominator, with ``a_1, a_0, c > 0``
stored as logarithms.  A second-order polynomial with positive coefficients
is Hurwitz, so no iterate can leave the set of stable, minimum-phase filters,
whatever the optimizer does.

``objective='lsq'`` minimizes the RMS dB error (bounded trust-region least
squares, ``scipy.optimize.least_squares``); ``'minimax'`` then minimizes the
largest error over the epigraph form with SLSQP.  Both have a bounded number
of iterations, start from the given filter and from a deterministic generic
start, and the result is kept only if it lowers the objective.  With more
than ``max_points`` samples the data are averaged in log-spaced frequency
bins first.

Two options make it fit estimates rather than samples of a spectrum:
``leakage`` compares the filter's spectrum seen through an FFT window with
the lowest bins of a Welch or periodogram estimate (:mod:`.leakage`), and
``min_width`` keeps every peak and notch wider than a number of local
sample spacings, so that noise is not fitted.
"""

import functools

import numpy as np
import scipy.linalg as sla
import control as ct
from scipy.optimize import minimize

from ._trf import least_squares_trf
from .leakage import WINDOWS, LeakageOperator, dft_bin_width
from .placement import NOISY_DB, noise_level

__all__ = ["RefinedFilter", "refine_filter", "filter_from_roots"]

_DB = 10.0 / np.log(10.0)


def _sections(roots):
    """Split stable roots into 2nd-order (a1, a0) pairs and 1st-order c's."""
    r = np.asarray(roots, dtype=complex)
    tol = 1e-9 * np.maximum(1.0, np.abs(r))
    cpx = r[r.imag > tol]
    real = np.sort(r[np.abs(r.imag) <= tol].real)
    secs = [(-2.0 * q.real, abs(q) ** 2) for q in cpx]
    while real.size >= 2:  # neighbouring real roots share a section
        secs.append((-(real[0] + real[1]), real[0] * real[1]))
        real = real[2:]
    return secs, [-x for x in real]


def _roots(secs, first):
    out = []
    for a1, a0 in secs:
        out.extend(np.roots([1.0, a1, a0]))
    out.extend(-c for c in first)
    return np.array(out, dtype=complex)


def _wz(secs):
    """(a1, a0) -> (natural frequency, damping); a real pair has zeta > 1."""
    return [(np.sqrt(a0), a1 / (2.0 * np.sqrt(a0))) for a1, a0 in secs]


def _pack(zeros, poles, gain):
    zs, zf = _sections(zeros)
    ps, pf = _sections(poles)
    x = np.log(np.r_[np.ravel(_wz(zs)), zf, np.ravel(_wz(ps)), pf,
                     gain].astype(float))
    return x, (len(zs), len(zf), len(ps), len(pf))


def _unpack(x, shape):
    e = np.exp(np.minimum(np.maximum(x, -300.0), 300.0))
    nzs, nzf, nps, npf = shape
    i = 0
    zs = e[i:i + 2 * nzs].reshape(-1, 2); i += 2 * nzs
    zf = e[i:i + nzf]; i += nzf
    ps = e[i:i + 2 * nps].reshape(-1, 2); i += 2 * nps
    pf = e[i:i + npf]

    def a(wz):  # (wn, zeta) -> (a1, a0)
        return [(2 * z * wn, wn * wn) for wn, z in wz]

    return _roots(a(zs), zf), _roots(a(ps), pf), e[-1]


@functools.lru_cache(maxsize=64)
def _slots(shape):
    """Indices of the log wn of the sections and of the first-order
    sections in the parameters, their signs (+1 zeros, -1 poles), and the
    indices of the sections' log zeta."""
    nzs, nzf, nps, npf = shape
    iw = np.r_[2 * np.arange(nzs), 2 * nzs + nzf + 2 * np.arange(nps)]
    i1 = np.r_[2 * nzs + np.arange(nzf), 2 * (nzs + nps) + nzf + np.arange(npf)]
    return (iw.astype(int), i1.astype(int), np.r_[np.ones(nzs), -np.ones(nps)],
            np.r_[np.ones(nzf), -np.ones(npf)], iw.astype(int) + 1)


def _log_spectrum(x, shape, w2):
    """``ln |G(j omega)|^2`` and its Jacobian in the log parameters."""
    e = np.exp(np.minimum(np.maximum(x, -300.0), 300.0))
    iw, i1, s2, s1, iz = _slots(shape)
    w2c = w2[:, None]
    J = np.empty((w2.size, x.size))   # every column is set below
    J[:, -1] = 2.0
    wn, z = e[iw], e[iz]
    a1, a0 = 2.0 * z * wn, wn * wn
    q = a0 - w2c
    t = a1 * a1 * w2c
    d = q * q + t
    j1 = s2 * (2.0 * t / d)                       # d/d log a1 (= d/d log zeta)
    j0 = s2 * (2.0 * q * a0 / d)                  # d/d log a0
    J[:, iw] = j1 + 2.0 * j0                      # d/d log wn
    J[:, iz] = j1
    c2 = e[i1] ** 2
    d1 = w2c + c2
    J[:, i1] = s1 * (2.0 * c2 / d1)
    val = (2.0 * x[-1] + np.log(d) @ s2 + np.log(d1) @ s1)
    return val, J


def _binned(omega, S, max_points):
    """Samples (averaged in log-spaced bins if more than `max_points`) and
    their least-squares weights.

    A bin is averaged only where that loses nothing: on a noisy estimate
    (:func:`noise_level` above :data:`NOISY_DB`) always, on samples of a
    spectrum only where ``log S`` is a straight line in ``log omega`` within
    the bin (to 0.01 dB), so that a sharp peak keeps its samples.  A sample
    at ``omega = 0`` is kept as it is, with the weight of the lowest one.

    A point's squared weight is ``sqrt(n * L)``: ``n`` samples covering a
    log-frequency width ``L`` (in mean sample widths), the geometric mean of
    one weight per sample and one per unit of log frequency.  On a
    logarithmic grid both are the same; on the linear grid of an FFT
    estimate weighting by samples leaves the lowest decade with 1 % of the
    weight (unfitted), and weighting by width lets its few noisy samples
    carry a hundred times the weight of one at the top.
    """
    zero = (omega == 0) & (S > 0)
    ok = (omega > 0) & (S > 0)
    w, s = omega[ok], S[ok]
    lw = np.log(w)
    d = np.gradient(lw) if w.size > 1 else np.ones(w.size)
    d = d / d.mean()
    if w.size <= max_points:
        wb, lsb, wtb = w, np.log(s), d ** 0.25
    else:
        wb, lsb, wtb = _log_bins(lw, np.log(s), d, max_points,
                                 noise_level(w, s) > NOISY_DB)
    if np.any(zero):
        wb = np.r_[np.zeros(np.count_nonzero(zero)), wb]
        lsb = np.r_[np.log(S[zero]), lsb]
        wtb = np.r_[np.full(np.count_nonzero(zero), wtb[0] if wtb.size else 1.0),
                    wtb]
    return wb, lsb, wtb


def _log_bins(lw, ls, d, max_points, noisy):
    """Averages in `max_points` log-spaced bins; see :func:`_binned`."""
    edges = np.linspace(lw[0], lw[-1], max_points + 1)
    idx = np.clip(np.searchsorted(edges, lw, side="right") - 1,
                  0, max_points - 1)
    cnt = np.bincount(idx, minlength=max_points)
    sx = np.bincount(idx, lw, max_points)
    sy = np.bincount(idx, ls, max_points)
    width = np.bincount(idx, d, max_points)
    k = cnt > 0
    keep = np.zeros(lw.size, dtype=bool)  # samples not averaged
    if not noisy:
        # straight line through each bin (least squares), and its residual
        n = np.maximum(cnt, 1)
        mx, my = sx / n, sy / n
        sxx = np.bincount(idx, (lw - mx[idx]) ** 2, max_points)
        sxy = np.bincount(idx, (lw - mx[idx]) * (ls - my[idx]), max_points)
        slope = np.where(sxx > 0, sxy / np.where(sxx > 0, sxx, 1.0), 0.0)
        res = np.abs(ls - my[idx] - slope[idx] * (lw - mx[idx]))
        worst = np.zeros(max_points)
        np.maximum.at(worst, idx, res)
        curved = worst > 0.01 / _DB
        keep = curved[idx]
        k &= ~curved
    w_out = np.r_[np.exp(sx[k] / cnt[k]), np.exp(lw[keep])]
    order = np.argsort(w_out, kind="stable")
    return (w_out[order], np.r_[sy[k] / cnt[k], ls[keep]][order],
            np.r_[(cnt[k] * width[k]) ** 0.25, d[keep] ** 0.25][order])


def filter_from_roots(zeros, poles, gain):
    """A filter ``gain * prod(s - z) / prod(s - p)`` as (TransferFunction, StateSpace).

    The state-space form is a series of real first- and second-order
    sections, better conditioned than a realization of the expanded
    polynomials.

    Examples
    --------
    >>> G, Gs = gfs.filter_from_roots([-1.0], [-2.0, -3 + 1j, -3 - 1j], 5.0)
    >>> G.poles().size, Gs.nstates, bool(np.isclose(G.dcgain(), Gs.dcgain()))
    (3, 3, True)
    """
    num, den = _polynomials(zeros, poles, gain)
    return ct.tf(num, den), ct.ss(*_section_arrays(zeros, poles, gain))


def _polynomials(zeros, poles, gain):
    """Numerator and denominator coefficients of ``gain * prod(s - z) /
    prod(s - p)``."""
    zeros = np.asarray(zeros, dtype=complex)
    poles = np.asarray(poles, dtype=complex)
    num = np.real(np.poly(zeros)) * gain if zeros.size else np.array([gain])
    den = np.real(np.poly(poles)) if poles.size else np.array([1.0])
    return num, den


def _section_arrays(zeros, poles, gain):
    """``(A, B, C, D)`` of the series of sections of :func:`filter_from_roots`
    (bare arrays: no python-control object is built)."""
    zeros = np.asarray(zeros, dtype=complex)
    poles = np.asarray(poles, dtype=complex)
    zs, zf = _sections(zeros)
    ps, pf = _sections(poles)
    nums = [[1.0, a1, a0] for a1, a0 in zs] + [[1.0, c] for c in zf]
    dens = [[1.0, a1, a0] for a1, a0 in ps] + [[1.0, c] for c in pf]
    n = poles.size
    A, B = np.zeros((n, n)), np.zeros((n, 1))
    Cy, Dy = np.zeros((1, n)), float(gain)  # output so far: Cy x + Dy u
    i = 0
    for k, d in enumerate(dens):
        num = nums[k] if k < len(nums) else [1.0]
        if len(num) > len(d):  # keep every section proper
            raise ValueError("filter_from_roots needs no more zeros than poles")
        num = np.r_[np.zeros(len(d) - len(num)), num]
        m = len(d) - 1
        # controllable canonical form of num/d
        As = np.zeros((m, m))
        As[0] = -np.asarray(d[1:])
        As[1:, :-1] = np.eye(m - 1)
        Bs = np.zeros((m, 1))
        Bs[0] = 1.0
        Cs = np.asarray(num[1:]) - num[0] * np.asarray(d[1:])
        Ds = num[0]
        sl = slice(i, i + m)
        A[sl, :i] = Bs @ Cy[:, :i]
        A[sl, sl] = As
        B[sl] = Bs * Dy
        Cy[:, :i] = Ds * Cy[:, :i]
        Cy[0, sl] = Cs
        Dy = Ds * Dy
        i += m
    if n:  # diagonal scaling: same system, better conditioned eigenproblems
        _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)
        A, B, Cy = A / sc[:, None] * sc[None, :], B / sc[:, None], Cy * sc
    return A, B, Cy, np.array([[Dy]])


class _Reached(Exception):
    """Raised inside a search whose iterate `y` is good enough."""

    def __init__(self, y):
        super().__init__()
        self.y = np.array(y, dtype=float, copy=True)


class RefinedFilter:
    """Result of :func:`refine_filter`.

    Attributes
    ----------
    zeros, poles : ndarray
        Of the returned filter (all in the open left half-plane).
    gain : float
    G, G_ss : control.TransferFunction, control.StateSpace
        The filter (:func:`filter_from_roots`, built on first use).
    accepted : bool
        True if the refinement lowered the objective (else the start is
        returned unchanged).
    objective : str
    before, after : float
        Objective value (dB, RMS or max) at the start and at the result.
    nfev : int
        Function evaluations used.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 30)
    >>> res = gfs.refine_filter([-1.5], [-0.8], 1.0, w, (4 + w**2) / (1 + w**2))
    >>> isinstance(res, gfs.RefinedFilter), res.objective
    (True, 'lsq')
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def _systems(self):
        d = self.__dict__
        if "G" not in d or "G_ss" not in d:
            d["G"], d["G_ss"] = filter_from_roots(self.zeros, self.poles,
                                                  self.gain)
        return d["G"], d["G_ss"]

    @property
    def G(self):
        """The filter as a TransferFunction."""
        return self._systems()[0]

    @property
    def G_ss(self):
        """The filter as a StateSpace (series of sections)."""
        return self._systems()[1]

    def __repr__(self):
        return (f"RefinedFilter(objective={self.objective!r}, "
                f"accepted={self.accepted}, {self.before:.4g} dB -> "
                f"{self.after:.4g} dB, nfev={self.nfev})")


def _interlaced(n_poles, n_zeros, omega, zeta=None):
    """Generic start: poles and zeros alternating log-spaced over the band.

    With `zeta`, the poles are taken pairwise as complex pairs of that
    damping at the geometric mean of the pair's two frequencies.
    """
    w = omega[omega > 0]
    pts = np.logspace(np.log10(w.min()), np.log10(w.max()),
                      n_poles + n_zeros + 2)[1:-1]
    kinds = ["p", "z"] * n_zeros + ["p"] * (n_poles - n_zeros)
    p = -pts[[i for i, k in enumerate(kinds) if k == "p"]].astype(complex)
    z = -pts[[i for i, k in enumerate(kinds) if k == "z"]].astype(complex)
    if zeta is not None:
        q = []
        for i in range(0, p.size - 1, 2):
            wn = np.sqrt(p[i].real * p[i + 1].real)
            c = complex(-zeta * wn, wn * np.sqrt(1 - zeta * zeta))
            q += [c, c.conjugate()]
        p = np.r_[q, p[len(q):]]
    return z, p


def _featured(n_poles, n_zeros, omega, peaks, notches):
    """Start with pole pairs at `peaks`, zero pairs at `notches`, rest
    interlaced real (see :func:`_interlaced`)."""
    z0, p0 = _interlaced(n_poles, n_zeros, omega)
    pp = [q for c in list(peaks)[: n_poles // 2] for q in (c, np.conj(c))]
    zz = [q for c in list(notches)[: n_zeros // 2] for q in (c, np.conj(c))]
    p = np.r_[pp, p0[len(pp):]] if pp else p0
    z = np.r_[zz, z0[len(zz):]] if zz else z0
    return z.astype(complex), p.astype(complex)


def refine_filter(zeros, poles, gain, omega, S, *, objective="lsq",
                  max_nfev=None, max_points=1024, starts="both",
                  features=None, leakage=None, bin_width=None,
                  detrend="constant", min_width=0.25, restart=False,
                  target_db=None):
    """Lower the dB error of a stable, minimum-phase filter by local search.

    Parameters
    ----------
    zeros, poles : array_like
        Of the starting filter; all must have negative real part (the GFS
        factor's do).  At most as many zeros as poles.
    gain : float
        Its gain ``k`` in ``k prod(s - z) / prod(s - p)``.
    omega, S : array_like
        Data; samples with ``S <= 0`` are ignored.
    objective : {'lsq', 'minimax'}
        RMS dB error (trust-region least squares), or in addition the
        maximum dB error (SLSQP on the epigraph form, from the 'lsq' result).
    max_nfev : int, optional
        Bound on evaluations per start and stage; default
        ``30 * (parameters + 1)``.
    max_points : int
        Bin the data to at most this many points.
    starts : {'both', 'given', 'generic'}
        'both' also starts from poles and zeros interlaced log-spaced over
        the band (same numbers as given; real, then with the poles paired
        into complex pairs of damping 0.5, then with pole pairs at `peaks`
        and zero pairs at `notches`), as long as the best result so far is
        above 1e-3 dB, and keeps the best; all starts are deterministic.
        'given' refines the given filter only (from where it is, and
        projected into the bounds of the generic starts if it lies outside
        them); 'generic' tries the generic starts only (they depend on the
        numbers of poles and zeros, not on their values), the given filter
        being what they must improve on.
    features : callable, optional
        Returns ``(peaks, notches)``, upper-half-plane roots for the last
        start (e.g. :func:`find_resonances` of ``S`` and of ``1/S``); called
        only if that start is reached.
    leakage : {None, 'hann', 'hamming', 'boxcar'}
        None: `S` are samples of the spectrum.  A window name: `S` is an
        FFT-based estimate (Welch, periodogram) with that window, and the
        filter's spectrum is compared with the estimate's expectation, its
        spectrum seen through the window's kernel, at the lowest 32 bins
        (:class:`LeakageOperator`); this removes the upward bias of the
        first bins of a steeply falling spectrum.
    bin_width : float, optional
        The estimate's bin width in the units of `omega`; by default read
        off the samples, which must then lie on a DFT grid ``k d``.
    detrend : {'constant', None}
        The estimate's per-segment detrending ('constant', the default of
        ``scipy.signal.welch``, changes bin 1).
    min_width : float or array_like
        Narrowest peak or notch, in local sample spacings: a section's
        half-power width ``2 zeta wn`` must span `min_width` times the
        relative spacing of the samples near ``wn``.  The default a quarter
        of a spacing keeps resonances between samples from being fitted; on
        a noisy estimate several spacings keep the fit off the noise.  One
        value per sample (of `omega`) sets it by frequency, for example
        small only at the resonances found in a noisy estimate.
    restart : bool
        Restart the trust region once where it stopped, unless the fit is
        already within 1e-3 dB (a fresh radius may leave a shallow basin).
        Off by default: on the 73 default fits of the benchmark
        (``benchmarks/run.py``) it changed no error.
    target_db : float, optional
        Good enough: a search stops as soon as the largest error is at most
        `target_db` (dB), and no further start is tried.  Default: every
        search runs until it converges.

    Returns
    -------
    RefinedFilter

    Notes
    -----
    A section ``s^2 + 2 zeta wn s + wn^2`` is parametrized by ``log wn`` and
    ``log zeta`` (``zeta > 1`` is a real pair), bounded to ``wn`` within a
    decade of the band and ``zeta_req(wn) <= zeta <= 10``, so that no pole
    or zero escapes to 0 or infinity (no spurious integrators below the
    band); ``zeta_req(wn)`` is ``min_width / 2`` times the relative spacing
    of the samples near ``wn``, between 1e-4 and ``1/sqrt(2)`` (where the
    samples are too sparse for the width, a section has no peak at all: a
    second-order section with ``zeta >= 1/sqrt(2)`` has none), since a resonance
    narrower than the sample spacing is not identified by the data (a fit
    to noise could put one between two samples).  It is imposed by the
    change of variables ``zeta = zeta_req(wn) + exp(t)``.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 40)
    >>> S = gfs.filter_spectrum(ct.tf([1, 2], [1, 1]), w)
    >>> res = gfs.refine_filter([-1.5], [-0.8], 1.2, w, S)
    >>> res.accepted, bool(res.after < 1e-6), bool(np.allclose(res.poles, -1))
    (True, True, True)
    """
    zeros = np.asarray(zeros, dtype=complex)
    poles = np.asarray(poles, dtype=complex)
    if np.any(zeros.real >= 0) or np.any(poles.real >= 0):
        raise ValueError("refine_filter needs a stable, minimum-phase start")
    if zeros.size > poles.size:
        raise ValueError("refine_filter needs no more zeros than poles")
    if starts not in ("both", "given", "generic"):
        raise ValueError(
            f"starts must be 'both', 'given' or 'generic', got {starts=!r}")
    if objective not in ("lsq", "minimax"):
        raise ValueError(
            f"objective must be 'lsq' or 'minimax', got {objective=!r}")
    if leakage is not None and leakage not in WINDOWS:
        raise ValueError(f"leakage must be None or one of {sorted(WINDOWS)}, "
                         f"got {leakage=!r}")
    mw = np.asarray(min_width, dtype=float)
    if not (mw.ndim == 0 or mw.shape == np.shape(omega)) or not (
            np.all(np.isfinite(mw)) and np.all(mw > 0)):
        raise ValueError(
            "min_width must be a positive number or one per sample, got "
            f"{min_width=!r}")
    omega = np.asarray(omega, float)
    w, ls, wt = _binned(omega, np.asarray(S, float), max_points)
    w2 = w * w
    leak = None
    if leakage is not None:
        if bin_width is None:
            bin_width = dft_bin_width(omega)
            if bin_width is None:
                raise ValueError(
                    f"leakage={leakage!r} needs samples on a DFT grid "
                    "k*d (or bin_width=d); omega is not evenly spaced from 0")
        leak = LeakageOperator(w, bin_width, leakage, detrend=detrend)
        if not leak.index.size:
            leak = None
        else:
            n2 = leak.nodes ** 2
    wdb = wt * _DB     # residual weights, dB
    x0, shape = _pack(zeros, poles, abs(gain))
    nfev_max = max_nfev or 30 * (x0.size + 1)
    wpos = w[w > 0]
    box = (np.log(wpos.min() / 10.0), np.log(wpos.max() * 10.0),
           np.log(10.0))
    # the given start's box holds it too, so that it is not distorted
    # before its score is taken (two real roots far apart make a section of
    # large zeta); the generic starts keep the default box
    iw0, i10, _, _, iz0 = _slots(shape)
    lw0 = x0[np.r_[iw0, i10]]  # log natural frequencies
    box0 = (min(box[0], float(np.min(lw0, initial=np.inf)) - 1e-6),
            max(box[1], float(np.max(lw0, initial=-np.inf)) + 1e-6),
            max(box[2], float(np.max(x0[iz0], initial=-np.inf)) + 1e-6))
    # A peak or notch narrower than the sample spacing cannot be identified:
    # the half-power width 2 zeta wn of a section must span `min_width`
    # local spacings of the samples, zeta >= zeta_req(wn).  This is a change
    # of variables, zeta = zeta_req(wn) + exp(t), so it holds at every
    # iterate and the bounds stay a box.
    lw, first = np.unique(np.log(omega[omega > 0]), return_index=True)
    mw = (np.broadcast_to(mw, omega.shape)[omega > 0][first] if mw.ndim
          else np.full(lw.size, float(mw)))
    if lw.size < 2:  # one positive sample: no spacing to speak of
        lw, mw = np.r_[lw, lw + 1.0], np.r_[mw, mw]
    gap = mw * (np.gradient(lw) if lw.size > 1 else np.ones(1))
    dgap = np.gradient(np.log(gap), lw) if lw.size > 2 else np.zeros(lw.size)
    lo_zr, hi_zr = np.log(1e-4), np.log(np.sqrt(0.5))

    def zeta_req(lwn):
        """log zeta_req at log wn, and its derivative in log wn."""
        raw = np.log(0.5 * np.interp(lwn, lw, gap))
        d = np.interp(lwn, lw, dgap) * (lwn > lw[0]) * (lwn < lw[-1])
        inside = (raw > lo_zr) & (raw < hi_zr)
        return np.minimum(np.maximum(raw, lo_zr), hi_zr), d * inside

    def bounds(shape, box):
        # natural frequencies within a decade of the band, damping in
        # [zeta_req, 10]: every root lies within [w_min/200, 200 w_max]
        nzs, nzf, nps, npf = shape
        lo, hi = [], []
        for ns, nf in ((nzs, nzf), (nps, npf)):
            lo_w, hi_w, lz_hi = box
            lo += [lo_w, np.log(1e-6)] * ns + [lo_w] * nf
            hi += [hi_w, lz_hi] * ns + [hi_w] * nf
        return np.r_[lo, -np.inf], np.r_[hi, np.inf]

    def solve(x_init, shape, box=box, search=True):
        lo, hi = bounds(shape, box)
        iw, _, _, _, iz = _slots(shape)
        y_init = np.clip(x_init, lo + 1e-9, hi - 1e-9)
        zr = np.exp(zeta_req(y_init[iw])[0])
        y_init[iz] = np.log(np.maximum(np.exp(x_init[iz]) - zr, 1e-2 * zr))
        y_init = np.clip(y_init, lo + 1e-9, hi - 1e-9)
        cache = {}

        def to_x(y):
            x = y.astype(float)     # a copy
            lzr, dlzr = zeta_req(y[iw])
            zr = np.exp(lzr)
            x[iz] = np.log(zr + np.exp(y[iz]))
            return x, zr, dlzr

        def ev(y):
            key = y.tobytes()
            if key not in cache:
                cache.clear()
                x, zr, dlzr = to_x(y)
                v, J = _log_spectrum(x, shape, w2)
                if leak is not None:  # the estimate's expectation, low bins
                    vn, Jn = _log_spectrum(x, shape, n2)
                    Sn = np.exp(vn - vn.max())
                    E = leak.K @ Sn
                    v[leak.index] = np.log(E) + vn.max()
                    J[leak.index] = (leak.K @ (Sn[:, None] * Jn)) / E[:, None]
                z = np.exp(x[iz])
                Jz = J[:, iz]          # a copy (fancy indexing)
                J[:, iz] = Jz * (np.exp(y[iz]) / z)
                J[:, iw] += Jz * (zr * dlzr / z)
                J *= wdb[:, None]
                cache[key] = (wdb * (v - ls), J)
            return cache[key]

        def reached(y):
            return target_db is not None and bool(
                np.abs(ev(y)[0] / wt).max() <= target_db)

        def score(y):
            e = ev(y)[0] / wt
            if objective == "lsq":
                return float(np.sqrt(np.average(e * e, weights=wt * wt)))
            return float(np.max(np.abs(e)))

        # in displacements from the start: the trust region's first radius
        # is then the same in any units of omega and S (it is the norm of
        # the scaled starting point), and so is the path
        def lsq(y0):
            calls = [0]

            def fun(y):
                calls[0] += 1
                if reached(y):  # good enough: stop the search here
                    raise _Reached(y)
                return ev(y)[0]

            try:
                sol = least_squares_trf(fun, lambda y: ev(y)[1], y0, lo, hi,
                                        nfev_max)
            except _Reached as hit:
                return hit.y, calls[0], True, None
            return sol.x, sol.nfev, False, sol.status

        if not search or reached(y_init):
            return x_init, score(y_init), score(y_init), 0, reached(y_init)
        y, nfev, done, status = lsq(y_init)
        if restart and status in (2, 3) and score(y) > 1e-3:
            # one restart where it stopped: a fresh trust region (its first
            # radius is set by the point) leaves a shallow basin
            y2, nf2, done, _ = lsq(y)
            nfev += nf2
            if done or score(y2) < score(y):
                y = y2
        if objective == "minimax" and not done:
            J1 = np.ones((w.size, 1))
            cons = [{"type": "ineq",
                     "fun": lambda u: u[-1] - ev(u[:-1])[0] / wt,
                     "jac": lambda u: np.hstack([-ev(u[:-1])[1] / wt[:, None],
                                                 J1])},
                    {"type": "ineq",
                     "fun": lambda u: u[-1] + ev(u[:-1])[0] / wt,
                     "jac": lambda u: np.hstack([ev(u[:-1])[1] / wt[:, None],
                                                 J1])}]
            u0 = np.r_[y, np.max(np.abs(ev(y)[0] / wt))]
            g = np.zeros(u0.size)
            g[-1] = 1.0
            mm = minimize(lambda u: u[-1], u0, jac=lambda u: g,
                          method="SLSQP", constraints=cons,
                          bounds=list(zip(np.r_[lo, 0], np.r_[hi, np.inf])),
                          options={"maxiter": nfev_max})
            nfev += mm.nfev
            if np.all(np.isfinite(mm.x)) and score(mm.x[:-1]) < score(y):
                y = mm.x[:-1]
        return to_x(y)[0], score(y), score(y_init), nfev, done

    if starts == "generic":  # the given filter is the one to improve on
        x, after, before, nfev, done = solve(x0, shape, box0, search=False)
    else:
        x, after, before, nfev, done = solve(x0, shape, box0)
    if box0 != box and starts != "generic" and after > 1e-3 and not done:
        # the start projected into the default box is one more start
        y, after2, _, nf2, done2 = solve(x0, shape, box)
        nfev += nf2
        if after2 < after:
            x, after, done = y, after2, done2
    generic = [(_interlaced, lambda: (None,)), (_interlaced, lambda: (0.5,))]
    if features is not None:
        generic.append((_featured, features))
    for make, extra in generic:  # while not already exact
        if starts == "given" or after <= 1e-3 or done:
            break
        args = extra()
        if make is _featured and not (len(args[0]) or len(args[1])):
            continue
        z2, p2 = make(poles.size, zeros.size, w, *args)
        x2, sh2 = _pack(z2, p2, 1.0)
        x2[-1] = 0.5 * np.mean(ls - _log_spectrum(x2, sh2, w2)[0])
        y, after2, _, nf2, done2 = solve(x2, sh2)
        nfev += nf2
        if after2 < after:
            x, after, shape, done = y, after2, sh2, done2
    accepted = bool(np.all(np.isfinite(x)) and after < before)
    if not accepted:
        x, after, shape = x0, before, _pack(zeros, poles, abs(gain))[1]
    z, p, k = _unpack(x, shape)
    return RefinedFilter(zeros=z, poles=p, gain=float(k), accepted=accepted,
                         objective=objective, before=before, after=after,
                         nfev=int(nfev))
