"""Spectral factorization of a positive-real summand, eq. (30)-(32) (Step 4).

For ``H = (A, F, C, E/2)`` strictly positive real, the Riccati equation (30)::

    P = A P A^T + (F - A P C^T)(E - C P C^T)^{-1}(F - A P C^T)^T

has a stabilizing solution; ``B = (F - A P C^T)(E - C P C^T)^{-1/2}`` (31) and
``D = (E - C P C^T)^{1/2}`` (32) give the factor ``G(z) = D + C (zI-A)^{-1} B``,
stable and minimum phase with ``G(z) G(1/z) = H(z) + H(1/z)``.  (30) is the
dual of python-control's ``dare``: ``X = -P`` for ``dare(A^T, C^T, 0, E, S=F)``.

A p x p summand ``(A, F, C, E/2)`` gives the same equations with the matrix
``E = D + D^T`` (``R`` of ``dare``); ``D_hat`` is the Cholesky factor of
``E - C P C^T`` and ``B_hat = (F - A P C^T) D_hat^{-T}``, so
``G(z) G(1/z)^T = H(z) + H(1/z)^T``.  Any other square root gives the same
factor times a constant orthogonal matrix on the right.
"""

import numpy as np
import scipy.linalg as sla
import control as ct

from ._riccati import dare
from .response import as_statespace

from ..exceptions import NotPositiveRealError
from .positivity import spectrum_minimum, _sampled_minimum

__all__ = ["spectral_factor"]


def _not_pr_error(H, m=None, *, sampled=False):
    if m is None:
        m = spectrum_minimum(H)
    return NotPositiveRealError.at_minimum(
        m, "the spectral summand is not strictly positive real: its spectrum "
        "reaches {value:.4g} at theta={theta:.6g} rad"
        + (" (smallest on a grid)" if sampled else "")
        + ", so Riccati equation (30) has no stabilizing solution")


def _dual_dare(A, F, C, E):
    """Stabilizing X of ``dare(A^T, C^T, 0, E, S=F)``, or None.

    SLICOT first; if it fails or warns that the solution may be inaccurate,
    scipy's independent Schur-based solver (:mod:`._riccati`, which leaves
    the warning filters alone).
    """
    n = A.shape[0]
    return dare(A.T, C.T, np.zeros((n, n)), E, F)


def spectral_factor(H, *, check=True):
    """Stable, minimum-phase spectral factor of a discrete summand.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time spectral summand ``(A, F, C, E/2)``, stable; SISO, or
        square p x p (:func:`spectral_summand` with matrix coefficients).
    check : bool
        Test strict positive realness on the whole circle first (exact, see
        :func:`spectrum_minimum`), and the
        factor's stability and minimum phase after.

    Returns
    -------
    Gd : control.StateSpace
        ``(A, B, C, D)`` from (31)-(32), discrete time.

    Raises
    ------
    NotPositiveRealError
        If H is not strictly positive real (the error says how negative its
        spectrum gets and where).

    Examples
    --------
    >>> G0 = ct.ss(0.5, 1.0, 0.6, 1.0, dt=True)
    >>> Gd = gfs.algorithm.spectral_factor(gfs.algorithm.spectral_summand(gfs.fir(1), [1.0, 0.25]))
    >>> th = np.linspace(0, np.pi, 5)
    >>> np.allclose(gfs.filter_spectrum(Gd, th), 1 + 0.5 * np.cos(th))
    True

    A 2 x 2 summand (``Phi = I (1 + cos(theta)/2)`` plus a cross term):

    >>> C = np.array([np.eye(2), [[0.25, 0.1], [0.0, 0.25]]])
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), C)
    >>> Gd = gfs.algorithm.spectral_factor(H)
    >>> F = gfs.algorithm.ss_response(Gd, np.exp(1j * th))
    >>> np.allclose(F @ F.conj().transpose(0, 2, 1),
    ...             gfs.algorithm.summand_spectrum(H, th))
    True
    """
    H = as_statespace(H, "H")
    if H.ninputs != 1 or H.noutputs != 1:
        return _matrix_factor(H, check)
    A, F, C, E = _summand_parts(H, check)
    n = A.shape[0]
    if n == 0:
        return ct.ss([], [], [], np.sqrt(E), dt=H.dt)
    X = _dual_dare(A, F, C, E)
    if X is None:
        raise _not_pr_error(H)
    P = -X
    Re = float((E - C @ P @ C.T).item())
    if not Re > 0:
        raise _not_pr_error(H)
    Bh = (F - A @ P @ C.T) / np.sqrt(Re)
    Gd = ct.ss(A, Bh, C, np.sqrt(Re), dt=H.dt)
    if check:
        zeros = np.linalg.eigvals(A - Bh @ C / np.sqrt(Re))
        if np.max(np.abs(zeros), initial=0.0) >= 1.0:
            raise _not_pr_error(H)
    return Gd


def _summand_parts(H, check):
    """``(A, F, C, E)`` of a summand ``(A, F, C, E/2)``, ``E = D + D^T``
    (``2 D`` for p = 1); if `check`, after the exact positive-real test."""
    A, F, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (H.A, H.B, H.C, H.D))
    if check:
        m = spectrum_minimum(H)
        if not m.value > 0:
            raise _not_pr_error(H, m)
    return A, F, C, D + D.T


def _matrix_factor(H, check):
    """(30)-(32) for a square p x p summand, matrix ``R = E = D + D^T``."""
    if H.ninputs != H.noutputs or not ct.isdtime(H, strict=True):
        raise ValueError(
            f"H must be a square discrete-time summand, got {H.noutputs} "
            f"outputs, {H.ninputs} inputs and dt={H.dt}")
    A, F, C, E = _summand_parts(H, check)
    n = A.shape[0]
    if n == 0:
        X = np.zeros((0, 0))
    else:
        X = _dual_dare(A, F, C, E)
        if X is None:
            raise _matrix_pr_error(H, check)
    P = -X
    try:
        L = np.linalg.cholesky((E - C @ P @ C.T + (E - C @ P @ C.T).T) / 2)
    except np.linalg.LinAlgError:
        raise _matrix_pr_error(H, check) from None
    if n == 0:
        return ct.ss([], [], [], L, dt=H.dt)
    Bh = sla.solve_triangular(L, (F - A @ P @ C.T).T, lower=True).T
    Gd = ct.ss(A, Bh, C, L, dt=H.dt)
    if check:
        zeros = np.linalg.eigvals(A - Bh @ np.linalg.solve(L, C))
        if np.max(np.abs(zeros), initial=0.0) >= 1.0:
            raise _not_pr_error(H)
    return Gd


def _matrix_pr_error(H, check):
    """The error of a p x p factorization that failed: the exact minimum
    when checking was asked for, else the sampled one."""
    if check:
        return _not_pr_error(H)
    return _not_pr_error(H, _sampled_minimum(H), sampled=True)
