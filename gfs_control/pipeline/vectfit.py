"""Vector fitting of a power spectrum as a rational function of omega^2.

``|G(j omega)|^2 = N(x) / D(x)`` with ``x = omega^2`` is fitted by the
Sanathanan-Koerner iteration in the form of vector fitting (B. Gustavsen and
A. Semlyen, "Rational approximation of frequency domain responses by vector
fitting", IEEE Trans. Power Delivery 14(3):1052-1061, 1999): ``N / D`` is
written in real partial fractions over the current poles ``q`` in ``x``
(``q = -p^2`` for a pole ``p`` of G), one linear least-squares problem gives
the residues of ``N / D_prev`` and of ``sigma = D / D_prev``, the zeros of
``sigma`` are the next poles, and a second one gives the residues with those
poles.  The weights divide by S (relative error) and by the factor
``c = ln rho / (rho - 1)`` of the last fit ``rho = fit / S``, so that the
iteration minimizes the log (dB) error.  A relative degree ``r >= 2`` is
imposed by moment constraints (the expansion at infinity starts at
``x^-r``).  The spectral factor follows from the roots in ``x``: each maps to
``s = -sqrt(-x)`` in the left half-plane.

Examples
--------
>>> from gfs_control.pipeline.vectfit import vector_fit
>>> w = np.logspace(-1, 1, 80)
>>> S = gfs.filter_spectrum(ct.tf([1, 3], [1, 1.2, 4]), w)
>>> vf = vector_fit(w, np.log(S), np.ones(w.size), [-1.0], [-0.5, -5.0])
>>> bool(np.allclose(sorted(vf.poles.imag), [-np.sqrt(3.64), np.sqrt(3.64)]))
True
>>> round(vf.gain, 9), round(float(vf.zeros[0].real), 9)
(1.0, -3.0)
"""

import numpy as np
import scipy.linalg as sla

__all__ = ["VectorFit", "vector_fit"]


class VectorFit:
    """Result of :func:`vector_fit`.

    Attributes
    ----------
    zeros, poles : ndarray
        Of the spectral factor, in the open left half-plane.
    gain : float
        Of the factor, ``k prod(s - z) / prod(s - p)``, set by the weighted
        mean log error.
    rms_db : float
        Weighted RMS dB error of ``N / D`` at the samples.
    iterations : int
    """

    def __init__(self, zeros, poles, gain, rms_db, iterations):
        self.zeros, self.poles, self.gain = zeros, poles, gain
        self.rms_db, self.iterations = rms_db, iterations

    def __repr__(self):
        return (f"VectorFit(poles={self.poles.size}, zeros={self.zeros.size},"
                f" rms_db={self.rms_db:.4g}, iterations={self.iterations})")


def _pairs_sorted(q):
    """Real roots first, then conjugate pairs (upper half first)."""
    q = np.asarray(q, dtype=complex)
    tol = 1e-12 * np.maximum(np.abs(q), 1e-300)
    real = q[np.abs(q.imag) <= tol].real
    up = q[q.imag > tol]
    out = np.empty(real.size + 2 * up.size, dtype=complex)
    out[:real.size] = real
    out[real.size::2] = up
    out[real.size + 1::2] = np.conj(up)
    return out


def _partial_fractions(x, q):
    """Real partial-fraction columns over the roots `q` (sorted by
    :func:`_pairs_sorted`), and the real ``(A, b)`` whose ``(x I - A)^-1 b``
    they are."""
    n = q.size
    nr = int(np.count_nonzero(q.imag == 0))
    A = np.zeros((n, n))
    b = np.zeros(n)
    Phi = np.empty((x.size, n))
    qr = q[:nr].real
    Phi[:, :nr] = 1.0 / (x[:, None] - qr[None, :])
    A[np.arange(nr), np.arange(nr)] = qr
    b[:nr] = 1.0
    qc = q[nr::2]
    if qc.size:
        f = 1.0 / (x[:, None] - qc[None, :])
        i = nr + 2 * np.arange(qc.size)
        Phi[:, i] = 2.0 * f.real
        Phi[:, i + 1] = -2.0 * f.imag
        A[i, i] = A[i + 1, i + 1] = qc.real
        A[i, i + 1] = qc.imag
        A[i + 1, i] = -qc.imag
        b[i] = 2.0
    return Phi, A, b


def _moments(A, b, k):
    """Rows ``A^j b``, ``j < k``: the coefficients of ``x^-(j+1)`` at
    infinity of the partial fractions, each row scaled to unit max."""
    rows, v = [], b.copy()
    for _ in range(k):
        rows.append(v)
        v = A @ v
    C = np.array(rows)
    return C / np.abs(C).max(axis=1, keepdims=True)


def _left_roots(qx):
    """Roots in x to roots in s, ``s = -sqrt(-x)`` (a root on the positive
    x axis, a zero crossing inside the band, is mirrored first)."""
    qx = np.asarray(qx, dtype=complex)
    on = (np.abs(qx.imag) <= 1e-9 * np.abs(qx)) & (qx.real > 0)
    return -np.sqrt(-np.where(on, -qx.real, qx) + 0j)


def _solve(M, rhs):
    return np.linalg.lstsq(M, rhs, rcond=None)[0]


def vector_fit(w, log_samples, weights, zeros, poles, *, iterations=8,
               tol=1e-4):
    """Fit ``N(omega^2) / D(omega^2)`` to samples of a spectrum.

    Parameters
    ----------
    w, log_samples, weights : array_like
        Frequencies (``>= 0``), ``ln S`` there and least-squares weights.
    zeros, poles : array_like
        Starting roots in s, in the left half-plane: their number sets the
        degrees (numerator ``zeros.size``, denominator ``poles.size``),
        their squares the starting poles in x.
    iterations : int
        Most pole relocations.
    tol : float
        Stop once the weighted RMS log error changes by less than this
        fraction.

    Returns
    -------
    VectorFit or None
        The iterate with the smallest weighted RMS error, as a spectral
        factor; None where no iterate is positive at every sample or the
        numerator degree cannot be kept.
    """
    w = np.asarray(w, dtype=float)
    ls = np.asarray(log_samples, dtype=float)
    wt = np.asarray(weights, dtype=float)
    zeros = np.asarray(zeros, dtype=complex)
    poles = np.asarray(poles, dtype=complex)
    nz, rd = zeros.size, poles.size - zeros.size
    if poles.size == 0 or rd < 0 or w.size < 2 * poles.size + 1:
        return None
    x = w * w
    xs = float(np.exp(np.mean(np.log(x[x > 0]))))   # scale of x
    x = x / xs
    S = np.exp(ls - ls.max())
    q = _pairs_sorted(-poles ** 2 / xs)
    c = np.ones(x.size)
    ones = np.ones(x.size)
    best, prev = None, np.inf
    for it in range(1, iterations + 1):
        Phi, A, b = _partial_fractions(x, q)
        An = np.column_stack((Phi, ones)) if rd == 0 else Phi
        M = np.hstack((An * (wt * c / S)[:, None], -Phi * (wt * c)[:, None]))
        rhs = wt * c
        if rd >= 2:
            C = _moments(A, b, rd - 1)
            M = np.vstack((M, 1e6 * np.hstack((C, np.zeros(C.shape)))))
            rhs = np.concatenate((rhs, np.zeros(C.shape[0])))
        with np.errstate(all="ignore"):
            sol = _solve(M, rhs)
            if not np.all(np.isfinite(sol)):
                break
            qn = np.linalg.eigvals(A - np.outer(b, sol[An.shape[1]:]))
        qn = np.where(np.abs(qn.imag) <= 1e-10 * np.abs(qn), qn.real, qn)
        on = (qn.imag == 0) & (qn.real > 0)      # a pole inside the band
        q = _pairs_sorted(np.where(on, -qn.real, qn))
        if not np.all(np.isfinite(q)) or np.any(q == 0):
            break
        Phi, A, b = _partial_fractions(x, q)
        An = np.column_stack((Phi, ones)) if rd == 0 else Phi
        Mn = An * (wt * c / S)[:, None]
        rn = wt * c
        if rd >= 2:
            C = _moments(A, b, rd - 1)
            Mn = np.vstack((Mn, 1e6 * C))
            rn = np.concatenate((rn, np.zeros(C.shape[0])))
        with np.errstate(all="ignore"):
            res = _solve(Mn, rn)
        fit = An @ res
        if not (np.all(np.isfinite(fit)) and np.all(fit > 0)):
            break
        rho = fit / S
        e = np.log(rho)
        dev = rho - 1.0
        small = np.abs(dev) < 1e-8
        c = np.where(small, 1.0, e / np.where(small, 1.0, dev))
        rms = float(np.sqrt(np.average(e * e, weights=wt * wt)))
        if best is None or rms < best[0]:
            best = (rms, q, A, b, res, it)
        if abs(prev - rms) <= tol * max(rms, 1e-12):
            break
        prev = rms
    if best is None:
        return None
    rms, q, A, b, res, it = best
    num = res[:A.shape[0]]
    with np.errstate(all="ignore"):
        if rd == 0:
            if res[-1] <= 0:
                return None
            zx = np.linalg.eigvals(A - np.outer(b, num) / res[-1])
        else:   # zeros of the system (A, b, num, 0): a generalized eigenproblem
            n = A.shape[0]
            Mz = np.block([[A, b[:, None]], [num[None, :], np.zeros((1, 1))]])
            Ez = np.zeros_like(Mz)
            Ez[:n, :n] = np.eye(n)
            zz = sla.eigvals(Mz, Ez, check_finite=False)
            zz = zz[np.isfinite(zz)]
            zx = zz[np.argsort(np.abs(zz))][:nz]
    if zx.size != nz or not np.all(np.isfinite(zx)):
        return None
    z, p = _left_roots(zx * xs), _left_roots(q * xs)
    jw = 1j * w[:, None]
    lg = (np.sum(np.log(np.abs(jw - z[None, :]) ** 2), axis=1)
          - np.sum(np.log(np.abs(jw - p[None, :]) ** 2), axis=1))
    k = float(np.exp(0.5 * np.average(ls - lg, weights=wt * wt)))
    return VectorFit(z, p, k, rms * 10.0 / np.log(10.0), it)
