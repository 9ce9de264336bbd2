"""The spectral summand H of eq. (25) as a discrete-time state-space model.

``H(z) = c_0/2 + sum_k c_k B~_k(z)`` shares the states of the basis: with the
basis realized as ``x = (zI - A)^{-1} B u``, H is ``(A, B, c[1:], c_0/2)``, in
the paper's notation ``(A, F, C, E/2)``.  Its spectrum is
``S(theta) = H(z) + H(1/z) = 2 Re H(e^{j theta})`` (24).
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
    coefficients : array_like, shape (M + 1,)
        ``[c_0, ..., c_M]`` from :func:`lstsq_coefficients` or
        :func:`dft_coefficients`.

    Returns
    -------
    H : control.StateSpace
        Discrete-time (``dt=True``) SISO model with the basis' A and B.

    Examples
    --------
    >>> H = gfs.spectral_summand(gfs.fir(1), [2.0, 0.5])   # S = 2 + cos(theta)
    >>> np.allclose(gfs.summand_spectrum(H, [0, np.pi]), [3, 1])
    True
    """
    c = np.asarray(coefficients, dtype=float).ravel()
    if c.size != len(basis) + 1:
        raise ValueError(
            f"coefficients must have M + 1 = {len(basis) + 1} entries for "
            f"this basis, got {c.size}")
    sys = basis.ss
    return ct.ss(sys.A, sys.B, c[None, 1:], [[c[0] / 2.0]], dt=True)
