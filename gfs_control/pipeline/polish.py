"""Local polish of a filter: Levenberg-Marquardt, then Lawson's minimax.

Both work on a residual function ``fun(y) -> (r, J)`` over a box
``lo <= y <= hi`` (:class:`FilterResiduals`), from a
start that vector fitting (:func:`vector_fit`) has already brought close, so
that tens of steps suffice:

- :func:`levenberg_marquardt` minimizes ``|r|^2``: Marquardt's scaling
  (the diagonal of ``J^T J``), Nielsen's damping update, steps projected on
  the box, each solved by a Cholesky factorization of the p x p normal
  matrix (p <= 2 n + 1 parameters, against m residuals: cheaper than an
  m x p SVD for m >> p).  It stops when the cost has gained less than
  `rel_gain` over the last `window` steps, at a target, or after
  `max_iter` steps.
- :func:`lawson` moves towards the smallest largest error (Lawson's
  iteratively reweighted least squares): each round multiplies a sample's
  weight by its absolute error and takes one LM step; it keeps the
  iterate with the smallest largest error.

Examples
--------
>>> from gfs_control.pipeline.polish import levenberg_marquardt
>>> fun = lambda y: (np.array([y[0] - 1, 10 * (y[1] - y[0]**2)]),
...                  np.array([[1.0, 0.0], [-20 * y[0], 10.0]]))
>>> res = levenberg_marquardt(fun, np.array([-1.2, 1.0]),
...                           np.full(2, -5.0), np.full(2, 5.0),
...                           max_iter=100, rel_gain=0.0)
>>> bool(np.allclose(res.y, 1.0)), res.steps < 100
(True, True)
"""

import numpy as np
from scipy.linalg.lapack import dposv as _posv

__all__ = ["PolishResult", "levenberg_marquardt", "lawson"]


class PolishResult:
    """Result of :func:`levenberg_marquardt` or :func:`lawson`.

    Attributes
    ----------
    y : ndarray
        The parameters reached (the best ones seen, for :func:`lawson`).
    cost : float
        ``|r|^2`` there (for :func:`lawson`: the largest absolute error).
    steps : int
        Accepted steps (LM) or rounds (Lawson).
    reason : str
        Why it stopped: 'gain', 'target', 'steps' or 'stuck' ('target' or
        'steps' for :func:`lawson`).
    """

    def __init__(self, y, cost, steps, reason):
        self.y, self.cost, self.steps, self.reason = y, cost, steps, reason

    def __repr__(self):
        return (f"PolishResult(cost={self.cost:.4g}, steps={self.steps}, "
                f"reason={self.reason!r})")


def levenberg_marquardt(fun, y, lo, hi, *, max_iter=30, rel_gain=1e-3,
                        window=6, weights=None, done=None):
    """Projected Levenberg-Marquardt on ``|r(y)|^2`` over a box.

    Parameters
    ----------
    fun : callable
        ``fun(y) -> (r, J)``, residuals and their Jacobian.
    y : ndarray
        Start, inside ``[lo, hi]``.
    lo, hi : ndarray
        Bounds (``-inf``/``inf`` allowed).
    max_iter : int
        Most accepted steps.
    rel_gain : float
        Stop once the cost has fallen by less than this fraction over the
        last `window` accepted steps.
    window : int
    weights : ndarray, optional
        Residual weights (Lawson's rounds).
    done : callable, optional
        ``done(y) -> bool``: stop at once when true (good enough).

    Returns
    -------
    PolishResult
    """
    r, J = fun(y)
    if weights is not None:
        r, J = r * weights, J * weights[:, None]
    cost = float(r @ r)
    hist = [cost]
    mu, nu = 1e-3, 2.0
    steps, reason = 0, "steps"
    while steps < max_iter:
        g = J.T @ r
        A = J.T @ J
        # a parameter on a bound that the gradient pushes outwards stays
        # there: the step is solved for the others (a step projected
        # afterwards would creep along the bound)
        free = ~(((y <= lo) & (g > 0)) | ((y >= hi) & (g < 0)))
        if not free.any():
            reason = "stuck"
            break
        every = bool(free.all())
        Af, gf = (A, g) if every else (A[np.ix_(free, free)], g[free])
        dA = Af.diagonal().copy()
        dA = np.maximum(dA, 1e-12 * max(dA.max(initial=0.0), 1e-300))
        moved = False
        for _ in range(8):
            # Cholesky solve of the damped normal equations (LAPACK dposv
            # directly: scipy's wrappers cost more than the p x p solve)
            M = Af.copy()
            M.flat[::dA.size + 1] += mu * dA     # the damped diagonal
            _, sol, info = _posv(M, gf, overwrite_a=1)
            if info != 0 or not np.isfinite(sol).all():
                mu *= 10.0
                continue
            if every:
                step = -sol
            else:
                step = np.zeros(y.size)
                step[free] = -sol
            y2 = np.minimum(np.maximum(y + step, lo), hi)
            r2, J2 = fun(y2)
            if weights is not None:
                r2, J2 = r2 * weights, J2 * weights[:, None]
            c2 = float(r2 @ r2)
            if np.isfinite(c2) and c2 < cost:
                d = y2 - y
                pred = -(2.0 * g @ d + d @ (A @ d))
                rho = (cost - c2) / pred if pred > 0 else 0.0
                mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                y, r, J, cost = y2, r2, J2, c2
                moved = True
                break
            mu *= nu
            nu *= 2.0
        if not moved:
            reason = "stuck"
            break
        steps += 1
        hist.append(cost)
        if done is not None and done(y):
            reason = "target"
            break
        if len(hist) > window and \
                hist[-window - 1] - cost <= rel_gain * hist[-window - 1]:
            reason = "gain"
            break
    return PolishResult(y, cost, steps, reason)


def lawson(fun, errors, scale, y, lo, hi, *, rounds=8, done=None,
           keep="best"):
    """Lawson's reweighting towards the smallest largest error.

    Parameters
    ----------
    fun : callable
        ``fun(y) -> (r, J)``, the (weighted) residuals.
    errors : callable
        ``errors(y)``: the errors whose largest absolute value is to be
        minimized, one per residual.
    scale : ndarray
        The residuals are ``scale * errors(y)`` (their least-squares
        weights).
    y, lo, hi : ndarray
        Start and bounds.
    rounds : int
        Most rounds (one reweighting and one LM step each).
    done : callable, optional
        ``done(y) -> bool``: stop when true.
    keep : {'best', 'last'}
        Return the iterate with the smallest largest error, or the last one
        where it is better than the start and within 10 % of the best (a
        continuous function of the data, where picking the best of nearly
        equal iterates is not: the result then does not depend on
        rounding); otherwise the best.

    Returns
    -------
    PolishResult
        With the iterate kept; its ``cost`` is its largest error.
    """
    if keep not in ("best", "last"):
        raise ValueError(f"keep must be 'best' or 'last', got {keep=!r}")
    e = errors(y)
    best_y, best = y, float(np.max(np.abs(e)))
    start = best
    if done is not None and done(y):
        return PolishResult(y, best, 0, "target")
    scale = np.maximum(np.abs(scale), 1e-300)
    v = np.full(e.size, 1.0 / e.size)
    k = 0
    for k in range(1, rounds + 1):
        v = v * np.abs(e)
        v = np.maximum(v / max(v.sum(), 1e-300), 1e-6 / e.size)
        v /= v.sum()
        # weights on the errors, relative to the residuals' own weights
        wts = np.sqrt(v * e.size) / scale
        y = levenberg_marquardt(fun, y, lo, hi, max_iter=1, rel_gain=0.0,
                                window=100, weights=wts).y
        e = errors(y)
        m = float(np.max(np.abs(e)))
        if m < best:
            best_y, best = y, m
            # (only a new best can be done: the start and each earlier
            # best were asked when they came)
            if done is not None and done(best_y):
                return PolishResult(best_y, best, k, "target")
    if keep == "last":
        last = float(np.max(np.abs(e)))
        if last < start and last <= 1.1 * best:
            return PolishResult(y, last, k, "steps")
    return PolishResult(best_y, best, k, "steps")
