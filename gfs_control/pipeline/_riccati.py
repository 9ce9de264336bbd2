"""Stabilizing solutions of algebraic Riccati equations, warning-free.

``control.dare``/``control.care`` change the process-wide warning filters
while they run (``warnings.catch_warnings``), which is not thread-safe: fits
running in threads left ``'error'`` filters behind.  Here SLICOT's SG02AD is
called through slycot's low-level wrapper, whose warning flag and error
code are read directly, and scipy's Schur solvers take over when SLICOT
fails or leaves a residual above ``1e-8`` (relative).  No warning
filter is touched.
"""

import numpy as np
import scipy.linalg as sla

__all__ = []


def _residual_ok(res, X, A):
    scale = max(float(np.abs(X).max()), 1e-300) * (1.0 + float(np.abs(A).max()))
    return bool(np.all(np.isfinite(res)) and np.abs(res).max() <= 1e-8 * scale)


def _slycot(dico, A, B, Q, R, S):
    try:
        from slycot import _wrapper
    except ImportError:  # pragma: no cover - slycot is a dependency
        return None
    n, m = B.shape
    f = np.asfortranarray
    try:
        out = _wrapper.sg02ad_bn(dico, "U", "N", "N", "S", "R", n, m, f(A),
                                 f(np.eye(n)), f(B), f(Q), f(R), f(S))
    except Exception:
        return None
    X, info = out[1], out[-1]
    # IWARN = 1 (the solution may be inaccurate: poor scaling, or spectrum
    # near the stability boundary) is not a failure by itself: the caller's
    # residual test decides, as it does for every solution.  It came on 33
    # of the 274 solves of the benchmark's refine=False fits (road and wave
    # summands); road-split's had relative residuals near 1e-14, and the
    # scipy fallback took 5-10 ms
    if info != 0 or not np.all(np.isfinite(X)):
        return None
    return X


def dare(A, B, Q, R, S):
    """X of ``A^T X A - X - (A^T X B + S)(B^T X B + R)^-1 (B^T X A + S^T)
    + Q = 0``, stabilizing; None if neither solver finds one."""
    X = _slycot("D", A, B, Q, R, S)
    if X is not None:
        K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T)
        if _residual_ok(A.T @ X @ A - X - (A.T @ X @ B + S) @ K + Q, X, A):
            return X
    if not all(np.all(np.isfinite(M)) for M in (A, B, Q, R, S)):
        return None
    try:
        # a summand at the edge of conditioning may overflow in the Schur
        # solver's balancing; that is a failure, reported as None
        with np.errstate(all="ignore"):
            X = sla.solve_discrete_are(A, B, Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return X if np.all(np.isfinite(X)) else None


def care(A, B, Q, R):
    """X of ``A^T X + X A - X B R^-1 B^T X + Q = 0``, stabilizing."""
    X = _slycot("C", A, B, Q, R, np.zeros(B.shape))
    if X is not None:
        res = A.T @ X + X @ A - X @ B @ np.linalg.solve(R, B.T @ X) + Q
        if _residual_ok(res, X, A):
            return X
    return sla.solve_continuous_are(A, B, Q, R)
