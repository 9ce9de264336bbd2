"""What the refinement minimizes: residuals of a filter against the data.

Two parts, kept apart so that either can be swapped:

- the *model*, :class:`~gfs_control.algorithm.FilterResiduals`: a stable, minimum-phase filter in
  the log parameters of ``gfs_control.refine`` (``log wn``, ``log(zeta -
  zeta_req)``, ``log c`` per section, ``log k``), its log spectrum
  ``v = ln |G(j omega)|^2`` at the samples (seen through an FFT window's
  kernel at the lowest bins of an estimate), and the Jacobian of ``v``;
- the *loss*, :class:`~gfs_control.algorithm.LogError`: residuals ``r(v)`` and ``dr/dv`` for the
  least-squares solver, here the weighted dB error of the samples.  Another
  loss (the likelihood of an estimate) is another class with the same two
  attributes and one method.

Examples
--------
>>> from gfs_control.objective import FilterResiduals
>>> from gfs_control.refine import _pack
>>> w = np.logspace(-1, 1, 30)
>>> S = gfs.filter_spectrum(ct.tf([1, 2], [1, 1]), w)
>>> x, shape = _pack(np.array([-2.0]), np.array([-1.0]), 1.0)
>>> prob = FilterResiduals(w, S)
>>> y, lo, hi = prob.start(x, shape)
>>> float(np.abs(prob.errors(y, shape)).max()) < 1e-12
True
"""

import numpy as np

from .leakage import LeakageOperator, dft_bin_width
from .placement import noise_level

__all__ = ["LogError", "FilterResiduals"]

_DB = 10.0 / np.log(10.0)


class LogError:
    """Weighted dB error of a log spectrum against log samples.

    ``r_k = c_k (v_k - ln S_k)`` with ``c_k = weight_k * 10 / ln 10``: in dB,
    times the sample weights.

    Attributes
    ----------
    log_samples, weights : ndarray

    Examples
    --------
    >>> from gfs_control.objective import LogError
    >>> r, drdv = LogError(np.zeros(2), np.ones(2))(np.log([10.0, 1.0]))
    >>> np.round(r, 9).tolist(), bool(np.allclose(drdv, 10 / np.log(10)))
    ([10.0, 0.0], True)
    """

    def __init__(self, log_samples, weights):
        self.log_samples = np.asarray(log_samples, dtype=float)
        self.weights = np.asarray(weights, dtype=float)
        self._c = self.weights * _DB

    def __call__(self, v):
        """Residuals at the log spectrum `v`, and their derivative in `v`
        (one per residual: the loss is separable)."""
        return self._c * (v - self.log_samples), self._c


class FilterResiduals:
    """The refinement's least-squares problem on one data set.

    Parameters
    ----------
    omega, S : array_like
        Samples (``S <= 0`` ignored); binned to at most `max_points`
        (as the refinement bins them).
    max_points : int
    leakage, bin_width, detrend
        As for :func:`~gfs_control.algorithm.refine_filter`: the window of an FFT
        estimate, whose lowest bins are compared with the filter's spectrum
        seen through the window's kernel.
    min_width : float or array_like
        Narrowest peak or notch in local sample spacings (one value, or one
        per sample of `omega`), imposed by the change of variables
        ``zeta = zeta_req(wn) + exp(t)``.
    loss : callable, optional
        ``loss(v) -> (r, dr/dv)`` for the log spectrum ``v`` at the binned
        frequencies ``w``; default :class:`~gfs_control.algorithm.LogError` of the binned
        samples.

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
        :func:`~gfs_control.algorithm.noise_level` of the binned samples.
    nev : int
        Residual evaluations so far.
    """

    def __init__(self, omega, S, *, max_points=1024, leakage=None,
                 bin_width=None, detrend="constant", min_width=0.25,
                 loss=None):
        from .refine import _binned     # the binning is the refinement's
        omega = np.asarray(omega, dtype=float)
        w, ls, wt = _binned(omega, np.asarray(S, dtype=float), max_points)
        self.w, self.log_samples, self.weights = w, ls, wt
        self._w2 = w * w
        self.loss = LogError(ls, wt) if loss is None else loss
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
        from .refine import _slots
        iw, i1, _, _, iz = _slots(shape)
        lw = x[np.r_[iw, i1]]
        b = self.box
        return (min(b[0], float(np.min(lw, initial=np.inf)) - 1e-6),
                max(b[1], float(np.max(lw, initial=-np.inf)) + 1e-6),
                max(b[2], float(np.max(x[iz], initial=-np.inf)) + 1e-6))

    def start(self, x, shape, box=None):
        """Parameters ``y`` of the filter `x` (log parameters, as
        ``gfs_control.refine._pack`` gives them), projected into the
        bounds of `box` (default: a box that holds `x`), and the bounds."""
        from .refine import _slots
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
        from .refine import _slots
        iw, _, _, _, iz = _slots(shape)
        x = np.array(y, dtype=float)
        lzr, dlzr = self.zeta_req(y[iw])
        zr = np.exp(lzr)
        x[iz] = np.log(zr + np.exp(y[iz]))
        return x, zr, dlzr

    def log_expectation(self, x, shape):
        """``v`` (the model's log spectrum at ``w``, through the window at
        an estimate's lowest bins) and ``dv/dx`` in the log parameters
        `x` (``gfs_control.refine._pack``)."""
        from .refine import _log_spectrum
        v, J = _log_spectrum(x, shape, self._w2)
        leak = self.leak
        if leak is not None:  # the estimate's expectation, low bins
            vn, Jn = _log_spectrum(x, shape, self._n2)
            Sn = np.exp(vn - vn.max())
            E = leak.K @ Sn
            v[leak.index] = np.log(E) + vn.max()
            J[leak.index] = (leak.K @ (Sn[:, None] * Jn)) / E[:, None]
        return v, J

    def log_spectrum(self, y, shape):
        """``v`` (:meth:`log_expectation`) and ``dv/dy``."""
        from .refine import _slots
        iw, _, _, _, iz = _slots(shape)
        x, zr, dlzr = self._to_x(y, shape)
        v, J = self.log_expectation(x, shape)
        z = np.exp(x[iz])
        Jz = J[:, iz]          # a copy (fancy indexing)
        J[:, iz] = Jz * (np.exp(y[iz]) / z)
        J[:, iw] += Jz * (zr * dlzr / z)
        return v, J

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

    def rms_max(self, y, shape):
        """Weighted RMS and largest absolute dB error."""
        e = self.errors(y, shape)
        return (float(np.sqrt(np.average(e * e, weights=self.weights ** 2))),
                float(np.max(np.abs(e))))
