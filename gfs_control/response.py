"""Frequency responses of SISO state-space models at many points.

One implementation, used everywhere a transfer function is evaluated: a
complex Schur form ``A = Z T Z^H`` once, then back substitution for all points
together, ``O(n^2 N)`` for N points.  The spectrum of a spectral summand,
``S(theta) = H(e^{j theta}) + H(e^{-j theta}) = 2 Re H(e^{j theta})`` (24),
and the spectrum of a continuous filter, ``|G(j omega)|^2`` (8), are built on it.
"""

import numpy as np
import scipy.linalg as sla
import control as ct

__all__ = ["ss_response", "evaluator", "as_statespace", "summand_spectrum",
           "filter_spectrum"]


def ss_response(sys, points):
    """Values of a SISO state-space system at complex points.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Single-input, single-output system.
    points : array_like of complex
        Values of s (continuous time) or z (discrete time).

    Returns
    -------
    values : ndarray of complex
        ``D + C (p I - A)^{-1} B`` at each point, same shape as `points`.

    Examples
    --------
    >>> G = ct.tf([1], [1, 1])
    >>> gfs.ss_response(G, [1j])
    array([0.5-0.5j])
    """
    pts = np.asarray(points, dtype=complex)
    return evaluator(sys)(pts.ravel()).reshape(pts.shape)


def as_statespace(sys):
    """`sys` as a ``control.StateSpace``, without a copy if it already is one.

    ``control.ss(sys)`` copies (and re-validates) a StateSpace; inside the
    pipeline, where systems are only read, that is wasted work.

    Examples
    --------
    >>> G = ct.ss(-1, 1, 1, 0)
    >>> gfs.as_statespace(G) is G, gfs.as_statespace(ct.tf([1], [1, 1])).nstates
    (True, 1)
    """
    return sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)


def _siso(sys, name, time=None):
    """`sys` as a SISO StateSpace, checked; `time` 'continuous' or 'discrete'.

    The messages name the argument: ``f"{name} must be SISO, ..."``.
    """
    sys = as_statespace(sys)
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError(
            f"{name} must be SISO, got {sys.ninputs} inputs and "
            f"{sys.noutputs} outputs")
    if time == "continuous" and not ct.isctime(sys, strict=True):
        raise ValueError(
            f"{name} must be a continuous-time system, got dt={sys.dt}")
    if time == "discrete" and not ct.isdtime(sys, strict=True):
        raise ValueError(
            f"{name} must be a discrete-time system, got dt={sys.dt}")
    return sys


def evaluator(sys):
    """A function ``p -> sys(p)`` for 1-D arrays of points, Schur form cached.

    Use it where one system is evaluated many times (minimization, level
    sets); :func:`ss_response` is ``evaluator(sys)(points)``.

    Examples
    --------
    >>> f = gfs.evaluator(ct.tf([1], [1, 1]))
    >>> f(np.array([0j, 1j]))
    array([1. +0.j , 0.5-0.5j])
    """
    sys = _siso(sys, "sys")
    D = complex(np.asarray(sys.D).item())
    n = sys.nstates
    if n == 0:
        return lambda p: np.full(np.shape(p), D)
    T, Z = sla.schur(np.asarray(sys.A, dtype=float), output="complex")
    b = Z.conj().T @ np.asarray(sys.B, dtype=float)[:, 0]
    c = np.asarray(sys.C, dtype=float)[0] @ Z
    diag = np.diag(T).copy()

    def f(p):
        p = np.asarray(p, dtype=complex)
        # back substitution of (p I - T) x = b for all points at once
        x = np.empty((n, p.size), dtype=complex)
        x[n - 1] = b[n - 1] / (p - diag[n - 1])
        for i in range(n - 2, -1, -1):
            x[i] = (b[i] + T[i, i + 1:] @ x[i + 1:]) / (p - diag[i])
        return D + c @ x

    return f


def summand_spectrum(H, theta):
    """Spectrum of a discrete spectral summand on the circle, eq. (24).

    ``S(theta) = H(e^{j theta}) + H(e^{-j theta}) = 2 Re H(e^{j theta})``.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time SISO spectral summand.
    theta : array_like
        Angles in rad.

    Returns
    -------
    ndarray of float

    Examples
    --------
    >>> H = ct.ss([], [], [], 0.5, dt=True)   # H = 1/2, S = 1
    >>> gfs.summand_spectrum(H, [0.0, 1.0])
    array([1., 1.])
    """
    z = np.exp(1j * np.asarray(theta, dtype=float))
    return 2.0 * ss_response(H, z).real


def filter_spectrum(G, omega):
    """Output spectrum ``|G(j omega)|^2`` of a shaping filter, eq. (8).

    For a discrete-time `G` the values ``|G(e^{j omega})|^2`` are returned
    (`omega` is then an angle).

    Examples
    --------
    >>> gfs.filter_spectrum(ct.tf([1], [1, 1]), [0.0, 1.0])
    array([1. , 0.5])
    """
    w = np.asarray(omega, dtype=float)
    pts = np.exp(1j * w) if ct.isdtime(G, strict=True) else 1j * w
    return np.abs(ss_response(G, pts)) ** 2
