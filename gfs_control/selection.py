"""The decisions of a fit, made on the filters that would be returned.

:class:`OrderSearch` builds, for an order n, the filter :func:`assemble`
makes of the reduced factor, tries one relocation of the basis and one
refinement, and keeps whichever :class:`Scorer` rates best; with
``order=None`` it takes the smallest n whose kept filter meets ``tol_db``.
:func:`finish` maps the chosen filter back to the user's units, measures it
once more and writes the notes from that measurement.
"""

from dataclasses import dataclass, field, replace

import numpy as np

import control as ct

from .pipeline.band import (FLAT_COST_DB, FLAT_COST_REL, HELD_TOL_DB,
                            band_check, flat_cost_ok, held_below,
                            variance_check)
from .pipeline._rational import rational_start
from .pipeline.refine import GOOD_DB, _polynomials, _section_arrays
from .result import SpectrumFit
from .pipeline.samples import ZERO_DB
from .pipeline.score import Roots
from .pipeline.stages import assemble, refine_stage, relocated, resonance_finder

__all__ = ["Candidate", "OrderSearch", "finish", "with_variance_hint"]


@dataclass
class Candidate:
    """A filter that could be returned, with what produced it.

    Attributes
    ----------
    roots : Roots
        The whole filter, normalized.
    score : Score
    reduced : Reduced
        The factor-and-reduce stage it came from (relocation makes another).
    summand : control.StateSpace
        The summand that was factored.
    refined : RefinedFilter or None
        The refinement tried on it (kept or not).
    kept_refinement, relocated : bool
    notes : list of str
    """

    roots: Roots
    score: object
    reduced: object
    summand: object
    refined: object = None
    kept_refinement: bool = False
    relocated: bool = False
    notes: list = field(default_factory=list)


def _leakage(opts, samples, prior):
    """(window, bin width, detrend) the estimate is modelled with."""
    window = opts.leakage
    if window == "auto":
        window = ("hann" if samples.noisy and samples.bin_width is not None
                  and not prior.explicit and opts.refine else None)
    if window is not None and samples.bin_width is None:
        raise ValueError(
            f"leakage={window!r} needs omega on a DFT grid k*d (an FFT "
            "estimate's bins); omega is not evenly spaced from 0")
    return window, samples.bin_width, opts.detrend


def _candidates(red, n, roots, scorer, moved=False):
    """`roots` (order n, of the factor and reduction `red`) scored by
    `scorer`, as Candidates (`moved`: of a relocated basis)."""
    summand = red.g_hat(n)[1]
    return [Candidate(r, scorer(r), red, summand, relocated=moved)
            for r in roots]


def _assembled(red, prior, n, scorer, moved=False):
    """The order-n filters :func:`assemble` makes of `red` with `prior`,
    as Candidates (:func:`_candidates`)."""
    return _candidates(red, n, assemble(lambda m: red.g_hat(m)[0], prior, n,
                                        scorer), scorer, moved)


#: With the default refinement, a refined filter within this many dB of
#: every sample is not refined again from the generic start, which could
#: gain at most that (on the 24 cases of ``benchmarks/cases.py`` at orders
#: 1-6, 8 and None it changed no returned filter, at 0.94 times their time;
#: ``refine='minimax'`` goes on down to ``GOOD_DB``).
GENERIC_DB = 0.01


class OrderSearch:
    """The order, relocation and refinement decisions of a fit.

    Parameters
    ----------
    reduced : Reduced
    samples : Samples
    prior : PriorChoice
    opts : FitOptions
    scorer : Scorer
        The one measure of every candidate.
    leakage : tuple
        ``(window, bin_width, detrend)`` of the refinement.
    can_relocate : bool
    shared : dict, optional
        Work already done on the same samples, which the searches of two
        priors share: rational starts by order and relative degree (they
        depend on the samples only), and refinements by start (two priors'
        searches often refine the same rational start, and without an
        explicit prior a refinement depends on nothing else).

    Attributes
    ----------
    tried : dict
        Order -> Candidate, every order tried.
    missed : str or None
        With ``order=None``, the warning text if no order met ``tol_db``.
    free : SpectrumFit or None
        On samples extended below the band, the free fit whose filter,
        held level (:meth:`hold_level`), competes with this search's; set
        before :meth:`run`.  Such a search makes no generic start, unless
        ``refine='minimax'``.
    full_rms : float or None
        On a noisy estimate, the RMS error of the full-order estimate:
        ``tol_db`` bounds how much a filter's RMS error may exceed it.
    """

    def __init__(self, reduced, samples, prior, opts, scorer, leakage,
                 can_relocate=False, shared=None):
        self.reduced, self.samples, self.prior = reduced, samples, prior
        self.opts, self.scorer, self.leakage = opts, scorer, leakage
        self.can_relocate = can_relocate
        self.shared = {} if shared is None else shared
        self.tried, self.missed, self.free = {}, None, None
        target = prior.s_fit if prior.explicit else samples.s
        self.features = resonance_finder(samples.w, target)
        self.full_rms = None
        self.lines, self.p_value = [], None   # (an estimate's, evidence.py)
        if samples.noisy:
            full = assemble(lambda m: reduced.g_hat(m)[0], prior,
                            reduced.nmax, scorer)[0]
            self.full_rms = scorer(full).rms_db

    def tol_error(self, cand):
        """The error ``tol_db`` is compared with (dB): the largest error
        over the samples; on a noisy estimate, whose largest error is noise,
        how much the RMS error exceeds that of the full-order estimate."""
        if self.full_rms is None:
            return cand.score.max_db
        return max(cand.score.rms_db - self.full_rms, 0.0)

    def max_order(self):
        """Largest order: the factor's rank (plus the relative degree put
        back by the prior), at most (positive samples - 1) / 2."""
        n = self.reduced.nmax + (self.prior.r or 0)
        return int(max(1, min(n, (np.count_nonzero(self.samples.positive)
                                  - 1) // 2 or 1)))

    def starts(self, n):
        """The order-n filters before refinement (built once).

        The first is the plain construction of :func:`assemble` from the
        reduced factor, or from one relocation of the basis when the best
        start is more than ``tol_db`` off and the relocated one scores
        better; the others follow, best first.
        """
        key = ("starts", n)
        if key in self.tried:
            return self.tried[key]
        out, rational = self._built(n)
        plain, rest = out[0], out[1:]
        moved = list(self._moved(n))
        if moved and moved[0].score < plain.score:
            plain, moved[0] = moved[0], plain
        rest = sorted(rest + moved + rational, key=lambda c: c.score.key)
        self.tried[key] = [plain] + rest
        return self.tried[key]

    def plain_starts(self, n):
        """:meth:`starts` without a relocation of the basis: the plain
        construction first, then the other assembled filters and the
        rational fits, best first."""
        out, rational = self._built(n)
        return [out[0]] + sorted(out[1:] + rational,
                                 key=lambda c: c.score.key)

    def _built(self, n):
        """The filters :func:`assemble` makes of the reduced factor, and
        the rational fits (:meth:`_rational`), as Candidates (built
        once)."""
        key = ("built", n)
        if key not in self.tried:
            red, scorer = self.reduced, self.scorer
            self.tried[key] = (_assembled(red, self.prior, n, scorer),
                               _candidates(red, n, self._rational(n), scorer))
        return self.tried[key]

    def _moved(self, n):
        """The filters assembled from one relocation of the basis
        (``gfs_control.pipeline.stages.relocated``), where relocation is
        allowed and the best assembled filter is more than ``tol_db`` off;
        else none (built once)."""
        key = ("moved", n)
        if key not in self.tried:
            red = self.reduced
            out = self._built(n)[0]
            red2 = None
            if (self.can_relocate and 0 < n < len(red.estimate.basis)
                    and self.tol_error(min(out, key=lambda c: c.score.key))
                    > self.opts.tol_db):
                red2 = relocated(red, red.g_hat(n)[0], self.samples,
                                 self.opts.positivity)
            self.tried[key] = ([] if red2 is None else
                               _assembled(red2, self.prior, n, self.scorer,
                                          moved=True))
        return self.tried[key]

    def _rational(self, n):
        """The rational fits in ``omega^2`` with n poles
        (:func:`rational_start`), gains set by the scorer: with the prior's
        relative degree and one less (a slope read at the top of the band
        overstates it where a floor is about to level the spectrum off); on
        clean samples, with a refinement and no explicit prior."""
        smp, pri = self.samples, self.prior
        if smp.noisy or pri.explicit or not self.opts.refine:
            return []
        data = smp.scored
        out = []
        for r in range(min(pri.r, n), max(pri.r - 1, 0) - 1, -1):
            if ("rational", n, r) not in self.shared:
                self.shared["rational", n, r] = rational_start(
                    smp.w[data], smp.s[data], n, r)
            roots = self.shared["rational", n, r]
            if roots is not None and roots.is_stable_minimum_phase():
                # pairs that cancel removed, as from every other start
                out.append(self.scorer.fit_gain(
                    roots.without_cancelling_pairs()))
        return out

    def unrefined(self, n):
        """The best order-n filter before refinement."""
        return min(self.starts(n), key=lambda c: c.score.key)

    def at(self, n):
        """The kept candidate of order n (built once): n states, or with an
        explicit prior n states besides the prior's.

        Nothing is refined on samples of a spectrum that a start already
        meets within ``1e-3 tol_db`` (the refinement could not change a
        table of dB errors).  Otherwise the plain start (the detected
        relative degree, :meth:`plain_starts`) is refined
        (:func:`refine_filter` with ``starts='given'``); where that misses
        ``tol_db``, the best other start too, the relocated ones of
        :meth:`starts` among them (with ``refine='minimax'``, and the best
        start of each other relative degree); then, unless within
        ``GENERIC_DB = 0.01`` dB (with ``refine='minimax'`` 1e-3 dB) or
        (with ``refine='lsq'``) beside a free fit held level
        (``free``, which had it), the generic start against the better
        of them
        (``starts='generic'``).  Each search stops once within
        ``1e-9 tol_db``.  Whatever scores best is kept, so a refinement is
        kept only if it improves on every start.  Without a refinement the
        candidate is the best of :meth:`starts`.

        The basis is relocated (``gfs_control.pipeline.stages.relocated``)
        for a refinement only where the refined plain start misses
        ``tol_db``: vector fitting, the refinement's first step, relocates
        the poles itself.  On the 24 cases of ``benchmarks/cases.py`` at
        orders 1-6, 8 and None that changed 6 of 192 errors, by at most
        0.006 dB.
        """
        if n in self.tried:
            return self.tried[n]
        # with a refinement, the basis is relocated only if the refined
        # plain start misses tol_db (vector fitting, its first step,
        # relocates the poles itself)
        starts = self.plain_starts(n) if self.opts.refine else self.starts(n)
        best = min(starts, key=lambda c: c.score.key)
        target = None if self.samples.noisy else 1e-3 * self.opts.tol_db
        exact = target is not None and best.score.max_db <= target
        # a search itself stops only where the filter is exact to rounding
        # (exactly rational spectra are recovered exactly)
        stop = None if target is None else 1e-6 * target
        if self.opts.refine and best.roots.order and not exact:
            tol = self.opts.tol_db
            refined = [self._refined(starts[0], "given", stop)]
            if self.tol_error(refined[0]) > tol:
                # every other start, the relocated ones too, best first
                starts = [starts[0]] + sorted(
                    (c for c in self.starts(n) if c is not starts[0]),
                    key=lambda c: c.score.key)
                best = min(starts, key=lambda c: c.score.key)
                if len(starts) > 1:
                    refined.append(self._refined(starts[1], "given", stop))
                if self.opts.refine == "minimax":
                    # the best start of every other relative degree too
                    # (JONSWAP 0.4-3 rad/s at order 4: 6.10 dB from
                    # relative degree 2, 4.02 from 1)
                    seen = {c.roots.relative_degree for c in starts[:2]}
                    for c in starts[2:]:
                        if c.roots.relative_degree not in seen:
                            seen.add(c.roots.relative_degree)
                            refined.append(self._refined(c, "given", stop))
            top = min(refined, key=lambda c: c.score.key)
            # (with the default refinement not beside a free fit held level,
            # which had the generic start on the data: on the 24 cases of
            # benchmarks/cases.py at orders 1-6, 8 and None this one changed
            # no returned filter; with 'minimax' dodds-robson-3-2 r=8 went
            # 0.021 -> 0.039 dB without it)
            minimax = self.opts.refine == "minimax"
            if top.refined.after > (GOOD_DB if minimax else GENERIC_DB) and (
                    self.free is None or minimax):
                g = self._refined(top, "generic", stop)
                if g.refined.accepted:
                    refined.append(g)
            first = refined[0].refined
            best = self._best(best, refined)
            if not best.kept_refinement:
                best = replace(best, refined=first)
        self.tried[n] = best
        return best

    @staticmethod
    def _best(best, refined):
        """The best of `best` and the stable, minimum-phase `refined`."""
        for c in refined:
            if c.roots.is_stable_minimum_phase() and c.score < best.score:
                best = c
        return best

    def _refined(self, cand, starts, target):
        """`cand` refined (:func:`refine_stage`) from `starts` (once per
        start: `shared`)."""
        r = cand.roots
        key = (r.zeros.tobytes(), r.poles.tobytes(), float(r.gain), starts,
               target, self.prior.explicit and id(self.prior))
        if key not in self.shared:
            self.shared[key] = refine_stage(
                r, self.samples, self.prior, self.opts, self.leakage,
                self.features, starts=starts, target_db=target)
        r3, res, notes = self.shared[key]
        return replace(cand, roots=r3, score=self.scorer(r3), refined=res,
                       kept_refinement=True, notes=list(notes))

    def run(self):
        """The candidate to return.

        With ``order=None``: the smallest order n0 whose unrefined filter
        meets ``tol_db``, then lower orders refined, going down while they
        still meet it; if no unrefined filter meets it, orders from 1 up,
        refined, until one does.
        """
        self.best = self._run()
        return self.best

    def held(self, free):
        """The `free` fit's filter polished to hold the level of the
        extended samples (``gfs_control.pipeline.band.held_below``), or None;
        computed once for the searches of all priors (`shared`)."""
        key = ("held", id(free))
        if key not in self.shared:
            self.shared[key] = held_below(
                free._roots, self.samples, _data_scorer(self, self.samples),
                free.score.max_db)
        return self.shared[key]

    def hold_level(self, free):
        """On samples extended below the band: the `free` fit's filter,
        polished to hold their level (:meth:`held`), replaces the best
        candidate if it scores better on the data (the samples without the
        extension, above a floor).  True if it did."""
        data = _data_scorer(self, self.samples)
        held = self.held(free)
        if held is None or not data(held) < data(self.best.roots):
            return False
        # (not the relocated basis's filter, if the best was: no such note)
        self.best = replace(self.best, roots=held, score=self.scorer(held),
                            refined=None, kept_refinement=True,
                            relocated=False,
                            notes=self.best.notes + [self._held_note(free)])
        return True

    def take_held(self, free):
        """With a given order, on samples extended below the band: the
        `free` fit's filter polished to hold their level (:meth:`held`) as
        the candidate to return, without a search, if its error on the data
        is within what holding the level may cost
        (``gfs_control.pipeline.band.flat_cost_ok``, by which
        ``choose_extrapolation`` then keeps it).  True if it did; otherwise
        the search is still to be run.

        The search on the extended samples is the costlier part of such a
        fit (36-89 ms of 64-160 in the 6 road fits of
        ``benchmarks/cases.py``, orders 1-6 and 8, that keep the held
        filter; an instrumented run), and in none of the 6 did it find a
        better one.
        """
        held = self.held(free) if self.opts.order is not None else None
        if held is None:
            return False
        if not flat_cost_ok(_data_scorer(self, self.samples)(held).max_db,
                            free.score.max_db):
            return False
        n = min(self.opts.order, self.max_order())
        self.best = replace(
            _candidates(self.reduced, n, [held], self.scorer)[0],
            kept_refinement=True,
            notes=[self._held_note(free, searched=False)])
        return True

    @staticmethod
    def _held_note(free, searched=True):
        e0 = free.score.max_db
        return (f"the free filter, polished on the data and the level held "
                f"below the band (errors in tolerances: {e0:.3g} dB on the "
                f"data, {HELD_TOL_DB:g} dB on the level), "
                + ("scored better on the data than the flat fit's search"
                   if searched else
                   f"is within max({FLAT_COST_DB:g} dB, {FLAT_COST_REL:.0%}) "
                   "of the free fit on the data: no search on the extended "
                   "samples"))

    def order_note(self, order):
        """What the automatic order is, for the notes (None for a given
        order)."""
        if self.opts.order is not None:
            return None
        tol_err = self.tol_error(self.best)
        if self.missed:
            return f"order {order}: {self.missed}"
        if self.samples.noisy:
            return (f"order {order}: the smallest whose RMS error is "
                    f"within tol_db={self.opts.tol_db} dB of the full-order "
                    f"estimate's ({tol_err:.3g} dB above it)")
        return (f"order {order}: the smallest within tol_db="
                f"{self.opts.tol_db} dB of the samples ({tol_err:.3g} dB)")

    def rank(self):
        """Sort key between searches of different priors: with
        ``order=None`` one that meets ``tol_db`` first, then the smaller
        order; then the better score."""
        c = self.best
        if self.opts.order is not None:
            return (c.score.key,)
        return (self.missed is not None, c.roots.order, c.score.key)

    def _run(self):
        opts, tol = self.opts, self.opts.tol_db
        if opts.order is not None:
            return self.at(min(opts.order, self.max_order()))
        top = self.max_order()
        n0 = next((n for n in range(1, top + 1)
                   if self.tol_error(self.unrefined(n)) <= tol), None)
        if n0 is not None:
            best = self.at(n0)
            for n in range(n0 - 1, 0, -1):
                c = self.at(n)
                if self.tol_error(c) > tol:
                    break
                best = c
            return best
        best = None
        for n in range(1, top + 1):
            c = self.at(n)
            if self.tol_error(c) <= tol:
                return c
            if best is None or self.tol_error(c) < self.tol_error(best):
                best = c
        extra = self.prior.roots.order if self.prior.explicit else 0
        self.missed = (
            f"no order up to {top} is within tol_db={tol} dB; "
            f"returned order {best.roots.order - extra}, "
            f"{self.tol_error(best):.3g} dB")
        return best


def _data_scorer(search, samples):
    """The search's measure on the data alone: without a flat extension
    below the band, above a floor (``samples.scored``)."""
    scored = samples.scored
    return (search.scorer if np.all(scored)
            else search.scorer.restricted(scored))


def finish(samples, opts, lam, search, names=None, hint=True):
    """The filter in the user's units, measured once more, as a SpectrumFit.

    With ``hint=False`` the variance warning names no order yet: the fit
    keeps how to name it (:func:`with_variance_hint`), for a fit that may
    not be returned.

    Returns the fit and the texts of the :class:`FitWarning` s it calls for
    (a missed ``tol_db``, the variance outside the band,
    :func:`band_check`), which ``fit.notes`` state too.

    Raises ValueError if the filter cannot be represented in double
    precision in the user's units (poles or gain beyond 1e308).
    """
    ws, ss = samples.w_scale, samples.s_scale
    prior, cand, notes = search.prior, search.best, search.notes
    names = {k: v for k, v in (names or {}).items() if v is not None}
    user = cand.roots.scaled(ws, ss)
    with np.errstate(all="ignore"):
        G = ct.tf(*_polynomials(user.zeros, user.poles, user.gain), **names)
        # the normalized realization, scaled by powers of two (exactly):
        # G(s) = sqrt(s_scale) G_n(s / w_scale)
        A, B, C, D = _section_arrays(cand.roots.zeros, cand.roots.poles,
                                     cand.roots.gain)
        G_ss = ct.ss(A * ws, B * ws, C * np.sqrt(ss), D * np.sqrt(ss),
                     **names)
    if not _representable(G, G_ss, user):
        raise ValueError(
            "the fitted filter cannot be represented in double precision in "
            f"the units of omega and S (gain {user.gain:.3g}, poles from "
            f"{np.min(np.abs(user.poles), initial=np.inf):.3g} to "
            f"{np.max(np.abs(user.poles), initial=0):.3g}): its polynomial "
            "coefficients over- or underflow; express omega in other units")
    if not (cand.roots.is_stable_minimum_phase()
            and np.all(np.linalg.eigvals(A).real < 0)
            if G_ss.nstates else True):
        raise RuntimeError(  # cannot happen by construction: never silent
            "internal error: the filter is not stable and minimum phase")
    # measured on the data only, without a flat extrapolation, above a floor
    final = _data_scorer(search, samples)(cand.roots)
    red = cand.reduced
    out = list(notes) + list(red.notes) + list(cand.notes)
    r_final = cand.roots.relative_degree
    if prior.r:
        out.append(f"data fall off like ω^{prior.slope:.2f} at the top of the "
                   f"band: fitted with relative degree {prior.r}"
                   + ("" if r_final == prior.r else
                      f"; the returned filter has relative degree {r_final}, "
                      "which scored better"))
    if cand.relocated:
        out.append(f"basis relocated with the poles of the order-"
                   f"{cand.roots.order} model")
    if cand.refined is not None:
        out.append("refined" + (" and kept" if cand.kept_refinement else
                                ": not kept (no better than the GFS filter)"))
    if search.leakage[0] is not None:
        out.append(f"refined against the expected {search.leakage[0]!r}-"
                   "window estimate at its lowest bins (bin width "
                   f"{search.leakage[1] * ws:.4g} rad/unit)")
    extra = prior.roots.order if prior.explicit else 0
    order = cand.roots.order - extra
    if (opts.order is not None and order < opts.order
            and search.p_value is None):   # (an estimate's note says why)
        out.append(f"order {opts.order} lowered to {order}: the rank of "
                   "the factor, without pole-zero pairs that cancel")
    text = search.order_note(order)
    if text:
        out.append(text)
    if samples.dof_estimated:
        out.append(f"ν = {samples.dof[0]:.3g} degrees of freedom per sample, "
                   "estimated from the scatter of the samples (noise level "
                   f"{samples.noise_db:.2g} dB, gfs.algorithm.dof_from_noise)"
                   "; pass dof= if it is known")
    lines = _line_frequencies(search, ws)
    line_text = None
    if lines.size:
        line_text = (f"{lines.size} spectral line(s) at omega = "
                     + ", ".join(f"{f:.4g}" for f in lines)
                     + (" rad/unit" if not opts.cycles else
                        " rad/unit (" + ", ".join(
                            f"{f / (2 * np.pi):.4g}" for f in lines)
                        + " cycles/unit)")
                     + " stand far above the continuum (gfs.algorithm."
                     "spectral_lines) and are left out of the fit: the "
                     "filter models the continuous spectrum only (max "
                     f"|error| {_without_lines(search, samples):.3g} dB "
                     "without their bins)")
        out.append(line_text)
    out += _hints(samples, prior)
    if samples.n_zeroed:
        out.append(f"{samples.n_zeroed} sample(s) more than {ZERO_DB:.0f} dB "
                   "below their neighbours treated as zeros of the spectrum "
                   "(no weight)")
    floor = (None if samples.floor_level is None
             else samples.floor_level * ss)
    if floor is not None:
        peak = float(np.max(samples.S))
        span = 10 * (np.log10(peak) - np.log10(np.min(samples.S[samples.S > 0])))
        out.append(f"S spans {span:.0f}"
                   f" dB: its {samples.n_floored} samples below {floor / peak:.3g}"
                   f" × its peak (S < {floor:.4g}) were raised to that floor "
                   "and the filter is fitted and measured above it (floor=)")
    measured = len(out)     # the band notes go before this measurement
    n_pos = int(np.count_nonzero(samples.positive & samples.scored))
    out.append(f"max |error| {final.max_db:.3g} dB over the {n_pos} samples "
               f"with S > 0" + (" above the floor" if floor is not None else "")
               + f", rms {final.rms_db:.3g} dB"
               + (f" (noise level {samples.noise_db:.2g} dB)"
                  if samples.noisy else ""))
    num = np.asarray(G.num[0][0], dtype=float)
    if num.size and np.max(np.abs(num)) <= 1e-14:
        out.append("the gain is below 1e-14: python-control's "
                   "TransferFunction.poles()/zeros() go through scipy's "
                   "normalize, which drops numerator coefficients below "
                   "1e-14 (scipy issue 15118); use fit.G_ss, or S in other "
                   "units")
    # the summands, normalized; SpectrumFit scales each on first use
    summands = {"H": red.pr.H, "H_raw": (red.estimate.basis,
                                         red.estimate.coefficients),
                "H_reduced": cand.summand}
    fit = SpectrumFit(
        G=G, G_ss=G_ss, _roots=cand.roots, _sections=(A, B, C, D),
        w_scale=ws, s_scale=ss, _summands=summands, _hsv=None,
        ssv=red.ssv, coefficients=np.asarray(red.pr.coefficients) * ss
        if red.pr.coefficients is not None else None,
        lam=lam * ws, basis=red.estimate.basis, order=order,
        method=opts.method, weighting=opts.weighting,
        reduction=opts.reduction, positivity=red.pr, refined=cand.refined,
        prior=prior.W, relative_degree=prior.r, omega=samples.omega,
        S=samples.S, theta=red.estimate.theta, score=final, notes=out,
        cycles=opts.cycles, onesided=opts.onesided,
        extrapolation="flat" if samples.n_below else "free", floor=floor)
    band_notes, outside = band_check(fit, samples)
    var_note, var_off = variance_check(fit, samples, search, hint=hint)
    if var_off and not hint:
        fit._pending_hint = (var_off, lambda: variance_check(
            fit, samples, search)[1])
    out[measured:measured] = band_notes + ([var_note] if var_note else [])
    fit.dof = None if search.p_value is None else samples.dof
    fit.p_value, fit.lines = search.p_value, lines
    fit._likelihood = (None if search.p_value is None else
                       (search.w, search.dof, search.gamma, search.leakage))
    return fit, [text for text in (search.missed, var_off, outside,
                                   line_text) if text]


def with_variance_hint(fit, warned):
    """The warning texts of the fit to be returned, its variance warning
    with the order that would bring the variance within the tolerance (a
    fit finished with ``hint=False``)."""
    pending = fit.__dict__.pop("_pending_hint", None)
    if pending is None:
        return warned
    partial, full = pending
    return [full() if text is partial else text for text in warned]


def _without_lines(search, samples):
    """Largest dB error of the returned filter off the lines' bins."""
    keep = samples.scored.copy()
    keep[search.line_samples()] = False
    return search.scorer.restricted(keep)(search.best.roots).max_db


def _line_frequencies(search, w_scale):
    """Centre frequencies (user's units) of the lines a search left out."""
    return np.array([float(search.w[b][np.argmax(search.s[b])]) * w_scale
                     for b in search.lines])


#: The odd-power hint ("pass S**2") is given for top-of-band slopes less
#: steep than this (amplitude spectra of first- and third-order filters).
ODD_HINT_STEEPEST = 4.0


def _hints(samples, prior):
    """Notes on natural mistakes in the data: a spectrum in dB, or an
    amplitude spectrum (an odd power law, which no rational power spectrum
    has)."""
    out = []
    s = samples.S
    n_bad = int(np.count_nonzero(s <= 0))
    neg = np.flatnonzero(s < 0)
    if neg.size:    # kept: the noise of eq. (7) can take a sample below 0
        k = int(neg[0])
        out.append(f"{neg.size} sample(s) of S are negative (the first "
                   f"S = {s[k]:.4g} at omega = {samples.omega[k]:.4g}): a "
                   "power spectrum is >= 0, so they are taken as noise "
                   "(eq. 7) and carry no weight")
    if n_bad > 0.2 * s.size:
        out.append(f"{n_bad} of the {s.size} samples are <= 0 and carry no "
                   "weight; if S is in dB, pass 10**(S/10)")
    slope = prior.slope
    # an odd power law steeper than omega^-4 is the equilibrium tail of a
    # wave spectrum (Pierson-Moskowitz, JONSWAP: omega^-5), not |G|
    if slope is not None and 0.5 < abs(slope) < ODD_HINT_STEEPEST:
        odd = abs(abs(slope) - 2 * np.floor(abs(slope) / 2) - 1) < 0.15
        if odd:
            out.append(f"S falls like ω^{slope:.2f} at the top of the band, "
                       "an odd power: a power spectrum of a rational filter "
                       "falls like an even one; if S is an amplitude "
                       "spectrum, pass S**2")
    return out


def _representable(G, G_ss, roots):
    """True if the filter's coefficients neither over- nor underflowed."""
    num, den = G.num[0][0], G.den[0][0]
    ok = all(np.all(np.isfinite(m)) for m in (num, den, G_ss.A, G_ss.B,
                                               G_ss.C, G_ss.D))
    ok = ok and np.isfinite(roots.gain) and roots.gain > 0
    # a constant term that underflowed to 0 would be a root at the origin
    ok = ok and (den[-1] != 0 or np.any(roots.poles == 0))
    return bool(ok and (num[-1] != 0 or np.any(roots.zeros == 0)))
