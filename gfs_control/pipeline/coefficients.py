"""Generalized Fourier coefficients of a spectrum: least squares (26)-(28)
and the inverse DFT (34) of Section V.

Both return ``c = [c_0, c_1, ..., c_M]`` with the estimated spectrum
``S(theta) = c_0 + 2 sum_k c_k Re B~_k(e^{j theta})``.

A p x p spectral density matrix (the scalar case being p = 1).  The summand ``H(z) = C_0/2 + sum_k C_k B~_k(z)`` has real p x p coefficient
matrices and ``Phi(theta) = H(e^{j theta}) + H(e^{j theta})^H``.  With
``B~_k(e^{j theta}) = R_k + j I_k`` this is, entry by entry::

    Re Phi_ij = C_0,ij + sum_k (C_k,ij + C_k,ji) R_k,
    Im Phi_ij =          sum_k (C_k,ij - C_k,ji) I_k,

so the least-squares problem (26) splits into one real problem per entry
``i <= j`` (the SISO regressor (28) on ``Re Phi_ij``, unknowns
``[C_0,ij, (C_k,ij + C_k,ji)/2]``) and one per ``i < j`` on ``Im Phi_ij``
(regressor ``2 I_k``, unknowns ``(C_k,ij - C_k,ji)/2``).  The imaginary part
of a cross-spectrum therefore fixes the antisymmetric part of the ``C_k``;
the diagonal is exactly the SISO fit.

Convention: ``Phi(omega) = G(j omega) G(j omega)^H``, i.e.
``Phi_ij = sum_k G_ik conj(G_jk)``.  ``scipy.signal.csd(x, y)`` estimates
``E[conj(X) Y]``, so ``Phi_ij`` is ``csd(x_j, x_i)``.
"""

import numpy as np
import scipy.linalg as sla
from scipy.interpolate import CubicSpline
from scipy.optimize import nnls

__all__ = ["regressor", "imag_regressor", "lstsq_coefficients",
           "spectrum_from_coefficients", "MatrixLstsq",
           "constrained_lstsq_coefficients", "dft_grid_size",
           "uniform_grid_samples", "dft_coefficients", "dft_weights"]

_CHUNK = 32768
_QR_ROWS = 2048


def regressor(basis, theta):
    """Regressor matrix Theta_N of eq. (28).

    Rows ``[1, 2 Re B~_1(e^{j theta_k}), ..., 2 Re B~_M(e^{j theta_k})]``.

    Parameters
    ----------
    basis : OrthonormalBasis
    theta : array_like, shape (N,)

    Returns
    -------
    ndarray, shape (N, M + 1)

    Examples
    --------
    >>> gfs.algorithm.regressor(gfs.fir(2), [0.0, np.pi])
    array([[ 1.,  2.,  2.],
           [ 1., -2.,  2.]])
    """
    theta = np.asarray(theta, dtype=float).ravel()
    out = np.empty((len(basis) + 1, theta.size))  # transposed: Fortran order
    out[0] = 1.0
    np.multiply(basis.freqresp(theta).real, 2.0, out=out[1:])
    return out.T


def lstsq_coefficients(basis, theta, S, weights=None):
    """Least-squares coefficients, eq. (26), without normal equations.

    Solves ``min || W (Theta_N c - S) ||_2`` with a QR factorization that is
    accumulated over blocks of rows (TSQR), so memory stays at
    O(block * M) for any number of samples N and time is O(N M^2).

    Parameters
    ----------
    basis : OrthonormalBasis
    theta : array_like, shape (N,)
        Angles ``2 arctan(omega / lam)`` of the samples, eq. (27).
    S : array_like, shape (N,) or (N, p, p)
        Real spectrum samples, or Hermitian density matrices
        (:class:`MatrixLstsq`).
    weights : array_like, shape (N,) or (N, p, p), optional
        Row weights W (e.g. ``1 / S`` for relative error).

    Returns
    -------
    c : ndarray, shape (M + 1,) or (M + 1, p, p)

    Raises
    ------
    ValueError
        If there are fewer samples than coefficients, ``N < M + 1``.

    Examples
    --------
    >>> th = np.linspace(0, np.pi, 20)
    >>> c = gfs.algorithm.lstsq_coefficients(gfs.fir(2), th, 3 + 2 * np.cos(th))
    >>> np.allclose(c, [3, 1, 0])
    True
    >>> C = np.array([2 * np.eye(2), [[0.3, 0.2], [-0.1, 0.4]]])
    >>> Phi = gfs.algorithm.spectrum_from_coefficients(gfs.fir(1), C, th)
    >>> np.allclose(gfs.algorithm.lstsq_coefficients(gfs.fir(1), th, Phi), C)
    True
    """
    if np.ndim(S) == 3:
        return MatrixLstsq(basis, theta, S, weights).solve()
    R, qb = _triangular_lstsq(basis, theta, S, weights)
    # R is (m x m) triangular; an SVD solve copes with a rank-deficient basis.
    c, *_ = np.linalg.lstsq(R, qb, rcond=None)
    return c


def _triangular_lstsq(basis, theta, S, weights=None):
    """TSQR: ``(R, Q^T W S)`` of ``W Theta_N = Q R``, block by block."""
    theta = np.asarray(theta, dtype=float).ravel()
    S = np.asarray(S, dtype=float).ravel()
    N, m = theta.size, len(basis) + 1
    if N < m:
        raise ValueError(
            f"least squares needs at least as many samples as coefficients: "
            f"got N={N} samples for M+1={m} coefficients; use a smaller "
            f"basis or method='dft'")
    w = None if weights is None else np.asarray(weights, dtype=float).ravel()
    # QR of [W Theta | W S] block by block; only R is formed: its last
    # column holds Q^T W S (no Q is ever built).  The regressor is evaluated
    # in large blocks, the QR done on cache-sized slices of them.
    Rb = np.zeros((0, m + 1))
    for k in range(0, N, _CHUNK):
        sl = slice(k, k + _CHUNK)
        X = np.empty((m + 1, theta[sl].size))
        X[:m] = regressor(basis, theta[sl]).T
        X[m] = S[sl]
        if w is not None:
            X *= w[sl]
        for j in range(0, X.shape[1], _QR_ROWS):
            blk = np.vstack([Rb, X[:, j:j + _QR_ROWS].T])
            qr, _, _, info = _geqrf(blk, overwrite_a=True)
            Rb = np.triu(qr[: m + 1])
    return Rb[:m, :m], Rb[:m, m]


def _geqrf(a, overwrite_a=False):
    """LAPACK Householder QR, factors in place (R in the upper triangle)."""
    f = sla.get_lapack_funcs("geqrf", (a,))
    return f(a, lwork=max(1, 64 * a.shape[1]), overwrite_a=overwrite_a)


def _lsi(R, qb, G, h):
    """``min ||R c - qb||`` subject to ``G c >= h`` (Lawson & Hanson, LSI).

    Reduced to least distance programming with ``z = Sigma V^T c - U^T qb``
    and solved exactly by NNLS (Lawson & Hanson, "Solving Least Squares
    Problems", 1974, ch. 23).  Returns None if the constraints are
    infeasible.
    """
    return _ldp(*_lsi_distance(R, qb), G, h)


def _lsi_distance(R, qb):
    """``(K, c0)`` of the reduction of :func:`_lsi` to least distance
    programming: ``c = c0 + K z``, ``||R c - qb|| = ||z||`` plus a constant
    (once for every set of constraints on the same problem)."""
    U, sv, Vt = np.linalg.svd(R, full_matrices=False)
    keep = sv > sv[0] * 1e-13
    U, sv, Vt = U[:, keep], sv[keep], Vt[keep]
    K = Vt.T / sv                       # c = K (z + U^T qb)
    return K, K @ (U.T @ qb)            # (c0: the unconstrained solution)


def _ldp(K, c0, G, h):
    """``c0 + K z`` with the least ``||z||`` such that ``G (c0 + K z) >= h``
    (least distance programming by NNLS, Lawson & Hanson ch. 23); None if
    infeasible.  `c0` itself without constraints (NNLS of scipy 1.17 aborts
    the interpreter on a problem with no unknowns).

    The constraints are taken in by an active set: NNLS on those that
    ``c0`` violates, then on those and every one its solution violates,
    until it violates none (a constraint a solution on a subset meets
    binds nothing, so this is the solution on all of them: the least
    ``||z||`` is unique).  Of the thousands of angles the positivity stage
    constrains, a few dozen enter (the paper's recipe: 2181 angles, a
    128 x 2181 NNLS problem otherwise).
    """
    if G.shape[0] == 0:
        return c0
    Gz = G @ K
    hz = h - G @ c0
    scale = np.maximum(np.abs(hz), np.linalg.norm(Gz, axis=1)) + 1e-300
    Gz, hz = Gz / scale[:, None], hz / scale
    active = hz > 0.0
    z = np.zeros(K.shape[1])
    while np.any(active):
        E = np.vstack([Gz[active].T, hz[active][None, :]])
        f = np.zeros(E.shape[0])
        f[-1] = 1.0
        u, _ = nnls(E, f, maxiter=50 * E.shape[1])
        r = E @ u - f
        if abs(r[-1]) < 1e-12:
            return None
        z = -r[:-1] / r[-1]
        more = (Gz @ z - hz < -_LDP_SLACK) & ~active
        if not np.any(more):
            break
        active |= more
    return c0 + K @ z


#: A constraint of :func:`_ldp`, scaled to unit row, counts as met by the
#: solution on the active set when violated by at most this much (the
#: rounding of that solution on its own active constraints).
_LDP_SLACK = 1e-12


def constrained_lstsq_coefficients(basis, theta, S, theta_c, floor, *,
                                   weights=None):
    """Least squares (26) subject to ``S_hat(theta_c) >= floor``.

    Solves ``min ||W (Theta_N c - S)||`` subject to
    ``Theta(theta_c) c >= floor`` exactly (LSI by NNLS).  Use it through
    :func:`enforce_positive_real`, which picks the constraint points so that
    the result is strictly positive real on the whole circle.

    Parameters
    ----------
    basis : OrthonormalBasis
    theta, S, weights
        As in :func:`lstsq_coefficients`.
    theta_c : array_like, shape (L,)
        Constraint angles.
    floor : array_like, shape (L,)
        Lower bounds of the estimated spectrum there.

    Returns
    -------
    c : ndarray, shape (M + 1,)

    Raises
    ------
    ValueError
        If the constraints cannot be met with this basis.

    Examples
    --------
    >>> th = np.linspace(0, np.pi, 50)
    >>> S = np.where(th < 1.5, 1.0, 0.0)        # a step: LS overshoots below 0
    >>> c = gfs.algorithm.constrained_lstsq_coefficients(gfs.fir(6), th, S, th,
    ...                                        np.full(50, 0.01))
    >>> bool(np.all(gfs.algorithm.regressor(gfs.fir(6), th) @ c >= 0.01 - 1e-12))
    True
    """
    R, qb = _triangular_lstsq(basis, theta, S, weights)
    c = _lsi(R, qb, regressor(basis, theta_c),
             np.asarray(floor, dtype=float).ravel())
    if c is None:
        raise ValueError(
            "the positivity constraints cannot be met with this basis")
    return c


def dft_grid_size(M):
    """Half-length K of the uniform grid for an FIR basis of size M.

    The grid is ``theta_l = pi l / K``, ``l = 0..K``, evenly extended to 2K
    points; K is the smallest power of two with ``K >= M + 2``.  For the
    paper's ``M = 126`` this is Section V's 129/256-point grid.

    Examples
    --------
    >>> gfs.algorithm.dft_grid_size(126)
    128
    """
    return int(2 ** np.ceil(np.log2(M + 2)))


def uniform_grid_samples(theta, S, K, *, kind="linear", s_pi=0.0):
    """Spectrum interpolated onto ``theta_l = pi l / K``, ``l = 0..K``.

    As in Section V: the value ``s_pi`` (0 in the paper) is placed at
    ``theta = pi``; if the first sample is above ``theta = 0`` the line
    through the first two samples is extended to ``theta = 0``.

    Parameters
    ----------
    theta, S : array_like
        Samples, theta in [0, pi), sorted increasing.
    K : int
        Half-length of the grid.
    kind : {'linear', 'cubic'}
        Piecewise-linear (the paper's) or cubic-spline interpolation.
    s_pi : float or None
        Value at ``theta = pi``; None holds the last sample.

    Returns
    -------
    ndarray, shape (K + 1,)

    Examples
    --------
    >>> gfs.algorithm.uniform_grid_samples([np.pi / 4, np.pi / 2], [3.0, 2.0], 2)
    array([4., 2., 0.])
    """
    th = np.asarray(theta, dtype=float)
    s = np.asarray(S, dtype=float)
    if th[0] > 0:
        s0 = s[0] - (s[1] - s[0]) / (th[1] - th[0]) * th[0] if th.size > 1 \
            else s[0]
        th, s = np.r_[0.0, th], np.r_[s0, s]
    if th[-1] < np.pi:
        th, s = np.r_[th, np.pi], np.r_[s, s[-1] if s_pi is None else s_pi]
    grid = np.pi * np.arange(K + 1) / K
    if kind == "linear":
        return np.interp(grid, th, s)
    if kind == "cubic":
        return CubicSpline(th, s)(grid)
    raise ValueError(f"kind must be 'linear' or 'cubic', got {kind=!r}")


def dft_coefficients(theta, S, M, *, n_grid=None, kind="linear", s_pi=0.0):
    """FIR coefficients by the inverse DFT of uniformly resampled data, eq. (34).

    The samples are interpolated onto ``K + 1`` uniform points on [0, pi]
    (:func:`uniform_grid_samples`), extended evenly to 2K points
    (``S~_{K+l} = S~_{K-l}``), and ``c_k = (1/2K) sum_l S~_l e^{j 2 pi k l/2K}``.

    Parameters
    ----------
    theta, S : array_like
        Samples, theta in [0, pi), sorted increasing.
    M : int
        Number of FIR basis functions.
    n_grid : int, optional
        K; default :func:`dft_grid_size` (M); must be at least ``M + 1``.
    kind, s_pi
        See :func:`uniform_grid_samples`.

    Returns
    -------
    c : ndarray, shape (M + 1,)

    Examples
    --------
    >>> th = np.pi * np.arange(8) / 8
    >>> c = gfs.algorithm.dft_coefficients(th, 1 + np.cos(th), 2)
    >>> np.allclose(c, [1, 0.5, 0])
    True
    """
    K = dft_grid_size(M) if n_grid is None else int(n_grid)
    return _dft_of_grid(uniform_grid_samples(theta, S, K, kind=kind,
                                             s_pi=s_pi), M)


def _dft_of_grid(half, M):
    """Eq. (34) on grid values ``half`` at ``theta_l = pi l / K``, l = 0..K."""
    K = half.size - 1
    if K < M + 1:
        raise ValueError(f"n_grid must be at least M + 1 = {M + 1}, got n_grid={K}")
    full = np.concatenate([half, half[-2:0:-1]])
    return np.fft.ifft(full).real[: M + 1]


def dft_weights(K):
    """Row weights that make least squares on the K+1 grid points equal (34).

    The even extension repeats every interior point, so the 2K-point DFT is
    the least-squares fit with weight sqrt(2) on ``l = 1..K-1`` and 1 at the
    ends (the cosines are orthogonal on the grid).  Used when a DFT fit has
    to be constrained.

    Examples
    --------
    >>> gfs.algorithm.dft_weights(2)
    array([1.        , 1.41421356, 1.        ])
    """
    w = np.full(K + 1, np.sqrt(2.0))
    w[0] = w[-1] = 1.0
    return w


def imag_regressor(basis, theta):
    """Regressor of the imaginary part of a cross-spectrum.

    Rows ``[2 Im B~_1(e^{j theta_k}), ..., 2 Im B~_M(e^{j theta_k})]``, the
    companion of :func:`regressor` (28) for ``Im Phi_ij``.

    Examples
    --------
    >>> gfs.algorithm.imag_regressor(gfs.fir(1), [np.pi / 2])   # B~_1 = e^{-j theta}
    array([[-2.]])
    """
    theta = np.asarray(theta, dtype=float).ravel()
    return 2.0 * basis.freqresp(theta).imag.T


def spectrum_from_coefficients(basis, coefficients, theta):
    """The estimated spectrum of coefficients ``c``, at angles `theta`.

    ``S(theta) = c_0 + 2 sum_k c_k Re B~_k(e^{j theta})`` (the regressor
    (28) times ``c``) for a vector ``c``; for coefficient matrices ``C_k``,
    shape (M + 1, p, p), ``Phi(theta) = H + H^H`` of the summand, shape
    (N, p, p).

    Examples
    --------
    >>> gfs.algorithm.spectrum_from_coefficients(gfs.fir(1), [3.0, 1.0], [0.0, np.pi])
    array([5., 1.])
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])
    >>> Phi = gfs.algorithm.spectrum_from_coefficients(gfs.fir(1), C, [0.0])
    >>> Phi[0].real
    array([[1. , 0.5],
           [0.5, 1. ]])
    """
    c = np.asarray(coefficients, dtype=float)
    if c.ndim == 1:
        return regressor(basis, theta) @ c
    Bv = basis.freqresp(theta)                       # (M, N)
    F = np.einsum("kn,kij->nij", Bv, c[1:]) + c[0] / 2.0
    return F + np.conj(np.swapaxes(F, 1, 2))


class MatrixLstsq:
    """The weighted least-squares problem (26) for a p x p spectrum, factored.

    One triangular factor per real entry problem and per imaginary one
    (see the module docstring); :meth:`solve` returns the coefficient
    matrices, :meth:`solve_constrained` the least-squares solution under
    linear constraints on the stacked unknowns (rows from
    :meth:`constraint_rows`).

    Parameters
    ----------
    basis : OrthonormalBasis
    theta : array_like, shape (N,)
    Phi : array_like, shape (N, p, p)
        Hermitian samples.
    weights : array_like, shape (N, p, p), optional
        Row weights of entry (i, j) (symmetric in i, j).

    Examples
    --------
    >>> th = np.linspace(0.1, 3.0, 40)
    >>> C = np.array([2 * np.eye(2), [[0.3, 0.2], [-0.1, 0.4]]])
    >>> Phi = gfs.algorithm.spectrum_from_coefficients(gfs.fir(1), C, th)
    >>> np.allclose(gfs.algorithm.MatrixLstsq(gfs.fir(1), th, Phi).solve(), C)
    True
    """

    def __init__(self, basis, theta, Phi, weights=None):
        self.basis = basis
        self.theta = np.asarray(theta, dtype=float).ravel()
        Phi = np.asarray(Phi)
        self.p = p = Phi.shape[1]
        M = len(basis)
        self.entries = [(i, j) for i in range(p) for j in range(i, p)]
        self.blocks = []  # (kind, i, j, R, qb)
        Xi = None
        for i, j in self.entries:
            w = None if weights is None else weights[:, i, j]
            R, qb = _triangular_lstsq(basis, self.theta, Phi[:, i, j].real, w)
            self.blocks.append(("re", i, j, R, qb))
        for i, j in self.entries:
            if i == j:
                continue
            if Xi is None:
                Xi = imag_regressor(basis, self.theta)
            wv = (np.ones(self.theta.size) if weights is None
                  else weights[:, i, j])
            Q, R = np.linalg.qr(Xi * wv[:, None])
            qb = Q.T @ (Phi[:, i, j].imag * wv)
            self.blocks.append(("im", i, j, R, qb))
        self.sizes = [M + 1 if b[0] == "re" else M for b in self.blocks]

    def solve(self):
        """Unconstrained coefficient matrices, shape (M + 1, p, p)."""
        x = [np.linalg.lstsq(R, qb, rcond=None)[0]
             for _, _, _, R, qb in self.blocks]
        return self._unstack(np.concatenate(x))

    def solve_constrained(self, G, h):
        """Least squares subject to ``G x >= h``; None if infeasible."""
        x = self._lsi(np.asarray(G, dtype=float), np.asarray(h, dtype=float))
        return None if x is None else self._unstack(x)

    def _lsi(self, G, h):
        """:func:`coefficients._lsi` with the SVD of the block-diagonal R
        computed once per problem (each cutting-plane round reuses it)."""
        if getattr(self, "_svd", None) is None:
            # block by block: R is block diagonal, so is its SVD
            parts = []
            for b in self.blocks:
                U, sv, Vt = np.linalg.svd(b[3], full_matrices=False)
                parts.append((U, sv, Vt, b[4]))
            top = max(p[1][0] for p in parts if p[1].size)
            K_cols, c0 = [], []
            for U, sv, Vt, qb in parts:
                keep = sv > top * 1e-13
                K = Vt[keep].T / sv[keep]
                K_cols.append(K)
                c0.append(K @ (U[:, keep].T @ qb))
            self._svd = sla.block_diag(*K_cols), np.concatenate(c0)
        return _ldp(*self._svd, G, h)

    def constraint_rows(self, theta, V):
        """Rows g with ``g x = v^H Phi_hat(theta) v`` for each (theta, v).

        Parameters
        ----------
        theta : array_like, shape (L,)
        V : array_like, shape (L, p)
            Complex directions.
        """
        theta = np.asarray(theta, dtype=float).ravel()
        V = np.asarray(V, dtype=complex)
        Xr = regressor(self.basis, theta)
        Xi = imag_regressor(self.basis, theta)
        cols = []
        for kind, i, j, _, _ in self.blocks:
            w = np.conj(V[:, i]) * V[:, j]
            if kind == "re":
                f = w.real if i == j else 2.0 * w.real
                cols.append(Xr * f[:, None])
            else:
                cols.append(Xi * (-2.0 * w.imag)[:, None])
        return np.hstack(cols)

    def _unstack(self, x):
        M, p = len(self.basis), self.p
        c = np.zeros((M + 1, p, p))
        pos = 0
        for (kind, i, j, _, _), n in zip(self.blocks, self.sizes):
            v = x[pos:pos + n]
            pos += n
            if kind == "re":
                c[0, i, j] = c[0, j, i] = v[0]
                c[1:, i, j] += v[1:]
                if i != j:
                    c[1:, j, i] += v[1:]
            else:
                c[1:, i, j] += v
                c[1:, j, i] -= v
        return c
