"""Frequency responses of state-space models at many points.

One implementation, used everywhere a transfer function is evaluated: a
complex Schur form ``A = Z T Z^H`` once, then back substitution for all points
(and all inputs of a MIMO system) together, ``O(n^2 N)`` for N points.  The
spectrum of a spectral summand, ``S(theta) = H(e^{j theta}) + H(e^{-j theta})
= 2 Re H(e^{j theta})`` (24), or ``H + H^H`` for a p x p summand, and the
spectrum of a continuous filter, ``|G(j omega)|^2`` (8), are built on it.
"""

import numpy as np
import scipy.linalg as sla
import control as ct

__all__ = ["ss_response", "evaluator", "as_statespace", "summand_spectrum",
           "filter_spectrum", "band_power", "matrix_filter_spectrum",
           "coherence_of"]


def ss_response(sys, points, *, squeeze=True):
    """Values of a state-space system at complex points.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
    points : array_like of complex
        Values of s (continuous time) or z (discrete time).
    squeeze : bool
        A SISO system's values have the shape of `points` unless `squeeze`
        is False; a MIMO system's always have shape
        ``points.shape + (noutputs, ninputs)``.

    Returns
    -------
    values : ndarray of complex
        ``D + C (p I - A)^{-1} B`` at each point.

    Examples
    --------
    >>> G = ct.tf([1], [1, 1])
    >>> gfs.algorithm.ss_response(G, [1j])
    array([0.5-0.5j])
    >>> G2 = ct.ss(-1.0, [[1.0, 2.0]], [[1.0], [0.0]], np.zeros((2, 2)))
    >>> gfs.algorithm.ss_response(G2, [0j]).real
    array([[[1., 2.],
            [0., 0.]]])
    """
    pts = np.asarray(points, dtype=complex)
    v = evaluator(sys)(pts.ravel())
    if v.ndim == 1 and not squeeze:
        v = v[:, None, None]
    return v.reshape(pts.shape + v.shape[1:])


def as_statespace(sys, name="sys"):
    """`sys` as a ``control.StateSpace``, without a copy if it already is one.

    ``control.ss(sys)`` copies (and re-validates) a StateSpace; inside the
    pipeline, where systems are only read, that is wasted work.  The raw
    coefficients are checked first: a
    TransferFunction with a NaN coefficient would never come back from
    python-control's conversion.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
    name : str
        Name of the argument in error messages.

    Raises
    ------
    ValueError
        If `sys` is not a StateSpace or TransferFunction, has a non-finite
        coefficient, or is an improper transfer function.

    Examples
    --------
    >>> G = ct.ss(-1, 1, 1, 0)
    >>> gfs.algorithm.as_statespace(G) is G, gfs.algorithm.as_statespace(ct.tf([1], [1, 1])).nstates
    (True, 1)
    >>> gfs.algorithm.as_statespace(ct.tf([np.nan], [1, 1]), "G")
    Traceback (most recent call last):
    ...
    ValueError: G must have finite coefficients, found nan in the numerator
    """
    return _check_system(sys, name, siso=False)


def _tf_parts(sys):
    """(label, coefficient array, denominator or None) of a TransferFunction."""
    multi = sys.ninputs > 1 or sys.noutputs > 1
    for i in range(sys.noutputs):
        for j in range(sys.ninputs):
            where = f" of output {i}, input {j}" if multi else ""
            yield (f"the numerator{where}", sys.num[i][j],
                   f"the denominator{where}", sys.den[i][j])


def _check_finite(name, label, c):
    c = np.asarray(c)
    if c.dtype.kind not in "biufc":
        try:
            c = c.astype(complex)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must have numeric coefficients, found "
                             f"{c!r} in {label}") from None
    bad = ~np.isfinite(c)
    if bad.any():
        v = c[bad].flat[0]
        v = v.real if np.iscomplexobj(v) and v.imag == 0 else v
        raise ValueError(
            f"{name} must have finite coefficients, found {v} in {label}")
    return c


def _check_coefficients(sys, name, *, proper=True):
    """Raw coefficients of a system checked, nothing converted.

    TransferFunction ``num``/``den`` or StateSpace ``A``, ``B``, ``C``,
    ``D`` must be finite, and so must a transfer function's coefficients
    divided by its leading denominator coefficient: python-control's
    conversion (slycot's TD04AD) never returns on a NaN or an overflow.
    With `proper`, a transfer function must be proper.
    """
    if isinstance(sys, ct.StateSpace):
        for label in "ABCD":
            _check_finite(name, label, getattr(sys, label))
    elif isinstance(sys, ct.TransferFunction):
        for nlabel, num, dlabel, den in _tf_parts(sys):
            num = np.trim_zeros(np.atleast_1d(_check_finite(name, nlabel, num)),
                                "f")
            den = np.trim_zeros(np.atleast_1d(_check_finite(name, dlabel, den)),
                                "f")
            if proper and num.size > den.size:
                raise ValueError(
                    f"{name} must be proper (numerator degree <= denominator "
                    f"degree), found degrees {num.size - 1} > {den.size - 1} "
                    f"in {nlabel}")
            with np.errstate(all="ignore"):  # overflow is the finding
                ok = (np.all(np.isfinite(num / den[0]))
                      and np.all(np.isfinite(den / den[0])))
            if not ok:
                raise ValueError(
                    f"{name} has coefficients out of double-precision range: "
                    f"divided by the leading denominator coefficient "
                    f"{den[0]:.6g} they overflow ({nlabel} {num.tolist()}, "
                    f"{dlabel} {den.tolist()}); rescale the variable s")
    else:
        raise ValueError(
            f"{name} must be a control.TransferFunction or control.StateSpace, "
            f"got {type(sys).__name__}")


def _check_system(sys, name, *, time=None, siso=True):
    """`sys` as a StateSpace, checked before python-control or slycot see it.

    :func:`_check_coefficients` first (finite, no overflow, proper), then
    SISO if `siso` and `time` ``'continuous'`` or ``'discrete'`` if given.
    The messages name the argument: ``f"{name} must ..."``.
    """
    _check_coefficients(sys, name)
    if siso and (sys.ninputs != 1 or sys.noutputs != 1):
        raise ValueError(
            f"{name} must be SISO, got {sys.ninputs} inputs and "
            f"{sys.noutputs} outputs")
    if time == "continuous" and not ct.isctime(sys, strict=True):
        raise ValueError(
            f"{name} must be a continuous-time system, got dt={sys.dt}")
    if time == "discrete" and not ct.isdtime(sys, strict=True):
        raise ValueError(
            f"{name} must be a discrete-time system, got dt={sys.dt}")
    if isinstance(sys, ct.StateSpace):
        return sys
    ss = ct.ss(sys)
    for label in "ABCD":  # the realization, in case conversion overflowed
        if not np.all(np.isfinite(getattr(ss, label))):
            raise ValueError(
                f"{name} has no finite state-space realization in double "
                f"precision (its {label} matrix overflows); rescale the "
                "variable s")
    return ss


def _siso(sys, name, time=None):
    """`sys` as a SISO StateSpace, checked; `time` 'continuous' or 'discrete'.

    The messages name the argument: ``f"{name} must be SISO, ..."``; see
    :func:`_check_system`.
    """
    return _check_system(sys, name, time=time, siso=True)


def evaluator(sys):
    """A function ``p -> sys(p)`` for 1-D arrays of points, Schur form cached.

    Use it where one system is evaluated many times (minimization, level
    sets); :func:`ss_response` is ``evaluator(sys)(points)``.  A SISO
    system gives values of shape (N,), a MIMO one (N, noutputs, ninputs).

    Examples
    --------
    >>> f = gfs.algorithm.evaluator(ct.tf([1], [1, 1]))
    >>> f(np.array([0j, 1j]))
    array([1. +0.j , 0.5-0.5j])
    """
    sys = _check_system(sys, "sys", siso=False)
    if sys.ninputs != 1 or sys.noutputs != 1:
        return _mimo_evaluator(sys)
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


def _mimo_evaluator(sys):
    """:func:`evaluator` of a MIMO system: the back substitution for all
    points and input columns together, values (N, ny, nu)."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (sys.A, sys.B, sys.C, sys.D))
    n = sys.nstates
    Dc = D.reshape(sys.noutputs, sys.ninputs).astype(complex)
    if n == 0:
        return lambda pts: np.broadcast_to(
            Dc, (np.size(pts),) + Dc.shape).copy()
    T, Z = sla.schur(A, output="complex")
    Bz = Z.conj().T @ B
    Cz = C @ Z
    diag = np.diag(T).copy()

    def f(pts):
        pts = np.asarray(pts, dtype=complex).ravel()
        nu = B.shape[1]
        x = np.empty((n, nu, pts.size), dtype=complex)
        flat = x.reshape(n, -1)            # a view: row i is x[i] raveled
        x[n - 1] = Bz[n - 1][:, None] / (pts - diag[n - 1])
        for i in range(n - 2, -1, -1):
            acc = (T[i, i + 1:] @ flat[i + 1:]).reshape(nu, -1)
            x[i] = (Bz[i][:, None] + acc) / (pts - diag[i])
        out = np.tensordot(Cz, x, axes=(1, 0))       # (ny, nu, N)
        return np.moveaxis(out, 2, 0) + Dc

    return f


def summand_spectrum(H, theta):
    """Spectrum of a discrete spectral summand on the circle, eq. (24).

    ``S(theta) = H(e^{j theta}) + H(e^{-j theta}) = 2 Re H(e^{j theta})``;
    for a p x p summand ``Phi(theta) = H(e^{j theta}) + H(e^{j theta})^H``.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time spectral summand, SISO or square.
    theta : array_like
        Angles in rad.

    Returns
    -------
    ndarray
        Real values of the shape of `theta` (SISO), or Hermitian matrices of
        shape ``theta.shape + (p, p)``.

    Examples
    --------
    >>> H = ct.ss([], [], [], 0.5, dt=True)   # H = 1/2, S = 1
    >>> gfs.algorithm.summand_spectrum(H, [0.0, 1.0])
    array([1., 1.])
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])
    >>> H2 = gfs.algorithm.spectral_summand(gfs.fir(1), C)
    >>> np.allclose(gfs.algorithm.summand_spectrum(H2, [np.pi / 2])[0],
    ...             [[1, -0.5j], [0.5j, 1]])
    True
    """
    H = _check_system(H, "H", siso=False)
    z = np.exp(1j * np.asarray(theta, dtype=float))
    F = ss_response(H, z)
    if F.ndim == z.ndim:
        return 2.0 * F.real
    if H.ninputs != H.noutputs:
        raise ValueError(
            f"H must be a square summand, got {H.noutputs} outputs and "
            f"{H.ninputs} inputs")
    return F + np.conj(np.swapaxes(F, -1, -2))


def filter_spectrum(G, omega):
    """Output spectrum ``|G(j omega)|^2`` of a shaping filter, eq. (8).

    For a discrete-time `G` with sampling time ``dt`` the values
    ``|G(e^{j omega dt})|^2`` are returned: `omega` is in rad per unit of
    time, as in python-control's ``frequency_response`` (``dt=True`` counts
    as 1, so `omega` is then an angle in rad per sample).

    Examples
    --------
    >>> gfs.filter_spectrum(ct.tf([1], [1, 1]), [0.0, 1.0])
    array([1. , 0.5])
    >>> Gd = ct.sample_system(ct.tf([1], [1, 1]), 1e-3, method="tustin")
    >>> bool(np.isclose(gfs.filter_spectrum(Gd, [1.0])[0], 0.5, rtol=1e-6))
    True
    """
    G = _siso(G, "G")
    w = np.asarray(omega, dtype=float)
    if ct.isdtime(G, strict=True):
        dt = 1.0 if G.dt is True else float(G.dt)
        pts = np.exp(1j * w * dt)
    else:
        pts = 1j * w
    return np.abs(ss_response(G, pts)) ** 2


def band_power(A, B, C, D, edges):
    """``integral |G(j omega)|^2 d omega`` of a stable SISO G between
    consecutive `edges`, exactly.

    With ``G(s) = C (sI - A)^-1 B + D``, the controllability Gramian ``P``
    (``A P + P A^T + B B^T = 0``) and ``L = integral_lo^hi (j w I - A)^-1 dw
    = -j (log(j hi I - A) - log(j lo I - A))`` (principal matrix logarithms,
    continuous on the path since ``Re(j w - lambda) > 0``), the integral
    over ``[lo, hi]`` is ``2 Re(C L (P C^T + B D)) + D^2 (hi - lo)``: the
    frequency-limited Gramian of Gawronski and Juang, ``L P + P L^H``,
    with the cross term of `D`.  An edge ``inf`` takes the limit (finite
    only for ``D = 0``).  The Gramian, the eigenvectors and one logarithm
    per edge serve every band; the logarithms are taken on the eigenvalues
    (scipy's ``logm`` where the eigenvectors are ill-conditioned, as for
    repeated poles).

    Parameters
    ----------
    A, B, C, D : array_like
        A stable SISO realization (A Hurwitz).
    edges : array_like
        ``0 <= e_0 <= e_1 <= ... <= inf``, rad per unit.

    Returns
    -------
    ndarray, shape (len(edges) - 1,)
        The integral over each ``[e_k, e_k+1]``.

    Examples
    --------
    >>> A, B, C, D = [[-1.0]], [[1.0]], [[1.0]], [[0.0]]   # 1/(s + 1)
    >>> [round(float(p), 12) for p in   # arctan(1), pi/2 - arctan(1)
    ...  gfs.algorithm.band_power(A, B, C, D, [0.0, 1.0, np.inf])]
    [0.785398163397, 0.785398163397]
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    C = np.asarray(C, dtype=float).reshape(1, -1)
    d = float(np.asarray(D, dtype=float).reshape(-1)[0]) if np.size(D) else 0.0
    e = np.asarray(edges, dtype=float).reshape(-1)
    if e.size < 2 or not (e[0] >= 0 and np.all(np.diff(e) >= 0)):
        raise ValueError("band_power needs edges 0 <= e_0 <= e_1 <= ..., "
                         f"got {edges=!r}")
    n = A.shape[0]
    width = np.diff(e)
    with np.errstate(invalid="ignore"):   # inf - inf, 0 * inf: no power
        square = np.where((width > 0) & (d != 0.0), d * d * width, 0.0)
    if n == 0:
        return square
    eye = np.eye(n)
    P = sla.solve_continuous_lyapunov(A, -B @ B.T)
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:     # log(j w I - A) = V log(j w - Lambda) V^-1
        Vi = np.linalg.inv(V)

        def log_at(w):
            return (V * np.log(1j * w - lam)) @ Vi
    else:                           # (nearly) repeated poles: Pade-Schur
        def log_at(w):
            return sla.logm(1j * w * eye - A)
    # log(j hi I - A) = (log hi + j pi/2) I + log(I - A/(j hi)): as hi goes
    # to inf the log hi term is imaginary and drops out of the real part
    logs = [1j * np.pi / 2.0 * eye if np.isinf(w) else log_at(w) for w in e]
    right = P @ C.T + B * d
    out = np.array([2.0 * np.real(C @ (-1j * (hi - lo)) @ right).item()
                    for lo, hi in zip(logs[:-1], logs[1:])])
    return np.where(width > 0, out + square, 0.0)


def matrix_filter_spectrum(G, omega):
    """Output spectrum ``G(j omega) G(j omega)^H`` of a p x m filter, (N, p, p).

    For a discrete-time `G` the values at ``e^{j omega}`` are returned.

    Examples
    --------
    >>> G = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [2.0]], [[0.0, 1.0], [1.0, 0.0]])
    >>> Phi = gfs.algorithm.matrix_filter_spectrum(G, [0.0])
    >>> Phi[0].real          # G(0) = [[1, 1], [3, 0]]
    array([[2., 3.],
           [3., 9.]])
    """
    w = np.asarray(omega, dtype=float).ravel()
    pts = np.exp(1j * w) if ct.isdtime(G, strict=True) else 1j * w
    F = ss_response(G, pts, squeeze=False)
    return F @ np.conj(np.swapaxes(F, 1, 2))


def coherence_of(Phi):
    """Magnitude-squared coherence ``|Phi_ij|^2 / (Phi_ii Phi_jj)``, (N, p, p).

    The definition of ``scipy.signal.coherence``; 1 on the diagonal.

    Examples
    --------
    >>> Phi = np.array([[[4.0, 1.0], [1.0, 1.0]]])
    >>> gfs.algorithm.coherence_of(Phi)[0]
    array([[1.  , 0.25],
           [0.25, 1.  ]])
    """
    Phi = np.asarray(Phi)
    d = np.real(np.diagonal(Phi, axis1=1, axis2=2))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(Phi) ** 2 / (d[:, :, None] * d[:, None, :])


def _coherency(Phi):
    d = np.sqrt(np.abs(np.real(np.diagonal(Phi, axis1=1, axis2=2))))
    with np.errstate(divide="ignore", invalid="ignore"):
        return Phi / (d[:, :, None] * d[:, None, :])


def _transmission_zeros(G):
    """Finite transmission zeros of a square StateSpace."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (G.A, G.B, G.C, G.D))
    if np.linalg.cond(D) < 1e10:
        return np.linalg.eigvals(A - B @ np.linalg.solve(D, C))
    return np.asarray(ct.zeros(G), dtype=complex)
