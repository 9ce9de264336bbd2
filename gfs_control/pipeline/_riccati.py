"""Stabilizing solutions of algebraic Riccati equations, warning-free.

``control.dare``/``control.care`` change the process-wide warning filters
while they run (``warnings.catch_warnings``), which is not thread-safe: fits
running in threads left ``'error'`` filters behind.  Here SLICOT's SG02AD is
called through slycot's low-level wrapper, whose warning flag and error
code are read directly, and scipy's Schur solvers take over when SLICOT
fails or leaves a residual above ``1e-8`` (relative).  No warning
filter is touched.

Equations with several inputs (the p x p fit's, 2n = 50-200) are solved
first by the structure-preserving doubling algorithm (:func:`_doubling`;
Chu, Fan & Lin, "A structure-preserving doubling algorithm for
continuous-time algebraic Riccati equations", Linear Algebra Appl. 396,
2005; the CARE through its Cayley transform), a dozen n x n solves and
products that converge quadratically: 5-7 times faster than SG02AD's 2n QZ
at those sizes (benchmarks/README.md).  It is kept only when it converged
to the stabilizing solution (certified by the doubling identity, see
:func:`_doubling`) and passes the same residual test; otherwise SLICOT
and scipy solve as for one input.
Single-input equations (the scalar pipeline) go to SLICOT first, so that
its results stay as they were.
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


def _doubling(A, G, H, maxiter=64):
    """Stabilizing X of ``X = H + A^T X (I + G X)^-1 A`` by doubling, or
    None.

    ``H_k`` must settle to rounding and ``A_k`` vanish within `maxiter`
    steps, and the limit must be the stabilizing solution: for a solution
    X with closed loop ``S = (I + G X)^-1 A``, ``(I + G_k X)^-1 A_k =
    S^(2^k)`` (the doubling identity), so a norm of that product below 1
    proves ``rho(S) < 1``; it is asked to be below 1e-3.  (A limit that is
    another solution has ``rho(S) >= 1`` and a product that does not
    vanish.)
    """
    n = A.shape[0]
    eye = np.eye(n)
    a0 = max(float(np.abs(A).sum(0).max()), 1.0)
    for _ in range(maxiter):
        # numpy's solve: a singular matrix raises LinAlgError (the callers
        # return None), with no LinAlgWarning as scipy's LU would give
        V = np.linalg.solve(eye + G @ H, np.hstack([A, G]))
        V1, V2 = V[:, :n], V[:, n:]
        H_new = H + A.T @ H @ V1
        G = G + A @ V2 @ A.T
        A = A @ V1
        if not np.all(np.isfinite(H_new)):
            return None
        step = float(np.abs(H_new - H).max())
        H = H_new
        if (step <= 1e-14 * float(np.abs(H).max())
                and float(np.abs(A).sum(0).max()) <= 1e-8 * a0):
            X = (H + H.T) / 2.0
            T = np.linalg.solve(eye + G @ X, A)
            return X if float(np.abs(T).sum(0).max()) <= 1e-3 else None
    return None


def _dare_doubling(A, B, Q, R, S):
    with np.errstate(all="ignore"):
        try:
            Ri_BT = np.linalg.solve(R, B.T)
            Ri_ST = np.linalg.solve(R, S.T)
            return _doubling(A - B @ Ri_ST, B @ Ri_BT, Q - S @ Ri_ST)
        except (np.linalg.LinAlgError, ValueError):
            return None


def _care_doubling(A, B, Q, R):
    # the Cayley transform (H + g)(H - g)^-1 of the Hamiltonian maps its
    # stable eigenvalues into the unit disc; in the standard symplectic
    # form (Chu, Fan & Lin 2005, eq. 2.3) with Ag = A - g I and
    # Wg = Ag^T + Q Ag^-1 G: A0 = I + 2g Wg^-T, G0 = 2g Ag^-1 G Wg^-1,
    # H0 = 2g Wg^-1 Q Ag^-1
    n = A.shape[0]
    with np.errstate(all="ignore"):
        try:
            # the shift near the geometric mean of the eigenvalues' sizes
            # (estimated by ||A|| and 1/||A^-1||), so that the Cayley
            # transform maps the smallest and the largest ones equally far
            # inside the circle: fewer doubling steps
            g = float(np.sqrt(np.abs(A).sum(0).max()
                              / np.abs(np.linalg.inv(A)).sum(0).max()))
            if not (np.isfinite(g) and g > 0.0):
                return None
            G = B @ np.linalg.solve(R, B.T)
            Ag_i = np.linalg.inv(A - g * np.eye(n))
            W_i = np.linalg.inv(A.T - g * np.eye(n) + Q @ Ag_i @ G)
            return _doubling(np.eye(n) + 2 * g * W_i.T,
                             2 * g * Ag_i @ G @ W_i, 2 * g * W_i @ Q @ Ag_i)
        except (np.linalg.LinAlgError, ValueError):
            return None


def _dare_solved(X, A, B, Q, R, S):
    """True if X (or None) solves the DARE of :func:`dare` to the residual
    test."""
    if X is None:
        return False
    K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T)
    return _residual_ok(A.T @ X @ A - X - (A.T @ X @ B + S) @ K + Q, X, A)


def _care_solved(X, A, B, Q, R):
    """True if X (or None) solves the CARE of :func:`care` to the residual
    test."""
    if X is None:
        return False
    res = A.T @ X + X @ A - X @ B @ np.linalg.solve(R, B.T @ X) + Q
    return _residual_ok(res, X, A)


def dare(A, B, Q, R, S):
    """X of ``A^T X A - X - (A^T X B + S)(B^T X B + R)^-1 (B^T X A + S^T)
    + Q = 0``, stabilizing; None if neither solver finds one."""
    if B.shape[1] > 1:
        X = _dare_doubling(A, B, Q, R, S)
        if _dare_solved(X, A, B, Q, R, S):
            return X
    X = _slycot("D", A, B, Q, R, S)
    if _dare_solved(X, A, B, Q, R, S):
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
    if B.shape[1] > 1:
        X = _care_doubling(A, B, Q, R)
        if _care_solved(X, A, B, Q, R):
            return X
    X = _slycot("C", A, B, Q, R, np.zeros(B.shape))
    if _care_solved(X, A, B, Q, R):
        return X
    return sla.solve_continuous_are(A, B, Q, R)
