"""A rational fit of clean samples in ``x = omega^2``: a start for the search.

A spectrum ``S = |G(j omega)|^2`` of a rational filter with n poles and
relative degree r is a rational function of ``x = omega^2``,
``S(x) = P(x) / Q(x)`` with ``deg Q = n`` and ``deg P = n - r``.  Its
coefficients solve the linearized problem ``P(x_k) - S_k Q(x_k) = 0``
exactly, whatever the sampling, so a resonance narrower than the sample
spacing, which the orthonormal-basis estimate of a fixed basis resolves
only slowly, is recovered exactly.  :func:`rational_start` solves it by
Sanathanan-Koerner iterations (each a weighted linear least-squares problem
with the previous denominator as weight, so that the error minimized is the
relative one) and factors the result: a root ``x_0`` of Q is a pole pair
``s^2 = -x_0``, the stable one kept, and likewise the zeros from P.  The
candidate it returns is scored like every other start (:class:`Scorer`);
it is used only where it scores better.
"""

import numpy as np

from .score import Roots

__all__ = ["rational_start"]

#: Sanathanan-Koerner iterations.
SK_ITERATIONS = 8


def _stable_roots(coefficients):
    """Roots ``s`` with ``s^2 = -x_k`` and ``Re s < 0`` for the roots
    ``x_k`` of a polynomial in x (highest power first); None if one lies on
    the imaginary axis (``x_k`` real and positive)."""
    if coefficients.size < 2:
        return np.zeros(0, dtype=complex)
    x = np.roots(coefficients)
    s = -np.sqrt(-x.astype(complex))
    if not np.all(np.isfinite(s)) or np.any(s.real >= -1e-12 * np.abs(s)):
        return None
    # conjugates paired exactly (np.roots gives them to rounding)
    s = np.where(np.abs(s.imag) <= 1e-12 * np.abs(s), s.real, s)
    return s


def rational_start(omega, S, n, r):
    """A stable, minimum-phase filter with n poles and n - r zeros whose
    ``|G|^2`` fits the samples as a rational function of ``omega^2``.

    Parameters
    ----------
    omega, S : array_like
        Samples (those with ``S > 0`` are used); ``omega^2`` is scaled
        to its geometric mean inside.
    n, r : int
        Number of poles and relative degree, ``0 <= r <= n``.

    Returns
    -------
    Roots or None
        Unit gain (the caller's measure sets it, :meth:`Scorer.fit_gain`);
        None if the fit has a pole or zero on the imaginary axis, or too
        few samples.

    Examples
    --------
    A resonance of damping 7.5e-4 between samples spaced 2e-3 apart:

    >>> w = np.logspace(-0.5, 1, 1500)
    >>> S = gfs.filter_spectrum(ct.tf([2], [1, 3e-3, 4]), w)
    >>> from gfs_control._rational import rational_start
    >>> r = rational_start(w, S, 2, 2)
    >>> bool(np.allclose(np.sort_complex(r.poles),
    ...                  np.sort_complex(np.roots([1, 3e-3, 4])), rtol=1e-9))
    True
    """
    w = np.asarray(omega, dtype=float)
    s = np.asarray(S, dtype=float)
    ok = (s > 0) & np.isfinite(s)
    w, s = w[ok], s[ok]
    m = n - r
    if n < 1 or m < 0 or w.size < n + m + 2:
        return None
    x = w * w
    xc = float(np.sqrt(x.min() * x.max())) or 1.0   # x near 1 mid-band
    xs = x / xc
    Vq = np.vander(xs, n + 1, increasing=True)       # Q monic: q_n = 1
    Vp = np.vander(xs, m + 1, increasing=True)
    q = np.zeros(n + 1)
    q[n] = 1.0
    q_prev = np.ones(w.size)
    with np.errstate(all="ignore"):
        for _ in range(SK_ITERATIONS):
            # (P - S Q) / (S Q_prev): the relative error, linear in P and Q
            d = 1.0 / (s * q_prev)
            A = np.hstack([Vp * d[:, None], -(Vq[:, :n] * (s * d)[:, None])])
            b = s * d * xs ** n
            scale = np.linalg.norm(A, axis=0)
            scale[scale == 0] = 1.0
            sol = np.linalg.lstsq(A / scale, b, rcond=None)[0] / scale
            if not np.all(np.isfinite(sol)):
                return None
            p, q[:n] = sol[:m + 1], sol[m + 1:]
            q_new = Vq @ q
            if np.any(q_new <= 0) or np.any(Vp @ p <= 0):
                return None
            q_prev = q_new
    poles = _stable_roots(q[::-1])
    zeros = _stable_roots(p[::-1]) if m else np.zeros(0, dtype=complex)
    if poles is None or zeros is None:
        return None
    # back from x / xc to x = omega^2: roots scale by sqrt(xc)
    return Roots(zeros * np.sqrt(xc), poles * np.sqrt(xc), 1.0)
