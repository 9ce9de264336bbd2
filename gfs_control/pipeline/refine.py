"""Optional refinement of the log-spectral error of a shaping filter.

Started from the GFS estimate, a bounded local search on
``e_k = 10 log10(|G(j omega_k)|^2 / S_k)`` (dB), over a parametrization in
which every iterate is stable and minimum phase: G is a gain times
second-order sections ``s^2 + a_1 s + a_0`` (and at most one first-order
section ``s + c``) in numerator and denominator, with ``a_1, a_0, c > 0``
stored as logarithms.  A second-order polynomial with positive coefficients
is Hurwitz, so no iterate can leave the set of stable, minimum-phase filters,
whatever the optimizer does.

Each start goes through three steps (issue 22): vector fitting of
``|G|^2`` as a rational function of ``omega^2`` (:func:`vector_fit`, 5-8
linear least-squares solves), a Levenberg-Marquardt polish of the dB
residuals in the parametrization above (:func:`levenberg_marquardt`, tens
of steps), and on samples of a spectrum Lawson's reweighting towards the
smallest largest error (:func:`lawson`); ``objective='minimax'`` has a
longer Lawson phase, and takes the best result to the minimax optimum
near it by sequential linear programming (:func:`chebyshev`).  The starts
are the given filter and a deterministic generic one, and the result is
kept only if it improves on the given filter.  With more than
``max_points`` samples the data are averaged in log-spaced frequency bins
first.  What is minimized is a part of its own (:class:`FilterResiduals`
with a loss such as :class:`LogError`), so that another objective can take
the place of the dB error.

Two options make it fit estimates rather than samples of a spectrum:
``leakage`` compares the filter's spectrum seen through an FFT window with
the lowest bins of a Welch or periodogram estimate (:mod:`.leakage`), and
``min_width`` keeps every peak and notch wider than a number of local
sample spacings, so that noise is not fitted.
"""

import numpy as np
import scipy.linalg as sla
import control as ct

from .leakage import WINDOWS
from .objective import (FilterResiduals, _log_spectrum, _pack,  # noqa: F401
                        _sections, _unpack)

__all__ = ["RefinedFilter", "refine_filter", "filter_from_roots"]

_DB = 10.0 / np.log(10.0)


def filter_from_roots(zeros, poles, gain):
    """A filter ``gain * prod(s - z) / prod(s - p)`` as (TransferFunction, StateSpace).

    The state-space form is a series of real first- and second-order
    sections, better conditioned than a realization of the expanded
    polynomials.

    Examples
    --------
    >>> G, Gs = gfs.algorithm.filter_from_roots([-1.0], [-2.0, -3 + 1j, -3 - 1j], 5.0)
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
    >>> res = gfs.algorithm.refine_filter([-1.5], [-0.8], 1.0, w, (4 + w**2) / (1 + w**2))
    >>> isinstance(res, gfs.algorithm.RefinedFilter), res.objective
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


#: A search stops where its largest error is below this (dB): exact to
#: rounding.
_EXACT_DB = 1e-9

#: No Lawson rounds on samples whose :func:`noise_level` exceeds this (dB):
#: the benchmark's spectra are at most 0.011 dB, samples with 5 %
#: multiplicative noise about 0.2 dB.
LAWSON_NOISE_DB = 0.05

#: Lawson rounds after the least-squares fit, by objective (8 for 'lsq'
#: instead of 16 saved about 8 % of the quick benchmark's time, but left
#: the ocean-waves notebook's heave filter behind Fossen's model on one
#: output, and a JONSWAP order-4 fit without the resonance whose variance
#: tests/test_numbers.py warns of).
LAWSON_ROUNDS = {"lsq": 16, "minimax": 30}

#: Pole relocations of the vector fitting that starts each search.
VF_ITERATIONS = 5

#: The least-squares polish on samples of a spectrum stops once its cost has
#: gained less than this fraction over 6 steps: with 1e-6 the quick benchmark
#: took about 6 % longer (in one process, alternating), and no error of its
#: 72 fits was lower by more than 0.005 dB or 1 % (jonswap-0.2-3 r=2 is
#: 21.2 dB with 1e-4 against 22.2 dB).
CLEAN_REL_GAIN = 1e-4

#: A result whose largest error is at most this (dB) is good enough: no
#: generic start is tried after it, and no minimax polish.
GOOD_DB = 1e-3


def refine_filter(zeros, poles, gain, omega, S, *, objective="lsq",
                  max_steps=None, max_points=1024, starts="both",
                  features=None, leakage=None, bin_width=None,
                  detrend="constant", min_width=0.25, target_db=None,
                  loss=None, floor=None):
    """Lower the dB error of a stable, minimum-phase filter by local search.

    Each start goes through three steps: vector fitting of ``|G|^2`` as a
    rational function of ``omega^2`` from the start's poles
    (:func:`vector_fit`, kept only where it scores
    better than the start), a Levenberg-Marquardt polish of the residuals
    (:func:`levenberg_marquardt`, in the stable,
    minimum-phase parametrization below) and, on samples of a spectrum, a
    Lawson phase towards the smallest largest error
    (:func:`lawson`).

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
        'lsq': the RMS dB error, followed on samples of a spectrum (no
        estimate's window, a :func:`noise_level` of at most
        ``LAWSON_NOISE_DB = 0.05`` dB) by a short Lawson phase (16 rounds,
        ``LAWSON_ROUNDS``);
        'minimax': the same with a longer one (30 rounds) and the start at
        `features`, and the best result then taken to the minimax optimum
        near it by sequential linear programming (:func:`chebyshev`),
        unless within ``GOOD_DB`` (1e-3 dB).
    max_steps : int, optional
        Bound on the Levenberg-Marquardt steps per start; default 80.
    max_points : int
        Bin the data to at most this many points.
    starts : {'both', 'given', 'generic'}
        'given' refines the given filter; 'generic' starts from poles and
        zeros interlaced log-spaced over the band (the same numbers as
        given), the given filter being what it must improve on; 'both'
        (default) does the first, then the second unless the result is
        already within ``GOOD_DB`` (1e-3 dB, or `target_db`), and keeps
        the better.  All starts are deterministic.
    features : callable, optional
        Returns ``(peaks, notches)``, upper-half-plane roots for one more
        start with pole pairs at the peaks and zero pairs at the notches
        (e.g. :func:`find_resonances` of ``S`` and of ``1/S``); used with
        ``objective='minimax'`` only, and called only if that start is
        reached.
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
        small only at the resonances found in a noisy estimate; it also
        marks the data as an estimate (no Lawson phase).
    target_db : float, optional
        Good enough: a search stops as soon as the largest error is at most
        `target_db` (dB), and no further start is tried.
    loss : callable, optional
        ``loss(v) -> (r, dr/dv)``: residuals of the log spectrum ``v`` at
        the binned samples (:class:`FilterResiduals`);
        default the weighted dB error.  Another loss is minimized by the
        polish alone (no vector fitting, no Lawson phase) and results are
        compared by its sum of squares.
    floor : float, optional
        The level samples of `S` were raised to, below which the spectrum
        lies (``floor=`` of :func:`fit_spectrum`): a sample at it counts
        only where the filter is above it.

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

    Results are compared as the pipeline's :class:`Scorer` compares them:
    by the largest dB error, then the RMS, on samples of a spectrum; by the
    RMS, then the largest, on an estimate.  The result is the given filter
    unchanged unless a search improves on it.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 40)
    >>> S = gfs.filter_spectrum(ct.tf([1, 2], [1, 1]), w)
    >>> res = gfs.algorithm.refine_filter([-1.5], [-0.8], 1.2, w, S)
    >>> res.accepted, bool(res.after < 1e-6), bool(np.allclose(res.poles, -1))
    (True, True, True)
    """
    from .polish import chebyshev, lawson, levenberg_marquardt
    from .vectfit import vector_fit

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
    if max_steps is not None and not (
            isinstance(max_steps, (int, np.integer)) and max_steps >= 0):
        raise ValueError(
            f"max_steps must be a non-negative integer, got {max_steps=!r}")
    steps = 80 if max_steps is None else int(max_steps)
    prob = FilterResiduals(omega, S, max_points=max_points, leakage=leakage,
                           bin_width=bin_width, detrend=detrend,
                           min_width=min_width, loss=loss, floor=floor)
    # vector fitting and Lawson's rounds are steps of the log error; another
    # loss is minimized by the polish alone, and compared by its own cost
    custom = loss is not None
    # (Lawson's rounds chase the largest error: not on samples with noise,
    # even below the pipeline's NOISY_DB, where that error is the noise's)
    rounds = 0 if (custom or not prob.clean
                   or prob.noise_db > LAWSON_NOISE_DB) else \
        LAWSON_ROUNDS[objective]
    scale = prob.weights * _DB

    def key(y, shape):
        if custom:
            r = prob(y, shape)[0]
            return (float(r @ r),)
        rms, mx = prob.rms_max(y, shape)
        return (mx, rms) if prob.clean else (rms, mx)

    # a search stops at `target_db`, or where the filter is exact to
    # rounding (1e-9 dB); the largest error is read off the residuals
    stop = _EXACT_DB if target_db is None else max(target_db, _EXACT_DB)

    def reached(y, shape):
        return not custom and bool(
            np.abs(prob.errors(y, shape)).max() <= stop)

    def search(z, p, k, box):
        """VF, LM and Lawson from one start; the best (key, y, shape, lo,
        hi)."""
        x, shape = _pack(z, p, k)
        y, lo, hi = prob.start(x, shape, box)
        best = (key(y, shape), y, shape, lo, hi)
        if reached(y, shape):
            return best
        # vector fitting has no window model: not on a leaking estimate
        vf = None if (custom or prob.leak is not None) else vector_fit(
            prob.w, prob.log_samples, prob.weights, z, p,
            iterations=VF_ITERATIONS)
        if vf is not None and vf.zeros.size == z.size and np.all(
                vf.poles.real < 0) and np.all(vf.zeros.real < 0):
            xv, sv = _pack(vf.zeros, vf.poles, vf.gain)
            yv, lov, hiv = prob.start(xv, sv, box)
            kv = key(yv, sv)
            if kv < best[0]:
                best = (kv, yv, sv, lov, hiv)
        _, y, shape, lo, hi = best
        if reached(y, shape):
            return best

        def fun(u):
            return prob(u, shape)

        def done(u):
            return reached(u, shape)

        # on samples of a spectrum the least-squares fit is the start of
        # the Lawson rounds, which move it anyway: a 0.01 % gain over 6
        # steps (CLEAN_REL_GAIN); on an estimate the stop at a 0.1 % gain
        # over 6 steps keeps the fit off the noise
        y = levenberg_marquardt(fun, y, lo, hi, max_iter=steps,
                                rel_gain=CLEAN_REL_GAIN if prob.clean else 1e-3,
                                done=done).y
        if rounds:
            # a fixed number of rounds (no stop on the gain, but at once
            # where `done`): the path, and so the result, is the same on
            # any scale of omega and S
            y = lawson(fun, lambda u: prob.errors(u, shape), scale, y, lo,
                       hi, rounds=rounds, done=done,
                       keep="last").y
        ky = key(y, shape)
        return (ky, y, shape, lo, hi) if ky < best[0] else best

    x0, shape0 = _pack(zeros, poles, abs(gain))
    box0 = prob.box_for(x0, shape0)
    y0, lo0, hi0 = prob.start(x0, shape0, box0)
    before = key(y0, shape0)
    best = (before, y0, shape0, lo0, hi0)
    if starts != "generic":
        best = min(best, search(zeros, poles, abs(gain), box0),
                   key=lambda b: b[0])
    generic = []
    if starts != "given":
        generic.append(lambda: _interlaced(poles.size, zeros.size, prob.w))
        if objective == "minimax" and features is not None:
            generic.append(features)
    for i, make in enumerate(generic):
        if (not custom and best[0][0] <= GOOD_DB) or reached(best[1], best[2]):
            break
        if make is features:   # at the peaks and notches, if any found
            peaks, notches = make()
            if not (len(peaks) or len(notches)):
                continue
            z2, p2 = _featured(poles.size, zeros.size, prob.w, peaks,
                               notches)
        else:
            z2, p2 = make()
        x2, sh2 = _pack(z2, p2, 1.0)
        k2 = np.exp(0.5 * np.mean(prob.log_samples - _log_spectrum(
            x2, sh2, prob.w ** 2)[0]))
        best = min(best, search(z2, p2, k2, prob.box), key=lambda b: b[0])
    if objective == "minimax" and rounds and best[0][0] > GOOD_DB:
        # the minimax optimum near the best (Lawson's rounds stall short
        # of it where the largest error is reached at several samples)
        _, y, shape, lo, hi = best
        y = chebyshev(lambda u: prob.error_jacobian(u, shape), y, lo, hi,
                      done=lambda u: reached(u, shape)).y
        ky = key(y, shape)
        if ky < best[0]:
            best = (ky, y, shape, lo, hi)
    kbest, y, shape = best[:3]
    accepted = bool(kbest < before and np.all(np.isfinite(y)))
    if not accepted:
        y, shape, kbest = y0, shape0, before
    x = prob.to_x(y, shape) if accepted else x0
    z, p, k = _unpack(x, shape)
    return RefinedFilter(zeros=z, poles=p, gain=float(k), accepted=accepted,
                         objective=objective, before=before[0],
                         after=kbest[0], nfev=int(prob.nev))
