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
- :func:`chebyshev` finishes the minimax fit (``refine='minimax'``):
  sequential linear programming, one linear program per step (the largest
  linearized error, within a trust region), which converges to the local
  minimax optimum where Lawson's one-step rounds stall.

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
from scipy.optimize import Bounds, LinearConstraint, milp

__all__ = ["PolishResult", "levenberg_marquardt", "lawson", "chebyshev"]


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
        'steps' for :func:`lawson`; 'gain', 'target', 'steps', 'radius' or
        'stuck' for :func:`chebyshev`).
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


#: :func:`chebyshev`'s first trust-region radius (in the log parameters).
CHEBYSHEV_RADIUS = 0.1


def _minimax_step(e, E, lo, hi):
    """``(d, t)``: the least ``t`` with ``|e + E d| <= t`` at every row and
    ``lo <= d <= hi`` (a linear program), or None if HiGHS fails.

    Solved on the rows of the largest errors first, 4 per unknown, then
    with every row whose constraint that solution breaks, until it breaks
    none: then it is the solution on all rows (an exchange; a near-minimax
    filter reaches its largest error at a few samples only).
    """
    m, n = E.shape
    rows = np.argsort(-np.abs(e), kind="stable")[:min(m, 4 * (n + 1))]
    take = np.zeros(m, dtype=bool)
    take[rows] = True
    cost = np.zeros(n + 1)
    cost[-1] = 1.0
    bounds = Bounds(np.r_[lo, 0.0], np.r_[hi, np.inf])
    while True:
        Es, es = E[take], e[take]
        ones = np.ones((es.size, 1))
        # (scipy's milp without integers: a lighter front end to HiGHS
        # than linprog's, 1.7 against 2.8 ms on 68 rows and 16 unknowns)
        lp = milp(cost, constraints=LinearConstraint(
            np.block([[Es, -ones], [-Es, -ones]]), -np.inf, np.r_[-es, es]),
            bounds=bounds, options={"presolve": False})
        if lp.status != 0 or lp.x is None:
            return None
        d, t = lp.x[:n], float(lp.x[-1])
        broken = (np.abs(e + E @ d) > t + 1e-12 * max(t, 1e-300)) & ~take
        if not broken.any():
            return d, t
        take |= broken


def chebyshev(errors, y, lo, hi, *, max_iter=40, rel_gain=1e-4,
              done=None):
    """Sequential linear programming towards the smallest largest error.

    Each step solves the linear program ``min t`` subject to
    ``|e + E d| <= t`` at every sample (``e, E = errors(y)``) and
    ``|d_i| <= radius`` within the box, by HiGHS
    (``scipy.optimize.milp``), and takes ``y + d`` if the largest error
    falls.  The radius halves where the fall is under a quarter of the
    predicted one, and doubles (up to 1) where it is over three quarters.
    Near a minimax optimum, where the largest error is reached at several
    samples, one-step reweighting (:func:`lawson`) stalls and this
    converges (K. Madsen, "An algorithm for minimax solution of
    overdetermined systems of non-linear equations", J. Inst. Maths
    Applics 16:321-328, 1975).

    Parameters
    ----------
    errors : callable
        ``errors(y) -> (e, E)``: the errors and their Jacobian.
    y, lo, hi : ndarray
        Start, inside ``[lo, hi]``, and bounds (``-inf``/``inf`` allowed).
    max_iter : int
        Most linear programs.
    rel_gain : float
        Stop once the predicted fall is below this fraction of the largest
        error, or the radius below ``1e-6``.
    done : callable, optional
        ``done(y) -> bool``: stop when true.

    Returns
    -------
    PolishResult
        Its ``cost`` is the largest absolute error at ``y``.

    Examples
    --------
    The best line through three points of a parabola, in the sense of the
    largest error (it is 1/8, reached at both ends and in the middle):

    >>> from gfs_control.pipeline.polish import chebyshev
    >>> t = np.linspace(0.0, 1.0, 3)
    >>> errs = lambda y: (y[0] + y[1] * t - t**2,
    ...                   np.column_stack([np.ones(3), t]))
    >>> res = chebyshev(errs, np.zeros(2), np.full(2, -5.0), np.full(2, 5.0))
    >>> round(res.cost, 12), np.round(res.y, 12).tolist()
    (0.125, [-0.125, 1.0])
    """
    e, E = errors(y)
    best = float(np.max(np.abs(e)))
    radius, steps, reason = CHEBYSHEV_RADIUS, 0, "steps"
    if done is not None and done(y):
        return PolishResult(y, best, 0, "target")
    for _ in range(max_iter):
        step = _minimax_step(e, E, np.maximum(-radius, lo - y),
                             np.minimum(radius, hi - y))
        if step is None:
            reason = "stuck"
            break
        d, t = step
        predicted = best - t
        if predicted <= rel_gain * best:
            reason = "gain"
            break
        y2 = np.minimum(np.maximum(y + d, lo), hi)
        e2, E2 = errors(y2)
        m2 = float(np.max(np.abs(e2)))
        rho = (best - m2) / predicted if np.isfinite(m2) else -1.0
        if rho > 0.0:
            y, e, E, best = y2, e2, E2, m2
            steps += 1
            if done is not None and done(y):
                reason = "target"
                break
        if rho < 0.25:
            radius *= 0.5
        elif rho > 0.75:
            radius = min(2.0 * radius, 1.0)
        if radius < 1e-6:
            reason = "radius"
            break
    return PolishResult(y, best, steps, reason)
