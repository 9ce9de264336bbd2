"""Exact sampled models of white-noise-driven filters.

A continuous system ``dx = A x dt + B dW`` with white noise of intensity q
sampled every h is, exactly, ``x[k+1] = Ad x[k] + v[k]`` with
``v[k] ~ N(0, Qd)`` (Van Loan's matrix exponential), and its stationary
state covariance solves ``A P + P A^T + q B B^T = 0``.  These are the
numerics that :mod:`gfs_control.simulate`, the result's
:meth:`SpectrumFit.sample` and the p x p fit share; the module
stands below all of them.
"""


import numpy as np
import scipy.linalg as sla
import control as ct

from .pipeline.response import _check_system
from .families.road import _positive

__all__ = ["discretize_noise", "stationary_covariance"]

# Slowest decay rate / fastest pole below which the stationary covariance
# (~ 1/decay rate) loses more than about 1e-5 of its digits (measured on a
# quarter car at low speed; near 1e-16 LAPACK's Sylvester solver perturbs
# the problem).
_STIFFNESS = 1e-10


def _stable_ss(sys, name="sys", siso=False):
    sys = _check_system(sys, name, time="continuous", siso=siso)
    if sys.nstates:
        _check_stationary(np.linalg.eigvals(np.asarray(sys.A, dtype=float)),
                          name)
    return sys


def _check_stationary(p, name, hint=""):
    """Poles `p` of a stationary process: Re < 0 by a margin double sees."""
    if np.max(p.real) >= 0:
        raise ValueError(
            f"{name} must be stable (all poles with Re < 0) for a stationary "
            f"process, found a pole at {p[np.argmax(p.real)] + 0.0:.6g}")
    slow, fast = np.min(-p.real), np.max(np.abs(p))
    if slow < _STIFFNESS * fast:
        raise ValueError(
            f"{name} has poles too close to the imaginary axis for a "
            f"stationary covariance in double precision: decay rate "
            f"{slow:.3g} against a fastest pole of magnitude {fast:.3g} "
            f"(ratio {slow / fast:.3g} < {_STIFFNESS:g}){hint}")


def _check_strictly_proper(sys, name):
    D = np.atleast_2d(np.asarray(sys.D, dtype=float))
    rows = np.flatnonzero(np.any(D != 0, axis=1))
    if rows.size:
        label = sys.output_labels[rows[0]]
        raise ValueError(
            f"{name} must be strictly proper (D = 0): output {label!r} has a "
            f"direct feedthrough D={D[rows[0]].tolist()} of the white noise, "
            "whose point samples have infinite variance; multiply the filter "
            "by gfs.road.convergence_factor() or another roll-off first")


def stationary_covariance(sys, intensity=1.0):
    """Stationary state covariance P of a system driven by white noise.

    Solves ``A P + P A^T + q B B^T = 0``.  The output covariance of a strictly
    proper system is ``C P C^T``; for ``|G(j 2 pi n)|^2 = S(n)`` and
    ``q = 1/2`` its output variance is ``int_0^inf S(n) dn``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable, continuous time.
    intensity : float or array_like
        Noise intensity q: a scalar, or a (ninputs, ninputs) matrix.

    Returns
    -------
    P : ndarray, shape (nstates, nstates)

    Raises
    ------
    ValueError
        If `sys` is not a continuous-time system with finite coefficients,
        is unstable, or its slowest decay rate is below 1e-10 times its
        fastest pole (the covariance would be lost in rounding).

    Examples
    --------
    ``G = b/(s + a)``: ``P = q b^2 / (2 a)``.

    >>> P = gfs.vehicles.stationary_covariance(ct.ss(-0.3, 1.0, 0.01, 0.0), 0.5)
    >>> round(float(P[0, 0]), 6)
    0.833333
    """
    sys = _stable_ss(sys)
    A = np.atleast_2d(np.asarray(sys.A, dtype=float))
    B = np.atleast_2d(np.asarray(sys.B, dtype=float))
    Q = B @ _intensity_matrix(intensity, sys.ninputs) @ B.T
    P = sla.solve_continuous_lyapunov(A, -Q)
    return (P + P.T) / 2.0


def _output_covariance(sys, intensity=1.0):
    """Output covariance ``C P C^T`` of `sys` driven by white noise of
    `intensity`, infinite in the rows and columns of outputs with a direct
    feedthrough of the noise: ``(cov, P, feed)``, `P` from
    :func:`stationary_covariance` (which checks stability) and `feed` the
    outputs with a feedthrough."""
    C = np.atleast_2d(np.asarray(sys.C, dtype=float))
    D = np.atleast_2d(np.asarray(sys.D, dtype=float))
    if sys.nstates == 0:
        P, cov = np.zeros((0, 0)), np.zeros((D.shape[0], D.shape[0]))
    else:
        P = stationary_covariance(sys, intensity)
        cov = C @ P @ C.T
    feed = np.any(D != 0, axis=1)
    cov[feed, :] = np.inf
    cov[:, feed] = np.inf
    return cov, P, feed


def _intensity_matrix(intensity, m):
    try:
        q = np.asarray(intensity, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"intensity must be a number or a matrix of numbers, "
                         f"got {intensity=!r}") from None
    if q.ndim == 0:
        if not np.isfinite(q) or q < 0:
            raise ValueError(
                f"intensity must be finite and non-negative, got {intensity=}")
        return float(q) * np.eye(m)
    if q.shape != (m, m):
        raise ValueError(
            f"intensity must be a scalar or a ({m}, {m}) matrix, got an array "
            f"of shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"intensity must be finite, got {intensity=}")
    return (q + q.T) / 2.0


def discretize_noise(sys, dt, *, intensity=1.0, form=None):
    """Exact sampled equivalent of a white-noise-driven continuous system.

    Both forms have ``Ad = e^{A dt}``, are driven by *unit* discrete white
    noise (independent standard normal samples), and give the outputs at
    ``t = k dt`` exactly the second-order statistics of the continuous
    system's (not a zero-order hold, which would treat the noise as
    piecewise constant):

    * ``form='states'``: ``(Ad, B_d, C, 0)`` with ``B_d B_d^T = Qd =
      int_0^dt e^{A t} q B B^T e^{A^T t} dt`` (Van Loan, 1978): the states
      have the continuous system's joint distribution; ``B_d`` has as many
      columns as ``Qd`` has rank.
    * ``form='output'``: one input per output, the stable, minimum-phase
      spectral factor (30)-(32) of the sampled output spectrum
      ``C (zI - Ad)^-1 Qd (z^-1 I - Ad^T)^-1 C^T`` (its summand is ``(Ad,
      Ad P C^T, C, C P C^T / 2)`` with ``P`` the stationary covariance): the
      innovations model, a SISO system for a SISO filter.

    The default is 'output' for a SISO `sys`, 'states' otherwise.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous time, strictly proper (``D = 0``).
    dt : float
        Sampling period.
    intensity : float or array_like
        Intensity q of the continuous white noise (scalar or matrix).
    form : {None, 'states', 'output'}
        See above.

    Returns
    -------
    sysd : control.StateSpace
        With sampling time `dt`.

    Raises
    ------
    ValueError
        If `sys` is not continuous time with finite coefficients, or has a
        direct feedthrough.

    Examples
    --------
    For ``dx = -a x dt + dW`` (q = 1), ``Qd = (1 - e^{-2 a dt}) / (2 a)``:

    >>> sysd = gfs.discretize_noise(ct.ss(-2.0, 1.0, 1.0, 0.0), 0.1,
    ...                             form="states")
    >>> Qd = sysd.B @ sysd.B.T
    >>> bool(np.isclose(Qd[0, 0], (1 - np.exp(-0.4)) / 4))
    True

    A second-order SISO filter stays SISO; its samples have the variance
    of the continuous output:

    >>> G = ct.tf([1.0], [1.0, 1.4, 1.0])
    >>> sysd = gfs.discretize_noise(G, 0.1)
    >>> sysd.ninputs, sysd.noutputs, sysd.nstates
    (1, 1, 2)
    >>> bool(np.isclose(ct.norm(sysd, 2) ** 2, ct.norm(G, 2) ** 2, rtol=1e-8))
    True
    """
    sys = _check_system(sys, "sys", time="continuous", siso=False)
    _check_strictly_proper(sys, "sys")
    dt = _positive("dt", dt)
    siso = sys.ninputs == 1 and sys.noutputs == 1
    if form is None:
        form = "output" if siso else "states"
    if form not in ("states", "output"):
        raise ValueError(
            f"form must be None, 'states' or 'output', got {form=!r}")
    Ad, Qd = _van_loan(sys, dt, intensity)
    C = np.atleast_2d(np.asarray(sys.C, dtype=float))
    if form == "output":
        return _innovations(Ad, Qd, C, dt, sys)
    L = _sqrt_psd(Qd)
    return ct.ss(Ad, L, C, np.zeros((C.shape[0], L.shape[1])), dt=dt,
                 states=sys.state_labels, outputs=sys.output_labels)


def _innovations(Ad, Qd, C, dt, sys):
    """The spectral factor of the sampled output spectrum (form='output')."""
    from .pipeline.factor import spectral_factor

    P = sla.solve_discrete_lyapunov(Ad, Qd)
    P = (P + P.T) / 2.0
    H = ct.ss(Ad, Ad @ P @ C.T, C, C @ P @ C.T / 2.0, dt=dt)
    Gd = spectral_factor(H, check=False)
    return ct.ss(Gd.A, Gd.B, Gd.C, Gd.D, dt=dt, outputs=sys.output_labels)


def _van_loan(sys, dt, intensity):
    A = np.atleast_2d(np.asarray(sys.A, dtype=float))
    B = np.atleast_2d(np.asarray(sys.B, dtype=float))
    n = A.shape[0]
    Q = B @ _intensity_matrix(intensity, sys.ninputs) @ B.T
    # Halve the step until |A| h <= 1/2, where expm([[-A, Q], [0, A^T]] h)
    # is well conditioned, then double back (e^{-A h} would overflow for
    # stiff systems on long steps).
    norm = np.linalg.norm(A, 1) * dt
    k = int(max(0, np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    h = dt / 2.0 ** k
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = Q
    M[n:, n:] = A.T
    F = sla.expm(M * h)
    Ad = F[n:, n:].T
    Qd = Ad @ F[:n, n:]
    for _ in range(k):
        Qd = Qd + Ad @ Qd @ Ad.T
        Ad = Ad @ Ad
    return Ad, (Qd + Qd.T) / 2.0


def _sqrt_psd(M):
    """L with L L^T = M for a symmetric positive semidefinite M."""
    if M.size == 0:
        return np.zeros((0, 0))
    d, V = np.linalg.eigh(M)
    keep = d > max(d.max(), 0.0) * M.shape[0] * np.finfo(float).eps
    return V[:, keep] * np.sqrt(d[keep])
