"""Bounded trust-region reflective least squares for small dense problems.

A transcription of ``scipy.optimize.least_squares(fun, x0, jac=jac,
bounds=(lb, ub), method='trf', x_scale='jac')`` (scipy 1.17,
``scipy/optimize/_lsq/trf.py`` ``trf_bounds`` with ``tr_solver='exact'``
and ``loss='linear'``, and the helpers of ``_lsq/common.py``; BSD licence),
the same iterates step for step, without the per-iteration cost of the
general front end: with the 60-1000 residuals and 5-20 parameters of a
refinement, input validation, the function wrappers and
``scipy.linalg.svd``'s workspace query took about 70 % of each iteration
(1.2 of 1.75 ms on the benchmark machine).  The SVD is LAPACK's ``gesdd``
through scipy, as in ``scipy.linalg.svd``, with its workspace computed once
per shape.

Only what :func:`refine_filter` uses is here: bounds (finite or not),
``x_scale='jac'``, ``max_nfev``, the default tolerances ``ftol = xtol =
gtol = 1e-8``.  ``tests/test_trf.py`` checks it against ``least_squares``.
"""

import functools
from math import copysign, sqrt

import numpy as np
from scipy.linalg import get_lapack_funcs

__all__ = []

EPS = np.finfo(float).eps


class Result:
    """What :func:`least_squares_trf` returns: ``x``, ``fun``, ``cost``,
    ``nfev``, ``njev``, ``status`` (scipy's codes: 0 ``max_nfev``, 1
    ``gtol``, 2 ``ftol``, 3 ``xtol``, 4 ``ftol`` and ``xtol``)."""

    def __init__(self, **fields):
        self.__dict__.update(fields)


def _norm(x):
    # numpy's norm of a real vector is sqrt(dot(x, x)); both square roots
    # are correctly rounded, so this is bitwise np.linalg.norm(x)
    return np.float64(sqrt(x.dot(x)))


@functools.lru_cache(maxsize=32)
def _gesdd(m, n):
    gesdd, lwork_fn = get_lapack_funcs(("gesdd", "gesdd_lwork"),
                                       (np.empty((1, 1)),))
    lwork, info = lwork_fn(m, n, compute_uv=1, full_matrices=0)
    if info != 0:  # pragma: no cover - LAPACK workspace query
        raise ValueError(f"gesdd workspace query failed ({info=})")
    return gesdd, int(lwork)


def _svd(a):
    """``scipy.linalg.svd(a, full_matrices=False)`` (gesdd), no checks."""
    gesdd, lwork = _gesdd(*a.shape)
    u, s, vt, info = gesdd(a, compute_uv=1, lwork=lwork, full_matrices=0)
    if info > 0:
        raise np.linalg.LinAlgError("SVD did not converge")
    return u, s, vt


def _scaling(x, g, lb, ub, lb_finite, ub_finite):
    """Coleman-Li scaling vector and its derivative (common.CL_scaling_vector);
    `lb_finite`, `ub_finite` are ``np.isfinite`` of the bounds."""
    upper = (g < 0) & ub_finite
    lower = (g > 0) & lb_finite
    # (x is finite: an infinite bound gives an infinite, unselected entry)
    v = np.where(lower, x - lb, np.where(upper, ub - x, 1.0))
    dv = lower.astype(float) - upper
    return v, dv


def _active(x, lb, ub, rtol):
    """common.find_active_constraints."""
    active = np.zeros_like(x, dtype=int)
    if rtol == 0:
        active[x <= lb] = -1
        active[x >= ub] = 1
        return active
    lower_dist = x - lb
    upper_dist = ub - x
    lower_threshold = rtol * np.maximum(1, np.abs(lb))
    upper_threshold = rtol * np.maximum(1, np.abs(ub))
    active[np.isfinite(lb) & (lower_dist <= np.minimum(upper_dist,
                                                       lower_threshold))] = -1
    active[np.isfinite(ub) & (upper_dist <= np.minimum(lower_dist,
                                                       upper_threshold))] = 1
    return active


def _strictly_feasible(x, lb, ub, rstep=1e-10):
    """common.make_strictly_feasible."""
    if rstep == 0 and ((x > lb) & (x < ub)).all():
        return x.copy()   # nothing on or beyond a bound: nothing moves
    x_new = x.copy()
    active = _active(x, lb, ub, rstep)
    lower, upper = active == -1, active == 1
    if rstep == 0:
        x_new[lower] = np.nextafter(lb[lower], ub[lower])
        x_new[upper] = np.nextafter(ub[upper], lb[upper])
    else:
        x_new[lower] = lb[lower] + rstep * np.maximum(1, np.abs(lb[lower]))
        x_new[upper] = ub[upper] - rstep * np.maximum(1, np.abs(ub[upper]))
    tight = (x_new < lb) | (x_new > ub)
    x_new[tight] = 0.5 * (lb[tight] + ub[tight])
    return x_new


def _tr_step(n, m, uf, s, V, Delta, initial_alpha, rtol=0.01, max_iter=10):
    """common.solve_lsq_trust_region (More's method on one SVD)."""
    suf = s * uf
    s2, suf2 = s ** 2, suf ** 2   # (the same values in every call)

    def phi_and_derivative(alpha):
        denom = s2 + alpha
        p_norm = _norm(suf / denom)
        return p_norm - Delta, -(suf2 / denom ** 3).sum() / p_norm

    full_rank = m >= n and s[-1] > EPS * m * s[0]
    if full_rank:
        p = -V.dot(uf / s)
        if _norm(p) <= Delta:
            return p, 0.0
    alpha_upper = _norm(suf) / Delta
    if full_rank:
        phi, phi_prime = phi_and_derivative(0.0)
        alpha_lower = -phi / phi_prime
    else:
        alpha_lower = 0.0
    if initial_alpha is None or not full_rank and initial_alpha == 0:
        alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
    else:
        alpha = initial_alpha
    for _ in range(max_iter):
        if alpha < alpha_lower or alpha > alpha_upper:
            alpha = max(0.001 * alpha_upper,
                        (alpha_lower * alpha_upper) ** 0.5)
        phi, phi_prime = phi_and_derivative(alpha)
        if phi < 0:
            alpha_upper = alpha
        ratio = phi / phi_prime
        alpha_lower = max(alpha_lower, alpha - ratio)
        alpha -= (phi + Delta) * ratio / Delta
        if abs(phi) < rtol * Delta:
            break
    p = -V.dot(suf / (s2 + alpha))
    p *= Delta / _norm(p)
    return p, alpha


def _quadratic(J, g, s, diag):
    """common.evaluate_quadratic for one step."""
    Js = J.dot(s)
    return 0.5 * (Js.dot(Js) + (s * diag).dot(s)) + s.dot(g)


def _quadratic_1d(J, g, s, diag, s0=None):
    """common.build_quadratic_1d."""
    v = J.dot(s)
    a = 0.5 * (np.dot(v, v) + np.dot(s * diag, s))
    b = np.dot(g, s)
    if s0 is None:
        return a, b, 0.0
    u = J.dot(s0)
    b += np.dot(u, v)       # the sums in scipy's order, term by term
    c = 0.5 * np.dot(u, u) + np.dot(g, s0)
    b += np.dot(s0 * diag, s)
    c += 0.5 * np.dot(s0 * diag, s0)
    return a, b, c


def _minimize_1d(a, b, lb, ub, c=0.0):
    """common.minimize_quadratic_1d."""
    t = [lb, ub]
    if a != 0:
        extremum = -0.5 * b / a
        if lb < extremum < ub:
            t.append(extremum)
    t = np.asarray(t)
    y = t * (a * t + b) + c
    i = np.argmin(y)
    return t[i], y[i]


def _to_bound(x, s, lb, ub):
    """common.step_size_to_bound."""
    nz = np.nonzero(s)
    steps = np.full_like(x, np.inf)
    with np.errstate(over="ignore"):
        steps[nz] = np.maximum((lb - x)[nz] / s[nz], (ub - x)[nz] / s[nz])
    min_step = np.min(steps)
    return min_step, np.equal(steps, min_step) * np.sign(s).astype(int)


def _intersect(x, s, Delta):
    """common.intersect_trust_region: the positive root."""
    a = np.dot(s, s)
    if a == 0:
        raise ValueError("`s` is zero.")
    b = np.dot(x, s)
    c = np.dot(x, x) - Delta ** 2
    if c > 0:
        raise ValueError("`x` is not within the trust region.")
    d = np.sqrt(b * b - a * c)
    q = -(b + copysign(d, b))
    t1, t2 = q / a, c / q
    return max(t1, t2)


def _select_step(x, J_h, diag_h, g_h, p, p_h, d, Delta, lb, ub, theta):
    """trf.select_step: the trust-region step, reflected, or the scaled
    gradient, whichever lowers the model most."""
    xp = x + p
    if ((xp >= lb) & (xp <= ub)).all():
        return p, p_h, -_quadratic(J_h, g_h, p_h, diag_h)
    p_stride, hits = _to_bound(x, p, lb, ub)
    r_h = np.copy(p_h)
    r_h[hits.astype(bool)] *= -1
    r = d * r_h
    p *= p_stride
    p_h *= p_stride
    x_on_bound = x + p
    to_tr = _intersect(p_h, r_h, Delta)
    to_bound, _ = _to_bound(x_on_bound, r, lb, ub)
    r_stride = min(to_bound, to_tr)
    if r_stride > 0:
        r_stride_l = (1 - theta) * p_stride / r_stride
        r_stride_u = theta * to_bound if r_stride == to_bound else to_tr
    else:
        r_stride_l, r_stride_u = 0, -1
    if r_stride_l <= r_stride_u:
        a, b, c = _quadratic_1d(J_h, g_h, r_h, diag_h, s0=p_h)
        r_stride, r_value = _minimize_1d(a, b, r_stride_l, r_stride_u, c=c)
        r_h *= r_stride
        r_h += p_h
        r = r_h * d
    else:
        r_value = np.inf
    p *= theta
    p_h *= theta
    p_value = _quadratic(J_h, g_h, p_h, diag_h)
    ag_h = -g_h
    ag = d * ag_h
    to_tr = Delta / _norm(ag_h)
    to_bound, _ = _to_bound(x, ag, lb, ub)
    ag_stride = theta * to_bound if to_bound < to_tr else to_tr
    a, b, _ = _quadratic_1d(J_h, g_h, ag_h, diag_h)
    ag_stride, ag_value = _minimize_1d(a, b, 0, ag_stride)
    ag_h *= ag_stride
    ag *= ag_stride
    if p_value < r_value and p_value < ag_value:
        return p, p_h, -p_value
    if r_value < p_value and r_value < ag_value:
        return r, r_h, -r_value
    return ag, ag_h, -ag_value


def least_squares_trf(fun, jac, x0, lb, ub, max_nfev, ftol=1e-8, xtol=1e-8,
                      gtol=1e-8):
    """``least_squares(fun, x0, jac=jac, bounds=(lb, ub), method='trf',
    x_scale='jac', max_nfev=max_nfev)``, for dense problems with at least
    one finite bound.

    Examples
    --------
    >>> from gfs_control._trf import least_squares_trf
    >>> t = np.linspace(0, 1, 20)
    >>> y = 2.0 * np.exp(-3.0 * t)
    >>> fun = lambda x: x[0] * np.exp(-x[1] * t) - y
    >>> jac = lambda x: np.c_[np.exp(-x[1] * t), -x[0] * t * np.exp(-x[1] * t)]
    >>> res = least_squares_trf(fun, jac, np.array([1.0, 1.0]),
    ...                         np.array([0.0, 0.0]), np.array([5.0, 5.0]), 100)
    >>> np.round(res.x, 6), res.status in (1, 2, 3, 4)
    (array([2., 3.]), True)
    """
    lb = np.asarray(lb, dtype=float)
    ub = np.asarray(ub, dtype=float)
    x = _strictly_feasible(np.atleast_1d(np.asarray(x0, dtype=float)), lb, ub)
    f = np.atleast_1d(fun(x))
    J = np.atleast_2d(jac(x))
    if not np.all(np.isfinite(f)):
        raise ValueError("Residuals are not finite in the initial point.")
    nfev = njev = 1
    m, n = J.shape
    cost = 0.5 * np.dot(f, f)
    g = J.T.dot(f)
    scale_inv = np.sum(J ** 2, axis=0) ** 0.5
    scale_inv[scale_inv == 0] = 1
    scale = 1 / scale_inv
    finite = np.isfinite(lb), np.isfinite(ub)
    v, dv = _scaling(x, g, lb, ub, *finite)
    v[dv != 0] *= scale_inv[dv != 0]
    Delta = _norm(x * scale_inv / v ** 0.5)
    if Delta == 0:
        Delta = 1.0
    f_aug = np.zeros(m + n)
    J_aug = np.zeros((m + n, n))
    J_h = J_aug[:m]
    diagonal = J_aug[m:].reshape(-1)[:: n + 1]   # a view of the last n rows
    alpha = 0.0
    status = None
    while True:
        v, dv = _scaling(x, g, lb, ub, *finite)
        g_norm = np.abs(g * v).max()
        if g_norm < gtol:
            status = 1
        if status is not None or nfev == max_nfev:
            break
        bound = dv != 0
        v[bound] *= scale_inv[bound]
        d = v ** 0.5 * scale
        diag_h = g * dv * scale
        g_h = d * g
        f_aug[:m] = f
        np.multiply(J, d, out=J_h)
        diagonal[:] = diag_h ** 0.5   # the rest of those rows stays 0
        U, s, Vt = _svd(J_aug)
        V = Vt.T
        uf = U.T.dot(f_aug)
        theta = max(0.995, 1 - g_norm)
        actual_reduction = -1
        while actual_reduction <= 0 and nfev < max_nfev:
            p_h, alpha = _tr_step(n, m, uf, s, V, Delta, alpha)
            p = d * p_h
            step, step_h, predicted = _select_step(
                x, J_h, diag_h, g_h, p, p_h, d, Delta, lb, ub, theta)
            x_new = _strictly_feasible(x + step, lb, ub, rstep=0)
            f_new = np.atleast_1d(fun(x_new))
            nfev += 1
            step_h_norm = _norm(step_h)
            if not np.isfinite(f_new).all():
                Delta = 0.25 * step_h_norm
                continue
            cost_new = 0.5 * f_new.dot(f_new)
            actual_reduction = cost - cost_new
            # common.update_tr_radius
            if predicted > 0:
                ratio = actual_reduction / predicted
            elif predicted == actual_reduction == 0:
                ratio = 1
            else:
                ratio = 0
            Delta_new = Delta
            if ratio < 0.25:
                Delta_new = 0.25 * step_h_norm
            elif ratio > 0.75 and step_h_norm > 0.95 * Delta:
                Delta_new = Delta * 2.0
            # common.check_termination
            ftol_ok = actual_reduction < ftol * cost and ratio > 0.25
            xtol_ok = _norm(step) < xtol * (xtol + _norm(x))
            status = (4 if ftol_ok and xtol_ok else 2 if ftol_ok else
                      3 if xtol_ok else None)
            if status is not None:
                break
            alpha *= Delta / Delta_new
            Delta = Delta_new
        if actual_reduction > 0:
            x, f, cost = x_new, f_new, cost_new
            J = np.atleast_2d(jac(x))
            njev += 1
            g = J.T.dot(f)
            scale_inv = np.maximum(np.sum(J ** 2, axis=0) ** 0.5, scale_inv)
            scale = 1 / scale_inv
    if status is None:
        status = 0
    return Result(x=x, fun=f, cost=cost, nfev=nfev, njev=njev, status=status)
