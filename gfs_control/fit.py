"""The entry point: Algorithm 3 from spectrum samples to a shaping filter.

``fit_spectrum`` runs the steps in order, each in its own module:
``omega -> theta`` (:mod:`.bilinear`), basis (:mod:`.basis`), coefficients
(:mod:`.coefficients`), summand (:mod:`.summand`), balanced truncation
(:mod:`.reduction`), positivity (:mod:`.positivity`), spectral factor
(:mod:`.factor`), and back to continuous time (:mod:`.bilinear`).
"""

import operator

import numpy as np
import control as ct

from .basis import OrthonormalBasis, fir
from .bilinear import omega_to_theta, d2c_bilinear, _check_lam
from .coefficients import lstsq_coefficients, dft_coefficients
from .summand import spectral_summand
from .reduction import hankel_singular_values, balanced_truncation
from .factor import spectral_factor
from .response import filter_spectrum, summand_spectrum

__all__ = ["SpectrumFit", "fit_spectrum", "shaping_filter", "default_lam"]

_METHODS = ("auto", "lstsq", "dft")


def _as_samples(omega, S):
    """Validate and sort the samples; returns (omega, real S)."""
    out = []
    for name, x in (("omega", omega), ("S", S)):
        try:
            a = np.asarray(x)
            a = a.astype(complex if np.iscomplexobj(a) else float)
        except (TypeError, ValueError):
            raise ValueError(
                f"{name} must be a 1-D array of numbers, got {type(x).__name__}"
            ) from None
        if a.ndim != 1:
            raise ValueError(
                f"{name} must be a 1-D array, got an array of shape {a.shape}")
        if a.size == 0:
            raise ValueError(f"{name} must not be empty")
        if not np.all(np.isfinite(a)):
            bad = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(
                f"{name} must be finite, found {a[bad]} at index {bad}")
        out.append(a)
    w, s = out
    if np.iscomplexobj(w):
        raise ValueError("omega must be real (angular frequencies in rad/unit)")
    if w.size != s.size:
        raise ValueError(
            f"omega and S must have the same length, got len(omega)={w.size} "
            f"and len(S)={s.size}")
    if np.any(w < 0):
        bad = int(np.flatnonzero(w < 0)[0])
        raise ValueError(
            f"omega must be non-negative (one-sided frequency samples), found "
            f"omega[{bad}]={w[bad]}")
    order = np.argsort(w, kind="stable")
    w, s = w[order], s[order].real  # eq. (7): the imaginary part is noise
    dup = np.flatnonzero(np.diff(w) == 0)
    if dup.size:
        raise ValueError(
            f"omega must not contain duplicates, found omega={w[dup[0]]} "
            "twice; average the samples first")
    if not np.any(s != 0):
        raise ValueError("S is zero everywhere: there is no spectrum to fit")
    return w, s


def default_lam(omega):
    """Default scaling of the bilinear map: the geometric mean of the band.

    ``lam = sqrt(omega_min * omega_max)`` over the positive frequencies, so
    that ``theta = 2 arctan(omega / lam)`` spreads a log-spaced band
    symmetrically about ``pi/2`` ("in the order of the bandwidth", Section
    III).

    Examples
    --------
    >>> gfs.default_lam([0.01, 1.0, 100.0])
    1.0
    """
    w = np.asarray(omega, dtype=float)
    w = w[w > 0]
    if w.size == 0:
        raise ValueError("omega has no positive frequency to set lam from")
    return float(np.sqrt(w.min() * w.max()))


def _default_order(hsv, rtol=1e-3, max_order=20):
    # Keep the Hankel singular values above rtol * the largest.
    return int(max(1, min(max_order, np.sum(hsv > rtol * hsv[0]))))


class SpectrumFit:
    """Result of :func:`fit_spectrum`.

    Attributes
    ----------
    G : control.TransferFunction
        Continuous-time shaping filter, stable and minimum phase;
        ``|G(j omega)|^2`` approximates the data.
    G_ss : control.StateSpace
        The same filter in state-space form (better conditioned than `G` for
        high orders).
    Gd : control.StateSpace
        Discrete-time spectral factor from (30)-(32), before the inverse
        bilinear map.
    H : control.StateSpace
        Full spectral summand (25), ``len(basis)`` states.
    H_reduced : control.StateSpace
        Balanced truncation of `H` to `order` states, the one factored.
    hsv : ndarray
        Hankel singular values of `H`, descending.
    coefficients : ndarray
        ``[c_0, ..., c_M]``.
    lam : float
        Scaling of the bilinear map.
    basis : OrthonormalBasis
    order : int
        Number of states of `Gd` (and of `G`).
    method : str
        ``'lstsq'`` or ``'dft'``, the estimator used.
    omega, S : ndarray
        The samples used (sorted; real part of S).
    theta : ndarray
        ``2 arctan(omega / lam)``.
    notes : list of str
        What the fit did beyond the plain algorithm.
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __repr__(self):
        err = self.error_db()
        return (f"<SpectrumFit order={self.order} lam={self.lam:.4g} "
                f"basis={self.basis!r} method={self.method!r} "
                f"max|err|={np.max(np.abs(err)):.3g} dB over "
                f"{len(self.omega)} samples>")

    def spectrum(self, omega=None):
        """Fitted spectrum ``|G(j omega)|^2`` (default: at the samples).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> bool(abs(fit.spectrum([0.0])[0] - 4.0) < 1e-3)
        True
        """
        return filter_spectrum(self.G_ss, self.omega if omega is None else omega)

    def summand_spectrum(self, omega=None, *, reduced=False):
        """Spectrum ``2 Re H(e^{j theta})`` of the (full or reduced) summand.

        This is the fit before factorization, eq. (24).
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        H = self.H_reduced if reduced else self.H
        return summand_spectrum(H, omega_to_theta(w, self.lam))

    def error_db(self, omega=None, S=None):
        """Error ``10 log10(|G|^2 / S)`` in dB (default: at the samples).

        Samples with ``S <= 0`` (noise) give NaN.
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        s = self.S if S is None else np.asarray(S, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return 10.0 * np.log10(self.spectrum(w) / np.where(s > 0, s, np.nan))


def fit_spectrum(omega, S, *, order=None, lam=None, basis=None, method="auto",
                 n_grid=None, interpolation="linear", s_pi=0.0):
    """Fit a stable, minimum-phase shaping filter to power spectrum samples.

    Akcay & Turkay's Algorithm 3: ``theta = 2 arctan(omega/lam)`` (27); the
    coefficients of the spectrum on a rational orthonormal basis by least
    squares (26) or inverse DFT (34); the spectral summand (25); balanced
    truncation to `order`; the Riccati factorization (30)-(32); and the
    inverse bilinear map (10).

    Parameters
    ----------
    omega : array_like, shape (N,)
        Angular frequencies (rad per unit), non-negative, distinct.
    S : array_like, shape (N,)
        Spectrum samples ``S(j omega) = |G(j omega)|^2``.  Complex samples
        are allowed (eq. 7): the imaginary part is treated as noise and only
        the real part is fitted; negative values from noise are allowed.
    order : int, optional
        Order of the filter.  Default: the number of Hankel singular values
        of the summand above 1e-3 times the largest (at most 20).
    lam : float, optional
        Scaling of the bilinear map.  Default :func:`default_lam`, the
        geometric mean of the positive frequencies.
    basis : OrthonormalBasis, optional
        Default ``fir(min(64, N // 2))``.
    method : {'auto', 'lstsq', 'dft'}
        Coefficient estimator.  ``'auto'`` is least squares.  ``'dft'``
        needs an FIR basis and follows Section V.
    n_grid, interpolation, s_pi
        Options of the DFT estimator (:func:`dft_coefficients`): grid
        half-length, ``'linear'`` or ``'cubic'``, value put at
        ``theta = pi`` (0 as in the paper).

    Returns
    -------
    SpectrumFit

    Raises
    ------
    ValueError
        For malformed input; the message names the argument.
    NotPositiveRealError
        If the reduced summand is not strictly positive real.

    See Also
    --------
    shaping_filter

    Examples
    --------
    A first-order filter ``G0 = (s + 2)/(s + 1)`` recovered from its spectrum:

    >>> w = np.logspace(-2, 2, 50)
    >>> G0 = ct.tf([1, 2], [1, 1])
    >>> S = gfs.filter_spectrum(G0, w)
    >>> p = gfs.poles_to_discrete(ct.poles(G0), lam=1.0)
    >>> fit = gfs.fit_spectrum(w, S, order=1, lam=1.0,
    ...                        basis=gfs.takenaka_malmquist(p))
    >>> np.allclose(fit.G.poles(), -1.0)
    True
    """
    w, s = _as_samples(omega, S)
    lam = default_lam(w) if lam is None else _check_lam(lam)
    if basis is None:
        basis = fir(max(1, min(64, w.size // 2)))
    elif not isinstance(basis, OrthonormalBasis):
        raise ValueError(
            f"basis must be an OrthonormalBasis (gfs.fir, gfs.laguerre, "
            f"gfs.kautz, gfs.takenaka_malmquist), got {type(basis).__name__}")
    if order is not None:
        try:
            order = operator.index(order)
        except TypeError:
            raise ValueError(f"order must be an integer, got {order=!r}") from None
        if order < 1:
            raise ValueError(f"order must be a positive integer, got {order=}")
        if order > len(basis):
            raise ValueError(
                f"order must not exceed the basis size M={len(basis)}, "
                f"got {order=}")
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method=!r}")
    if method == "dft" and not basis.is_fir:
        raise ValueError(
            f"method='dft' needs an FIR basis (gfs.fir(M)), got basis={basis!r}")
    method = "lstsq" if method == "auto" else method

    theta = omega_to_theta(w, lam)
    if method == "lstsq":
        c = lstsq_coefficients(basis, theta, s)
    else:
        c = dft_coefficients(theta, s, len(basis), n_grid=n_grid,
                             kind=interpolation, s_pi=s_pi)
    H = spectral_summand(basis, c)
    hsv = hankel_singular_values(H, input_normal=True)
    notes = []
    if order is None:
        order = _default_order(hsv)
        notes.append(f"order {order} chosen from the Hankel singular values")
    rank = int(np.sum(hsv > hsv[0] * 1e3 * np.finfo(float).eps * len(hsv)))
    if order > rank:
        notes.append(f"order {order} lowered to {rank}, the numerical rank of "
                     "the summand")
        order = rank
    Hr = H if order == len(basis) else balanced_truncation(
        H, order, input_normal=True)
    Gd = spectral_factor(Hr)
    G_ss = d2c_bilinear(Gd, lam)
    return SpectrumFit(G=ct.tf(G_ss), G_ss=G_ss, Gd=Gd, H=H, H_reduced=Hr,
                       hsv=hsv, coefficients=c, lam=lam, basis=basis,
                       order=order, method=method, omega=w, S=s, theta=theta,
                       notes=notes)


def shaping_filter(omega, S, **kwargs):
    """Shaping filter G(s) for spectrum samples: ``fit_spectrum(...).G``.

    Examples
    --------
    >>> w = np.logspace(-1, 1, 40)
    >>> G = gfs.shaping_filter(w, (4 + w**2) / (1 + w**2), order=1)
    >>> isinstance(G, ct.TransferFunction), G.isctime()
    (True, True)
    """
    return fit_spectrum(omega, S, **kwargs).G
