"""The p x p fit's search: stages 2-7 of :mod:`gfs_control.multivariable`.

On the channels scaled, rotated and divided by their priors (stage 1):
the basis (4 and 8 real poles a decade, two starting bases), the
least-squares problem, the strictly positive-real summand, the Riccati
factor and its balanced stochastic truncation, the order, the relocation
steps, and with a relative degree the rows ``W_i G_hat_i`` or the priors
cascaded at the McMillan degree kept.  ``_MatrixSearch`` holds what is
built once per fit (bases, stages, attempts, candidates); the p x p
counterpart of :mod:`gfs_control.selection`, with the one measure
``_score`` (autos in dB, coherency, in units of their tolerances).
"""

import numpy as np
import control as ct

from ._blas import single_blas_thread
from .exceptions import NotPositiveRealError
from .pipeline.basis import takenaka_malmquist
from .pipeline.bilinear import (omega_to_theta, theta_to_omega, d2c_bilinear,
                                poles_to_discrete)
from .pipeline.coefficients import (MatrixLstsq, dft_grid_size, dft_weights,
                                    uniform_grid_samples)
from .pipeline.factor import spectral_factor
from .pipeline.placement import default_basis, find_resonances
from .pipeline.positivity import (PositiveRealFit, enforce_positive_real,
                                  is_positive_real, spectrum_minimum,
                                  _sampled_minimum)
from .pipeline.reduction import _ct_balance, _project, _stochastic_balance
from .pipeline.response import (matrix_filter_spectrum, ss_response,
                                _coherency, _transmission_zeros)
from .pipeline.summand import spectral_summand

__all__ = []

_FLOOR = 0.1   # positivity floor: Phi_hat >= Phi / 10 (SISO: -10 dB)
# A score this small (a thousandth of tol_db and tol_coherence) ends the
# search among alternatives: the other starting basis, or the cascade beside
# the rows, is not tried (each costs more than the fit found; it could gain
# only below this)
_ENOUGH = 1e-3
# A degree whose candidates from the first starting basis score above this
# (ten times the tolerances) is not searched with the denser basis: where
# that basis won on the benchmark it gained at most 5x (1.29 -> 0.276)
_FAR = 10.0
# A score this small (a millionth of the tolerances) is an exact fit: the
# relocation steps stop (exact fits level off at 1e-7 - 1e-6 by rounding)
_EXACT = 1e-6


def _matrix_basis(w, lam, autos, per_decade=8):
    """Real poles over the band plus a pair at each auto-spectrum's peaks.

    Eight real poles per decade by default, twice the SISO default: the
    coherency of two channels depends on the difference of their errors,
    so the entries need a finer fit than one auto-spectrum (measured on
    the two-track road of the tests: at order 12 the coherence error is
    0.08 with four per decade, 0.04 with eight).
    """
    base = default_basis(w, lam, per_decade=per_decade)
    pairs = []
    for s in autos.T:
        for q in find_resonances(w, s):
            if all(abs(q - x) > 0.05 * abs(q) for x in pairs):
                pairs.append(q)
    cap = max(1, (w.size - 1) // 2)
    room = max(0, (cap - len(base)) // 2)
    # each pair twice: the peak's damping read off the samples is coarse,
    # and a repeated pair absorbs a pole error to first order
    pc = np.repeat(np.array(pairs[:room // 2], dtype=complex), 2)
    extra = poles_to_discrete(np.r_[pc, np.conj(pc)], lam)
    return takenaka_malmquist(np.r_[base.poles, extra])


def _score(Phi_hat, Phi_ref, tol_db, tol_coherence):
    """One number for every decision: <= 1 means within both tolerances.

    ``max(max |auto dB error| / tol_db, max |coherency error| / tol_coherence)``;
    the coherency is ``Phi_ij / sqrt(Phi_ii Phi_jj)`` (magnitude and phase).
    """
    d = np.real(np.diagonal(Phi_ref, axis1=1, axis2=2))
    dh = np.real(np.diagonal(Phi_hat, axis1=1, axis2=2))
    with np.errstate(divide="ignore", invalid="ignore"):
        db = np.abs(10.0 * np.log10(dh / d))
        coh = np.abs(_coherency(Phi_hat) - _coherency(Phi_ref))
    db = np.where(d > 0, db, 0.0)
    if not np.all(np.isfinite(db)):
        return np.inf
    coh = np.where(np.isfinite(coh), coh, 0.0)
    return float(max(db.max() / tol_db, coh.max() / tol_coherence))


def _interpolated_floor(theta, d_ref, K_ref):
    """``floor(t) = _FLOOR * D^{1/2} K D^{1/2}``: the data, interpolated.

    ``log d_i`` and the coherency matrix K are interpolated linearly in
    theta (K stays positive semidefinite: a convex combination).
    """
    ld = np.log(d_ref)

    def floor(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = np.sqrt(np.exp(np.stack([np.interp(t, theta, x) for x in ld.T], 1)))
        K = np.empty((t.size,) + K_ref.shape[1:], dtype=complex)
        for i in range(K_ref.shape[1]):
            for j in range(K_ref.shape[2]):
                K[:, i, j] = (np.interp(t, theta, K_ref[:, i, j].real)
                              + 1j * np.interp(t, theta, K_ref[:, i, j].imag))
        return _FLOOR * s[:, :, None] * K * s[:, None, :]

    return floor


def _rows_with_prior(A, B, C, D, Ws, r, w):
    """Rows ``W_i G_hat_i`` on the states of ``G_hat``: order kept.

    For ``G_hat = W^{-1} G0`` the row ``W_i G_hat_i`` (relative degree
    ``r_i``) is exactly ``c_i (sI - A)^{-1} B`` for one real row ``c_i``:
    ``lam/(s+lam) G_i(s) = lam G_i(-lam)/(s+lam) + lam c_i (lam I + A)^{-1}
    (sI - A)^{-1} B`` with ``G_i(-lam) = 0``.  Rather than that closed form,
    which divides by ``lam I + A`` (singular when a pole sits at ``-lam``),
    ``c_i`` is the least-squares fit of ``W_i G_hat_i`` at the samples,
    relative to its size; it is the same row when the exact one exists.
    """
    C, D = C.copy(), D.copy()
    n = A.shape[0]
    if not np.any(r) or n == 0:
        return A, B, C, D
    pts = 1j * w
    X = ss_response(ct.ss(A, B, np.eye(n), np.zeros((n, B.shape[1]))),
                    pts, squeeze=False)                   # (N, n, p)
    Gv = ss_response(ct.ss(A, B, C, D), pts, squeeze=False)   # (N, p, p)
    for i, ri in enumerate(r):
        if not ri:
            continue
        T = Gv[:, i, :] * ss_response(Ws[i], pts, squeeze=False)[:, 0, :]
        scale = 1.0 / np.maximum(np.linalg.norm(T, axis=1), 1e-300)
        Xs = X * scale[:, None, None]
        Ts = T * scale[:, None]
        # real unknowns c (n,): sum_k c_k X[:, k, j] = T[:, j]
        lhs = np.concatenate([Xs.real.transpose(0, 2, 1).reshape(-1, n),
                              Xs.imag.transpose(0, 2, 1).reshape(-1, n)])
        rhs = np.concatenate([Ts.real.ravel(), Ts.imag.ravel()])
        C[i] = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        D[i] = 0.0
    return A, B, C, D


class _MatrixSearch:
    """Stages 2-6 of the p x p fit on the scaled, prior-divided samples:
    basis, the least-squares (or DFT) problem, the strictly positive-real
    summand, the factor and its balanced stochastic truncation, the order
    and the relocation steps; ``best(order)`` is the best over the starting
    bases, built once per order."""

    def __init__(self, w, lam, ch, basis, opts, n_grid, interpolation):
        Pt, ref, live = ch["Pt"], ch["ref"], ch["live"]
        self.w, self.lam, self.Pt = w, lam, Pt
        self.p = p = Pt.shape[1]
        self.opts = opts
        self.theta = theta = omega_to_theta(w, lam)
        self.own_basis = basis is None
        if self.own_basis:
            basis = _matrix_basis(w, lam, ch["autos"], per_decade=4)
        order = opts["order"]
        if order is not None and order > p * len(basis):
            raise ValueError(
                f"order must not exceed p * M = {p * len(basis)} for this "
                f"basis, got {order=}")
        if opts["method"] == "lstsq":
            if w.size < len(basis) + 1:
                raise ValueError(
                    f"least squares needs at least M+1={len(basis) + 1} "
                    f"samples for this basis, got {w.size}; use a smaller "
                    "basis")
            self.th_ls, self.P_ls = theta, Pt
            wt = (1.0 / np.sqrt(ref[:, :, None] * ref[:, None, :])
                  if opts["weighting"] == "relative" else np.ones(Pt.shape))
            # entries of a channel without power at a sample carry no
            # weight (the scalar fit's S <= 0 samples)
            if not np.all(live):
                wt = wt * (live[:, :, None] & live[:, None, :])
            elif opts["weighting"] != "relative":
                wt = None
        else:
            K = dft_grid_size(len(basis)) if n_grid is None else int(n_grid)
            if K < len(basis) + 1:
                raise ValueError(f"n_grid must be at least M + 1 = "
                                 f"{len(basis) + 1}, got n_grid={K}")
            self.th_ls = np.pi * np.arange(K + 1) / K
            P_ls = np.empty((K + 1, p, p), dtype=complex)
            for i in range(p):
                for j in range(p):
                    ok = live[:, i] & live[:, j]
                    re = uniform_grid_samples(theta[ok], Pt[ok, i, j].real, K,
                                              kind=interpolation, s_pi=None)
                    im = uniform_grid_samples(theta[ok], Pt[ok, i, j].imag, K,
                                              kind=interpolation, s_pi=0.0)
                    P_ls[:, i, j] = re + 1j * im
            self.P_ls = (P_ls + np.conj(np.swapaxes(P_ls, 1, 2))) / 2
            wt = np.broadcast_to(dft_weights(K)[:, None, None],
                                 self.P_ls.shape)
        self.wt = wt
        # the floor interpolates the samples where every channel has power
        full = np.all(live, axis=1)
        if not np.any(full):
            raise ValueError(
                "Phi has no sample at which every auto-spectrum is positive: "
                "the coherency of the channels is not defined anywhere")
        Kref = _coherency(Pt[full])
        evK = np.linalg.eigvalsh(Kref)
        self.floor = _interpolated_floor(theta[full], ref[full], Kref)
        self.margin = 1e-3 * _FLOOR * max(
            float(np.min(evK[:, 0] * ref[full].min(axis=1))),
            1e-9 * float(ref.max()))
        # the default basis at two densities (4 and 8 real poles per
        # decade): the one whose reduced model scores best is kept
        self.starts = ([basis] if not self.own_basis else
                       [_matrix_basis(w, lam, ch["autos"], per_decade=k)
                        for k in (4, 8)])
        self._best = {}
        self._attempts = {}       # (start index, order) -> attempt
        self._candidates = {}     # (kind, degree, id(attempt)) -> candidate
        self._start_stages = {}   # id(start basis) -> stage(start basis)

    def positive_summand(self, b, notes, enforce=True):
        """Least squares on basis b, made strictly positive real (None if
        it is not and `enforce` is false)."""
        prob = MatrixLstsq(b, self.th_ls, self.P_ls, self.wt)
        c0 = prob.solve()
        Hc = spectral_summand(b, c0)
        if is_positive_real(Hc, floor=self.margin, expansion=(b, c0)):
            return PositiveRealFit(c0, Hc, None, 0, "none"), Hc
        if not enforce:
            return None
        positivity = self.opts["positivity"]
        # the note's minimum on the test's grid: the exact search (level
        # sets and a bounded polish) cost up to 0.2 s a summand, 4 times
        # its factor
        m = (spectrum_minimum(Hc) if positivity == "raise"
             else _sampled_minimum(Hc, expansion=(b, c0)))
        where = float(theta_to_omega(m.theta, self.lam))
        if positivity == "raise":
            raise NotPositiveRealError.at_minimum(
                m, "the p x p spectral summand is not strictly positive real:"
                " the smallest eigenvalue of its spectrum reaches {value:.4g} "
                "at theta={theta:.6g} rad (omega={omega:.6g}); use "
                "positivity='constrained' or 'lift' to enforce it",
                omega=where)
        fix = enforce_positive_real(b, self.th_ls, self.P_ls, self.floor,
                                    weights=self.wt, problem=prob,
                                    scheme=positivity, coefficients=c0,
                                    margin=self.margin)
        how = (f"{fix.scheme!r} in {fix.rounds} round(s)" if fix.scheme !=
               "lift" else f"'lift' (Phi_hat + {fix.lift:.3g} I)")
        notes.append(
            f"summand not strictly positive real (min eigenvalue on a grid "
            f"{m.value:.3g} at omega={where:.4g}); fixed by {how}")
        return fix, Hc

    def stage(self, b, enforce=True):
        """Fit on basis b to the full-order factor; its notes kept apart
        (None if the summand is not positive real and `enforce` is
        false)."""
        notes = []
        out = self.positive_summand(b, notes, enforce)
        if out is None:
            return None
        pr_, Hraw = out
        G_full = d2c_bilinear(spectral_factor(pr_.H, check=False), self.lam)
        try:
            bal = _stochastic_balance(G_full)
        except (np.linalg.LinAlgError, ValueError):
            bal = _ct_balance(G_full)
            notes.append("stochastic balancing failed (spectrum nearly "
                         "singular somewhere): ordinary balanced truncation "
                         "of the factor used")
        nmax = int(np.sum(bal[1] > 1e3 * np.finfo(float).eps * len(bal[1])))
        return pr_, Hraw, G_full, bal, nmax, notes

    @staticmethod
    def _once(store, key, compute):
        """``compute()``, stored under `key`: computed once (a failure
        too: it is raised again)."""
        if key not in store:
            try:
                store[key] = compute()
            except (ValueError, np.linalg.LinAlgError) as err:
                store[key] = err
        out = store[key]
        if isinstance(out, Exception):
            raise out
        return out

    def start_stage(self, b0):
        """``stage(b0)`` of a starting basis, computed once for every
        order."""
        return self._once(self._start_stages, id(b0), lambda: self.stage(b0))

    @staticmethod
    def truncate(G_full, bal, n):
        abcd, sv, Lc, Lo, U, Vt = bal
        return G_full if n >= len(sv) else _project(abcd, Lc, Lo, U, sv, Vt, n)

    def score(self, G, Pref):
        """The one measure: <= 1 within tol_db and tol_coherence."""
        return _score(matrix_filter_spectrum(G, self.w), Pref,
                      self.opts["tol_db"], self.opts["tol_coherence"])

    def attempt(self, b0, order):
        """Stages 3-6 from basis b0: (score, order, fields, notes)."""
        tol_db, tol_coh = self.opts["tol_db"], self.opts["tol_coherence"]
        notes = []
        pr, H_raw, G_full, bal, nmax, snotes = self.start_stage(b0)
        notes += snotes
        if order is None:
            Pf = matrix_filter_spectrum(G_full, self.w)
            for n in range(1, nmax + 1):
                if self.score(self.truncate(G_full, bal, n), Pf) <= 1.0:
                    break
            order = n
            notes.append(f"order {order}: the smallest truncation within "
                         f"tol_db={tol_db} dB and tol_coherence={tol_coh}"
                         " of the full-order fit")
        if order > nmax:
            notes.append(f"order {order} lowered to {nmax}, the numerical "
                         "rank of the factor")
            order = nmax
        G_hat = self.truncate(G_full, bal, order)
        e_best = e_first = self.score(G_hat, self.Pt)
        basis = b0
        # 6. GOBF steps: the reduced model's poles join the basis, twice (a
        # repeated pole absorbs its own error to first order), with the
        # previous step's, while each step gets closer to the data and the
        # model is not yet exact (a score of _EXACT: 1e-6 dB; exact fits
        # level off at 1e-7 - 1e-6).  On the benchmark no step gained after
        # one that did not.  Only the first starting basis is relocated:
        # where the denser one won (22 of the benchmark's orders), it won
        # unrelocated, and its steps (80-90 states) cost the most.
        if (self.own_basis and self.opts["method"] == "lstsq"
                and b0 is self.starts[0] and order < self.p * len(b0)):
            prev, G_cur = np.zeros(0, dtype=complex), G_hat
            for step in range(self.opts["relocate"]):
                if e_best <= _EXACT:
                    break
                pz = poles_to_discrete(np.linalg.eigvals(G_cur.A), self.lam)
                if not np.all(np.abs(pz) < 1):
                    break
                if _same_poles(pz, prev):
                    # a fixed point: the model fitted on a basis holding
                    # its poles returned them; the next basis would only
                    # repeat them once more
                    break
                b2 = takenaka_malmquist(np.r_[b0.poles, prev, pz, pz])
                if self.w.size < len(b2) + 1:
                    break
                # a relocated summand that is not positive real ends the
                # steps: enforced, it has never scored better than the
                # model it came from on the benchmark, and the enforcement
                # costs up to 20 times the stage (benchmarks/README.md)
                try:
                    out = self.stage(b2, enforce=False)
                except (ValueError, np.linalg.LinAlgError):
                    break
                if out is None:
                    break
                pr2, H2, G2, bal2, nmax2, notes2 = out
                if nmax2 < order:
                    break
                G_cur = self.truncate(G2, bal2, order)
                prev = pz
                e2 = self.score(G_cur, self.Pt)
                if e2 < e_best * (1 - 1e-3):
                    notes = [x for x in notes if "relocated" not in x] + notes2
                    notes.append(f"basis relocated {step + 1} time(s) with "
                                 f"the poles of the order-{order} model "
                                 f"(score {e_first:.3g} -> {e2:.3g})")
                    basis, pr, H_raw, G_hat, bal, e_best = (b2, pr2, H2, G_cur,
                                                            bal2, e2)
                else:
                    break
        return e_best, order, (basis, pr, H_raw, G_hat, bal), notes

    def best(self, order, starts=None):
        """The best attempt over the starting bases, or over the first
        `starts` of them (None below order 1, or when those fail)."""
        if order is not None and order < 1:
            return None
        k = len(self.starts) if starts is None else min(starts,
                                                         len(self.starts))
        # small dense problems: one BLAS thread (as fit_spectrum, see _blas)
        with single_blas_thread():
            return self._best_of_starts(order, k)

    def candidate(self, key, res, build, *args):
        """``build(self, *args, res)``, once per `key` and attempt `res`
        (the rows or the cascade of a degree, met again when the other
        basis loses)."""
        k = key + (id(res),)
        if k not in self._candidates:
            self._candidates[k] = build(self, *args, res)
        return self._candidates[k]

    def _attempt(self, i, order):
        """``attempt(starts[i], order)``, computed once; with ``order=None``
        also stored under the order it chose (the same attempt)."""
        out = self._once(self._attempts, (i, order),
                         lambda: self.attempt(self.starts[i], order))
        if order is None:
            self._attempts.setdefault((i, out[1]), out)
        return out

    def _best_of_starts(self, order, k):
        full = k == len(self.starts)
        if order in self._best:    # over all the bases already: no worse
            return self._best[order]
        best = None
        for i in range(k):
            try:
                res = self._attempt(i, order)
            except (ValueError, np.linalg.LinAlgError):
                if full and i == k - 1 and best is None:
                    raise
                continue
            if best is None or res[0] < best[0]:
                best = res
            if best[0] <= _ENOUGH:
                break
        if full:
            self._best[order] = best
            if order is None:
                self._best[best[1]] = best
        return best


def _same_poles(a, b, rtol=1e-8):
    """True if two sets of discrete poles agree to `rtol` (matched by
    sorting; all inside the unit circle)."""
    if len(a) != len(b) or len(a) == 0:
        return False
    return bool(np.max(np.abs(np.sort_complex(a) - np.sort_complex(b)))
                <= rtol)


def _with_relative_degree(search, order, ch):
    """Stage 7 with a detected relative degree R: the McMillan degree n is
    kept, as in SISO, by either the rows ``W_i G_hat_i`` refitted on the
    states of the order-n model or the priors cascaded with an order-(n -
    R) model, whichever is closer to the data; with ``order=None`` the
    smallest n within the tolerances.  Returns (G, best attempt, note)."""
    R = int(ch["r_auto"].sum())
    if order is None:
        first = search.best(None)
        targets = list(range(first[1], first[1] + R + 1))
    else:
        # the degree asked; R more only if it is not within tolerance
        targets = [order, order + R]
    tried, chosen = [], None
    for n in targets:
        top = _degree_candidates(search, n, ch, tried)
        if top is not None:
            if chosen is None or top[0] < chosen[0]:
                chosen = top
            if chosen[0] <= 1.0:
                break
    if order is None and chosen is not None and chosen[0] <= 1.0:
        # the automatic order counts truncations of the full-order fit; a
        # smaller degree can meet the tolerances once relocated (an exact
        # factor does): fewer states while one stays within them
        n = chosen[1] - 1
        while n >= 1:
            top = _degree_candidates(search, n, ch, tried)
            if top is None or top[0] > 1.0:
                break
            chosen, n = top, n - 1
    if chosen is None:   # neither at this degree: cascade, more states
        res = search.best(targets[0])
        Gc = ch["Wd"] * res[2][3]
        return (Gc, res, f"relative degree ({'; '.join(tried)}): the priors "
                f"are cascaded, adding {R} states")
    return (chosen[3], chosen[4],
            f"relative degree {ch['r_auto'].tolist()} at McMillan degree "
            f"{chosen[1]}: {chosen[2]} kept ({'; '.join(tried)}; score "
            "units, <= 1 within tol_db and tol_coherence)")


def _degree_candidates(search, n, ch, tried):
    """The better of the rows and the cascade at McMillan degree n:
    ``(score, n, how, G, attempt)`` or None; `tried` gets what each
    scored.  Both are built from the first starting basis first; the other
    basis is tried only if the better of them is neither within _ENOUGH
    nor beyond _FAR."""
    for starts in (1, None):
        cands, notes = _rows_and_cascade(search, n, ch, starts)
        e = min((c[0] for c in cands), default=np.inf)
        if (starts is None or len(search.starts) == 1 or e <= _ENOUGH
                or e > _FAR):
            break
    tried.extend(notes)
    return min(cands, key=lambda c: c[0]) if cands else None


def _rows_and_cascade(search, n, ch, starts):
    """The rows at n states and the cascade of the order-(n - R) model, the
    cascade not tried when the rows are within _ENOUGH: the finite-scored
    candidates and the notes of what each scored."""
    R = int(ch["r_auto"].sum())
    cands, notes = [], []
    res = search.best(n, starts)
    if res is not None:
        cand, note = search.candidate(("rows", n), res, _rows, n, ch)
        notes.append(note)
        cands.append(cand)
    res = (None if cands and cands[0][0] <= _ENOUGH
           else search.best(n - R, starts))
    if res is not None:
        cand, note = search.candidate(("cascade", n), res, _cascade, n, ch)
        notes.append(note)
        cands.append(cand)
    return [c for c in cands if np.isfinite(c[0])], notes


def _cascade(search, n, ch, res):
    """The priors cascaded with the model of attempt `res` (n states in
    all) and its note."""
    Gc = ch["Wd"] * res[2][3]
    e = search.score(Gc, ch["Pk"])
    return ((e, n, "cascade", Gc, res), f"cascade of the order-"
            f"{n - int(ch['r_auto'].sum())} model: {e:.3g}")


def _rows(search, n, ch, res):
    """The rows candidate on the states of attempt `res` and its note."""
    Gh = res[2][3]
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (Gh.A, Gh.B, Gh.C, Gh.D))
    Gr = ct.ss(*_rows_with_prior(A, B, C, D, ch["Ws"], ch["r_auto"],
                                 search.w))
    ok = (np.all(np.linalg.eigvals(Gr.A).real < 0)
          and np.all(_transmission_zeros(Gr).real < 0))
    e = search.score(Gr, ch["Pk"]) if ok else np.inf
    return ((e, n, "rows", Gr, res),
            f"rows at {n} states: " + (f"{e:.3g}" if ok
                                       else "not minimum phase"))
