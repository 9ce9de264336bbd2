"""One measure of a candidate filter against the data.

Every decision of :func:`fit_spectrum` (the automatic order, the relative
degree, relocation, keeping the refinement) compares candidate filters by
:class:`Scorer`, and the final guard reports what it measures on the filter
that is returned.  Candidates are kept as :class:`Roots` (zeros, poles and
gain of the normalized filter) between the stages; python-control objects
are built once, at the end.

The error at a sample is ``e_k = 10 log10(Shat_k / S_k)`` in dB, where
``Shat = |G(j omega)|^2``, or, for an FFT estimate whose window leakage is
modelled, the filter's spectrum seen through the window at the lowest bins
(:class:`LeakageOperator`).  Samples with ``S_k <= 0`` carry no information
about a log error and are skipped; a sample at ``omega = 0`` counts like any
other.
"""

from dataclasses import dataclass, field

import numpy as np

from .likelihood import whittle_deviance, whittle_level

__all__ = ["Roots", "Score", "Scorer", "log_spectrum", "log_weights"]

_DB = 10.0 / np.log(10.0)


@dataclass(frozen=True)
class Roots:
    """A filter ``gain * prod(s - z) / prod(s - p)`` as its roots.

    Attributes
    ----------
    zeros, poles : ndarray of complex
        Conjugates paired; no more zeros than poles.
    gain : float
        Positive.

    Examples
    --------
    >>> r = gfs.algorithm.Roots([-2.0], [-1.0], 1.0)
    >>> r.order, r.relative_degree
    (1, 0)
    """

    zeros: np.ndarray
    poles: np.ndarray
    gain: float

    def __post_init__(self):
        object.__setattr__(self, "zeros", np.asarray(self.zeros, dtype=complex))
        object.__setattr__(self, "poles", np.asarray(self.poles, dtype=complex))
        object.__setattr__(self, "gain", float(self.gain))

    @property
    def order(self):
        """Number of poles (states of a minimal realization)."""
        return int(self.poles.size)

    @property
    def relative_degree(self):
        return int(self.poles.size - self.zeros.size)

    def is_stable_minimum_phase(self):
        """True if every pole and zero has a negative real part."""
        return bool(np.all(self.poles.real < 0) and np.all(self.zeros.real < 0)
                    and np.isfinite(self.gain) and self.gain > 0)

    def scaled(self, w_scale, s_scale):
        """The same filter in other units: ``sqrt(s_scale) G(s / w_scale)``.

        Examples
        --------
        >>> r = gfs.algorithm.Roots([], [-1.0], 1.0).scaled(10.0, 4.0)
        >>> r.poles, r.gain
        (array([-10.+0.j]), 20.0)
        """
        lg = (0.5 * np.log(s_scale) + np.log(self.gain)
              + self.relative_degree * np.log(w_scale))
        with np.errstate(over="ignore"):
            gain = float(np.exp(lg))
        return Roots(self.zeros * w_scale, self.poles * w_scale, gain)

    def without_cancelling_pairs(self, rtol=1e-6):
        """The filter with pole-zero pairs that cancel to `rtol` removed.

        A zero within ``rtol |p|`` of a pole ``p`` changes ``|G(j omega)|``
        by less than ``20 log10(1 + rtol)`` dB at any frequency (9e-6 dB
        at the default).

        Examples
        --------
        >>> r = gfs.algorithm.Roots([-240.6, -1.0], [-240.6 * (1 + 1e-9), -2.0, -3.0], 1.0)
        >>> r.without_cancelling_pairs().poles
        array([-2.+0.j, -3.+0.j])
        """
        z, p = list(self.zeros), list(self.poles)
        changed = True
        while changed and z:
            changed = False
            for i, q in enumerate(p):
                d = np.abs(np.asarray(z) - q)
                j = int(np.argmin(d))
                if d[j] <= rtol * abs(q):
                    # (s - z)/(s - p) -> 1: the leading gain is unchanged
                    z.pop(j)
                    p.pop(i)
                    changed = True
                    break
        return Roots(np.array(z, dtype=complex), np.array(p, dtype=complex),
                     self.gain)


def log_spectrum(roots, omega):
    """``ln |G(j omega)|^2`` of a filter given by its roots.

    Examples
    --------
    >>> lg = gfs.algorithm.log_spectrum(gfs.algorithm.Roots([], [-1.0], 1.0), [0.0, 1.0])
    >>> np.round(np.exp(lg), 12)
    array([1. , 0.5])
    """
    jw = 1j * np.asarray(omega, dtype=float)[:, None]
    return (2.0 * np.log(roots.gain)
            + np.sum(np.log(np.abs(jw - roots.zeros[None, :]) ** 2), axis=1)
            - np.sum(np.log(np.abs(jw - roots.poles[None, :]) ** 2), axis=1))


@dataclass(frozen=True)
class Score:
    """A candidate filter measured against the data by :class:`Scorer`.

    Attributes
    ----------
    max_db : float
        Largest ``|e_k|`` over the samples (dB).
    rms_db : float
        Weighted RMS of ``e_k`` (dB), with the weights of the refinement.
    error_db : ndarray
        ``e_k`` at the samples with ``S_k > 0`` (NaN elsewhere).
    key : tuple
        What decisions compare: ``(max_db, rms_db)`` on samples of a
        spectrum, ``(rms_db, max_db)`` on a noisy estimate, where the
        largest error is set by the noise; ``(deviance, rms_db)`` on an
        estimate of known degrees of freedom.
    deviance : float or None
        The Whittle deviance (:func:`whittle_deviance`) on an estimate of
        known degrees of freedom (``Scorer(dof=)``), else None.
    """

    max_db: float
    rms_db: float
    error_db: np.ndarray = field(repr=False)
    key: tuple = field(repr=False)
    deviance: float | None = None

    def __lt__(self, other):
        return self.key < other.key


def _at_floor(log_s, log_floor):
    """Mask of the samples (``ln S``) at a floor they were raised to
    (``gfs_control.pipeline.samples.apply_floor``, ``ln`` of its level), or
    None where there is no floor or no sample at it.

    Examples
    --------
    >>> from gfs_control.pipeline.score import _at_floor
    >>> _at_floor(np.log([1e-6, 1.0]), np.log(1e-6)).tolist(), _at_floor(np.zeros(2), None)
    ([True, False], None)
    """
    if log_floor is None:
        return None
    low = np.asarray(log_s) <= log_floor + 1e-9
    return low if low.any() else None


def _one_sided(e, floored):
    """Errors `e` with those of the samples at the floor (`floored`, from
    ``_at_floor``) that lie below it set to 0 (the spectrum lies below
    the floor there), and the mask of those set.

    Examples
    --------
    >>> from gfs_control.pipeline.score import _one_sided
    >>> e, below = _one_sided(np.array([-1.0, -1.0, 2.0]), np.array([False, True, True]))
    >>> e.tolist(), below.tolist()
    ([-1.0, 0.0, 2.0], [False, True, False])
    """
    below = floored & (e < 0)
    return np.where(below, 0.0, e), below


class Scorer:
    """The measure of candidate filters against the (normalized) samples.

    Parameters
    ----------
    omega, S : array_like
        The samples.
    noisy : bool
        Decide by the RMS error (an estimate, whose largest error is noise)
        instead of the largest error.
    leakage : {None, 'hann', 'hamming', 'boxcar'}
        With a window, the filter's spectrum is compared through it at the
        lowest bins (the expectation of an FFT estimate,
        :class:`LeakageOperator`), with `bin_width` and `detrend`.
    weights : array_like, optional
        Weights of the RMS error (default: :func:`log_weights`).
    dof : array_like, optional
        The equivalent degrees of freedom of an estimate, one per sample:
        candidates are then compared by their Whittle deviance
        (:mod:`gfs_control.pipeline.likelihood`), the estimate's likelihood.
    floor : float, optional
        The level samples were raised to (``Samples.floor_level``; the
        spectrum lies below it there): a sample at it counts as an error
        only where the filter is above it.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 20)
    >>> scorer = gfs.algorithm.Scorer(w, 1 / (1 + w**2))
    >>> sc = scorer(gfs.algorithm.Roots([], [-1.0], 1.0))
    >>> bool(sc.max_db < 1e-12), bool(scorer(gfs.algorithm.Roots([], [-2.0], 2.0)) > sc)
    (True, True)
    """

    def __init__(self, omega, S, *, noisy=False, leakage=None, bin_width=None,
                 detrend="constant", weights=None, dof=None, floor=None):
        self.omega = np.asarray(omega, dtype=float)
        self.S = np.asarray(S, dtype=float)
        self.ok = self.S > 0
        self.dof = (None if dof is None else
                    np.broadcast_to(np.asarray(dof, dtype=float),
                                    self.S.shape)[self.ok])
        self.log_s = np.log(self.S[self.ok])
        self.floored = _at_floor(self.log_s,
                                None if floor is None else np.log(floor))
        self.noisy = bool(noisy)
        self.leakage = None
        if leakage is not None:
            from .leakage import LeakageOperator

            op = LeakageOperator(self.omega[self.ok], bin_width, leakage,
                                 detrend=detrend)
            self.leakage = op if op.index.size else None
        wt = log_weights(self.omega[self.ok]) if weights is None else weights
        self.weights = np.asarray(wt, dtype=float) ** 2
        self._options = dict(noisy=noisy, leakage=leakage,
                             bin_width=bin_width, detrend=detrend,
                             floor=floor)
        self._dof = dof

    def restricted(self, mask):
        """The same measure on the samples ``omega[mask]`` only (the data
        without an extrapolation, say), with default weights."""
        mask = np.asarray(mask, dtype=bool)
        dof = (None if self._dof is None else
               np.broadcast_to(np.asarray(self._dof, dtype=float),
                               self.S.shape)[mask])
        return Scorer(self.omega[mask], self.S[mask], dof=dof,
                      **self._options)

    def model(self, roots):
        """``ln`` of what the samples estimate, for this filter."""
        v = log_spectrum(roots, self.omega[self.ok])
        lk = self.leakage
        if lk is not None:  # the estimate's expectation at the lowest bins
            vn = log_spectrum(roots, lk.nodes)
            top = vn.max()
            v[lk.index] = np.log(lk.K @ np.exp(vn - top)) + top
        return v

    def __call__(self, roots):
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            e = _DB * (self.model(roots) - self.log_s)
        if not np.all(np.isfinite(e)):
            e = np.where(np.isfinite(e), e, np.inf)
        if self.floored is not None:   # below the floor: no error
            e = _one_sided(e, self.floored)[0]
        err = np.full(self.S.shape, np.nan)
        err[self.ok] = e
        mx = float(np.max(np.abs(e)))
        rms = float(np.sqrt(np.average(e * e, weights=self.weights)))
        if self.dof is not None:
            dev = (whittle_deviance(self.log_s, self.log_s + e / _DB,
                                    self.dof) if np.all(np.isfinite(e))
                   else np.inf)
            return Score(mx, rms, err, (dev, rms), dev)
        key = (rms, mx) if self.noisy else (mx, rms)
        return Score(mx, rms, err, key)


    def fit_gain(self, roots):
        """The same roots with the gain that is best by this measure.

        A gain shifts every log error by the same amount: the best gain
        centres the error range on samples of a spectrum, and zeros the
        weighted mean error on a noisy estimate.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 20)
        >>> scorer = gfs.algorithm.Scorer(w, 4 / (1 + w**2))
        >>> scorer.fit_gain(gfs.algorithm.Roots([], [-1.0], 1.0)).gain
        2.0
        """
        e = self(roots).error_db[self.ok]
        if not np.all(np.isfinite(e)):
            return roots
        if self.dof is not None:   # the likelihood's gain
            shift = -_DB * whittle_level(-e / _DB, self.dof)
        else:
            shift = (float(np.average(e, weights=self.weights)) if self.noisy
                     else 0.5 * float(e.max() + e.min()))
        return Roots(roots.zeros, roots.poles,
                     roots.gain * 10.0 ** (-shift / 20.0))


def log_weights(omega):
    """Per-sample weights halfway between one per sample and one per unit
    of log frequency (the square root of the local log spacing, relative).

    On a logarithmic grid every sample has weight 1; on the linear grid of
    an FFT estimate the lowest decade keeps a fair share of the total
    without its few samples carrying a hundred times the weight of one at
    the top.  A sample at ``omega = 0`` gets its neighbour's weight.

    Examples
    --------
    >>> np.round(gfs.algorithm.log_weights(np.logspace(0, 1, 5)), 12)
    array([1., 1., 1., 1., 1.])
    """
    w = np.asarray(omega, dtype=float)
    pos = w > 0
    out = np.ones(w.size)
    if np.count_nonzero(pos) > 1:
        d = np.gradient(np.log(w[pos]))
        out[pos] = (d / d.mean()) ** 0.25
        out[~pos] = out[pos][0]
    return out
