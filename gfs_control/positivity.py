"""Strict positive realness of a discrete spectral summand on the whole circle.

A summand H is strictly positive real when ``S(theta) = 2 Re H(e^{j theta})``
is positive for every theta; only then does Riccati (30) have a stabilizing
solution.  Sampling cannot prove it.  Here the points where S equals a level
``g`` are computed exactly as the unit-circle eigenvalues of the pencil of
``Phi(z) = H(z) + H(1/z)^T - g`` (in variables ``x, w, u``)::

    [A 0 B ]       [I 0   0  ]
    [0 I 0 ]  - z  [0 A^T C^T]
    [C B^T R]      [0 0   0  ],   R = 2 D - g,

and the global minimum of S follows by the level-set iteration of Boyd,
Balakrishnan, Bruinsma and Steinbuch (as used for the H-infinity norm): take
the best value found as level, evaluate S at the midpoints of the intervals
where it lies below, repeat.
"""

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar
import control as ct

from .response import summand_spectrum

__all__ = ["SpectrumMinimum", "level_crossings", "spectrum_minimum",
           "is_positive_real"]

# |z| within this of 1 counts as on the circle (a tangency splits a double
# eigenvalue by about sqrt(eps)); extra candidates are only evaluated.
_CIRCLE_TOL = 1e-6


class SpectrumMinimum:
    """Minimum of a summand's spectrum on the unit circle.

    Attributes
    ----------
    value : float
        ``min_theta S(theta)``.
    theta : float
        Where it is attained, in [0, pi].
    crossings : ndarray
        Angles in [0, pi] where S crosses zero (empty if S > 0).

    The object unpacks as ``value, theta = spectrum_minimum(H)``.
    """

    def __init__(self, value, theta, crossings):
        self.value, self.theta, self.crossings = value, theta, crossings

    def __iter__(self):
        return iter((self.value, self.theta))

    def __repr__(self):
        return (f"SpectrumMinimum(value={self.value:.6g}, "
                f"theta={self.theta:.6g}, crossings={len(self.crossings)})")


def _abcd(H):
    H = ct.ss(H)
    if not ct.isdtime(H, strict=True):
        raise ValueError(f"H must be a discrete-time summand, got dt={H.dt}")
    if H.ninputs != 1 or H.noutputs != 1:
        raise ValueError("H must be SISO")
    return tuple(np.atleast_2d(np.asarray(m, dtype=float))
                 for m in (H.A, H.B, H.C, H.D))


def level_crossings(H, level=0.0):
    """Angles in [0, pi] where ``2 Re H(e^{j theta}) = level``, exactly.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time SISO summand.
    level : float

    Returns
    -------
    theta : ndarray
        Sorted angles (tangencies included, possibly repeated).

    Examples
    --------
    >>> H = gfs.spectral_summand(gfs.fir(1), [0.0, 0.5])   # S = cos(theta)
    >>> gfs.level_crossings(H, 0.0)
    array([1.5707963...])
    """
    A, B, C, D = _abcd(H)
    n = A.shape[0]
    if n == 0:
        return np.zeros(0)
    R = 2.0 * D - level
    Z, I = np.zeros((n, n)), np.eye(n)
    zc, z1 = np.zeros((n, 1)), np.zeros((1, n))
    Mm = np.block([[A, Z, B], [Z, I, zc], [C, B.T, R]])
    Nm = np.block([[I, Z, zc], [Z, A.T, C.T], [z1, z1, np.zeros((1, 1))]])
    ev = sla.eigvals(Mm, Nm, check_finite=False)
    ev = ev[np.isfinite(ev)]
    on = ev[np.abs(np.abs(ev) - 1.0) < _CIRCLE_TOL]
    return np.sort(np.abs(np.angle(on)))


def spectrum_minimum(H, *, rtol=1e-10, maxiter=60):
    """Global minimum of ``S(theta) = 2 Re H(e^{j theta})`` on the circle.

    Exact up to rounding (level-set iteration on the pencil of
    :func:`level_crossings`, then a local polish), not a sampled estimate.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time SISO summand.
    rtol : float
        Stop when an iteration lowers the minimum by less than
        ``rtol * max|S|``.
    maxiter : int
        Bound on level-set iterations.

    Returns
    -------
    SpectrumMinimum

    Examples
    --------
    >>> H = gfs.spectral_summand(gfs.fir(1), [1.0, 0.25])  # S = 1 + cos(theta)/2
    >>> value, theta = gfs.spectrum_minimum(H)
    >>> round(value, 12), round(theta, 8)
    (0.5, 3.14159265)
    """
    A, B, C, D = _abcd(H)
    n = A.shape[0]
    grid = np.linspace(0.0, np.pi, 32 * (n + 1) + 1)
    if n:
        ang = np.abs(np.angle(np.linalg.eigvals(A)))
        grid = np.union1d(grid, ang)
    vals = summand_spectrum(H, grid)
    k = int(np.argmin(vals))
    best, where = float(vals[k]), float(grid[k])
    scale = max(np.max(np.abs(vals)), np.finfo(float).tiny)
    for _ in range(maxiter if n else 0):
        cross = level_crossings(H, best)
        pts = np.unique(np.r_[0.0, cross, np.pi])
        mids = (pts[:-1] + pts[1:]) / 2.0
        if mids.size == 0:
            break
        mv = summand_spectrum(H, mids)
        j = int(np.argmin(mv))
        if mv[j] < best - rtol * scale:
            best, where = float(mv[j]), float(mids[j])
        else:
            break
    # Local polish around the best point (the level sets bracket it).
    h = np.pi / (32 * (n + 1))
    lo, hi = max(0.0, where - h), min(np.pi, where + h)
    if hi > lo:
        res = minimize_scalar(lambda t: summand_spectrum(H, [t])[0],
                              bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-12})
        if res.fun < best:
            best, where = float(res.fun), float(res.x)
    for t in (0.0, np.pi):
        v = float(summand_spectrum(H, [t])[0])
        if v < best:
            best, where = v, t
    return SpectrumMinimum(best, where, level_crossings(H, 0.0))


def is_positive_real(H, *, floor=0.0):
    """True if ``2 Re H(e^{j theta}) > floor`` for every theta (exact test).

    Combines the global minimum of :func:`spectrum_minimum` with the absence
    of unit-circle crossings of the level `floor`.

    Examples
    --------
    >>> gfs.is_positive_real(gfs.spectral_summand(gfs.fir(1), [1.0, 0.25]))
    True
    >>> gfs.is_positive_real(gfs.spectral_summand(gfs.fir(1), [1.0, 0.75]))
    False
    """
    m = spectrum_minimum(H)
    return bool(m.value > floor and level_crossings(H, floor).size == 0)
