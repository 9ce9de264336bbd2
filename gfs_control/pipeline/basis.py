"""Rational orthonormal bases with prescribed poles, eq. (21)-(23).

A basis is stored as a cascade of all-pass sections with orthogonal
realization matrices, one first-order section per real pole and one
second-order section per complex-conjugate pair.  The states of the cascade
are the real-valued basis functions B~_k: with ``x(z) = (zI - A)^{-1} B u(z)``
and ``A A^T + B B^T = I`` the controllability Gramian is the identity, which
is exactly orthonormality of the functions ``(zI - A)^{-1} B`` in L2 of the
unit circle.

Convention: poles are discrete-time poles in python-control's sense (z is the
forward shift, stable means inside the unit disc).  The paper writes its basis
as functions of the backward shift, ``B_k(z) = sqrt(1-|z_k|^2)/(1 - conj(z_k) z)
prod_{i<k} (z - z_i)/(1 - conj(z_i) z)``; with z replaced by 1/z this is
``sqrt(1-|p_k|^2)/(z - p_k) prod_{i<k} (1 - conj(p_i) z)/(z - p_i)`` with
``p_k = conj(z_k)``, the Takenaka-Malmquist functions below.  On the circle
the two only differ by complex conjugation, so ``Re B~_k(e^{j theta})``, which
is all the regressor (28) uses, is the same.
"""

import operator

import numpy as np
import scipy.linalg as sla
import control as ct

__all__ = [
    "OrthonormalBasis",
    "fir",
    "laguerre",
    "kautz",
    "takenaka_malmquist",
]


def _section(p):
    """All-pass section for pole p (real) or pair (p, conj p), orthogonal form.

    Returns real arrays (A, B, C, D) with ``[[A, B], [C, D]]`` orthogonal and
    transfer function ``prod (1 - conj(p) z) / (z - p)`` over the section's
    poles.
    """
    if p.imag == 0.0:
        a = p.real
        s = np.sqrt((1.0 - a) * (1.0 + a))
        return (np.array([[a]]), np.array([[s]]), np.array([[s]]),
                np.array([[-a]]))
    a, r2 = p.real, abs(p) ** 2
    # Controllable canonical form of (1 - conj(p) z)(1 - p z)/((z-p)(z-conj p))
    A = np.array([[2 * a, -r2], [1.0, 0.0]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[2 * a * (r2 - 1.0), 1.0 - r2 * r2]])
    D = np.array([[r2]])
    # Input-normalize: P = A P A^T + B B^T = L L^T, new state L^{-1} x.
    P = sla.solve_discrete_lyapunov(A, B @ B.T)
    L = np.linalg.cholesky(P)
    A = np.linalg.solve(L, A @ L)
    B = np.linalg.solve(L, B)
    C = C @ L
    return A, B, C, D


_KINDS = ("fir", "laguerre", "kautz", "takenaka_malmquist")


def _check_poles(poles):
    """Poles for :class:`OrthonormalBasis`: 1-D, inside the disc, pairs adjacent.

    Returns a complex array with each conjugate pair written positive
    imaginary part first, as the cascade expects.
    """
    try:
        p = np.asarray(poles, dtype=complex)
    except (TypeError, ValueError):
        raise ValueError(
            f"poles must be an array of complex numbers, got {poles!r}") from None
    if p.ndim != 1 or p.size == 0:
        raise ValueError(
            f"poles must be a non-empty 1-D array, got shape {p.shape}")
    for k, pk in enumerate(p):
        _check_pole_inside(pk, f"poles[{k}]")
    out = p.copy()
    k = 0
    while k < p.size:
        if p[k].imag == 0.0:
            k += 1
            continue
        if k + 1 == p.size or abs(p[k + 1] - p[k].conjugate()) > 1e-10:
            raise ValueError(
                f"complex pole poles[{k}]={p[k]} must be followed by its "
                f"conjugate, got {'nothing' if k + 1 == p.size else p[k + 1]}; "
                "gfs.takenaka_malmquist pairs poles given in any order")
        out[k] = complex(p[k].real, abs(p[k].imag))
        out[k + 1] = out[k].conjugate()
        k += 2
    return out


class OrthonormalBasis:
    """Real rational orthonormal basis with prescribed discrete-time poles.

    Build one with :func:`fir`, :func:`laguerre`, :func:`kautz` or
    :func:`takenaka_malmquist` rather than directly.

    Parameters
    ----------
    poles : array_like of complex, shape (M,)
        Discrete-time poles, ``|p| < 1``; each complex pole immediately
        followed by its conjugate.
    kind : str
        One of ``'fir'``, ``'laguerre'``, ``'kautz'``,
        ``'takenaka_malmquist'``.

    Raises
    ------
    ValueError
        If `poles` is empty or not 1-D, a pole is not finite or not inside
        the unit circle, or a complex pole is not followed by its conjugate.

    Attributes
    ----------
    poles : ndarray of complex, shape (M,)
        Poles of the basis functions in cascade order, conjugate pairs
        adjacent (positive imaginary part first).
    kind : str
        ``'fir'``, ``'laguerre'``, ``'kautz'`` or ``'takenaka_malmquist'``.
    sections : list of tuple
        ``(A, B, C, D)`` of each all-pass section, orthogonal realization.

    Notes
    -----
    ``len(basis)`` is the number M of basis functions (the constant function
    ``B_0 = 1`` is not counted).  The basis functions are the M outputs of
    :attr:`ss`.

    Examples
    --------
    >>> b = gfs.takenaka_malmquist([0.5, 0.1 + 0.2j, 0.1 - 0.2j])
    >>> isinstance(b, gfs.algorithm.OrthonormalBasis), len(b), b.kind
    (True, 3, 'takenaka_malmquist')
    """

    def __init__(self, poles, kind="takenaka_malmquist"):
        self.poles = _check_poles(poles)
        if kind not in _KINDS:
            raise ValueError(f"kind must be one of {_KINDS}, got {kind=!r}")
        self.kind = kind
        # One section per real pole or conjugate pair; reuse equal sections.
        cache, self.sections = {}, []
        k = 0
        while k < len(self.poles):
            p = self.poles[k]
            if p not in cache:
                cache[p] = _section(p)
            self.sections.append(cache[p])
            k += 1 if p.imag == 0.0 else 2
        self._ss = None

    def __len__(self):
        return len(self.poles)

    def __repr__(self):
        if self.kind == "fir":
            return f"fir({len(self)})"
        if self.kind in ("laguerre", "kautz"):
            p = self.poles[0]
            p = p.real if self.kind == "laguerre" else p
            return f"{self.kind}({p:.6g}, {len(self)})"
        return f"takenaka_malmquist(<{len(self)} poles>)"

    @property
    def is_fir(self):
        """True if every pole is at the origin (basis z^-1, ..., z^-M).

        Examples
        --------
        >>> gfs.fir(3).is_fir, gfs.laguerre(0.5, 3).is_fir
        (True, False)
        """
        return bool(np.all(self.poles == 0))

    @property
    def ss(self):
        """Discrete-time StateSpace, 1 input, M outputs: the basis functions.

        ``A A^T + B B^T = I``; ``C = I`` and ``D = 0`` so that output k is
        the state of the cascade that realizes B~_k.

        Examples
        --------
        >>> sys = gfs.laguerre(0.5, 3).ss
        >>> sys.ninputs, sys.noutputs, sys.dt
        (1, 3, True)
        """
        if self._ss is None:
            M = len(self)
            A = np.zeros((M, M))
            B = np.zeros((M, 1))
            Cy = np.zeros((1, M))  # output of the cascade so far: Cy x + Dy u
            Dy = 1.0
            i = 0
            for As, Bs, Cs, Ds in self.sections:
                k = As.shape[0]
                sl = slice(i, i + k)
                A[sl, :i] = Bs @ Cy[:, :i]
                A[sl, sl] = As
                B[sl] = Bs * Dy
                Cy[:, :i] = Ds * Cy[:, :i]
                Cy[:, sl] = Cs
                Dy = Ds[0, 0] * Dy
                i += k
            self._ss = ct.ss(A, B, np.eye(M), np.zeros((M, 1)), dt=True)
        return self._ss

    def freqresp(self, theta):
        """Basis functions on the unit circle, ``B~_k(exp(j theta))``.

        Evaluated section by section in O(N M) operations.

        Parameters
        ----------
        theta : array_like, shape (N,)
            Angles in rad.

        Returns
        -------
        values : ndarray of complex, shape (M, N)
            Row k-1 holds B~_k at the N points (python-control's order,
            outputs first).

        Examples
        --------
        >>> b = gfs.fir(2)
        >>> np.allclose(b.freqresp([0.3]).ravel(), np.exp(-1j * 0.3 * np.arange(1, 3)))
        True
        """
        z = np.exp(1j * np.asarray(theta, dtype=float).ravel())
        out = np.empty((len(self), z.size), dtype=complex)
        u = np.ones_like(z)  # input of the current section
        i = 0
        resolvents = {}  # sections repeat (Laguerre, Kautz): divide once
        secs = self.sections
        j = 0
        while j < len(secs):
            As, Bs, Cs, Ds = secs[j]
            key = id(As)
            if As.shape[0] == 1:
                # a run of identical first-order sections (Laguerre, FIR):
                # x_k = r u phi^(k-1) with the all-pass phi = D + C r
                run = 1
                while j + run < len(secs) and secs[j + run][0] is As:
                    run += 1
                r = Bs[0, 0] / (z - As[0, 0])
                phi = Ds[0, 0] + Cs[0, 0] * r
                np.multiply(r, u, out=out[i])
                for k in range(i + 1, i + run):  # one product per function
                    np.multiply(out[k - 1], phi, out=out[k])
                u = out[i + run - 1] * (phi / r)
                i += run
                j += run
                continue
            if key not in resolvents:
                (a11, a12), (a21, a22) = As
                b1, b2 = Bs[:, 0]
                det = (z - a11) * (z - a22) - a12 * a21
                resolvents[key] = (((z - a22) * b1 + a12 * b2) / det,
                                   (a21 * b1 + (z - a11) * b2) / det)
            r1, r2 = resolvents[key]
            x1, x2 = r1 * u, r2 * u
            out[i], out[i + 1] = x1, x2
            u = Cs[0, 0] * x1 + Cs[0, 1] * x2 + Ds[0, 0] * u
            i += 2
            j += 1
        return out


def _check_size(M):
    try:
        M = operator.index(M)
    except TypeError:
        raise ValueError(f"M must be a positive integer, got {M=!r}") from None
    if M < 1:
        raise ValueError(
            f"M must be a positive integer (basis of size >= 1), got {M=}")
    return M


def _check_pole_inside(p, name):
    if not np.isfinite(p) or abs(p) >= 1.0:
        raise ValueError(
            f"{name} must lie strictly inside the unit circle (a stable "
            f"discrete-time pole), got {name}={p} with |{name}|={abs(p):.6g}")


def fir(M):
    """FIR basis ``z^-1, ..., z^-M`` (all poles at the origin).

    The case of Section V of the paper; it admits the DFT estimator (34).

    Parameters
    ----------
    M : int
        Number of basis functions, ``M >= 1``.

    Returns
    -------
    OrthonormalBasis

    Examples
    --------
    >>> b = gfs.fir(126)
    >>> len(b), b.is_fir
    (126, True)
    """
    M = _check_size(M)
    return OrthonormalBasis(np.zeros(M), kind="fir")


def laguerre(pole, M):
    """Laguerre basis: one real pole repeated M times.

    ``B_k(z) = sqrt(1-a^2)/(z-a) ((1-a z)/(z-a))^(k-1)``; ``pole=0`` gives the
    FIR basis.

    Parameters
    ----------
    pole : float
        Real discrete-time pole, ``-1 < pole < 1``.  Use
        :func:`poles_to_discrete` to place it from a continuous-time pole.
    M : int
        Number of basis functions.

    Examples
    --------
    >>> b = gfs.laguerre(0.9, 4)
    >>> np.allclose(b.ss.poles(), 0.9)
    True
    """
    M = _check_size(M)
    p = complex(pole)
    if p.imag != 0.0:
        raise ValueError(
            f"pole of a Laguerre basis must be real, got {pole=}; "
            "use kautz() for a complex pair")
    _check_pole_inside(p, "pole")
    return OrthonormalBasis(np.full(M, p.real, dtype=complex), kind="laguerre")


def kautz(pole, M):
    """Kautz basis: one complex-conjugate pole pair repeated M/2 times.

    Parameters
    ----------
    pole : complex
        Discrete-time pole with nonzero imaginary part, ``|pole| < 1``; its
        conjugate is added.
    M : int
        Number of basis functions, even.

    Examples
    --------
    >>> b = gfs.kautz(0.5 + 0.5j, 4)
    >>> b.poles
    array([0.5+0.5j, 0.5-0.5j, 0.5+0.5j, 0.5-0.5j])
    """
    M = _check_size(M)
    p = complex(pole)
    if p.imag == 0.0:
        raise ValueError(
            f"pole of a Kautz basis must be complex, got {pole=}; "
            "use laguerre() for a real pole")
    if M % 2:
        raise ValueError(f"M of a Kautz basis must be even, got {M=}")
    _check_pole_inside(p, "pole")
    p = complex(p.real, abs(p.imag))
    return OrthonormalBasis(np.tile([p, p.conjugate()], M // 2), kind="kautz")


def takenaka_malmquist(poles):
    """General Takenaka-Malmquist (GOBF) basis with the given poles, eq. (21).

    Parameters
    ----------
    poles : array_like
        Discrete-time poles, each ``|p| < 1``; complex poles must come with
        their conjugates (in any order).  Repeated poles are allowed.

    Returns
    -------
    OrthonormalBasis

    Raises
    ------
    ValueError
        If `poles` is empty, a pole is on or outside the unit circle, or a
        complex pole has no conjugate.

    Examples
    --------
    >>> b = gfs.takenaka_malmquist([0.5, 0.2 - 0.3j, 0.2 + 0.3j])
    >>> b.poles
    array([0.5+0.j , 0.2+0.3j, 0.2-0.3j])
    """
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    if p.ndim != 1 or p.size == 0:
        raise ValueError(
            f"poles must be a non-empty 1-D sequence, got shape {p.shape}")
    for k, pk in enumerate(p):
        _check_pole_inside(pk, f"poles[{k}]")
    tol = 1e-10
    # Snap tiny imaginary parts and pair each complex pole with a conjugate.
    p = np.where(abs(p.imag) <= tol * np.maximum(1.0, abs(p)), p.real, p)
    used = np.zeros(p.size, dtype=bool)
    out = []
    for k, pk in enumerate(p):
        if used[k]:
            continue
        used[k] = True
        if pk.imag == 0.0:
            out.append(complex(pk.real))
            continue
        cand = [j for j in range(p.size)
                if not used[j] and abs(p[j] - pk.conjugate()) <= tol]
        if not cand:
            raise ValueError(
                f"complex pole poles[{k}]={pk} has no conjugate in poles; "
                "a real basis needs each complex pole with its conjugate")
        used[cand[0]] = True
        q = complex(pk.real, abs(pk.imag))
        out += [q, q.conjugate()]
    return OrthonormalBasis(np.array(out), kind="takenaka_malmquist")
