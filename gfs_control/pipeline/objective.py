"""What the refinement minimizes: residuals of a filter against the data.

Two parts, kept apart so that either can be swapped:

- the *model*, :class:`FilterResiduals`: a stable, minimum-phase filter in
  the log parameters of ``gfs_control.pipeline.refine`` (``log wn``, ``log(zeta -
  zeta_req)``, ``log c`` per section, ``log k``), its log spectrum
  ``v = ln |G(j omega)|^2`` at the samples (seen through an FFT window's
  kernel at the lowest bins of an estimate), and the Jacobian of ``v``;
- the *loss*, :class:`LogError`: residuals ``r(v)`` and ``dr/dv`` for the
  least-squares solver, here the weighted dB error of the samples.  Another
  loss (the likelihood of an estimate) is another class with the same two
  attributes and one method.

Examples
--------
>>> from gfs_control.pipeline.objective import FilterResiduals
>>> from gfs_control.pipeline.refine import _pack
>>> w = np.logspace(-1, 1, 30)
>>> S = gfs.filter_spectrum(ct.tf([1, 2], [1, 1]), w)
>>> x, shape = _pack(np.array([-2.0]), np.array([-1.0]), 1.0)
>>> prob = FilterResiduals(w, S)
>>> y, lo, hi = prob.start(x, shape)
>>> float(np.abs(prob.errors(y, shape)).max()) < 1e-12
True
"""

import functools

import numpy as np

from .leakage import LeakageOperator, dft_bin_width
from .likelihood import log_spectrum_sd
from .placement import NOISY_DB, noise_level
from .score import _at_floor, _one_sided

__all__ = ["LogError", "ToleratedError", "FilterResiduals", "log_spectrum_band"]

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


def _log_spectrum(x, shape, w2, chain=None):
    """``ln |G(j omega)|^2`` and its Jacobian in the log parameters.

    With ``chain=(g, h)`` (one number per second-order section each) the
    Jacobian is that of the refinement's parameters ``y`` instead, in which
    ``log zeta = log(zeta_req(wn) + exp(y_z))``: the columns of a section's
    ``log zeta`` are multiplied by ``h = d log zeta / d y_z`` and those of its
    ``log wn`` get ``g = d log zeta / d log wn`` times them
    (:meth:`FilterResiduals.log_spectrum`), without a second pass over J.
    """
    e = np.exp(np.minimum(np.maximum(x, -300.0), 300.0))
    iw, i1, s2, s1, iz = _slots(shape)
    # computed as (parameter, frequency): numpy's inner loops then run over
    # the frequencies, not over the few sections; J is returned transposed
    JT = np.empty((x.size, w2.size))   # every row is set below
    JT[-1] = 2.0
    val = np.full(w2.size, 2.0 * x[-1])
    if iw.size:
        wn, z = e[iw], e[iz]
        a1, a0 = 2.0 * z * wn, wn * wn
        q = a0[:, None] - w2
        t = (a1 * a1)[:, None] * w2
        d = q * q + t
        rd = 2.0 / d
        j1 = t * rd                 # d/d log a1 (= d/d log zeta), unsigned
        g, h = (0.0, 1.0) if chain is None else chain
        # d/d log wn = d/d log a1 + 2 d/d log a0, with 2 q a0 / d the latter
        JT[iw] = j1 * (s2 * (1.0 + g))[:, None] \
            + (q * rd) * (2.0 * s2 * a0)[:, None]
        JT[iz] = j1 * (s2 * h)[:, None]
        val += s2 @ np.log(d)
    if i1.size:
        c2 = e[i1] ** 2
        d1 = c2[:, None] + w2
        JT[i1] = (2.0 * s1 * c2)[:, None] / d1
        val += s1 @ np.log(d1)
    return val, JT.T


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


class LogError:
    """Weighted dB error of a log spectrum against log samples.

    ``r_k = c_k (v_k - ln S_k)`` with ``c_k = weight_k * 10 / ln 10``: in dB,
    times the sample weights.

    With a `log_floor`, a sample at the floor (raised to it by
    ``gfs_control.pipeline.samples.apply_floor``: the spectrum lies below)
    counts only where the model is above it: ``r_k = c_k max(v_k - ln S_k,
    0)``.

    Attributes
    ----------
    log_samples, weights : ndarray
    floored : ndarray of bool or None
        The samples at the floor (``score._at_floor``).

    Examples
    --------
    >>> from gfs_control.pipeline.objective import LogError
    >>> r, drdv = LogError(np.zeros(2), np.ones(2))(np.log([10.0, 1.0]))
    >>> np.round(r, 9).tolist(), bool(np.allclose(drdv, 10 / np.log(10)))
    ([10.0, 0.0], True)
    >>> r, _ = LogError(np.zeros(2), np.ones(2), log_floor=0.0)(
    ...     np.log([10.0, 0.1]))
    >>> np.round(r, 9).tolist()     # below the floor: no error
    [10.0, 0.0]
    """

    def __init__(self, log_samples, weights, log_floor=None):
        self.log_samples = np.asarray(log_samples, dtype=float)
        self.weights = np.asarray(weights, dtype=float)
        self._c = self.weights * _DB
        self.floored = _at_floor(self.log_samples, log_floor)

    def __call__(self, v):
        """Residuals at the log spectrum `v`, and their derivative in `v`
        (one per residual: the loss is separable)."""
        r = self._c * (v - self.log_samples)
        if self.floored is None:
            return r, self._c
        r, below = _one_sided(r, self.floored)
        return r, np.where(below, 0.0, self._c)


class ToleratedError:
    """The dB error of a log spectrum in units of a tolerance per sample,
    squared: ``r_k = sign(e_k) (e_k / tau_k)^2``.

    The sum of squares is ``sum (e_k / tau_k)^4``, an L4 norm of the errors
    in tolerances: it presses on the samples furthest outside theirs, as the
    largest error would, and lets samples with a wide tolerance (a level
    held below the band to within 3 dB) move where the data need it.

    Examples
    --------
    >>> from gfs_control.pipeline.objective import ToleratedError
    >>> r, _ = ToleratedError(np.zeros(2), [1.0, 2.0])(np.log([10.0, 10.0]))
    >>> np.round(r, 9).tolist()
    [100.0, 25.0]
    """

    def __init__(self, log_samples, tolerance):
        self.log_samples = np.asarray(log_samples, dtype=float)
        self._c = _DB / np.asarray(tolerance, dtype=float)

    def __call__(self, v):
        """Residuals at the log spectrum `v`, and their derivative in `v`."""
        e = self._c * (v - self.log_samples)
        return np.sign(e) * e * e, 2.0 * np.abs(e) * self._c


class FilterResiduals:
    """The refinement's least-squares problem on one data set.

    Parameters
    ----------
    omega, S : array_like
        Samples (``S <= 0`` ignored); binned to at most `max_points`
        (as the refinement bins them).
    max_points : int
    leakage, bin_width, detrend
        As for :func:`refine_filter`: the window of an FFT
        estimate, whose lowest bins are compared with the filter's spectrum
        seen through the window's kernel.
    min_width : float or array_like
        Narrowest peak or notch in local sample spacings (one value, or one
        per sample of `omega`), imposed by the change of variables
        ``zeta = zeta_req(wn) + exp(t)``.
    loss : callable, optional
        ``loss(v) -> (r, dr/dv)`` for the log spectrum ``v`` at the binned
        frequencies ``w``; default :class:`LogError` of the binned
        samples.
    floor : float, optional
        The level samples were raised to (``Samples.floor_level``): the
        default loss counts a sample at it only where the model is above.

    Attributes
    ----------
    w, log_samples, weights : ndarray
        The binned frequencies, ``ln S`` there and the least-squares weights.
    box : tuple
        Default bounds ``(log wn_min, log wn_max, log zeta_max)``: natural
        frequencies within a decade of the band, damping at most 10.
    clean : bool
        True for samples of a spectrum: no estimate's window, one
        `min_width` for all (an estimate gets one per sample).
    noise_db : float
        :func:`noise_level` of the binned samples.
    nev : int
        Residual evaluations so far.
    """

    def __init__(self, omega, S, *, max_points=1024, leakage=None,
                 bin_width=None, detrend="constant", min_width=0.25,
                 loss=None, floor=None):
        omega = np.asarray(omega, dtype=float)
        w, ls, wt = _binned(omega, np.asarray(S, dtype=float), max_points)
        self.w, self.log_samples, self.weights = w, ls, wt
        self._w2 = w * w
        self.loss = LogError(ls, wt, None if floor is None else
                             np.log(floor)) if loss is None else loss
        self.leak = None
        if leakage is not None:
            if bin_width is None:
                bin_width = dft_bin_width(omega)
                if bin_width is None:
                    raise ValueError(
                        f"leakage={leakage!r} needs samples on a DFT grid "
                        "k*d (or bin_width=d); omega is not evenly spaced "
                        "from 0")
            leak = LeakageOperator(w, bin_width, leakage, detrend=detrend)
            if leak.index.size:
                self.leak = leak
                self._n2 = leak.nodes ** 2
        wpos = w[w > 0]
        self.box = (np.log(wpos.min() / 10.0), np.log(wpos.max() * 10.0),
                    np.log(10.0))
        mw = np.asarray(min_width, dtype=float)
        self.clean = self.leak is None and mw.ndim == 0
        pos = w > 0
        self.noise_db = float(noise_level(w[pos], np.exp(ls[pos])))
        lw, first = np.unique(np.log(omega[omega > 0]), return_index=True)
        mw = (np.broadcast_to(mw, omega.shape)[omega > 0][first] if mw.ndim
              else np.full(lw.size, float(mw)))
        if lw.size < 2:  # one positive sample: no spacing to speak of
            lw, mw = np.r_[lw, lw + 1.0], np.r_[mw, mw]
        gap = mw * np.gradient(lw)
        self._lw, self._gap = lw, gap
        self._dgap = (np.gradient(np.log(gap), lw) if lw.size > 2
                      else np.zeros(lw.size))
        self._zr_lo, self._zr_hi = np.log(1e-4), np.log(np.sqrt(0.5))
        self.nev = 0
        self._cache = (None, None)

    def zeta_req(self, lwn):
        """``log zeta_req`` at ``log wn`` and its derivative in ``log wn``."""
        raw = np.log(0.5 * np.interp(lwn, self._lw, self._gap))
        d = np.interp(lwn, self._lw, self._dgap) * (lwn > self._lw[0]) * (
            lwn < self._lw[-1])
        inside = (raw > self._zr_lo) & (raw < self._zr_hi)
        return np.minimum(np.maximum(raw, self._zr_lo), self._zr_hi), \
            d * inside

    def bounds(self, shape, box=None):
        """Lower and upper bounds of the parameters ``y`` in `box`."""
        lo_w, hi_w, lz_hi = self.box if box is None else box
        nzs, nzf, nps, npf = shape
        lo, hi = [], []
        for ns, nf in ((nzs, nzf), (nps, npf)):
            lo += [lo_w, np.log(1e-6)] * ns + [lo_w] * nf
            hi += [hi_w, lz_hi] * ns + [hi_w] * nf
        return np.r_[lo, -np.inf], np.r_[hi, np.inf]

    def box_for(self, x, shape):
        """The default box widened to hold the log parameters `x`."""
        iw, i1, _, _, iz = _slots(shape)
        lw = x[np.r_[iw, i1]]
        b = self.box
        return (min(b[0], float(np.min(lw, initial=np.inf)) - 1e-6),
                max(b[1], float(np.max(lw, initial=-np.inf)) + 1e-6),
                max(b[2], float(np.max(x[iz], initial=-np.inf)) + 1e-6))

    def start(self, x, shape, box=None):
        """Parameters ``y`` of the filter `x` (log parameters, as
        ``gfs_control.pipeline.refine._pack`` gives them), projected into the
        bounds of `box` (default: a box that holds `x`), and the bounds."""
        box = self.box_for(x, shape) if box is None else box
        lo, hi = self.bounds(shape, box)
        iw, _, _, _, iz = _slots(shape)
        y = np.clip(x, lo + 1e-9, hi - 1e-9)
        zr = np.exp(self.zeta_req(y[iw])[0])
        y[iz] = np.log(np.maximum(np.exp(x[iz]) - zr, 1e-2 * zr))
        return np.clip(y, lo + 1e-9, hi - 1e-9), lo, hi

    def to_x(self, y, shape):
        """Log parameters of the filter ``y`` stands for."""
        return self._to_x(y, shape)[0]

    def _to_x(self, y, shape):
        iw, _, _, _, iz = _slots(shape)
        x = np.array(y, dtype=float)
        lzr, dlzr = self.zeta_req(y[iw])
        zr = np.exp(lzr)
        x[iz] = np.log(zr + np.exp(y[iz]))
        return x, zr, dlzr

    def log_expectation(self, x, shape, chain=None):
        """``v`` (the model's log spectrum at ``w``, through the window at
        an estimate's lowest bins) and ``dv/dx`` in the log parameters
        `x` (``gfs_control.pipeline.refine._pack``); with `chain`, ``dv/dy``
        (:func:`_log_spectrum`)."""
        v, J = _log_spectrum(x, shape, self._w2, chain)
        leak = self.leak
        if leak is not None:  # the estimate's expectation, low bins
            vn, Jn = _log_spectrum(x, shape, self._n2, chain)
            Sn = np.exp(vn - vn.max())
            E = leak.K @ Sn
            v[leak.index] = np.log(E) + vn.max()
            J[leak.index] = (leak.K @ (Sn[:, None] * Jn)) / E[:, None]
        return v, J

    def log_spectrum(self, y, shape):
        """``v`` (:meth:`log_expectation`) and ``dv/dy``."""
        iz = _slots(shape)[4]
        x, zr, dlzr = self._to_x(y, shape)
        z = np.exp(x[iz])
        # d log zeta / d log wn and d log zeta / d y_z
        return self.log_expectation(x, shape, chain=(zr * dlzr / z,
                                                     np.exp(y[iz]) / z))

    def __call__(self, y, shape):
        """Residuals at ``y`` and their Jacobian (cached for the last y)."""
        key = (shape, np.asarray(y, dtype=float).tobytes())
        if self._cache[0] != key:
            self.nev += 1
            v, J = self.log_spectrum(y, shape)
            r, drdv = self.loss(v)
            self._cache = (key, (r, J * drdv[:, None]))
        return self._cache[1]

    def errors(self, y, shape):
        """dB errors ``10 log10(model / S)`` at ``w`` (unweighted)."""
        if isinstance(self.loss, LogError):   # residuals: weighted dB errors
            return self(y, shape)[0] / self.loss.weights
        v = self.log_spectrum(y, shape)[0]
        return _DB * (v - self.log_samples)

    def error_jacobian(self, y, shape):
        """:meth:`errors` and their Jacobian in ``y``."""
        if isinstance(self.loss, LogError):
            r, J = self(y, shape)
            w = self.loss.weights
            return r / w, J / w[:, None]
        v, J = self.log_spectrum(y, shape)
        return _DB * (v - self.log_samples), _DB * J

    def rms_max(self, y, shape):
        """Weighted RMS and largest absolute dB error."""
        e = self.errors(y, shape)
        return (float(np.sqrt(np.average(e * e, weights=self.weights ** 2))),
                float(np.max(np.abs(e))))


def log_spectrum_band(roots, likelihood, omega):
    """Standard deviation of ``ln |G(j omega)|^2`` of a filter fitted by
    :class:`LikelihoodSearch` (normalized units): the Fisher information
    of its likelihood (:func:`log_spectrum_sd`).

    Parameters
    ----------
    roots : Roots
    likelihood : tuple
        ``(w, dof, gamma, leakage)`` of the search's bins.
    omega : ndarray
        Normalized frequencies.
    """
    w, dof, gamma, (window, bin_width, detrend) = likelihood
    prob = FilterResiduals(w, np.ones(w.size), max_points=w.size,
                           leakage=window, bin_width=bin_width,
                           detrend=detrend)
    x, shape = _pack(roots.zeros, roots.poles, roots.gain)
    J = prob.log_expectation(x, shape)[1]
    Je = _log_spectrum(x, shape, np.asarray(omega, dtype=float) ** 2)[1]
    return log_spectrum_sd(J, dof, Je, gamma)
