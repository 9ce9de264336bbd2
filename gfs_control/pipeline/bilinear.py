"""The bilinear map between continuous and discrete time, eq. (10) and (27).

``s = lam * (z - 1) / (z + 1)`` maps the unit circle onto the imaginary axis,
``z = exp(j*theta)`` onto ``s = j*omega`` with ``theta = 2*arctan(omega/lam)``.
It is Tustin's transformation with sampling time ``T = 2/lam``.  The state-space
forms below carry the balanced scaling ``sqrt(2*lam)`` on B and C, so that the
controllability and observability Gramians, hence the Hankel singular values,
are the same on both sides.
"""

import numpy as np
import control as ct

from .response import as_statespace

__all__ = [
    "omega_to_theta",
    "theta_to_omega",
    "c2d_bilinear",
    "d2c_bilinear",
    "poles_to_discrete",
    "poles_to_continuous",
]


def _check_lam(lam):
    """`lam` as a float, or a ValueError naming it: a positive real number."""
    if isinstance(lam, (bool, np.bool_, str, bytes)) or np.ndim(lam) != 0:
        raise ValueError(f"lam must be a positive real number, got {lam=!r}")
    try:
        if np.iscomplexobj(lam):
            raise TypeError
        value = float(lam)
    except (TypeError, ValueError):
        raise ValueError(
            f"lam must be a positive real number, got {lam=!r}") from None
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"lam must be a finite positive number, got {lam=!r}")
    return value


def omega_to_theta(omega, lam):
    """Angle on the unit circle for angular frequency `omega`, eq. (27).

    Parameters
    ----------
    omega : array_like
        Angular frequencies (rad per unit of the independent variable).
    lam : float
        Scaling of the bilinear map (10), ``lam > 0``.

    Returns
    -------
    theta : ndarray
        ``2 * arctan(omega / lam)``, in (-pi, pi).

    Examples
    --------
    >>> gfs.algorithm.omega_to_theta([0.0, 1.0], lam=1.0)
    array([0.        , 1.57079633])
    """
    lam = _check_lam(lam)
    return 2.0 * np.arctan(np.asarray(omega, dtype=float) / lam)


def theta_to_omega(theta, lam):
    """Angular frequency for angle `theta` on the unit circle, inverse of (27).

    Examples
    --------
    >>> round(float(gfs.algorithm.theta_to_omega(np.pi / 2, lam=0.2)), 12)
    0.2
    """
    lam = _check_lam(lam)
    return lam * np.tan(np.asarray(theta, dtype=float) / 2.0)


def _abcd(sys):
    return (np.atleast_2d(np.asarray(m, dtype=float))
            for m in (sys.A, sys.B, sys.C, sys.D))


def c2d_bilinear(sys, lam):
    """Map a continuous-time system to discrete time, ``s = lam (z-1)/(z+1)``.

    In closed form, with ``L = (lam I - A)^{-1}``::

        Ad = (lam I + A) L,   Bd = sqrt(2 lam) L B,
        Cd = sqrt(2 lam) C L, Dd = D + C L B.

    The result has the same transfer function values on the circle as `sys`
    has on the imaginary axis, ``Gd(exp(j theta)) = G(j lam tan(theta/2))``,
    and the same Gramians.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system (``dt = 0``).
    lam : float
        Scaling, ``lam > 0``; the sampling time of the equivalent Tustin map
        is ``2 / lam``.

    Returns
    -------
    sysd : control.StateSpace
        Discrete-time system with ``dt=True``.

    See Also
    --------
    d2c_bilinear, control.sample_system

    Examples
    --------
    >>> G = ct.tf([1], [1, 1])
    >>> Gd = gfs.algorithm.c2d_bilinear(G, lam=2.0)
    >>> Gd.dt, np.allclose(Gd.poles(), 1 / 3)
    (True, True)
    """
    lam = _check_lam(lam)
    sys = as_statespace(sys, "sys")
    if not ct.isctime(sys, strict=True):
        raise ValueError(f"sys must be a continuous-time system, got dt={sys.dt}")
    A, B, C, D = _abcd(sys)
    if A.shape[0] == 0:
        return ct.ss([], [], [], D, dt=True)
    return ct.ss(*_c2d(A, B, C, D, lam), dt=True)


def _c2d(A, B, C, D, lam):
    """Arrays of :func:`c2d_bilinear` (n >= 1)."""
    M = lam * np.eye(A.shape[0]) - A
    LB = np.linalg.solve(M, B)
    CL = np.linalg.solve(M.T, C.T).T
    Ad = np.linalg.solve(M.T, (2 * lam * np.eye(A.shape[0]) - M).T).T
    r = np.sqrt(2.0 * lam)
    return Ad, r * LB, r * CL, D + C @ LB


def _d2c(A, B, C, D, lam):
    """Arrays of :func:`d2c_bilinear` (n >= 1, no eigenvalue at -1)."""
    ApI = A + np.eye(A.shape[0])
    KB = np.linalg.solve(ApI, B)
    CK = np.linalg.solve(ApI.T, C.T).T
    Ac = lam * (np.eye(A.shape[0]) - 2 * np.linalg.solve(ApI.T, np.eye(
        A.shape[0])).T)  # lam (A - I)(A + I)^{-1} = lam (I - 2 (A+I)^{-1})
    r = np.sqrt(2.0 * lam)
    return Ac, r * KB, r * CK, D - C @ KB


def d2c_bilinear(sysd, lam):
    """Map a discrete-time system to continuous time, inverse of (10).

    With ``K = (Ad + I)^{-1}``::

        A = lam (Ad - I) K,   B = sqrt(2 lam) K Bd,
        C = sqrt(2 lam) Cd K, D = Dd - Cd K Bd.

    python-control has no discrete-to-continuous conversion; this is the exact
    inverse of :func:`c2d_bilinear`.

    Parameters
    ----------
    sysd : control.StateSpace or control.TransferFunction
        Discrete-time system with no pole at ``z = -1``.
    lam : float
        Scaling, ``lam > 0``.

    Returns
    -------
    sys : control.StateSpace
        Continuous-time system.

    Raises
    ------
    ValueError
        If `sysd` is not discrete time or has a pole at ``z = -1`` (which maps
        to ``s = infinity``).

    Examples
    --------
    >>> Gd = ct.ss(0.5, 1.0, 1.0, 0.0, dt=True)
    >>> G = gfs.algorithm.d2c_bilinear(Gd, lam=1.0)
    >>> G.dt, np.allclose(G.poles(), -1 / 3)
    (0, True)
    """
    lam = _check_lam(lam)
    sysd = as_statespace(sysd, "sysd")
    if not ct.isdtime(sysd, strict=True):
        raise ValueError(
            f"sysd must be a discrete-time system, got dt={sysd.dt}")
    A, B, C, D = _abcd(sysd)
    n = A.shape[0]
    if n == 0:
        return ct.ss([], [], [], D)
    if np.linalg.cond(A + np.eye(n)) > 1e14:
        raise ValueError(
            "sysd has a pole at z = -1 (s = infinity under the bilinear map); "
            "it has no continuous-time equivalent")
    return ct.ss(*_d2c(A, B, C, D, lam))


def poles_to_discrete(poles, lam):
    """Map continuous-time poles to the discrete domain, ``z = (lam+s)/(lam-s)``.

    Use it to place the poles of a basis (:func:`takenaka_malmquist`,
    :func:`laguerre`, :func:`kautz`) from prior knowledge of the continuous-time
    spectrum.  Stable poles (``Re s < 0``) map inside the unit disc.

    Examples
    --------
    >>> gfs.algorithm.poles_to_discrete([-1.0, -1 + 1j], lam=1.0)
    array([ 0. +0.j , -0.2+0.4j])
    """
    lam = _check_lam(lam)
    s = np.asarray(poles, dtype=complex)
    return (lam + s) / (lam - s)


def poles_to_continuous(poles, lam):
    """Map discrete-time poles to continuous time, ``s = lam (z-1)/(z+1)``.

    Examples
    --------
    >>> gfs.algorithm.poles_to_continuous([0.0], lam=2.0)
    array([-2.+0.j])
    """
    lam = _check_lam(lam)
    z = np.asarray(poles, dtype=complex)
    return lam * (z - 1) / (z + 1)
