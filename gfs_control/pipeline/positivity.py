"""Strict positive realness of a discrete spectral summand on the whole circle.

A summand H is strictly positive real when ``S(theta) = 2 Re H(e^{j theta})``
is positive for every theta (for a p x p summand: when every eigenvalue of
``Phi(theta) = H(e^{j theta}) + H(e^{j theta})^H`` is; the scalar case is
p = 1, and ``S`` below stands for the smallest eigenvalue); only then does
Riccati (30) have a stabilizing solution.  Sampling cannot prove it.  Here the points where S equals a level
``g`` are computed exactly as the unit-circle eigenvalues of the pencil of
``Phi(z) = H(z) + H(1/z)^T - g`` (in variables ``x, w, u``)::

    [A 0 B ]       [I 0   0  ]
    [0 I 0 ]  - z  [0 A^T C^T]
    [C B^T R]      [0 0   0  ],   R = D + D^T - g I,

and the global minimum of S follows by the level-set iteration of Boyd,
Balakrishnan, Bruinsma and Steinbuch (as used for the H-infinity norm): take
the best value found as level, evaluate S at the midpoints of the intervals
where it lies below, repeat.

The pencil is never formed in full when a cheaper problem has the same
eigenvalues.  When ``A`` is strictly triangular (an FIR summand, every pole
at the origin), ``S(theta) - g = sum_k a_k cos(k theta)`` is a polynomial of
degree n in ``x = cos(theta)``, and the crossings are the roots of that
Chebyshev series (an n x n colleague matrix).  Otherwise, when ``R`` and
``F = A - B C / R`` are well conditioned, eliminating ``u`` leaves the
standard 2n x 2n symplectic eigenproblem of ``N_r^{-1} L_r`` with
``L_r = [[F, -G], [0, I]]``, ``N_r = [[I, 0], [-Q, F^T]]``,
``G = B B^T / R``, ``Q = C^T C / R``.  A dip of S below the level on a grid
already decides a test (or starts the minimum) without any eigenproblem;
only proving positivity, or that no lower point exists, needs one.  A
p x p summand has the same pencil and reduction (``R`` a matrix); the
Chebyshev shortcut is for p = 1.

Enforcement (:func:`enforce_positive_real`) is least squares subject to
``S_hat >= floor`` on a set of angles, exchanged until the exact test
passes.  For p x p samples the constraint is ``v^H Phi_hat(theta) v >=
v^H F(theta) v`` for a floor matrix F, one cut per angle along the direction
where ``Phi_hat`` falls furthest below F (Kelley's cutting planes for the
semi-infinite matrix inequality); p = 1 is the scalar constraint.
"""

import hashlib
import threading
from collections import OrderedDict

import numpy as np
import scipy.linalg as sla
import control as ct

from .coefficients import (MatrixLstsq, lstsq_coefficients, regressor,
                           spectrum_from_coefficients, _triangular_lstsq,
                           _ldp, _lsi_distance)
from ..exceptions import NotPositiveRealError
from .summand import spectral_summand
from .response import evaluator, _check_system

__all__ = ["SpectrumMinimum", "level_crossings", "spectrum_minimum",
           "is_positive_real", "lift_summand", "PositiveRealFit",
           "enforce_positive_real"]

# |z| within this of 1 counts as on the circle (a tangency splits a double
# eigenvalue by about sqrt(eps)); extra candidates are only evaluated.
_CIRCLE_TOL = 1e-6

# the 2n x 2n reduction is used only when F = A - B C / R is this well
# conditioned (reciprocal 1-norm condition number) and the reduced matrix is
# no larger than this factor times the pencil; otherwise the full pencil
_RCOND_MIN = 1e-6
_GROWTH_MAX = 1e6

#: Bound on the cutting planes of one p x p enforcement (then: lift).
_MAX_CUTS = 800

# level_crossings of recently seen (summand, level) pairs, behind a lock:
# fits may run in threads (fit_spectra with a thread pool)
_CACHE_SIZE = 32
_cache = OrderedDict()
_cache_lock = threading.Lock()


class SpectrumMinimum:
    """Minimum of a summand's spectrum on the unit circle.

    Attributes
    ----------
    value : float
        ``min_theta S(theta)``.
    theta : float
        Where it is attained, in [0, pi].
    crossings : ndarray
        Angles in [0, pi] where S crosses zero (empty if S > 0); computed
        on first use when `summand` is given instead.

    The object unpacks as ``value, theta = spectrum_minimum(H)``.

    Examples
    --------
    >>> m = gfs.algorithm.spectrum_minimum(gfs.algorithm.spectral_summand(gfs.fir(1), [1.0, 0.75]))
    >>> round(m.value, 12), round(m.theta, 8), m.crossings.size
    (-0.5, 3.14159265, 1)
    """

    def __init__(self, value, theta, crossings=None, *, summand=None):
        if crossings is None and summand is None:
            raise ValueError(
                "SpectrumMinimum needs crossings or the summand to compute "
                f"them from, got {crossings=} and {summand=}")
        self.value, self.theta = value, theta
        self._crossings, self._summand = crossings, summand

    @property
    def crossings(self):
        """Angles in [0, pi] where S crosses zero (empty if S > 0).

        Examples
        --------
        >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), [0.0, 0.5])   # S = cos(theta)
        >>> gfs.algorithm.spectrum_minimum(H).crossings
        array([1.5707963...])
        """
        if self._crossings is None:
            self._crossings = (level_crossings(self._summand, 0.0)
                               if self.value <= 0 else np.zeros(0))
        return self._crossings

    def __iter__(self):
        return iter((self.value, self.theta))

    def __repr__(self):
        return (f"SpectrumMinimum(value={self.value:.6g}, "
                f"theta={self.theta:.6g}, crossings={len(self.crossings)})")


def _summand(H):
    """`H` checked: a discrete-time StateSpace, SISO or square."""
    H = _check_system(H, "H", time="discrete", siso=False)
    if H.ninputs != H.noutputs:
        raise ValueError(
            f"H must be a square summand, got {H.noutputs} outputs and "
            f"{H.ninputs} inputs")
    return H


def _abcd(H):
    H = _summand(H)
    return tuple(np.atleast_2d(np.asarray(m, dtype=float))
                 for m in (H.A, H.B, H.C, H.D))


def _fir_cosines(A, B, C, D):
    """Cosine coefficients ``a`` of ``S(theta) = sum_k a_k cos(k theta)``
    when `A` is strictly triangular (all poles at 0: ``A^n = 0`` exactly),
    else None.

    ``H(z) = D + sum_k h_k z^-k`` with the Markov parameters
    ``h_k = C A^{k-1} B``, so ``a_0 = 2 D`` and ``a_k = 2 h_k``.
    """
    n = A.shape[0]
    if D.shape != (1, 1) or not (np.all(np.triu(A) == 0)
                                 or np.all(np.tril(A) == 0)):
        return None
    a = np.empty(n + 1)
    a[0] = 2.0 * D[0, 0]
    v = B[:, 0].copy()
    for k in range(1, n + 1):
        a[k] = 2.0 * (C[0] @ v)
        v = A @ v
    return a


def _lowest(Phi):
    """The smallest eigenvalue of each Hermitian matrix of `Phi`, (N,)."""
    return np.linalg.eigvalsh(Phi)[:, 0]


def _spectrum_function(H, expansion=None):
    """``theta -> S(theta)`` for arrays of angles: a Chebyshev sum (Clenshaw)
    for an FIR summand, the Schur-form evaluator otherwise, or through the
    ``expansion=(basis, coefficients)`` H was built from
    (:func:`spectrum_from_coefficients`); for a p x p summand the smallest
    eigenvalue of ``Phi(theta)``."""
    if expansion is not None:
        basis, c = expansion
        if np.ndim(c) == 3:
            return lambda t: _lowest(spectrum_from_coefficients(basis, c, t))
        return lambda t: spectrum_from_coefficients(basis, c, t)
    A, B, C, D = _abcd(H)
    a = _fir_cosines(A, B, C, D) if A.shape[0] else None
    if a is not None:
        return lambda t: np.polynomial.chebyshev.chebval(
            np.cos(np.atleast_1d(np.asarray(t, dtype=float))), a)
    ev = evaluator(H)
    if D.shape[0] > 1:
        def smallest(t):
            F = ev(np.exp(1j * np.atleast_1d(np.asarray(t, dtype=float))))
            return _lowest(F + np.conj(np.swapaxes(F, 1, 2)))
        return smallest
    return lambda t: 2.0 * ev(
        np.exp(1j * np.atleast_1d(np.asarray(t, dtype=float)))).real


def _unit_circle_angles(ev):
    """Angles in [0, pi] of the eigenvalues on the unit circle (one of each
    conjugate pair)."""
    ev = ev[np.isfinite(ev)]
    on = ev[np.abs(np.abs(ev) - 1.0) < _CIRCLE_TOL]
    # each crossing at theta gives the conjugate pair e^{+-j theta}: keep one
    on = on[on.imag >= -_CIRCLE_TOL]
    return np.sort(np.abs(np.angle(on)))


def _chebyshev_crossings(a):
    """Angles in [0, pi] where ``sum_k a_k cos(k theta) = 0``: the roots
    ``x`` of the Chebyshev series, mapped to ``z = x + sqrt(x^2 - 1)`` (one
    of the pair ``z, 1/z`` of the symplectic pencil) and kept when ``|z|`` is
    within the circle tolerance of 1, as for the pencil."""
    a = np.asarray(a, dtype=float)
    # trailing coefficients that together change S by less than rounding
    # (their sum bounds the change on the whole circle) only add roots far
    # from [-1, 1] and ill-condition the colleague matrix
    tail = np.cumsum(np.abs(a[::-1]))[::-1]
    keep = tail > 4.0 * np.finfo(float).eps * tail[0]
    if not np.any(keep[1:]):
        return np.zeros(0)
    a = a[:int(np.flatnonzero(keep)[-1]) + 1]
    x = np.polynomial.chebyshev.chebroots(a).astype(complex)
    x = x[np.isfinite(x)]
    s = np.sqrt(x * x - 1.0)
    # of z = x +- s (product 1) the larger, free of cancellation
    z = np.where(np.abs(x + s) >= np.abs(x - s), x + s, x - s)
    on = np.abs(z) - 1.0 < _CIRCLE_TOL
    return np.sort(np.abs(np.angle(z[on])))


def _lu(M):
    """LU factors ``(lu, piv)`` of `M` for ``lu_solve``, or None if it is
    exactly singular (LAPACK's getrf, which warns of nothing)."""
    lu, piv, info = sla.lapack.dgetrf(M)
    return None if info != 0 else (lu, piv)


def _symplectic(A, B, C, R):
    """The standard 2n x 2n eigenproblem of the pencil of
    :func:`level_crossings` with ``u`` eliminated (``R`` invertible), or
    None when ``R``, ``F = A - B R^-1 C`` or the result is too ill
    conditioned for it.

    ``u = -R^-1 (C x + B^T w)`` leaves ``L_r v = z N_r v`` with
    ``L_r = [[F, -G], [0, I]]``, ``N_r = [[I, 0], [-Q, F^T]]``,
    ``G = B R^-1 B^T``, ``Q = C^T R^-1 C`` (``R`` is symmetric); the matrix
    is ``N_r^{-1} L_r = [[F, -G], [F^-T Q F, F^-T (I - Q G)]]``.
    """
    n, p = A.shape[0], R.shape[0]
    scale = max(np.abs(A).sum(0).max(), np.abs(B).sum(), np.abs(C).sum(),
                np.abs(R).sum(0).max())
    if p == 1:
        r = float(R[0, 0])
        if not abs(r) > _RCOND_MIN * scale:
            return None
        F = A - (B @ C) / r
        G = (B @ B.T) / r
        Q = (C.T @ C) / r
    else:
        norm = np.abs(R).sum(0).max()
        if not norm > _RCOND_MIN * scale:
            return None
        lu_r = _lu(R)
        if lu_r is None:
            return None
        rcond, info = sla.lapack.dgecon(lu_r[0], norm, norm="1")
        if info != 0 or not rcond > _RCOND_MIN:
            return None
        RiC = sla.lu_solve(lu_r, C, check_finite=False)
        F = A - B @ RiC
        G = B @ sla.lu_solve(lu_r, B.T, check_finite=False)
        Q = C.T @ RiC
    if not np.all(np.isfinite(F)):
        return None
    lu_f = _lu(F)
    if lu_f is None:
        return None
    lu, piv = lu_f
    rcond, info = sla.lapack.dgecon(lu, np.abs(F).sum(0).max(), norm="1")
    if info != 0 or not rcond > _RCOND_MIN:
        return None
    rhs = np.hstack([Q @ F, np.eye(n) - Q @ G])
    low = sla.lu_solve((lu, piv), rhs, trans=1, check_finite=False)
    M = np.block([[F, -G], [low]])
    if not np.abs(M).sum(0).max() <= _GROWTH_MAX * scale:
        return None
    return M


def _key(A, B, C, D, level):
    h = hashlib.blake2b(digest_size=16)
    for m in (A, B, C, D):
        h.update(np.ascontiguousarray(m).tobytes())
        h.update(repr(m.shape).encode())
    return h.hexdigest(), float(level)


def level_crossings(H, level=0.0):
    """Angles in [0, pi] where ``2 Re H(e^{j theta}) = level``, exactly.

    The unit-circle eigenvalues of the pencil in the module docstring, from
    the smallest problem with the same eigenvalues: the roots of a Chebyshev
    series of degree n for an FIR summand (``A`` strictly triangular), else
    the standard 2n x 2n symplectic eigenproblem when ``R = D + D^T -
    level I`` (``2 D - level`` for p = 1) and ``A - B R^-1 C`` are well
    conditioned, else the (2n+p)-square pencil itself.  For a p x p summand,
    the angles where an eigenvalue of ``Phi(theta)`` equals `level`.
    Results for the last few summands and levels are reused.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time summand, SISO or square.
    level : float

    Returns
    -------
    theta : ndarray
        Sorted angles, one per crossing (a tangency may appear twice).

    Examples
    --------
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), [0.0, 0.5])   # S = cos(theta)
    >>> gfs.algorithm.level_crossings(H, 0.0)
    array([1.5707963...])

    Eigenvalues ``1 + cos(theta)/2 +- 1/2`` of a 2 x 2 summand; the smaller
    one is 0.6 where ``cos(theta) = 0.2``:

    >>> C = np.array([np.eye(2), [[0.25, 0.5], [0.0, 0.25]]])
    >>> gfs.algorithm.level_crossings(gfs.algorithm.spectral_summand(gfs.fir(1), C), 0.6)
    array([1.3694...])
    """
    A, B, C, D = _abcd(H)
    n = A.shape[0]
    if n == 0:
        return np.zeros(0)
    key = _key(A, B, C, D, level)
    with _cache_lock:
        if key in _cache:
            _cache.move_to_end(key)
            return _cache[key].copy()
    a = _fir_cosines(A, B, C, D)
    if a is not None:
        a[0] -= level
        theta = _chebyshev_crossings(a)
    else:
        theta = _pencil_crossings(A, B, C, D, level)
    with _cache_lock:
        _cache[key] = theta
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
    return theta.copy()


def _pencil_crossings(A, B, C, D, level, *, reduce=True):
    """:func:`level_crossings` from the 2n x 2n reduction (`reduce` and
    well conditioned) or the full (2n+p)-square pencil."""
    n, p = A.shape[0], D.shape[0]
    R = D + D.T - level * np.eye(p)
    M = _symplectic(A, B, C, R) if reduce else None
    if M is not None:
        return _unit_circle_angles(sla.eigvals(M, check_finite=False))
    Z, I = np.zeros((n, n)), np.eye(n)
    zc, z1 = np.zeros((n, p)), np.zeros((p, n))
    Mm = np.block([[A, Z, B], [Z, I, zc], [C, B.T, R]])
    Nm = np.block([[I, Z, zc], [Z, A.T, C.T], [z1, z1, np.zeros((p, p))]])
    return _unit_circle_angles(sla.eigvals(Mm, Nm, check_finite=False))


def spectrum_minimum(H, *, rtol=1e-10, maxiter=60):
    """Global minimum of ``S(theta) = 2 Re H(e^{j theta})`` on the circle
    (of the smallest eigenvalue of ``Phi(theta)`` for a p x p summand).

    Exact up to rounding (level-set iteration on the crossings of
    :func:`level_crossings`, with a local polish), not a sampled estimate.
    The best point of a grid, polished, is the first level; each exact
    level set then either brackets a lower point (polished, the next level)
    or proves there is none, so a minimum that the grid finds costs one
    eigenproblem.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time summand, SISO or square.
    rtol : float
        Stop when an iteration lowers the minimum by less than
        ``rtol * max|S|``.
    maxiter : int
        Bound on level-set iterations.

    Returns
    -------
    SpectrumMinimum
        Its `crossings` are computed on first use.

    Examples
    --------
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), [1.0, 0.25])  # S = 1 + cos(theta)/2
    >>> value, theta = gfs.algorithm.spectrum_minimum(H)
    >>> round(value, 12), round(theta, 8)
    (0.5, 3.14159265)
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])  # eig 1 +- 0.5
    >>> m = gfs.algorithm.spectrum_minimum(gfs.algorithm.spectral_summand(gfs.fir(1), C))
    >>> round(m.value, 10)
    0.5
    """
    H = _summand(H)
    A = np.atleast_2d(np.asarray(H.A, dtype=float))
    n = A.shape[0]
    spec = _spectrum_function(H)
    grid = _grid(A)
    vals = spec(grid)
    k = int(np.argmin(vals))
    best, where = float(vals[k]), float(grid[k])
    scale = max(np.max(np.abs(vals)), np.finfo(float).tiny)
    noise = 64.0 * np.finfo(float).eps * scale
    h = np.pi / (16 * (n + 1))

    def polish(best, where):
        # a grid of 33 points zoomed 16 times a round, to 1e-12 rad, around
        # the best point; a point replaces it only if lower by more than
        # rounding, so that a flat minimum at an end stays at 0 or pi
        lo, hi = max(0.0, where - h), min(np.pi, where + h)
        while hi - lo > 1e-12:
            t = np.linspace(lo, hi, 33)
            v = spec(t)
            j = int(np.argmin(v))
            if v[j] < best - noise:
                best, where = float(v[j]), float(t[j])
            step = (hi - lo) / 32.0
            lo, hi = max(lo, t[j] - step), min(hi, t[j] + step)
        return best, where

    best, where = polish(best, where)
    for _ in range(maxiter if n else 0):
        cross = level_crossings(H, best)
        pts = np.unique(np.r_[0.0, cross, np.pi])
        mids = (pts[:-1] + pts[1:]) / 2.0
        if mids.size == 0:
            break
        mv = spec(mids)
        j = int(np.argmin(mv))
        if mv[j] < best - rtol * scale:
            best, where = polish(float(mv[j]), float(mids[j]))
        else:
            break
    ends = spec(np.array([0.0, np.pi]))
    for t, v in zip((0.0, np.pi), ends):
        if v < best:
            best, where = float(v), t
    return SpectrumMinimum(best, where, summand=H)


def _grid(A, poles=None):
    """Angles where a test samples S first: a uniform grid with 16 points
    per state and the angles of the poles (none but 0 for an FIR
    summand; `poles` if known)."""
    n = A.shape[0]
    grid = np.linspace(0.0, np.pi, 16 * (n + 1) + 1)
    if poles is not None:
        grid = np.union1d(grid, np.abs(np.angle(poles)))
    elif n and not (np.all(np.triu(A) == 0) or np.all(np.tril(A) == 0)):
        grid = np.union1d(grid, np.abs(np.angle(np.linalg.eigvals(A))))
    return grid


def _sampled_minimum(H, expansion=None):
    """The smallest value of the spectrum on the grid :func:`spectrum_minimum`
    starts from (:func:`_grid`), with no eigenproblem: for the message of a
    failure whose caller has tested positivity already (on the same grid,
    through the same `expansion` as :func:`is_positive_real`)."""
    H = _summand(H)
    grid = _grid(np.atleast_2d(np.asarray(H.A, dtype=float)),
                 None if expansion is None else expansion[0].poles)
    vals = _spectrum_function(H, expansion)(grid)
    k = int(np.argmin(vals))
    return SpectrumMinimum(float(vals[k]), float(grid[k]), np.zeros(0))


def is_positive_real(H, *, floor=0.0, expansion=None):
    """True if ``2 Re H(e^{j theta}) > floor`` for every theta (exact test);
    for a p x p summand, if ``Phi(theta) > floor I``.

    One eigenproblem (:func:`level_crossings` at the level `floor`): no
    crossing on the circle and one value above `floor` prove it by
    continuity.  A sample at or below `floor` on the grid of 16 points per
    state and at the angles of the poles disproves it without one.
    ``expansion=(basis, coefficients)``, the expansion H was built from
    (:func:`spectral_summand`), samples the spectrum through it
    (:func:`spectrum_from_coefficients`) and takes the poles' angles from
    the basis: the same values, for a p x p summand in about half the time
    of its state space.

    Examples
    --------
    >>> gfs.algorithm.is_positive_real(gfs.algorithm.spectral_summand(gfs.fir(1), [1.0, 0.25]))
    True
    >>> gfs.algorithm.is_positive_real(gfs.algorithm.spectral_summand(gfs.fir(1), [1.0, 0.75]))
    False
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])  # eig 1 +- 0.5
    >>> H2 = gfs.algorithm.spectral_summand(gfs.fir(1), C)
    >>> gfs.algorithm.is_positive_real(H2), gfs.algorithm.is_positive_real(H2, floor=0.6)
    (True, False)
    """
    H = _summand(H)
    A = np.atleast_2d(np.asarray(H.A, dtype=float))
    # the eigenproblem proves it; values at the ends, at the angles of the
    # poles and on a grid can only disprove it, and catch a pencil whose
    # eigenvalues are too ill-conditioned to land on the circle
    grid = _grid(A, None if expansion is None else expansion[0].poles)
    if np.any(_spectrum_function(H, expansion)(grid) <= floor):
        return False
    return bool(level_crossings(H, floor).size == 0)


def lift_summand(H, min_value):
    """Raise the constant term of a summand so its spectrum's minimum is `min_value`.

    The baseline positivity fix: ``c_0`` grows by ``min_value - min S``, so
    ``S`` shifts up by the same amount everywhere (``C_0`` by that times
    ``I`` for a p x p summand).  Cheap and always works,
    but it swamps a spectrum's small values (a road spectrum's high-frequency
    end).

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time summand.
    min_value : float
        Wanted minimum of ``2 Re H``, > 0.

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), [1.0, 0.75])   # min S = -0.5
    >>> round(gfs.algorithm.spectrum_minimum(gfs.algorithm.lift_summand(H, 0.1)).value, 12)
    0.1
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])  # eig 1 +- 0.5
    >>> H2 = gfs.algorithm.lift_summand(gfs.algorithm.spectral_summand(gfs.fir(1), C), 0.1)
    >>> round(gfs.algorithm.spectrum_minimum(H2).value, 10)
    0.1
    """
    H = _summand(H)
    m = spectrum_minimum(H)
    shift = float(min_value) - m.value
    D = np.asarray(H.D, dtype=float)
    if D.size > 1:
        D = D + (shift / 2.0) * np.eye(D.shape[0])
    else:
        D = D + shift / 2.0
    return ct.ss(H.A, H.B, H.C, D, dt=H.dt)


class PositiveRealFit:
    """Result of :func:`enforce_positive_real`.

    Attributes
    ----------
    coefficients : ndarray, shape (M + 1,) or (M + 1, p, p)
        Coefficients of a strictly positive-real summand.
    H : control.StateSpace
        That summand.
    minimum : SpectrumMinimum
        Exact minimum of its spectrum (> 0).
    rounds : int
        Constraint-exchange rounds used (0 if the input was already PR).
    scheme : str
        ``'none'``, ``'constrained'`` or ``'lift'``.
    lift : float
        How much ``'lift'`` raised ``c_0`` (``C_0 += lift I``); else 0.

    Examples
    --------
    >>> th = np.linspace(0.01, 3.1, 60)
    >>> res = gfs.algorithm.enforce_positive_real(gfs.fir(8), th, np.exp(-3 * th),
    ...                                 lambda t: 0.5 * np.exp(-3 * t))
    >>> isinstance(res, gfs.algorithm.PositiveRealFit), res.rounds >= 1
    (True, True)
    """

    def __init__(self, coefficients, H, minimum, rounds, scheme, lift=0.0):
        self.coefficients, self.H, self._minimum = coefficients, H, minimum
        self.rounds, self.scheme, self.lift = rounds, scheme, lift

    @property
    def minimum(self):
        """Exact minimum of the summand's spectrum (computed on first use).

        Examples
        --------
        >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), [1.0, 0.25])
        >>> round(gfs.algorithm.PositiveRealFit(None, H, None, 0, "none").minimum.value, 12)
        0.5
        """
        if self._minimum is None:
            self._minimum = spectrum_minimum(self.H)
        return self._minimum

    def __repr__(self):
        return (f"PositiveRealFit(scheme={self.scheme!r}, rounds={self.rounds}, "
                f"min={self.minimum.value:.4g})")


def enforce_positive_real(basis, theta, S, floor, *, weights=None,
                          scheme="constrained", coefficients=None,
                          theta_c=None, margin=0.0, max_rounds=12,
                          problem=None):
    """Coefficients of a strictly positive-real summand close to the data.

    Parameters
    ----------
    basis : OrthonormalBasis
    theta, S, weights
        The least-squares problem (26), as in :func:`lstsq_coefficients`;
        `S` of shape (N, p, p) for a p x p spectrum.
    floor : callable
        ``floor(theta) > 0``: the lowest admissible estimated spectrum;
        for p x p samples, positive semidefinite matrices (L, p, p).
    scheme : {'constrained', 'lift'}
        ``'constrained'``: least squares subject to ``S_hat >= floor`` on a
        set of angles, enlarged by the points where the exact test of
        :func:`level_crossings` still finds ``S_hat`` crossing `margin` (the
        crossings and the middle of each interval between them) until it
        finds none (an exchange method).  ``'lift'``: raise ``c_0`` until
        ``min S_hat = min floor`` (:func:`lift_summand`).
    coefficients : array_like, optional
        Unconstrained solution, if already computed; returned unchanged when
        it is strictly positive real.
    theta_c : array_like, optional
        Initial constraint angles; default a uniform grid on [0, pi] plus
        the sample angles.
    margin : float
        The summand counts as positive real when its spectrum exceeds
        `margin` (>= 0) everywhere, so that Riccati (30) is well
        conditioned.
    max_rounds : int
        Bound on exchange rounds.
    problem : MatrixLstsq, optional
        The factored p x p problem, if already built from `theta`, `S` and
        `weights`.

    Returns
    -------
    PositiveRealFit

    Raises
    ------
    NotPositiveRealError
        If no strictly positive-real summand is found within `max_rounds`.
        A p x p enforcement falls back to the lift instead: along a
        direction a cut can be refused where the scalar one cannot.

    Examples
    --------
    >>> th = np.linspace(0.01, 3.1, 60)
    >>> S = np.exp(-3 * th)                   # falls to 1e-4 at theta = pi
    >>> res = gfs.algorithm.enforce_positive_real(gfs.fir(8), th, S,
    ...                                 lambda t: 0.5 * np.exp(-3 * t))
    >>> res.minimum.value > 0, res.scheme
    (True, 'constrained')

    A 2 x 2 spectrum, one entry falling to 1e-4:

    >>> Phi = np.zeros((60, 2, 2))
    >>> Phi[:, 0, 0], Phi[:, 1, 1] = S, 1.0
    >>> floor2 = lambda t: 0.1 * np.stack([np.diag([np.exp(-3 * x), 1.0])
    ...                                    for x in np.atleast_1d(t)])
    >>> res = gfs.algorithm.enforce_positive_real(gfs.fir(6), th, Phi, floor2)
    >>> res.minimum.value > 0, res.scheme
    (True, 'constrained')
    """
    if problem is not None or np.ndim(S) == 3:
        if problem is None:
            problem = MatrixLstsq(basis, theta, S, weights)
        return _enforce_matrix(problem, floor, scheme=scheme,
                               coefficients=coefficients, margin=margin,
                               theta_c=theta_c, max_rounds=max_rounds)
    if coefficients is None:
        coefficients = lstsq_coefficients(basis, theta, S, weights)
    c = np.asarray(coefficients, dtype=float)
    H = spectral_summand(basis, c)
    if is_positive_real(H, floor=margin):
        return PositiveRealFit(c, H, None, 0, "none")
    if scheme == "lift":
        grid = np.linspace(0.0, np.pi, 1025)
        H = lift_summand(H, max(float(np.min(floor(grid))), 2 * margin))
        c0 = c[0]
        c = c.copy()
        c[0] = 2.0 * float(np.asarray(H.D).item())
        return PositiveRealFit(c, H, None, 1, "lift", lift=float(c[0] - c0))
    if scheme != "constrained":
        raise ValueError(
            f"scheme must be 'constrained' or 'lift', got {scheme=!r}")
    R, qb = _triangular_lstsq(basis, theta, S, weights)
    if theta_c is None:
        theta_c = np.union1d(np.linspace(0.0, np.pi, 16 * len(basis) + 65),
                             np.asarray(theta, dtype=float))
    tc = np.asarray(theta_c, dtype=float)
    distance = _lsi_distance(R, qb)     # the same problem every round
    for rounds in range(1, max_rounds + 1):
        c = _ldp(*distance, regressor(basis, tc), floor(tc))
        if c is None:
            break
        H = spectral_summand(basis, c)
        cross = level_crossings(H, margin)
        if cross.size == 0 and _spectrum_function(H)(0.0)[0] > margin:
            return PositiveRealFit(c, H, None, rounds, "constrained")
        # constrain the crossings and the middle of every interval between
        pts = np.unique(np.r_[0.0, cross, np.pi])
        mids = (pts[:-1] + pts[1:]) / 2.0
        tc = np.union1d(tc, np.r_[cross, mids])
    raise NotPositiveRealError.at_minimum(
        spectrum_minimum(H),
        f"no strictly positive-real summand found by {scheme=!r} in "
        f"{max_rounds} rounds (spectrum minimum {{value:.4g}} at "
        "theta={theta:.6g}); try positivity='lift' or a different basis")


def _worst_directions(Phi_hat, F):
    """Smallest generalized eigenvalue of ``(Phi_hat, F)`` and its vector."""
    P = (Phi_hat + np.conj(np.swapaxes(Phi_hat, 1, 2))) / 2
    Fh = (F + np.conj(np.swapaxes(F, 1, 2))) / 2
    try:
        # all angles at once: F = L L^H, eig of L^-1 P L^-H, v = L^-H u
        L = np.linalg.cholesky(Fh)
        Li = np.linalg.inv(L)
        LiH = np.conj(np.swapaxes(Li, 1, 2))
        w, U = np.linalg.eigh(Li @ P @ LiH)
        V = (LiH @ U[:, :, :1])[:, :, 0]
        return w[:, 0], V / np.linalg.norm(V, axis=1, keepdims=True)
    except np.linalg.LinAlgError:  # F singular somewhere: one at a time
        pass
    mus, vs = [], []
    for P, Fm in zip(Phi_hat, F):
        P = (P + P.conj().T) / 2
        Fm = (Fm + Fm.conj().T) / 2
        try:
            w, V = sla.eigh(P, Fm)
        except np.linalg.LinAlgError:  # F singular here: plain eigenvalues
            w, V = np.linalg.eigh(P)
        mus.append(w[0])
        vs.append(V[:, 0] / np.linalg.norm(V[:, 0]))
    return np.array(mus), np.array(vs)


def _enforce_matrix(problem, floor, *, scheme, coefficients, margin,
                    theta_c, max_rounds):
    """:func:`enforce_positive_real` for p x p samples (`problem` a
    :class:`MatrixLstsq`): cutting planes along the worst directions, then
    the lift of the unconstrained solution if they fail."""
    basis = problem.basis
    c = problem.solve() if coefficients is None else np.asarray(coefficients)
    c_ls = c
    H = spectral_summand(basis, c)
    if is_positive_real(H, floor=margin):
        return PositiveRealFit(c, H, None, 0, "none")
    if scheme not in ("constrained", "lift"):
        raise ValueError(
            f"scheme must be 'constrained' or 'lift', got {scheme=!r}")
    if scheme == "constrained":
        if theta_c is None:
            theta_c = np.union1d(np.linspace(0.0, np.pi, 4 * len(basis) + 65),
                                 problem.theta)
        grid = np.asarray(theta_c, dtype=float)
        Fg = floor(grid)
        mu, V = _worst_directions(
            spectrum_from_coefficients(basis, c, grid), Fg)
        bad = mu < 1.0
        tc, vc = grid[bad], V[bad]
        if tc.size == 0:
            # the grid misses the dip the exact test found: cut there
            t0 = np.array([spectrum_minimum(H).theta])
            mu0, v0 = _worst_directions(
                spectrum_from_coefficients(basis, c, t0), floor(t0))
            tc, vc = t0, v0
        for rounds in range(1, max_rounds + 1):
            G = problem.constraint_rows(tc, vc)
            h = np.einsum("li,lij,lj->l", np.conj(vc), floor(tc), vc).real
            c_new = problem.solve_constrained(G, h)
            if c_new is None:
                break
            c = c_new
            H = spectral_summand(basis, c)
            cross = level_crossings(H, margin)
            if cross.size == 0 and is_positive_real(H, floor=margin):
                return PositiveRealFit(c, H, None, rounds, "constrained")
            pts = np.unique(np.r_[0.0, cross, np.pi])
            new = np.union1d(grid, np.r_[cross, (pts[:-1] + pts[1:]) / 2])
            mu, V = _worst_directions(
                spectrum_from_coefficients(basis, c, new), floor(new))
            keep = []
            for i in np.flatnonzero(mu < 1.0 - 1e-6):
                # a cut already there along (nearly) this direction adds nothing
                same = np.flatnonzero(tc == new[i])
                if not np.any(np.abs(np.conj(vc[same]) @ V[i]) > 0.999):
                    keep.append(i)
            if not keep or tc.size + len(keep) > _MAX_CUTS:
                break
            tc, vc = np.r_[tc, new[keep]], np.vstack([vc, V[keep]])
    # lift of the unconstrained solution: always strictly positive real
    c = c_ls
    H = spectral_summand(basis, c)
    grid = np.linspace(0.0, np.pi, 1025)
    Fg = floor(grid)
    target = max(float(np.min(np.linalg.eigvalsh(
        (Fg + np.conj(np.swapaxes(Fg, 1, 2))) / 2)[:, 0])), 2.0 * margin)
    m = spectrum_minimum(H)
    delta = max(target - m.value, 0.0)
    c = np.array(c, dtype=float)
    c[0] = c[0] + delta * np.eye(c.shape[1])
    H = spectral_summand(basis, c)
    if not is_positive_real(H, floor=0.0):  # cannot happen: a check
        raise NotPositiveRealError.at_minimum(
            spectrum_minimum(H),
            "lift failed: minimum eigenvalue {value:.4g} at theta={theta:.6g}")
    return PositiveRealFit(c, H, None, 0, "lift", lift=delta)
