"""The decisions of a fit to an estimate, made by its likelihood.

On an estimate whose degrees of freedom are known (``fit_spectrum(dof=)``,
:func:`fit_signal`) or read off its scatter, :class:`LikelihoodSearch`
takes the place of :class:`OrderSearch`: each filter is polished by
maximum likelihood (the Whittle deviance, :class:`Whittle`, through the
window's kernel at the lowest bins), in the stable, minimum-phase
parametrization of the refinement; the order and the relative degree (1 or
2, and the one read at the top of the band) are those of the smallest BIC
(:func:`bic`, corrected for the correlation of neighbouring bins).  A
spectral line (:func:`spectral_lines`) is taken out of the fit and named.
"""

from dataclasses import replace

import numpy as np

from .pipeline.likelihood import (Whittle, bic, bin_correlation, goodness_of_fit,
                         spectral_lines, whittle_deviance, whittle_level)
from .pipeline.objective import FilterResiduals
from .pipeline.polish import levenberg_marquardt
from .pipeline.objective import _pack, _unpack
from .pipeline.refine import _interlaced
from .pipeline.score import Roots
from .selection import _assembled
from .pipeline.stages import noisy_widths, resonance_finder

__all__ = ["LikelihoodSearch"]

#: A fit at a larger order is tried until the BIC has risen above its
#: smallest value at this many orders in a row.
BIC_PATIENCE = 2
#: Levenberg-Marquardt steps every start gets before the best goes on.
SCREEN_STEPS = 8


class LikelihoodSearch:
    """Order, relative degree and filter of an estimate, by likelihood.

    Parameters
    ----------
    reduced : Reduced
        The GFS factor (its filters are the starts).
    samples : Samples
        With ``samples.dof``.
    prior : PriorChoice
    opts : FitOptions
    scorer : Scorer
        With the same ``dof``: its ``deviance`` is the measure.
    leakage : tuple
        ``(window, bin_width, detrend)``.

    Attributes
    ----------
    gamma : float
        Bin correlation of the window (:func:`bin_correlation`).
    tried : dict
        ``(order, relative degree)`` -> Candidate.
    lines : list of ndarray
        Indices (into the data) of the spectral lines left out of the fit.
    narrow : list of ndarray
        Line candidates that were fitted (as resonances narrower than a
        bin) rather than left out.
    largest : int
        The largest order tried.
    p_value : float or None
        Goodness of fit of the returned filter (:func:`goodness_of_fit`).
    missed : str or None
        Warning text: with ``order=None``, the model family does not
        explain the estimate even at the largest order tried.
    """

    def __init__(self, reduced, samples, prior, opts, scorer, leakage):
        self.reduced, self.samples, self.prior = reduced, samples, prior
        self.opts, self.scorer, self.leakage = opts, scorer, leakage
        self.gamma = bin_correlation(leakage[0]) if leakage[0] else 1.0
        data = samples.scored & samples.positive & (samples.w > 0)
        self._index = np.flatnonzero(data)
        self.w, self.s = samples.w[data], samples.s[data]
        self.dof = np.asarray(samples.dof, dtype=float)[data].copy()
        self.features = resonance_finder(samples.w, samples.s)
        self.width, self.width_note = noisy_widths(
            self.w, np.ones(self.w.size, dtype=bool), self.features)
        self.tried, self.lines, self.missed = {}, [], None
        self.p_value = None
        self._problem()

    def _problem(self):
        window, bin_width, detrend = self.leakage
        self.prob = FilterResiduals(
            self.w, self.s, max_points=self.w.size, leakage=window,
            bin_width=bin_width, detrend=detrend, min_width=self.width,
            loss=Whittle(np.log(self.s), self.dof))

    # ---------------------------------------------------------- measures
    def n_params(self, cand):
        """Free parameters: zeros, poles and the gain."""
        return cand.roots.zeros.size + cand.roots.poles.size + 1

    def criterion(self, cand):
        """The BIC of a candidate (:func:`bic`)."""
        n = int(np.count_nonzero(self.dof > 0))
        return bic(self._deviance(cand.roots), self.n_params(cand), n,
                   self.gamma)

    def _deviance(self, roots):
        """The Whittle deviance of a filter over the bins of the fit."""
        return whittle_deviance(np.log(self.s),
                                self._data(self.scorer.model(roots)),
                                self.dof)

    def max_order(self):
        """Largest order: the factor's rank plus the relative degree, at
        most (bins - 1) / 4 (a pole pair per eight bins)."""
        n = self.reduced.nmax + (self.prior.r or 0)
        return int(max(1, min(n, (self.w.size - 1) // 4 or 1)))

    # ------------------------------------------------------------ starts
    def _gfs(self, n):
        key = ("gfs", n)
        if key not in self.tried:
            self.tried[key] = _assembled(self.reduced, self.prior, n,
                                         self.scorer)
        return self.tried[key]

    def unrefined(self, n):
        """The best order-n GFS filter (before the likelihood polish)."""
        return min(self._gfs(n), key=lambda c: c.score.key)

    def degrees(self, n):
        """Relative degrees tried at order n: 1, 2 and the detected one."""
        return sorted(d for d in {1, 2, self.prior.r or 0} if d <= n)

    def _starts(self, n, d):
        """Starts for order n, relative degree d: the GFS filter of that
        relative degree (else the best one, roots adapted), the fits of
        order n - 1 a pole (and a zero) added, and poles and zeros
        interlaced over the band where no lower order was fitted."""
        m = n - d
        gfs = self._gfs(n)
        same = [c for c in gfs if c.roots.relative_degree == d]
        best = min(same or gfs, key=lambda c: c.score.key)
        out = [_adapted(best.roots, m, n, self.w)]
        nested = [self.tried[k] for k in ((n - 1, d), (n - 1, d - 1))
                  if k in self.tried]
        out += [_adapted(c.roots, m, n, self.w) for c in nested]
        if not nested:
            z, p = _interlaced(n, m, self.w)
            out.append(Roots(z, p, 1.0))
        return out

    def _polished(self, roots, steps):
        """`roots` polished by maximum likelihood (at most `steps`
        Levenberg-Marquardt steps): (deviance, Roots)."""
        prob = self.prob
        x, shape = _pack(roots.zeros, roots.poles, roots.gain)
        y, lo, hi = prob.start(x, shape)
        # the likelihood's gain first (a shift of the log spectrum)
        v = prob.log_spectrum(y, shape)[0]
        y[-1] += 0.5 * whittle_level(prob.loss.log_samples - v, self.dof)
        res = levenberg_marquardt(lambda q: prob(q, shape), y, lo, hi,
                                  max_iter=steps, rel_gain=1e-4)
        z, p, k = _unpack(prob.to_x(res.y, shape), shape)
        return res.cost, Roots(z, p, k)

    def fit(self, n, d):
        """The maximum-likelihood candidate of order n, relative degree d:
        every start polished for ``SCREEN_STEPS`` steps, the best of
        them to convergence."""
        key = (n, d)
        if key not in self.tried:
            screened = [self._polished(s, SCREEN_STEPS)
                        for s in self._starts(n, d)
                        if s.is_stable_minimum_phase()]
            dev, roots = min(screened, key=lambda t: t[0])
            dev, roots = min((dev, roots), self._polished(roots, 80),
                             key=lambda t: t[0])
            base = self.unrefined(n)
            cand = replace(base, roots=roots, score=self.scorer(roots),
                           kept_refinement=True, notes=[self.width_note])
            self.tried[key] = cand
        return self.tried[key]

    def at(self, n):
        """The kept candidate of order n: the relative degree of the
        smallest BIC."""
        return min((self.fit(n, d) for d in self.degrees(n)),
                   key=self.criterion)

    # --------------------------------------------------------- decisions
    def rank(self):
        """Sort key between searches of different priors: the BIC."""
        return (self.criterion(self.best),)

    def run(self):
        """The candidate to return.

        Where the estimate has spectral lines (:func:`spectral_lines`), the
        search runs again with their bins left out.  The lines are left out
        if that is the smaller BIC over all the bins, the lines' bins
        counted as free values (one parameter each, deviance 0): the line
        dragged the continuous fit.  Otherwise they are fitted, as the
        resonances narrower than a bin that they may be.
        """
        self.best = self._run()
        self.narrow = []
        # (a line is judged by the chi2 tail of nu: not where nu was only
        # read off the scatter, which says nothing of the tail)
        found = ([] if self.samples.dof_estimated else
                 spectral_lines(np.log(self.s), self.dof, self.w))
        if found:
            kept = (self.best, self.tried, self.dof, self.prob, self.largest)
            dof = self.dof.copy()
            for b in found:
                dof[b] = 0.0
            self.dof = dof
            self.tried = {k: c for k, c in self.tried.items()
                          if k[0] == "gfs"}
            self._problem()
            without = self._run()
            # the lines' bins as free values (deviance 0 there): one
            # parameter a bin, against the continuous fit of every bin
            n_all = int(np.count_nonzero(kept[2] > 0))
            m = int(np.count_nonzero((kept[2] > 0) & (dof == 0)))
            left = bic(self._deviance(without.roots),
                       self.n_params(without) + m, n_all, self.gamma)
            self.narrow = found
            if left < bic(whittle_deviance(
                    np.log(self.s), self._data(self.scorer.model(
                        kept[0].roots)), kept[2]),
                    self.n_params(kept[0]), n_all, self.gamma):
                self.best, self.lines, self.narrow = without, found, []
            else:
                self.best, self.tried, self.dof, self.prob, self.largest = kept
        self._measure()
        return self.best

    def line_samples(self):
        """Indices into the samples of the bins of the lines left out."""
        return self._index[np.concatenate(self.lines)] if self.lines else \
            np.zeros(0, dtype=int)

    def _data(self, v):
        """Values at the scorer's samples restricted to this search's."""
        pos = np.flatnonzero(self.scorer.ok)
        where = np.searchsorted(pos, self._index)
        return np.asarray(v)[where]

    def _run(self):
        """The smallest BIC over orders 1, 2, ... up to `order` (or the
        largest order), until it has risen at BIC_PATIENCE orders in a row:
        a given order above what the evidence supports is lowered, the
        guard against fitting the estimate's noise."""
        top = self.max_order()
        if self.opts.order is not None:
            top = min(self.opts.order, top)
        best, worse = None, 0
        for n in range(1, top + 1):
            c = self.at(n)
            if best is None or self.criterion(c) < self.criterion(best):
                best, worse = c, 0
            else:
                worse += 1
                if worse >= BIC_PATIENCE:
                    break
        self.largest = n
        return best

    def _measure(self):
        v = self._data(self.scorer.model(self.best.roots))
        self.p_value = goodness_of_fit(np.log(self.s), v, self.dof,
                                       self.gamma)
        if self.opts.order is None and self.p_value < 0.01:
            last = self.at(self.largest)
            p_last = goodness_of_fit(
                np.log(self.s), self._data(self.scorer.model(last.roots)),
                self.dof, self.gamma)
            if p_last < 0.01:
                self.missed = (
                    f"the goodness of fit of the returned order "
                    f"{self.best.roots.order} is p = {self.p_value:.2g}, and "
                    f"p = {p_last:.2g} at order {self.largest}, the largest "
                    "tried: no filter of this family explains the estimate "
                    "(a spectral line, or a spectrum that is not rational)")

    def order_note(self, order):
        """What the returned order is, for the notes."""
        crit = self.criterion(self.best)
        asked = self.opts.order
        if asked is None:
            how = "the smallest BIC"
        elif order < asked:
            how = (f"order={asked} lowered to {order}, the smallest BIC over "
                   f"the orders up to {asked}: the estimate's evidence "
                   "supports no more, and a higher order would fit its "
                   "noise (refine=False gives the GFS filter of the order "
                   "asked)")
        else:
            how = f"order={asked}"
        return (f"order {order}, relative degree "
                f"{self.best.roots.relative_degree}: {how} (BIC {crit:.1f}) "
                f"of the Whittle likelihood with ν from "
                f"{self.dof[self.dof > 0].min():.3g} to "
                f"{self.dof.max():.3g} and bin correlation "
                f"γ = {self.gamma:.3g}; goodness of fit p = "
                f"{self.p_value:.2g}" + (f"; {self.missed}" if self.missed
                                         else "") + self._narrow_note())

    def _narrow_note(self):
        if not self.narrow:
            return ""
        ws = self.samples.w_scale
        f = [float(self.w[b][np.argmax(self.s[b])]) * ws for b in self.narrow]
        return ("; narrow peak(s) far above their neighbours at omega = "
                + ", ".join(f"{x:.4g}" for x in f) + " (spectral lines, or "
                "resonances narrower than a bin) are fitted by its poles: "
                "leaving them out scored a larger BIC")


def _adapted(roots, m, n, w):
    """`roots` with `n` poles and `m` zeros: the fastest real roots (or
    pairs) dropped, missing ones added real, log-spaced over the band."""
    return Roots(_count(roots.zeros, m, w), _count(roots.poles, n, w),
                 roots.gain)


def _count(q, n, w):
    q = np.asarray(q, dtype=complex)
    q = q[np.isfinite(q) & (q.real < 0)]
    units = [[complex(c.real, 0.0)] for c in q if abs(c.imag) <= 1e-9 * abs(c)]
    units += [[c, np.conj(c)] for c in q if c.imag > 1e-9 * abs(c)]
    units.sort(key=lambda u: -abs(u[0]))
    total = sum(len(u) for u in units)
    while total > n:
        total -= len(units.pop(0))
    out = [c for u in units for c in u]
    if n > total:
        lo, hi = np.log10(w.min()), np.log10(w.max())
        out += list(-np.logspace(lo, hi, n - total + 2)[1:-1].astype(complex))
    return np.array(out, dtype=complex)
