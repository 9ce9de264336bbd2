"""Balanced realization and truncation of discrete-time models (Step 3).

python-control 0.10.2's ``balred`` and ``hsvd`` treat every model as
continuous time (``balred`` of a discrete summand returns an untruncated
continuous-time model; ``hsvd`` raises), so the discrete case is done here
from the discrete Gramians with the square-root method.
"""


import numpy as np
import scipy.linalg as sla
import control as ct

from .response import as_statespace, _siso

from .bilinear import _c2d
from ._riccati import care

__all__ = ["gramians", "hankel_singular_values", "balanced_truncation",
           "stochastic_singular_values", "stochastic_truncation"]


def _check_dt(sys):
    sys = as_statespace(sys)
    if not ct.isdtime(sys, strict=True):
        raise ValueError(
            f"sys must be a discrete-time system, got dt={sys.dt}; for "
            "continuous time use control.balred")
    return sys


def gramians(sys, *, input_normal=False):
    """Controllability and observability Gramians of a stable discrete system.

    ``P = A P A^T + B B^T`` and ``Q = A^T Q A + C^T C``.

    Parameters
    ----------
    sys : control.StateSpace
        Stable discrete-time system.
    input_normal : bool
        If True the realization is known to satisfy ``A A^T + B B^T = I``
        (as every basis and summand of this package does) and ``P = I`` is
        used without solving for it.

    Returns
    -------
    P, Q : ndarray

    Examples
    --------
    >>> P, Q = gfs.algorithm.gramians(ct.ss(0.5, 1, 1, 0, dt=True))
    >>> float(P[0, 0]), float(Q[0, 0])
    (1.333..., 1.333...)
    """
    sys = _check_dt(sys)
    A, B, C = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C))
    # An input-normal realization (A A^T + B B^T = I, (A, B) controllable)
    # is stable by construction; otherwise check.
    if not input_normal and np.max(np.abs(np.linalg.eigvals(A)),
                                   initial=0.0) >= 1.0:
        raise ValueError("sys must be stable (all poles inside the unit circle)")
    P = np.eye(A.shape[0]) if input_normal else _dlyap(A, B @ B.T)
    Q = _dlyap(A.T, C.T @ C)
    return P, Q


def _rank_one(W):
    """True if the PSD matrix W is ``w w^T`` (checked on its largest column)."""
    k = int(np.argmax(np.diag(W)))
    if W[k, k] <= 0:
        return False
    w = W[:, k] / np.sqrt(W[k, k])
    return bool(np.allclose(W, np.outer(w, w), rtol=1e-12,
                            atol=1e-14 * W[k, k]))


def _dlyap(A, W, max_doublings=40):
    """``X = A X A^T + W`` for stable A by Smith's doubling.

    ``X = sum_k A^k W (A^T)^k`` summed in ``log2`` steps of matrix products
    (every term is positive semidefinite, so it is accurate).  A strictly
    triangular A (the FIR shift) is nilpotent and the finite sum is formed
    directly; poles very close to the circle go to scipy's Bartels-Stewart.
    """
    n = A.shape[0]
    if n and np.array_equal(A, np.eye(n, k=1)) and _rank_one(W):
        # transposed FIR shift: O is the Hankel matrix of the coefficients
        k = int(np.argmax(np.diag(W)))
        c = W[:, k] / np.sqrt(W[k, k])
        O = sla.hankel(c)
        return O.T @ O
    if n and _rank_one(W) and not np.any(np.triu(A)):
        # W = w w^T: X = O^T O with the rows w^T (A^T)^k, k < n.
        k = int(np.argmax(np.diag(W)))
        O = (W[:, k] / np.sqrt(W[k, k]))[None, :]
        Ak = A
        while O.shape[0] < n:  # rows (A^k v)^T, doubling the count
            O = np.vstack([O, O @ Ak.T])
            Ak = Ak @ Ak
        O = O[:n]
        return O.T @ O
    X, Ak = W.copy(), A.copy()
    for _ in range(max_doublings):
        X = X + Ak @ X @ Ak.T
        Ak = Ak @ Ak
        if np.abs(Ak).max(initial=0.0) < 1e-18:
            return X
    return sla.solve_discrete_lyapunov(A, W, method="bilinear")


def _square_root(P, Q):
    """Square-root balancing from Gramians: ``(sv, Lc, Lo, U, Vt)``.

    ``P = Lc Lc^T``, ``Q = Lo Lo^T``, ``Lo^T Lc = U diag(sv) Vt``.
    """
    Lc, Lo = _sqrt_factor(P), _sqrt_factor(Q)
    U, sv, Vt = np.linalg.svd(Lo.T @ Lc)
    return sv, Lc, Lo, U, Vt


def _projections(parts, order):
    """Left and right projections of balanced truncation to `order`."""
    sv, Lc, Lo, U, Vt = parts
    s = sv[:order] ** -0.5
    return (s[:, None] * U[:, :order].T) @ Lo.T, Lc @ Vt[:order].T * s


def _sqrt_factor(X):
    # X = L L^T for a symmetric positive semidefinite X known to rounding.
    w, V = np.linalg.eigh((X + X.T) / 2.0)
    return V * np.sqrt(np.clip(w, 0.0, None))


def _balance(sys, input_normal=False):
    """Square-root balancing: Hankel singular values and projections."""
    P, Q = gramians(sys, input_normal=input_normal)
    if input_normal:  # P = I: the SVD of Lo^T is the eigendecomposition of Q
        w, V = np.linalg.eigh((Q + Q.T) / 2.0)
        w, V = np.clip(w[::-1], 0.0, None), V[:, ::-1]
        hsv = np.sqrt(w)
        eye = np.eye(Q.shape[0])
        return hsv, eye, V * hsv, eye, V.T
    return _square_root(P, Q)


def hankel_singular_values(sys, *, input_normal=False):
    """Hankel singular values of a stable discrete-time system, descending.

    ``sqrt(eig(P Q))`` from the discrete Gramians; for a continuous-time
    system use ``control.hsvd``.  The bilinear map :func:`d2c_bilinear`
    leaves them unchanged.

    Examples
    --------
    >>> gfs.algorithm.hankel_singular_values(ct.ss(0.5, 1, 1, 0, dt=True))
    array([1.333...])
    """
    return _balance(sys, input_normal)[0]


def balanced_truncation(sys, order, *, input_normal=False):
    """Balanced truncation of a stable discrete-time system to `order` states.

    Keeps the `order` largest Hankel singular values (square-root method);
    the result is balanced (its Gramians are ``diag(hsv[:order])``),
    discrete time with the same ``dt`` as `sys`, its error obeys
    ``||G - Gr||_inf <= 2 sum_{k > order} hsv_k``, and it is exact at
    ``z = -1`` (``theta = pi``).  This is continuous-time balanced truncation
    of the bilinear image of `sys`, mapped back.

    Parameters
    ----------
    sys : control.StateSpace
        Stable discrete-time system.
    order : int
        Number of states to keep, ``1 <= order <= sys.nstates``; it must
        not exceed the number of nonzero Hankel singular values.
    input_normal : bool
        See :func:`gramians`.

    Returns
    -------
    sysr : control.StateSpace

    Examples
    --------
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(4), [1.0, 0.5, 0.1, 0.01, 0.001])
    >>> Hr = gfs.algorithm.balanced_truncation(H, 2, input_normal=True)
    >>> Hr.nstates, Hr.dt
    (2, True)
    """
    sys = _check_dt(sys)
    return _truncate_balanced(sys, _balance(sys, input_normal), order)


def _truncate_balanced(sys, parts, order):
    """Balanced truncation from the output of :func:`_balance`."""
    n = sys.nstates
    order = int(order)
    if not 1 <= order <= n:
        raise ValueError(f"order must be between 1 and {n}, got {order=}")
    hsv = parts[0]
    if hsv[order - 1] <= hsv[0] * 1e3 * np.finfo(float).eps * n:
        raise ValueError(
            f"order={order} exceeds the numerical rank of sys (Hankel "
            f"singular values {hsv[:order]})")
    # Truncate the bilinear image: its Gramians are the discrete ones, and a
    # truncated continuous balanced model stays balanced (a directly
    # truncated discrete one does not), with H(-1) kept exactly.
    # Projected in closed form: with Ac = I - 2 (A + I)^{-1} (lam = 1) and
    # Tl Tr = I, only (A + I)^{-1} applied to Tr, B and C^T is needed.
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (sys.A, sys.B, sys.C, sys.D))
    Tl, Tr = _projections(parts, order)
    lu = sla.lu_factor(A + np.eye(n), check_finite=False)
    X = sla.lu_solve(lu, np.hstack([Tr, B]), check_finite=False)
    Y = sla.lu_solve(lu, C.T, trans=1, check_finite=False)
    r2 = np.sqrt(2.0)
    red = (np.eye(order) - 2.0 * Tl @ X[:, :order], r2 * Tl @ X[:, order:],
           r2 * (Y.T @ Tr), D - C @ X[:, order:])
    return ct.ss(*_c2d(*red, 1.0), dt=sys.dt)


def _check_ct_biproper(G):
    G = as_statespace(G, "G")
    if G.ninputs != 1 or G.noutputs != 1:
        return _check_ct_square_biproper(G)
    G = _siso(G, "G", "continuous")
    D = float(np.asarray(G.D).item())
    if D == 0.0:
        raise ValueError("G must be biproper (D != 0) for stochastic truncation")
    return G


def _check_ct_square_biproper(G):
    """A p x p filter for stochastic truncation: square, D invertible."""
    if not ct.isctime(G, strict=True):
        raise ValueError(f"G must be a continuous-time system, got dt={G.dt}")
    if G.ninputs != G.noutputs:
        raise ValueError(
            f"G must be square for stochastic truncation, got {G.noutputs} "
            f"outputs and {G.ninputs} inputs")
    D = np.atleast_2d(np.asarray(G.D, dtype=float))
    if np.linalg.cond(D) > 1e12:
        raise ValueError(
            "G must be biproper (D invertible) for stochastic truncation, "
            f"got D with condition number {np.linalg.cond(D):.3g}")
    return G


def _care(A, B, Q, R):
    """Stabilizing CARE solution: SLICOT first (fast), scipy if SLICOT
    warns, fails or leaves a residual above 1e-8 (relative)."""
    return care(A, B, Q, R)


def _stochastic_balance(G):
    """Gramians of balanced stochastic truncation (Desai & Pal; Green 1988).

    P: controllability Gramian of G.  Q: stabilizing solution of
    ``A^T Q + Q A + (C - Bw^T Q)^T (D D^T)^{-1} (C - Bw^T Q) = 0`` with
    ``Bw = P C^T + B D^T``; it is the observability Gramian of the phase
    matrix W^{-T} G, whose Hankel singular values are ``<= 1``.
    """
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (G.A, G.B, G.C, G.D))
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    R = D @ D.T
    Ri = np.linalg.inv(R)
    Bw = P @ C.T + B @ D.T
    # With X = -Q this is a standard CARE; its stabilizing solution is -Q.
    Qc = -C.T @ Ri @ C
    X = _care(A - Bw @ Ri @ C, Bw, (Qc + Qc.T) / 2.0, R)
    return ((A, B, C, D),) + _square_root(P, -X)


def _ct_balance(G):
    """Ordinary (Lyapunov) balancing of a stable continuous G, same output
    form as :func:`_stochastic_balance`."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (G.A, G.B, G.C, G.D))
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Q = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    return ((A, B, C, D),) + _square_root(P, Q)


def _project_arrays(abcd, Lc, Lo, U, sv, Vt, order):
    A, B, C, D = abcd
    Tl, Tr = _projections((sv, Lc, Lo, U, Vt), order)
    return Tl @ A @ Tr, Tl @ B, C @ Tr, D


def _project(abcd, Lc, Lo, U, sv, Vt, order):
    return ct.ss(*_project_arrays(abcd, Lc, Lo, U, sv, Vt, order))


def stochastic_singular_values(G):
    """Stochastic (phase-matrix Hankel) singular values of a shaping filter.

    For a stable, minimum-phase, biproper continuous-time G they lie in
    [0, 1]; truncating those after `r` bounds the relative error of the
    reduced filter (see :func:`stochastic_truncation`).

    Examples
    --------
    >>> G = ct.tf([1, 2], [1, 1])
    >>> ssv = gfs.algorithm.stochastic_singular_values(G)
    >>> bool(0 < ssv[0] < 1)
    True
    """
    G = _check_ct_biproper(G)
    return _stochastic_balance(G)[1]


def stochastic_truncation(G, order):
    """Balanced stochastic truncation of a continuous-time shaping filter.

    Reduces a stable, minimum-phase, biproper G to `order` states.  The
    result is again stable and minimum phase, and its relative error obeys
    ``||G^{-1}(G - Gr)||_inf <= prod_{k > order} (1 + s_k)/(1 - s_k) - 1``
    with `s` the :func:`stochastic_singular_values` (Green 1988), which is
    the error that matters on the log axes spectra are read on; balanced
    truncation of the summand bounds only the absolute error.

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Stable, minimum-phase continuous-time system with ``D != 0``: SISO,
        or square p x p with D invertible (the relative error is then
        ``||G^{-1}(G - Gr)||_inf``, and the reduced filter keeps every
        transmission zero in the open left half-plane).
    order : int
        States to keep, ``1 <= order <= G.nstates``.

    Returns
    -------
    Gr : control.StateSpace

    References
    ----------
    M. Green, "A relative error bound for balanced stochastic truncation",
    IEEE Trans. Automatic Control 33(10):961-965, 1988.

    Examples
    --------
    >>> G = ct.tf([1, 3, 2.5], [1, 1.2, 0.2])
    >>> Gr = gfs.algorithm.stochastic_truncation(G, 1)
    >>> Gr.nstates, bool(np.all(Gr.poles().real < 0))
    (1, True)
    """
    G = _check_ct_biproper(G)
    n = G.nstates
    order = int(order)
    if not 1 <= order <= n:
        raise ValueError(f"order must be between 1 and {n}, got {order=}")
    abcd, ssv, Lc, Lo, U, Vt = _stochastic_balance(G)
    if ssv[order - 1] <= 1e3 * np.finfo(float).eps * n:
        raise ValueError(f"order={order} exceeds the numerical rank of G")
    return _project(abcd, Lc, Lo, U, ssv, Vt, order)
