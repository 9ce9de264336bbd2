"""The spectral summand H of eq. (25) as a discrete-time state-space model.

``H(z) = c_0/2 + sum_k c_k B~_k(z)`` shares the states of the basis: with the
basis realized as ``x = (zI - A)^{-1} B u``, H is ``(A, B, c[1:], c_0/2)``, in
the paper's notation ``(A, F, C, E/2)``.  Its spectrum is
``S(theta) = H(z) + H(1/z) = 2 Re H(e^{j theta})`` (24).

For a p x p spectrum the coefficients are real p x p matrices ``C_k`` with
the same scalar basis in every entry, ``H(z) = C_0/2 + sum_k C_k B~_k(z)``,
realized on ``A kron I_p`` (still input normal), and
``Phi(theta) = H(e^{j theta}) + H(e^{j theta})^H``.
"""

import numpy as np
import control as ct

__all__ = ["spectral_summand"]


def spectral_summand(basis, coefficients):
    """Spectral summand ``H(z) = c_0/2 + sum_k c_k B~_k(z)``, eq. (25).

    Parameters
    ----------
    basis : OrthonormalBasis
        Basis of size M.
    coefficients : array_like, shape (M + 1,) or (M + 1, p, p)
        ``[c_0, ..., c_M]`` from :func:`lstsq_coefficients` or
        :func:`dft_coefficients`; or real p x p matrices ``[C_0, ..., C_M]``
        (``C_0`` symmetric) for a p x p spectrum.

    Returns
    -------
    H : control.StateSpace
        Discrete-time (``dt=True``) model with the basis' A and B (SISO), or
        ``(A kron I_p, B kron I_p, [C_1 ... C_M], C_0/2)`` (p x p), whose
        spectrum is ``H(e^{j theta}) + H(e^{j theta})^H``.

    Examples
    --------
    >>> H = gfs.algorithm.spectral_summand(gfs.fir(1), [2.0, 0.5])   # S = 2 + cos(theta)
    >>> np.allclose(gfs.algorithm.summand_spectrum(H, [0, np.pi]), [3, 1])
    True
    >>> C = np.array([np.eye(2), [[0.0, 0.3], [0.0, 0.0]]])
    >>> H2 = gfs.algorithm.spectral_summand(gfs.fir(1), C)
    >>> H2.ninputs, H2.noutputs, H2.nstates
    (2, 2, 2)
    """
    c = np.asarray(coefficients, dtype=float)
    if c.ndim == 3:
        return _matrix_summand(basis, c)
    c = c.ravel()
    if c.size != len(basis) + 1:
        raise ValueError(
            f"coefficients must have M + 1 = {len(basis) + 1} entries for "
            f"this basis, got {c.size}")
    sys = basis.ss
    return ct.ss(sys.A, sys.B, c[None, 1:], [[c[0] / 2.0]], dt=True)


def _matrix_summand(basis, c):
    M, p = len(basis), c.shape[1]
    if c.shape != (M + 1, p, p):
        raise ValueError(
            f"coefficients must have shape (M + 1, p, p) = ({M + 1}, p, p) "
            f"for this basis, got {c.shape}")
    sys = basis.ss
    eye = np.eye(p)
    A = np.kron(np.asarray(sys.A, dtype=float), eye)
    B = np.kron(np.asarray(sys.B, dtype=float), eye)
    # state block k (p states) is B~_k(z) u: C = [C_1 ... C_M]
    C = np.concatenate(list(c[1:]), axis=1) if M else np.zeros((p, 0))
    D = (c[0] + c[0].T) / 4.0  # C_0/2, symmetrized (only its symmetric part acts)
    return ct.ss(A, B, C, D, dt=True)
