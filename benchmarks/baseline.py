"""Algorithm 3 as a plain composition of python-control pieces.

The same fit as ``gfs.fit_spectrum(omega, S, order=r, lam=lam,
basis=basis, method='lstsq')`` assembled the way a user would without the
package's own numerics: python-control's frequency response of ``basis.ss``
for the regressor (28), ``numpy.linalg.lstsq`` for (26), ``ct.balred``
through the continuous-time route (the discrete summand mapped with
``gfs.algorithm.d2c_bilinear``, truncated, mapped back with ``gfs.algorithm.c2d_bilinear``;
``balred`` itself only knows continuous time), and ``ct.dare`` for the
Riccati equation (30) with (31)-(32).  No positivity test on the circle:
a failing ``dare`` is the only sign of a non-positive-real summand.
"""

import numpy as np
import control as ct

import gfs_control as gfs

__all__ = ["plain_composition"]


def plain_composition(omega, S, order, lam, basis):
    """Shaping filter by Algorithm 3 from python-control building blocks.

    Returns a continuous-time ``control.StateSpace``.
    """
    theta = gfs.algorithm.omega_to_theta(omega, lam)
    B = basis.ss.frequency_response(theta).complex[:, 0, :]   # (M, N)
    Theta = np.column_stack([np.ones(theta.size), 2.0 * B.real.T])
    c, *_ = np.linalg.lstsq(Theta, S, rcond=None)
    H = ct.ss(basis.ss.A, basis.ss.B, c[None, 1:], c[0] / 2.0, dt=True)
    Hc = ct.balred(gfs.algorithm.d2c_bilinear(H, lam), order)
    Hr = gfs.algorithm.c2d_bilinear(Hc, lam)
    A, F, C = (np.asarray(m, dtype=float) for m in (Hr.A, Hr.B, Hr.C))
    E = 2.0 * float(np.asarray(Hr.D).item())
    X, _, _ = ct.dare(A.T, C.T, np.zeros_like(A), E, S=F)
    P = -X
    Re = E - float((C @ P @ C.T).item())
    Bh = (F - A @ P @ C.T) / np.sqrt(Re)
    Gd = ct.ss(A, Bh, C, np.sqrt(Re), dt=True)
    return gfs.algorithm.d2c_bilinear(Gd, lam)
