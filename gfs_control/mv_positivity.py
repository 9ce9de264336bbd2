"""Positive realness of a p x p spectral summand on the whole circle.

A p x p summand H is strictly positive real when
``Phi(theta) = H(e^{j theta}) + H(e^{j theta})^H`` is positive definite for
every theta.  As in the SISO test (:mod:`gfs_control.positivity`), the
angles where an eigenvalue of Phi equals a level ``g`` are computed exactly:
they are the unit-circle eigenvalues of the pencil of the Popov function
``H(z) + H(1/z)^T - g I`` (variables ``x, w, u``; ``R = D + D^T - g I``)::

    [A 0 B ]       [I 0   0  ]
    [0 I 0 ]  - z  [0 A^T C^T]
    [C B^T R]      [0 0   0  ],

and the minimum over theta of the smallest eigenvalue follows by the
level-set iteration of Boyd, Balakrishnan, Bruinsma and Steinbuch (between
crossings the number of eigenvalues below the level is constant).  For
p = 1 the pencil is the SISO one.

Enforcement (:func:`enforce_matrix_positive_real`) is least squares subject
to ``v^H Phi_hat(theta) v >= v^H F(theta) v`` for a floor matrix F: one cut
per angle, along the direction where ``Phi_hat`` falls furthest below F
(Kelley's cutting planes for the semi-infinite matrix inequality), angles
exchanged until the exact test passes; or a lift ``C_0 += delta I``.
"""

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar
import control as ct

from .exceptions import NotPositiveRealError
from .positivity import SpectrumMinimum, _CIRCLE_TOL
from .response import as_statespace
from .summand import spectral_summand
from .mv_coefficients import matrix_spectrum_from_coefficients

#: Bound on the cutting planes of one enforcement (then: lift).
_MAX_CUTS = 800

__all__ = ["matrix_response", "matrix_summand_spectrum",
           "matrix_level_crossings", "matrix_spectrum_minimum",
           "is_matrix_positive_real", "MatrixPositiveRealFit",
           "enforce_matrix_positive_real"]


def _abcd(sys):
    return tuple(np.atleast_2d(np.asarray(m, dtype=float))
                 for m in (sys.A, sys.B, sys.C, sys.D))


def _matrix_evaluator(sys):
    """``p -> sys(p)`` for 1-D arrays of points, values (N, ny, nu).

    Complex Schur form once, then back substitution for all points and
    input columns together (the MIMO form of :func:`gfs.algorithm.evaluator`).
    """
    A, B, C, D = _abcd(as_statespace(sys))
    n = A.shape[0]
    Dc = D.astype(complex)
    if n == 0:
        return lambda pts: np.broadcast_to(
            Dc, (np.size(pts),) + D.shape).copy()
    T, Z = sla.schur(A, output="complex")
    Bz = Z.conj().T @ B
    Cz = C @ Z
    diag = np.diag(T).copy()

    def f(pts):
        pts = np.asarray(pts, dtype=complex).ravel()
        x = np.empty((n, B.shape[1], pts.size), dtype=complex)
        x[n - 1] = Bz[n - 1][:, None] / (pts - diag[n - 1])
        for i in range(n - 2, -1, -1):
            acc = np.tensordot(T[i, i + 1:], x[i + 1:], axes=(0, 0))
            x[i] = (Bz[i][:, None] + acc) / (pts - diag[i])
        out = np.tensordot(Cz, x, axes=(1, 0))       # (ny, nu, N)
        return np.moveaxis(out, 2, 0) + Dc

    return f


def matrix_response(sys, points):
    """Values ``D + C (p I - A)^{-1} B`` of a MIMO system, shape (N, ny, nu).

    Examples
    --------
    >>> G = ct.ss(-1.0, [[1.0, 2.0]], [[1.0], [0.0]], np.zeros((2, 2)))
    >>> gfs.algorithm.matrix_response(G, [0j]).real
    array([[[1., 2.],
            [0., 0.]]])
    """
    return _matrix_evaluator(sys)(points)


def matrix_summand_spectrum(H, theta):
    """``Phi(theta) = H(e^{j theta}) + H(e^{j theta})^H``, shape (N, p, p).

    Examples
    --------
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), C)
    >>> Phi = gfs.algorithm.matrix_summand_spectrum(H, [np.pi / 2])
    >>> np.allclose(Phi[0], [[1, -0.5j], [0.5j, 1]])
    True
    """
    F = matrix_response(H, np.exp(1j * np.asarray(theta, dtype=float)))
    return F + np.conj(np.swapaxes(F, 1, 2))


def _hermitian_eigvalsh(Phi):
    return np.linalg.eigvalsh((Phi + np.conj(np.swapaxes(Phi, -1, -2))) / 2)


def matrix_level_crossings(H, level=0.0):
    """Angles in [0, pi] where an eigenvalue of ``Phi(theta)`` equals `level`.

    Exact: the unit-circle eigenvalues of the pencil in the module
    docstring.

    Parameters
    ----------
    H : control.StateSpace
        Discrete-time square summand (p inputs, p outputs).
    level : float

    Returns
    -------
    theta : ndarray
        Sorted angles (a tangency may appear twice).

    Examples
    --------
    Eigenvalues ``1 + cos(theta)/2 +- 1/2``; the smaller one is 0.6 where
    ``cos(theta) = 0.2``:

    >>> C = np.array([np.eye(2), [[0.25, 0.5], [0.0, 0.25]]])
    >>> gfs.algorithm.matrix_level_crossings(gfs.algorithm.spectral_summand(gfs.fir(1), C), 0.6)
    array([1.3694...])
    """
    A, B, C, D = _abcd(as_statespace(H))
    n, p = A.shape[0], D.shape[0]
    if n == 0:
        return np.zeros(0)
    R = D + D.T - level * np.eye(p)
    Z, I = np.zeros((n, n)), np.eye(n)
    znp, zpn = np.zeros((n, p)), np.zeros((p, n))
    Mm = np.block([[A, Z, B], [Z, I, znp], [C, B.T, R]])
    Nm = np.block([[I, Z, znp], [Z, A.T, C.T], [zpn, zpn, np.zeros((p, p))]])
    ev = sla.eigvals(Mm, Nm, check_finite=False)
    ev = ev[np.isfinite(ev)]
    on = ev[np.abs(np.abs(ev) - 1.0) < _CIRCLE_TOL]
    on = on[on.imag >= -_CIRCLE_TOL]
    return np.sort(np.abs(np.angle(on)))


def matrix_spectrum_minimum(H, *, rtol=1e-10, maxiter=60):
    """Global minimum over theta of the smallest eigenvalue of ``Phi(theta)``.

    Exact up to rounding (level-set iteration on
    :func:`matrix_level_crossings`, then a local polish).

    Returns
    -------
    SpectrumMinimum
        ``value`` (the minimum eigenvalue), ``theta`` (where), and the
        crossings of level 0 if ``value <= 0``.

    Examples
    --------
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])  # eig 1 +- 0.5
    >>> m = gfs.algorithm.matrix_spectrum_minimum(gfs.algorithm.spectral_summand(gfs.fir(1), C))
    >>> round(m.value, 10)
    0.5
    """
    H = as_statespace(H)
    A = np.atleast_2d(np.asarray(H.A, dtype=float))
    n = A.shape[0]
    ev = _matrix_evaluator(H)

    def lam_min(t):
        F = ev(np.exp(1j * np.atleast_1d(t)))
        return _hermitian_eigvalsh(F + np.conj(np.swapaxes(F, 1, 2)))[:, 0]

    grid = np.linspace(0.0, np.pi, 16 * (n + 1) + 1)
    if n:
        grid = np.union1d(grid, np.abs(np.angle(np.linalg.eigvals(A))))
    vals = lam_min(grid)
    k = int(np.argmin(vals))
    best, where = float(vals[k]), float(grid[k])
    scale = max(np.max(np.abs(vals)), np.finfo(float).tiny)
    for _ in range(maxiter if n else 0):
        pts = np.unique(np.r_[0.0, matrix_level_crossings(H, best), np.pi])
        mids = (pts[:-1] + pts[1:]) / 2.0
        if mids.size == 0:
            break
        mv = lam_min(mids)
        j = int(np.argmin(mv))
        if mv[j] < best - rtol * scale:
            best, where = float(mv[j]), float(mids[j])
        else:
            break
    h = np.pi / (16 * (n + 1))
    lo, hi = max(0.0, where - h), min(np.pi, where + h)
    if hi > lo:
        res = minimize_scalar(lambda t: lam_min(t)[0], bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-12})
        if res.fun < best:
            best, where = float(res.fun), float(res.x)
    for t, v in zip((0.0, np.pi), lam_min(np.array([0.0, np.pi]))):
        if v < best:
            best, where = float(v), t
    crossings = matrix_level_crossings(H, 0.0) if best <= 0 else np.zeros(0)
    return SpectrumMinimum(best, where, crossings)


def is_matrix_positive_real(H, *, floor=0.0):
    """True if ``Phi(theta) > floor I`` for every theta (exact test).

    No eigenvalue crosses `floor` anywhere on the circle (one pencil) and
    all eigenvalues at ``theta = 0`` are above it.

    Examples
    --------
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), C)
    >>> gfs.algorithm.is_matrix_positive_real(H), gfs.algorithm.is_matrix_positive_real(H, floor=0.6)
    (True, False)
    """
    if _hermitian_eigvalsh(matrix_summand_spectrum(H, [0.0]))[0, 0] <= floor:
        return False
    return bool(matrix_level_crossings(H, floor).size == 0)


class MatrixPositiveRealFit:
    """Result of :func:`enforce_matrix_positive_real`.

    Attributes
    ----------
    coefficients : ndarray, shape (M + 1, p, p)
        Coefficient matrices of a strictly positive-real summand.
    H : control.StateSpace
        That summand.
    minimum : SpectrumMinimum
        Exact minimum eigenvalue of its spectrum (computed on first use).
    rounds : int
        Cutting-plane rounds (0 if the input was already positive real).
    scheme : str
        ``'none'``, ``'constrained'`` or ``'lift'``.
    lift : float
        ``delta`` added to ``Phi_hat`` (``C_0 += delta I``) by ``'lift'``.

    Examples
    --------
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), C)
    >>> fix = gfs.algorithm.MatrixPositiveRealFit(C, H, None, 0, "none")
    >>> round(fix.minimum.value, 10)
    0.5
    """

    def __init__(self, coefficients, H, minimum, rounds, scheme, lift=0.0):
        self.coefficients, self.H, self._minimum = coefficients, H, minimum
        self.rounds, self.scheme, self.lift = rounds, scheme, lift

    @property
    def minimum(self):
        if self._minimum is None:
            self._minimum = matrix_spectrum_minimum(self.H)
        return self._minimum

    def __repr__(self):
        return (f"MatrixPositiveRealFit(scheme={self.scheme!r}, "
                f"rounds={self.rounds}, min={self.minimum.value:.4g})")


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


def enforce_matrix_positive_real(problem, floor, *, scheme="constrained",
                                 coefficients=None, margin=0.0,
                                 theta_c=None, max_rounds=12):
    """Coefficient matrices of a strictly positive-real p x p summand.

    Parameters
    ----------
    problem : MatrixLstsq
        The least-squares problem (basis, samples, weights).
    floor : callable
        ``floor(theta)`` -> (L, p, p) positive semidefinite matrices, the
        lowest admissible ``Phi_hat`` (e.g. a tenth of the data).
    scheme : {'constrained', 'lift'}
        'constrained': least squares subject to
        ``v^H Phi_hat(theta) v >= v^H floor(theta) v`` along the worst
        direction v at each constraint angle, angles added where the exact
        test still finds an eigenvalue below `margin` (the crossings and the
        middle of each interval between them), until it finds none.  Falls
        back to 'lift' if that fails.  'lift': ``C_0 += delta I`` with
        ``delta`` raising the minimum eigenvalue to that of the floor (at
        least ``2 margin``); always succeeds, but lifts small spectra.
    coefficients : ndarray, optional
        Unconstrained solution, if already computed.
    margin : float
        Positive real means ``Phi_hat > margin I`` everywhere.
    theta_c : array_like, optional
        Initial constraint angles (default a uniform grid plus the samples).
    max_rounds : int

    Returns
    -------
    MatrixPositiveRealFit

    Examples
    --------
    >>> th = np.linspace(0.01, 3.1, 80)
    >>> s = np.exp(-3 * th)
    >>> Phi = np.zeros((80, 2, 2))
    >>> Phi[:, 0, 0], Phi[:, 1, 1] = s, 1.0
    >>> prob = gfs.algorithm.MatrixLstsq(gfs.fir(6), th, Phi)
    >>> floor = lambda t: 0.1 * np.stack([np.diag([np.exp(-3 * x), 1.0])
    ...                                   for x in np.atleast_1d(t)])
    >>> fix = gfs.algorithm.enforce_matrix_positive_real(prob, floor)
    >>> fix.minimum.value > 0, fix.scheme
    (True, 'constrained')
    """
    basis = problem.basis
    c = problem.solve() if coefficients is None else np.asarray(coefficients)
    c_ls = c
    H = spectral_summand(basis, c)
    if is_matrix_positive_real(H, floor=margin):
        return MatrixPositiveRealFit(c, H, None, 0, "none")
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
            matrix_spectrum_from_coefficients(basis, c, grid), Fg)
        bad = mu < 1.0
        tc, vc = grid[bad], V[bad]
        if tc.size == 0:
            # the grid misses the dip the exact test found: cut there
            t0 = np.array([matrix_spectrum_minimum(H).theta])
            mu0, v0 = _worst_directions(
                matrix_spectrum_from_coefficients(basis, c, t0), floor(t0))
            tc, vc = t0, v0
        for rounds in range(1, max_rounds + 1):
            G = problem.constraint_rows(tc, vc)
            h = np.einsum("li,lij,lj->l", np.conj(vc), floor(tc), vc).real
            c_new = problem.solve_constrained(G, h)
            if c_new is None:
                break
            c = c_new
            H = spectral_summand(basis, c)
            cross = matrix_level_crossings(H, margin)
            if cross.size == 0 and is_matrix_positive_real(H, floor=margin):
                return MatrixPositiveRealFit(c, H, None, rounds, "constrained")
            pts = np.unique(np.r_[0.0, cross, np.pi])
            new = np.union1d(grid, np.r_[cross, (pts[:-1] + pts[1:]) / 2])
            mu, V = _worst_directions(
                matrix_spectrum_from_coefficients(basis, c, new), floor(new))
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
    target = max(float(np.min(_hermitian_eigvalsh(floor(grid))[:, 0])),
                 2.0 * margin)
    m = matrix_spectrum_minimum(H)
    delta = max(target - m.value, 0.0)
    c = np.array(c, dtype=float)
    c[0] = c[0] + delta * np.eye(c.shape[1])
    H = spectral_summand(basis, c)
    if not is_matrix_positive_real(H, floor=0.0):  # cannot happen: a check
        m = matrix_spectrum_minimum(H)
        raise NotPositiveRealError(
            f"lift failed: minimum eigenvalue {m.value:.4g} at "
            f"theta={m.theta:.6g}", min_value=m.value, theta=m.theta)
    return MatrixPositiveRealFit(c, H, None, 0, "lift", lift=delta)
