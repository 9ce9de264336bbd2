"""Generalized Fourier coefficients of a p x p spectral density matrix.

The summand ``H(z) = C_0/2 + sum_k C_k B~_k(z)`` has real p x p coefficient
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

from .coefficients import _ldp, _triangular_lstsq, regressor

__all__ = ["imag_regressor", "MatrixLstsq", "matrix_spectrum_from_coefficients"]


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


def matrix_spectrum_from_coefficients(basis, coefficients, theta):
    """``Phi(theta) = H + H^H`` of the summand with matrices ``C_k``, (N, p, p).

    Examples
    --------
    >>> C = np.array([np.eye(2), [[0.0, 0.5], [0.0, 0.0]]])
    >>> Phi = gfs.algorithm.matrix_spectrum_from_coefficients(gfs.fir(1), C, [0.0])
    >>> Phi[0].real
    array([[1. , 0.5],
           [0.5, 1. ]])
    """
    c = np.asarray(coefficients, dtype=float)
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
    >>> Phi = gfs.algorithm.matrix_spectrum_from_coefficients(gfs.fir(1), C, th)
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
