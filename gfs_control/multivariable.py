"""Multivariable spectra: a p x p density matrix to a p x p shaping filter.

``fit_matrix_spectrum(omega, Phi)`` fits a stable, minimum-phase p x p
``G(s)`` with ``G(j omega) G(j omega)^H = Phi(omega)``: driven by p
independent white noises, its outputs have the auto- and cross-spectra
``Phi``.  The stages are those of the SISO fit with matrix coefficients
(refs. [5], [7], [20] of the paper give the multivariable theory):

1. ``theta = 2 arctan(omega / lam)`` (27); every channel scaled by a
   constant, and, for a channel falling like ``omega^(-2 r_i)`` at the top of
   the band, divided by ``W_i = (lam/(s + lam))^(r_i)``:
   ``Phi_ij / (W_i conj(W_j))`` is fitted (:mod:`gfs_control.pipeline.prior`).
   When ``Phi(inf)`` (extrapolated) is singular and no channel spans its
   null space (relative degrees mixed across a row), the channels are first
   rotated by its eigenvectors ``V``, constant and orthogonal, so that the
   rotated channels fall off one by one (``G = K V diag(W) G_hat``).
   Entries of a channel whose auto-spectrum is 0 at a sample carry no
   weight there.
2. One scalar orthonormal basis in every entry (:func:`default_basis`, plus
   a pair at each resonance of each auto-spectrum).
3. Real p x p coefficient matrices by least squares on the real and
   imaginary parts of the entries (:class:`MatrixLstsq`), each entry
   weighted by ``1/sqrt(S_ii S_jj)`` (relative error of the autos, absolute
   error of the coherency).
4. The exact p x p positive-real test on the whole circle
   (:func:`spectrum_minimum`) and, where it fails, least squares
   under ``Phi_hat >= Phi/10`` by cutting planes, or a lift
   (:func:`enforce_positive_real`).
5. The Riccati factor (30)-(32) with matrix ``R = D + D^T``
   (:func:`spectral_factor`), mapped to continuous time, then balanced
   stochastic truncation (:func:`stochastic_truncation`), which keeps
   stability and every transmission zero in the open left half-plane.
6. Generalized-orthonormal-basis steps: the reduced model's poles join the
   basis and the fit is repeated while it gets closer to the data.
7. The channel priors multiplied back (``G = K V diag(W) G_hat``); a detected
   relative degree keeps the order (row ``W_i G_hat_i`` refitted on the
   states of ``G_hat``, exact when ``G_hat = W^{-1} G0``).

Convention: ``Phi_ij = sum_k G_ik conj(G_jk)``; from time series,
``Phi[:, i, j] = scipy.signal.csd(x[j], x[i])`` (scipy conjugates its first
argument).
"""

import warnings
from dataclasses import replace

import numpy as np
import control as ct
from scipy.ndimage import median_filter

from .pipeline.basis import OrthonormalBasis, takenaka_malmquist
from .pipeline.bilinear import (omega_to_theta, theta_to_omega, d2c_bilinear,
                       poles_to_discrete, _check_lam)
from .pipeline.band import band_check
from .pipeline.coefficients import (MatrixLstsq, dft_grid_size, dft_weights,
                                    uniform_grid_samples)
from ._blas import single_blas_thread
from .exceptions import FitWarning, NotPositiveRealError
from .pipeline.factor import spectral_factor
from .pipeline.placement import default_basis, find_resonances
from .pipeline.positivity import (PositiveRealFit, enforce_positive_real,
                                  is_positive_real, spectrum_minimum,
                                  _sampled_minimum)
from .pipeline.prior import check_prior, decay_prior, relative_degree
from .pipeline.reduction import _ct_balance, _project, _stochastic_balance
from .pipeline.response import band_power, ss_response, summand_spectrum
from .result import PLOTTERS, SpectrumFit, _band_edges
from .pipeline.samples import extend_below, prepare_samples
from .pipeline.stages import _integer, _one_of, _real
from .pipeline.summand import spectral_summand

__all__ = ["MatrixSpectrumFit", "fit_matrix_spectrum", "matrix_filter_spectrum",
           "coherence_of"]

_FLOOR = 0.1   # positivity floor: Phi_hat >= Phi / 10 (SISO: -10 dB)
# A score this small (a thousandth of tol_db and tol_coherence) ends the
# search among alternatives: the other starting basis, or the cascade beside
# the rows, is not tried (each costs more than the fit found; it could gain
# only below this)
_ENOUGH = 1e-3
# A degree whose candidates from the first starting basis score above this
# (ten times the tolerances) is not searched with the denser basis: where
# that basis won on the benchmark it gained at most 5x (1.29 -> 0.276)
_FAR = 10.0
# A score this small (a millionth of the tolerances) is an exact fit: the
# relocation steps stop (exact fits level off at 1e-7 - 1e-6 by rounding)
_EXACT = 1e-6
_POSITIVITY = ("auto", "constrained", "lift", "raise")
_METHODS = ("auto", "lstsq", "dft")
_WEIGHTING = ("auto", "relative", "absolute")
_EXTRAPOLATION = ("auto", "flat", "free")


def matrix_filter_spectrum(G, omega):
    """Output spectrum ``G(j omega) G(j omega)^H`` of a p x m filter, (N, p, p).

    For a discrete-time `G` the values at ``e^{j omega}`` are returned.

    Examples
    --------
    >>> G = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [2.0]], [[0.0, 1.0], [1.0, 0.0]])
    >>> Phi = gfs.algorithm.matrix_filter_spectrum(G, [0.0])
    >>> Phi[0].real          # G(0) = [[1, 1], [3, 0]]
    array([[2., 3.],
           [3., 9.]])
    """
    w = np.asarray(omega, dtype=float).ravel()
    pts = np.exp(1j * w) if ct.isdtime(G, strict=True) else 1j * w
    F = ss_response(G, pts, squeeze=False)
    return F @ np.conj(np.swapaxes(F, 1, 2))


def coherence_of(Phi):
    """Magnitude-squared coherence ``|Phi_ij|^2 / (Phi_ii Phi_jj)``, (N, p, p).

    The definition of ``scipy.signal.coherence``; 1 on the diagonal.

    Examples
    --------
    >>> Phi = np.array([[[4.0, 1.0], [1.0, 1.0]]])
    >>> gfs.algorithm.coherence_of(Phi)[0]
    array([[1.  , 0.25],
           [0.25, 1.  ]])
    """
    Phi = np.asarray(Phi)
    d = np.real(np.diagonal(Phi, axis1=1, axis2=2))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.abs(Phi) ** 2 / (d[:, :, None] * d[:, None, :])


def _coherency(Phi):
    d = np.sqrt(np.abs(np.real(np.diagonal(Phi, axis1=1, axis2=2))))
    with np.errstate(divide="ignore", invalid="ignore"):
        return Phi / (d[:, :, None] * d[:, None, :])


class MatrixSpectrumFit(SpectrumFit):
    """Result of :func:`fit_matrix_spectrum`: a :class:`SpectrumFit` whose
    filter is p x p.

    What applies to a p x p filter is as in SISO (`G`, `G_ss`, `Gd`, `H`,
    `coefficients`, `noise_intensity`, `cycles`, `onesided`, `notes`,
    :meth:`spectrum`, :meth:`error_db`, :meth:`variance`,
    :meth:`SpectrumFit.sample`);
    `S` is the (N, p, p) density matrix, :meth:`variance` gives the output
    covariance matrix, and the coherence has its own methods.

    Attributes
    ----------
    G : control.TransferFunction
        p x p continuous-time shaping filter, stable, every transmission
        zero in the open left half-plane; ``G(j w) G(j w)^H`` approximates
        the data.
    G_ss : control.StateSpace
        The same filter in state space, minimal (`order` states).
    order : int
        McMillan degree of `G` (``G_ss.nstates``).
    lam : float
        Scaling of the bilinear map.
    basis : OrthonormalBasis
        The scalar basis used in every entry (after relocation).
    omega : ndarray, shape (N,)
        The frequencies (sorted).
    S : ndarray, shape (N, p, p)
        The samples (sorted, Hermitian part), complex.
    theta : ndarray
        ``2 arctan(omega / lam)``.
    coefficients : ndarray, shape (M + 1, p, p)
        Coefficient matrices of the factored summand `H`.
    H : control.StateSpace
        p x p discrete summand, strictly positive real.
    positivity : PositiveRealFit
        Whether and how `H` was made strictly positive real.
    ssv : ndarray
        Stochastic singular values of the full-order factor.
    prior : list of control.StateSpace or None
        The channel priors ``W_i`` divided out (None: none).
    relative_degree : ndarray of int, shape (p,)
        Relative degree of each channel detected with ``prior='auto'``.
    scale : ndarray, shape (p,)
        The constant channel scaling ``K`` (``G = K V diag(W) G_hat``).
    rotation : ndarray, shape (p, p)
        The constant matrix ``V`` (identity unless ``Phi(inf)`` is singular
        with no channel spanning its null space: then its eigenvectors, each
        column scaled, so that the priors ``W_i`` divide out the relative
        degree of each rotated channel).
    cycles, onesided : bool
        The density conventions of the data (as :func:`fit_spectrum`): with
        ``cycles=True`` the frequencies were given in cycles per unit and
        `omega` is ``2 pi`` times them; they set
        :attr:`SpectrumFit.noise_intensity`.
    method, weighting : str
        The options used.
    reduction : str
        ``'stochastic'`` (balanced stochastic truncation of the factor).
    H_reduced : control.StateSpace
        The summand factored, `H` itself (``reduction='stochastic'``).
    refined : None
        No refinement is made for p x p filters.
    extrapolation : str
        ``'free'``: nothing is imposed below the band; ``'flat'``: Phi was
        held at ``Phi(omega_min)`` below it (``fit.notes`` say how closely).
    floor : None
        No floor is applied to p x p samples.
    notes : list of str
        What the fit did beyond the plain algorithm, and its final errors.

    Examples
    --------
    >>> w = np.logspace(-2, 2, 60)
    >>> G0 = ct.ss([[-1.0, 0.0], [0.0, -3.0]], np.eye(2),
    ...            [[1.0, 0.5], [0.0, 2.0]], np.eye(2))
    >>> fit = gfs.fit_matrix_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w),
    ...                               order=2)
    >>> fit.order, fit.G_ss.ninputs, bool(fit.relative_error() < 1e-4)
    (2, 2, True)
    >>> isinstance(fit, gfs.SpectrumFit), fit.noise_intensity == np.pi
    (True, True)
    """

    def variance(self, band=None):
        """Output covariance matrix of the filter driven by
        :attr:`SpectrumFit.noise_intensity`, (p, p): ``q C P C^T``.

        Parameters
        ----------
        band : (lo, hi), optional
            Only the power in ``lo <= |frequency| <= hi``, in the data's
            frequency unit (cycles/unit with ``cycles=True``): the
            covariance of the outputs band-passed to it,
            ``(q / pi) Re integral G G^H d omega`` over ``[lo, hi]``
            (rad/unit), as :meth:`SpectrumFit.variance`.  Default: the
            whole axis.

        Returns
        -------
        ndarray, shape (p, p)
            Infinite in the rows and columns of channels with a direct
            feedthrough (biproper rows) when the band reaches infinity,
            as :meth:`SpectrumFit.variance`.

        Examples
        --------
        >>> w = np.logspace(-3, 3, 80)
        >>> G0 = ct.ss(-np.eye(2), [[1.0, 0.0], [0.5, 1.0]], np.eye(2),
        ...            np.zeros((2, 2)))
        >>> fit = gfs.fit_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w), order=2)
        >>> np.round(fit.variance() / np.pi, 4)    # P = B B^T / 2
        array([[0.5  , 0.25 ],
               [0.25 , 0.625]])
        >>> np.round(fit.variance((0, 1)) / fit.variance(), 4)  # arctan(1)/(pi/2)
        array([[0.5, 0.5],
               [0.5, 0.5]])
        """
        if band is not None:
            lo, hi = _band_edges(band)
            return self._powers([lo, hi])[0]
        from .noise import stationary_covariance

        G = self.G_ss
        p = G.noutputs
        if G.nstates == 0:
            cov = np.zeros((p, p))
        else:
            C = np.atleast_2d(np.asarray(G.C, dtype=float))
            cov = C @ stationary_covariance(G, self.noise_intensity) @ C.T
        feed = np.any(np.atleast_2d(np.asarray(G.D)) != 0, axis=1)
        cov[feed, :] = np.inf
        cov[:, feed] = np.inf
        return cov

    def _powers(self, edges):
        """:meth:`variance` in each band between consecutive `edges` (the
        data's frequency unit), shape (len(edges) - 1, p, p).

        Each entry from :func:`band_power` of single-input rows: the
        diagonal ``integral |g_i|^2`` summed over the inputs, the rest by
        polarization, ``Re g_i g_k^H = (|g_i + g_k|^2 - |g_i|^2 -
        |g_k|^2) / 2`` on rows scaled to unit power (no cancellation
        between channels of different size).
        """
        c = 2.0 * np.pi if self.cycles else 1.0
        e = c * np.asarray(edges, dtype=float)
        G = self.G_ss
        A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                      for m in (G.A, G.B, G.C, G.D))
        p = C.shape[0]

        def power(c_row, d_row):        # integral |c (sI - A)^-1 B + d|^2
            return sum(band_power(A, B[:, j], c_row, d_row[j], e)
                       for j in range(B.shape[1]))

        out = np.empty((e.size - 1, p, p))
        for i in range(p):
            out[:, i, i] = power(C[i], D[i])
        d = np.diagonal(out, axis1=1, axis2=2)
        big = np.where(np.isfinite(d) & (d > 0), d, 0.0).max(axis=0)
        r = 1.0 / np.sqrt(np.where(big > 0, big, 1.0))
        for i in range(p):
            for k in range(i):
                both = power(r[i] * C[i] + r[k] * C[k], r[i] * D[i] + r[k] * D[k])
                with np.errstate(invalid="ignore"):
                    x = (both - r[i] ** 2 * d[:, i] - r[k] ** 2 * d[:, k]) / (
                        2.0 * r[i] * r[k])
                out[:, i, k] = out[:, k, i] = np.where(
                    np.isinf(d[:, i]) | np.isinf(d[:, k]), np.inf, x)
        return self.noise_intensity / np.pi * out

    def summand_spectrum(self, omega=None, *, reduced=False):
        """Spectrum of the summand, ``H + H^H`` at ``theta``, in the units of
        the data (channel scaling and priors multiplied back), (N, p, p).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 40)
        >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
        >>> Phi = gfs.algorithm.matrix_filter_spectrum(G0, w)
        >>> fit = gfs.fit_spectrum(w, Phi)
        >>> bool(np.max(np.abs(fit.summand_spectrum() - Phi)) < 1e-6)
        True
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        Ph = summand_spectrum(self.H, omega_to_theta(w, self.lam))
        v = np.ones((w.size, Ph.shape[1]), dtype=complex)
        for i, W in enumerate(self.prior or []):
            if W is not None:
                v[:, i] *= ss_response(W, 1j * w)
        T = self.scale[:, None] * getattr(self, "rotation",
                                          np.eye(Ph.shape[1]))
        X = v[:, :, None] * Ph * np.conj(v[:, None, :])
        return T @ X @ T.T

    def __repr__(self):
        return (f"<MatrixSpectrumFit p={self.S.shape[1]} order={self.order} "
                f"lam={self.lam:.4g} max|autos err|="
                f"{np.nanmax(np.abs(self.error_db())):.3g} dB, max coherence "
                f"err={np.nanmax(self.coherence_error()):.3g} over "
                f"{len(self.omega)} samples>")

    def spectrum(self, omega=None):
        """Fitted ``G(j omega) G(j omega)^H``, shape (N, p, p) (default: samples).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 40)
        >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
        >>> fit = gfs.fit_matrix_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w))
        >>> fit.spectrum([0.0, 1.0]).shape
        (2, 2, 2)
        """
        return matrix_filter_spectrum(self.G_ss,
                                      self.omega if omega is None else omega)

    def error_db(self, omega=None, S=None):
        """Error of the auto-spectra, ``10 log10(Phi_hat_ii / Phi_ii)``, (N, p).

        Default: at the samples; `S` may be (N, p, p) or the autos (N, p).
        Samples with ``Phi_ii <= 0`` give NaN.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 40)
        >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
        >>> fit = gfs.fit_matrix_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w))
        >>> bool(np.max(np.abs(fit.error_db())) < 0.01)
        True
        """
        S = self.S if S is None else np.asarray(S)
        d = np.real(np.diagonal(S, axis1=1, axis2=2) if S.ndim == 3 else S)
        dh = np.real(np.diagonal(self.spectrum(omega), axis1=1, axis2=2))
        with np.errstate(divide="ignore", invalid="ignore"):
            return 10.0 * np.log10(dh / np.where(d > 0, d, np.nan))

    def coherence(self, omega=None):
        """Magnitude-squared coherence of the fitted filter, (N, p, p).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 40)
        >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
        >>> Phi = gfs.algorithm.matrix_filter_spectrum(G0, w)
        >>> fit = gfs.fit_matrix_spectrum(w, Phi)
        >>> bool(np.max(np.abs(fit.coherence() - gfs.algorithm.coherence_of(Phi))) < 1e-3)
        True
        """
        return coherence_of(self.spectrum(omega))

    def coherence_error(self):
        """``|coherence_hat - coherence|`` at the samples, (N, p, p).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 40)
        >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
        >>> fit = gfs.fit_matrix_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w))
        >>> fit.coherence_error().shape
        (40, 2, 2)
        """
        return np.abs(self.coherence() - coherence_of(self.S))

    def relative_error(self):
        """``max_omega ||Phi_hat - Phi||_F / ||Phi||_F`` over the samples.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 40)
        >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
        >>> fit = gfs.fit_matrix_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w))
        >>> bool(fit.relative_error() < 1e-4)
        True
        """
        num = np.linalg.norm(self.spectrum() - self.S, axis=(1, 2))
        den = np.linalg.norm(self.S, axis=(1, 2))
        # an all-zero sample (no weight in the fit) has no relative error
        return float(np.max(num[den > 0] / den[den > 0]))

    def plot(self, *, fig=None, ax=None, **kwargs):
        """Auto-spectra, coherences and cross-spectrum phases, data and fit.

        A p x p grid: the auto-spectra on the diagonal (log-log), the
        magnitude-squared coherence of each pair below it and the phase of
        its cross-spectrum ``Phi_ij`` above it (in degrees, drawn where the
        coherence is at least 1e-3; elsewhere the data do not define it).
        The frequency axis is labelled in the fit's unit (cycles per unit
        with ``cycles=True``), as :func:`plot_fit` does; the panels are named
        after the filter's outputs and the figure after the filter.

        Parameters
        ----------
        fig : matplotlib Figure, optional
            Figure to draw in.  Default: a new one.
        ax : (p, p) array of Axes, optional
            Axes to draw in instead.
        **kwargs
            `omega`, `cycles`, `units`, `label`, `show_data`, `quantity`
            and `title` as for :func:`plot_fit` (`title` is the figure's).

        Returns
        -------
        axes : ndarray of Axes, shape (p, p)

        Examples
        --------
        >>> w = np.logspace(-1, 1, 40)
        >>> G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
        >>> fit = gfs.fit_matrix_spectrum(w, gfs.algorithm.matrix_filter_spectrum(G0, w))
        >>> axs = fit.plot(units="s")
        >>> axs.shape, axs[1, 0].get_xlabel(), axs[0, 1].get_title()
        ((2, 2), '$\\\\omega$ [rad/s]', 'phase 0-1')
        """
        return PLOTTERS["matrix"](self, fig=fig, ax=ax, **kwargs)


def _as_matrix_samples(omega, Phi, hermitian_tol, psd_tol):
    """Validate and sort the samples; returns (omega, Hermitian Phi)."""
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"omega must be a 1-D array of numbers, got {type(omega).__name__}"
        ) from None
    if w.ndim != 1 or w.size == 0:
        raise ValueError(
            f"omega must be a non-empty 1-D array, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        bad = int(np.flatnonzero(~(np.isfinite(w) & (w >= 0)))[0])
        raise ValueError(
            f"omega must be finite and non-negative, found omega[{bad}]={w[bad]}")
    try:
        P = np.asarray(Phi, dtype=complex)
    except (TypeError, ValueError):
        raise ValueError(
            f"Phi must be an array of numbers, got {type(Phi).__name__}") from None
    if P.ndim == 2:  # (N, p): a diagonal density matrix
        P = np.einsum("ni,ij->nij", P, np.eye(P.shape[1]))
    if P.ndim != 3 or P.shape[1] != P.shape[2] or P.shape[1] < 1:
        raise ValueError(
            f"Phi must have shape (N, p, p) (a p x p density matrix per "
            f"frequency) or (N, p) (its diagonal), got shape {np.shape(Phi)}")
    if P.shape[0] != w.size:
        raise ValueError(
            f"omega and Phi must have the same number of samples, got "
            f"len(omega)={w.size} and Phi.shape[0]={P.shape[0]}")
    if not np.all(np.isfinite(P)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(P), axis=(1, 2)))[0])
        raise ValueError(f"Phi must be finite, found a non-finite entry in "
                         f"Phi[{bad}] (omega={w[bad]:.6g})")
    PH = np.conj(np.swapaxes(P, 1, 2))
    scale = np.maximum(np.linalg.norm(P, axis=(1, 2)), np.finfo(float).tiny)
    asym = np.linalg.norm(P - PH, axis=(1, 2)) / scale
    if np.any(asym > hermitian_tol):
        k = int(np.argmax(asym > hermitian_tol))
        raise ValueError(
            f"Phi must be Hermitian (Phi[k] equal to its conjugate transpose, "
            f"relative tolerance {hermitian_tol=}), but sample {k} "
            f"(omega={w[k]:.6g}) differs from its conjugate transpose by "
            f"{asym[k]:.3g} (relative, Frobenius norm)")
    P = (P + PH) / 2.0
    ev = np.linalg.eigvalsh(P)
    top = np.maximum(ev[:, -1], 0.0)
    neg = ev[:, 0] < -psd_tol * top
    if np.any(neg):
        k = int(np.argmax(neg))
        raise ValueError(
            f"Phi must be positive semidefinite (a density matrix, "
            f"eigenvalues >= -{psd_tol=} x the largest), but sample {k} "
            f"(omega={w[k]:.6g}) has eigenvalues {np.round(ev[k], 12)}")
    order = np.argsort(w, kind="stable")
    w, P = w[order], P[order]
    dup = np.flatnonzero(np.diff(w) == 0)
    if dup.size:
        raise ValueError(
            f"omega must not contain duplicates, found omega={w[dup[0]]} "
            "twice; average the samples first")
    d = np.real(np.diagonal(P, axis1=1, axis2=2))
    dead = np.flatnonzero(~np.any(d > 0, axis=0))
    if dead.size:
        raise ValueError(
            f"Phi has no positive sample of auto-spectrum {dead[0]} "
            f"(Phi[:, {dead[0]}, {dead[0]}]): a channel without power cannot "
            "be factored")
    return w, P


def _positive_envelope(s):
    """Smooth positive version of real samples (weights and floors).

    Non-positive (noise) samples take the nearest positive neighbour; a
    running median of 5 in log smooths noisy estimates.
    """
    pos = s > 0
    idx = np.flatnonzero(pos)
    near = idx[np.clip(np.searchsorted(idx, np.arange(s.size)), 0, idx.size - 1)]
    ref = np.where(pos, s, s[near])
    if ref.size >= 10:
        ref = np.exp(median_filter(np.log(ref), size=5, mode="mirror"))
    return ref


def _channel_priors(prior, w, d, lam, p):
    """Priors ``W_i`` (StateSpace or None) and detected relative degrees."""
    r = np.zeros(p, dtype=int)
    notes = []
    if prior is None:
        return [None] * p, r, notes
    if isinstance(prior, str):
        if prior != "auto":
            raise ValueError(
                f"prior must be 'auto', None, a system or a list of p={p} "
                f"systems, got {prior!r}")
        Ws = []
        for i in range(p):
            r[i], slope = relative_degree(w, d[:, i])
            Ws.append(ct.ss(decay_prior(r[i], lam)) if r[i] else None)
            if r[i]:
                notes.append(f"channel {i} falls off like omega^{slope:.2f} "
                             f"at the top of the band: fitted with relative "
                             f"degree {r[i]}")
        return Ws, r, notes
    items = list(prior) if isinstance(prior, (list, tuple)) else [prior] * p
    if len(items) != p:
        raise ValueError(
            f"prior must be one system or a list of p={p} systems (or None), "
            f"got a list of {len(items)}")
    return [None if W is None else check_prior(W) for W in items], r, notes


def _infinity_rotation(w, Pk, r_plain, top=0.15):
    """Orthogonal ``V`` that separates the singular part of ``Phi(inf)``.

    A p x p factor with a singular ``D = G(inf)`` has some combination
    ``u^T G`` of its rows strictly proper although no single row is (the
    rows' relative degrees are mixed).  ``Phi(inf) = D D^T`` is real, and
    ``Re Phi(omega)`` is even in omega: it is extrapolated to omega = inf
    by least squares in ``(omega_top / omega)^2`` over the top `top`
    fraction of the band (in decades).  Its eigenvectors ``V`` make the
    channels of ``V^T Phi V`` fall off one by one, so the channel priors
    divide out their relative degrees.  ``V`` (columns ordered and signed to
    stay closest to the identity) is returned only when the rotated autos
    show more relative degree in all than the given channels
    (`r_plain`); else None.
    """
    p = Pk.shape[1]
    pos = w > 0
    if p < 2 or pos.sum() < 6:
        return None, None
    lw = np.log10(w[pos])
    sel = np.flatnonzero(pos)[lw >= lw.max() - top * (lw.max() - lw.min())]
    if sel.size < 6:
        sel = np.flatnonzero(pos)[-6:]
    x = (w[sel].max() / w[sel]) ** 2
    X = np.vander(x, min(4, sel.size - 2), increasing=True)
    Y = np.real(Pk[sel]).reshape(sel.size, -1)
    P_inf = np.linalg.lstsq(X, Y, rcond=None)[0][0].reshape(p, p)
    ev, V = np.linalg.eigh((P_inf + P_inf.T) / 2)
    if not ev[0] < 1e-6 * max(ev[-1], np.finfo(float).tiny):
        return None, None
    # each rotated channel next to the given one it is most aligned with
    perm, free = np.zeros(p, dtype=int), list(range(p))
    for i in np.argsort(-np.max(np.abs(V), axis=1)):
        j = max(free, key=lambda c: abs(V[i, c]))
        perm[i] = j
        free.remove(j)
    V = V[:, perm]
    V = V * np.where(np.diag(V) < 0, -1.0, 1.0)
    Pr = np.einsum("ki,nkl,lj->nij", V, Pk, V)
    dr = np.real(np.diagonal(Pr, axis1=1, axis2=2))
    r_rot = np.array([relative_degree(w, dr[:, i])[0] for i in range(p)])
    if r_rot.sum() <= np.sum(r_plain):
        return None, None
    return V, ev


def _matrix_basis(w, lam, autos, per_decade=8):
    """Real poles over the band plus a pair at each auto-spectrum's peaks.

    Eight real poles per decade by default, twice the SISO default: the
    coherency of two channels depends on the difference of their errors,
    so the entries need a finer fit than one auto-spectrum (measured on
    the two-track road of the tests: at order 12 the coherence error is
    0.08 with four per decade, 0.04 with eight).
    """
    base = default_basis(w, lam, per_decade=per_decade)
    pairs = []
    for s in autos.T:
        for q in find_resonances(w, s):
            if all(abs(q - x) > 0.05 * abs(q) for x in pairs):
                pairs.append(q)
    cap = max(1, (w.size - 1) // 2)
    room = max(0, (cap - len(base)) // 2)
    # each pair twice: the peak's damping read off the samples is coarse,
    # and a repeated pair absorbs a pole error to first order
    pc = np.repeat(np.array(pairs[:room // 2], dtype=complex), 2)
    extra = poles_to_discrete(np.r_[pc, np.conj(pc)], lam)
    return takenaka_malmquist(np.r_[base.poles, extra])


def _score(Phi_hat, Phi_ref, tol_db, tol_coherence):
    """One number for every decision: <= 1 means within both tolerances.

    ``max(max |auto dB error| / tol_db, max |coherency error| / tol_coherence)``;
    the coherency is ``Phi_ij / sqrt(Phi_ii Phi_jj)`` (magnitude and phase).
    """
    d = np.real(np.diagonal(Phi_ref, axis1=1, axis2=2))
    dh = np.real(np.diagonal(Phi_hat, axis1=1, axis2=2))
    with np.errstate(divide="ignore", invalid="ignore"):
        db = np.abs(10.0 * np.log10(dh / d))
        coh = np.abs(_coherency(Phi_hat) - _coherency(Phi_ref))
    db = np.where(d > 0, db, 0.0)
    if not np.all(np.isfinite(db)):
        return np.inf
    coh = np.where(np.isfinite(coh), coh, 0.0)
    return float(max(db.max() / tol_db, coh.max() / tol_coherence))


def _interpolated_floor(theta, d_ref, K_ref):
    """``floor(t) = _FLOOR * D^{1/2} K D^{1/2}``: the data, interpolated.

    ``log d_i`` and the coherency matrix K are interpolated linearly in
    theta (K stays positive semidefinite: a convex combination).
    """
    ld = np.log(d_ref)

    def floor(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = np.sqrt(np.exp(np.stack([np.interp(t, theta, x) for x in ld.T], 1)))
        K = np.empty((t.size,) + K_ref.shape[1:], dtype=complex)
        for i in range(K_ref.shape[1]):
            for j in range(K_ref.shape[2]):
                K[:, i, j] = (np.interp(t, theta, K_ref[:, i, j].real)
                              + 1j * np.interp(t, theta, K_ref[:, i, j].imag))
        return _FLOOR * s[:, :, None] * K * s[:, None, :]

    return floor


def _rows_with_prior(A, B, C, D, Ws, r, w):
    """Rows ``W_i G_hat_i`` on the states of ``G_hat``: order kept.

    For ``G_hat = W^{-1} G0`` the row ``W_i G_hat_i`` (relative degree
    ``r_i``) is exactly ``c_i (sI - A)^{-1} B`` for one real row ``c_i``:
    ``lam/(s+lam) G_i(s) = lam G_i(-lam)/(s+lam) + lam c_i (lam I + A)^{-1}
    (sI - A)^{-1} B`` with ``G_i(-lam) = 0``.  Rather than that closed form,
    which divides by ``lam I + A`` (singular when a pole sits at ``-lam``),
    ``c_i`` is the least-squares fit of ``W_i G_hat_i`` at the samples,
    relative to its size; it is the same row when the exact one exists.
    """
    C, D = C.copy(), D.copy()
    n = A.shape[0]
    if not np.any(r) or n == 0:
        return A, B, C, D
    pts = 1j * w
    X = ss_response(ct.ss(A, B, np.eye(n), np.zeros((n, B.shape[1]))),
                    pts, squeeze=False)                   # (N, n, p)
    Gv = ss_response(ct.ss(A, B, C, D), pts, squeeze=False)   # (N, p, p)
    for i, ri in enumerate(r):
        if not ri:
            continue
        T = Gv[:, i, :] * ss_response(Ws[i], pts, squeeze=False)[:, 0, :]
        scale = 1.0 / np.maximum(np.linalg.norm(T, axis=1), 1e-300)
        Xs = X * scale[:, None, None]
        Ts = T * scale[:, None]
        # real unknowns c (n,): sum_k c_k X[:, k, j] = T[:, j]
        lhs = np.concatenate([Xs.real.transpose(0, 2, 1).reshape(-1, n),
                              Xs.imag.transpose(0, 2, 1).reshape(-1, n)])
        rhs = np.concatenate([Ts.real.ravel(), Ts.imag.ravel()])
        C[i] = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        D[i] = 0.0
    return A, B, C, D


def _labels(key, value, p):
    """Signal names for p signals: None, a str prefix or a list of p str."""
    if value is None:
        return None
    if isinstance(value, str):
        return [value] if p == 1 else [f"{value}[{i}]" for i in range(p)]
    if (isinstance(value, (list, tuple)) and len(value) == p
            and all(isinstance(x, str) for x in value)):
        return list(value)
    raise ValueError(f"{key} must be a string or a list of p={p} strings (or "
                     f"None), got {key}={value!r}")


def _transmission_zeros(G):
    """Finite transmission zeros of a square StateSpace."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (G.A, G.B, G.C, G.D))
    if np.linalg.cond(D) < 1e10:
        return np.linalg.eigvals(A - B @ np.linalg.solve(D, C))
    return np.asarray(ct.zeros(G), dtype=complex)


def _normalized_tf(G_hat, rot, k, lam, names):
    """``ct.tf`` of ``diag(k) rot G_hat(s)``, converted at the normalized scale.

    ``rot G_hat`` is taken to the frequency ``s / lam`` (poles near 1) and
    converted there; the channel scales ``k`` and the frequency scale are
    put back in the coefficients.  Converted in the data's units, tiny poles
    or rows (omega scaled by 1e-6, channels 1e-40 apart) fall below the
    conversion's tolerances and come back as poles at s = 0.
    """
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (G_hat.A, G_hat.B, G_hat.C, G_hat.D))
    p = D.shape[0]
    if A.size == 0:
        return ct.tf(ct.ss([], [], [], k[:, None] * (rot @ D)), **names)
    r = np.sqrt(lam)
    Gn = ct.tf(ct.ss(A / lam, B / r, rot @ C / r, rot @ D))
    num, den = [], []
    for i in range(p):
        nrow, drow = [], []
        for j in range(Gn.ninputs):
            a = np.atleast_1d(np.asarray(Gn.den[i][j], dtype=float))
            b = np.atleast_1d(np.asarray(Gn.num[i][j], dtype=float))
            # c(s / lam) with c = sum c_m x^(n-m): coefficient m times lam^-(n-m)
            n = len(a) - 1
            da = a * lam ** -np.arange(n, -1, -1.0)
            nb = b * lam ** -np.arange(len(b) - 1, -1, -1.0)
            lead = da[0] if da[0] != 0 else 1.0
            drow.append(da / lead)
            nrow.append(k[i] * nb / lead)
        num.append(nrow)
        den.append(drow)
    return ct.tf(num, den, **names)


def fit_matrix_spectrum(omega, Phi, *, order=None, lam=None, basis=None,
                        method="auto", weighting="auto", prior="auto",
                        positivity="auto", tol_db=1.0, tol_coherence=0.05,
                        relocate=4, n_grid=None, interpolation="linear",
                        hermitian_tol=1e-6, psd_tol=1e-6, cycles=False,
                        onesided=True, extrapolation="auto", inputs=None,
                        outputs=None, name=None):
    """Fit a p x p stable, minimum-phase shaping filter to a density matrix.

    Finds ``G(s)``, p x p, continuous time, stable, with every transmission
    zero in the open left half-plane, such that
    ``G(j omega) G(j omega)^H ~ Phi(omega)``; p independent unit white
    noises through G have the auto- and cross-spectra Phi.  The stages are
    listed in :mod:`gfs_control.multivariable`.

    Parameters
    ----------
    omega : array_like, shape (N,)
        Angular frequencies, non-negative, distinct.
    Phi : array_like, shape (N, p, p) or (N, p)
        Hermitian, positive semidefinite density matrices,
        ``Phi_ij = sum_k G_ik conj(G_jk)`` (complex cross-spectra allowed);
        shape (N, p) gives a diagonal Phi.
    order : int, optional
        McMillan degree of G (with an explicit `prior`: of the fitted
        factor, W's states added).  A relative degree detected with
        ``prior='auto'`` (R channels in all) keeps it: the rows
        ``W_i G_hat_i`` refitted on the states of the order-n model, or the
        priors cascaded with an order-(n - R) model, whichever is closer to
        the data; if neither is within `tol_db` and `tol_coherence`, the
        same choice at n + R states is also tried and the better kept
        (``fit.notes`` says which).  Default: the smallest truncation within
        `tol_db` (autos) and `tol_coherence` (coherency) of the full-order
        fit, and then the smallest McMillan degree, up to R more, whose
        filter is within them of the data.
    lam : float, optional
        Scaling of the bilinear map; default the geometric mean of the
        positive frequencies (as :func:`default_lam`).
    basis : OrthonormalBasis, optional
        Scalar basis for every entry; default real poles over the band plus
        a pair at each resonance of each auto-spectrum.
    method : {'auto', 'lstsq', 'dft'}
        Least squares (default) or, with an FIR basis, the inverse DFT (34)
        of the entries interpolated onto the uniform grid (computed as the
        least-squares fit on the grid with :func:`dft_weights`, which equals
        it).
    weighting : {'auto', 'relative', 'absolute'}
        'relative' (default) weighs entry (i, j) by ``1/sqrt(S_ii S_jj)``
        (smoothed); 'absolute' the paper's (26).
    prior : 'auto', None, a system or a list of p systems
        'auto': channel i falling off like ``omega^(-2 r_i)`` (its
        auto-spectrum, :func:`relative_degree`) is divided by
        ``W_i = (lam/(s + lam))^(r_i)`` and G keeps relative degree r_i in
        that row at the same order; this handles a singular ``Phi(inf)``
        when whole channels are strictly proper.  A system or list: fit
        ``Phi_ij / (W_i conj(W_j))``, return ``diag(W) G_hat`` (W's states
        added).
    positivity : {'auto', 'constrained', 'lift', 'raise'}
        When the summand is not strictly positive real (exact test):
        'constrained' (default) least squares under
        ``Phi_hat >= Phi/10`` by cutting planes, falling back to 'lift'
        (``C_0 += delta I``); 'raise' raises :class:`NotPositiveRealError`.
    tol_db, tol_coherence : float
        Tolerances of the automatic order (and of the relocation trigger).
    relocate : int
        Maximum number of relocation steps (the reduced model's poles join
        the default basis and the fit is repeated, kept while it gets closer
        to the data); 0 disables them.
    n_grid, interpolation
        Grid half-length and 'linear'/'cubic' interpolation for 'dft'.
    hermitian_tol, psd_tol : float
        Tolerances of the checks on Phi (relative).
    cycles, onesided : bool
        The density conventions, as in :func:`fit_spectrum`: with
        ``cycles=True`` `omega` is in cycles per unit (Hz, cycles/m) and Phi
        per cycle per unit; the filter is fitted as
        ``G(j 2 pi f) G(j 2 pi f)^H = Phi(f)`` and returned in rad per unit.
        With `onesided` they set :attr:`SpectrumFit.noise_intensity`, the
        intensity of each of the p white noises that reproduces Phi.
    extrapolation : {'auto', 'flat', 'free'}
        'flat': Phi is held at its level at the bottom of the band,
        ``Phi(omega_min)``, from ``omega_min / 100`` to ``omega_min / 2``,
        as :func:`extend_below` holds a spectrum (its frequencies and level
        read off the trace of Phi, the matrix scaled to that trace), and the
        fit is scored on the samples and this extension.  'free' (and
        'auto', for p x p spectra): nothing is imposed below the band.
        ``fit.notes`` say how much of the summed variance of the outputs
        (the trace of ``fit.variance()``) lies outside the band, and a
        :class:`FitWarning` when more than half of it lies where the
        filter extrapolates freely, or when 'flat' leaves an auto-spectrum
        more than 3 dB off its level (:func:`band_check`).
    inputs, outputs, name : str or list of str, optional
        Signal names of ``fit.G`` and ``fit.G_ss`` (a str ``'w'`` gives
        ``'w[0]', ..., 'w[p-1]'``) and the system's name.

    Returns
    -------
    MatrixSpectrumFit

    Raises
    ------
    ValueError
        Malformed Phi (wrong shape, not Hermitian, indefinite: the message
        names the sample) or arguments.
    NotPositiveRealError
        With ``positivity='raise'``, if the summand is not strictly
        positive real.

    Warns
    -----
    FitWarning
        When the filter's extrapolation sets most of the variance, or a
        flat extrapolation is missed (see `extrapolation`).

    Examples
    --------
    A 2 x 2 factor with first-order entries, recovered at its McMillan
    degree:

    >>> w = np.logspace(-2, 2, 80)
    >>> G0 = ct.tf([[[1, 2], [0.5]], [[0.3], [2, 1]]],
    ...            [[[1, 1], [1, 3]], [[1, 0.5], [1, 4]]])
    >>> fit = gfs.fit_matrix_spectrum(w, gfs.algorithm.matrix_filter_spectrum(ct.ss(G0), w),
    ...                               order=4)
    >>> fit.G_ss.nstates, bool(fit.relative_error() < 1e-4)
    (4, True)
    """
    w, P = _as_matrix_samples(omega, Phi, hermitian_tol, psd_tol)
    opts = _check_matrix_options(
        P.shape[1], cycles=cycles, onesided=onesided, lam=lam, method=method,
        weighting=weighting, positivity=positivity, tol_db=tol_db,
        tol_coherence=tol_coherence, basis=basis, order=order,
        relocate=relocate, extrapolation=extrapolation, inputs=inputs,
        outputs=outputs, name=name)
    if cycles:
        w = 2.0 * np.pi * w
    lam = _default_or_checked_lam(w, lam)
    order = opts["order"]
    smp, w_x, P_x = _held_below(w, P, opts["extrapolation"], lam)
    ch = _scaled_channels(P_x, w_x, prior, lam)                      # 1.
    search = _MatrixSearch(w_x, lam, ch, basis, opts, n_grid,        # 2.-6.
                           interpolation)
    notes = list(ch["notes"])
    R = int(ch["r_auto"].sum())
    if not R:                                                        # 7.
        best = search.best(order)
        G_ss = (ch["Wd"] * best[2][3] if ch["Wd"] is not None
                else best[2][3])
    else:
        G_ss, best, note = _with_relative_degree(search, order, ch)
        notes.append(note)
    return _matrix_fit(G_ss, best, search, ch, P, notes, opts,
                       cycles=cycles, onesided=onesided, samples=smp)


def _check_matrix_options(p, *, cycles, onesided, lam, method, weighting,
                          positivity, tol_db, tol_coherence, basis, order,
                          relocate, extrapolation, inputs, outputs, name):
    """The options of :func:`fit_matrix_spectrum`, validated, 'auto'
    resolved, for p channels: a dict (``lam`` is checked by
    :func:`_default_or_checked_lam`)."""
    for flag, val in (("cycles", cycles), ("onesided", onesided)):
        if not isinstance(val, (bool, np.bool_)):
            raise ValueError(f"{flag} must be True or False, got {flag}={val!r}")
    names = {key: lab for key, val in (("inputs", inputs), ("outputs", outputs))
             if (lab := _labels(key, val, p)) is not None}
    if name is not None and not isinstance(name, str):
        raise ValueError(f"name must be a string (or None), got {name=!r}")
    if name is not None:
        names["name"] = name
    for key, val, allowed in (("method", method, _METHODS),
                              ("weighting", weighting, _WEIGHTING),
                              ("positivity", positivity, _POSITIVITY),
                              ("extrapolation", extrapolation, _EXTRAPOLATION)):
        _one_of(key, val, allowed)
    for key, val in (("tol_db", tol_db), ("tol_coherence", tol_coherence)):
        if not (np.isfinite(_real(key, val)) and val > 0):
            raise ValueError(f"{key} must be a positive number, got {key}={val}")
    if basis is not None and not isinstance(basis, OrthonormalBasis):
        raise ValueError(
            f"basis must be an OrthonormalBasis (gfs.fir, gfs.laguerre, "
            f"gfs.kautz, gfs.takenaka_malmquist), got {type(basis).__name__}")
    if method == "dft" and not (basis is not None and basis.is_fir):
        raise ValueError(
            f"method='dft' needs an FIR basis (basis=gfs.fir(M)), got {basis=!r}")
    if order is not None:
        order = _integer("order", order, 1)
    relocate = _integer("relocate", relocate, 0)
    return dict(order=order, relocate=relocate, tol_db=tol_db,
                tol_coherence=tol_coherence, names=names,
                method="lstsq" if method == "auto" else method,
                weighting="relative" if weighting == "auto" else weighting,
                positivity="constrained" if positivity == "auto" else positivity,
                extrapolation="free" if extrapolation == "auto" else extrapolation)


def _held_below(w, P, extrapolation, lam):
    """The samples with Phi held level below the band if asked, as
    :func:`extend_below` holds a spectrum: ``(samples, w, P)``, `samples`
    those of the trace of Phi (extended, with the level matrix as
    ``below_level``: ``Phi(omega_min)`` scaled to the trace's level, so
    that an estimate's level is read as for p = 1), `w` and `P` extended
    likewise."""
    tr = prepare_samples(w, np.real(np.trace(P, axis1=1, axis2=2)))
    smp = extend_below(tr, extrapolation, lam / tr.w_scale)
    if not smp.n_below:
        return smp, w, P
    k = int(np.flatnonzero((tr.w > 0) & (tr.s > 0))[0])
    level = P[k] * (smp.below_level / tr.s[k])       # the trace's level
    i = int(np.flatnonzero(w > 0)[0])
    held = np.broadcast_to(level, (smp.n_below,) + level.shape)
    return (replace(smp, below_level=level / tr.s_scale),
            smp.w * smp.w_scale, np.concatenate([P[:i], held, P[i:]]))


def _default_or_checked_lam(w, lam):
    """``lam``: the geometric mean of the positive band by default."""
    if lam is not None:
        return _check_lam(lam)
    wp = w[w > 0]
    if wp.size == 0:
        raise ValueError("omega has no positive frequency to set lam from")
    return float(np.sqrt(wp.min() * wp.max()))


def _scaled_channels(P, w, prior, lam):
    """Stage 1: the constant channel scaling K, a rotation where Phi(inf) is
    singular and no channel spans its null space, the channel priors W_i,
    and the samples divided by them: a dict with ``k``, ``rot``, ``Pk``
    (scaled), ``Ws``, ``Wd`` (their block diagonal, or None), ``r_auto``,
    ``Pt`` (scaled and divided), ``autos`` (its diagonal), ``ref`` (their
    positive envelopes), ``live`` (autos > 0) and ``notes``."""
    p = P.shape[1]
    notes = []
    d = np.real(np.diagonal(P, axis1=1, axis2=2))
    k = np.sqrt(np.array([np.median(d[d[:, i] > 0, i]) for i in range(p)]))
    Pk = P / (k[:, None] * k[None, :])
    Ws, r_auto, pnotes = _channel_priors(prior, w, d, lam, p)
    # a singular Phi(inf) whose null space no channel spans: the channels
    # rotated (constant, orthogonal) so that the priors can divide it out
    rot = np.eye(p)
    if isinstance(prior, str):
        V, ev = _infinity_rotation(w, Pk, r_auto)
        if V is not None:
            Pv = np.einsum("ki,nkl,lj->nij", V, Pk, V)
            dv = np.real(np.diagonal(Pv, axis1=1, axis2=2))
            if np.all(np.any(dv > 0, axis=0)):
                k2 = np.sqrt(np.array([np.median(dv[dv[:, i] > 0, i])
                                       for i in range(p)]))
                rot = V * k2[None, :]
                Pk = Pv / (k2[:, None] * k2[None, :])
                Ws, r_auto, pnotes = _channel_priors(prior, w, dv, lam, p)
                pnotes = [x.replace("channel", "rotated channel", 1)
                          for x in pnotes]
                notes.append(
                    f"Phi(inf) (extrapolated from the top of the band) is "
                    f"singular, eigenvalues {np.array2string(ev, precision=3)}"
                    f": the channels rotated by its eigenvectors V "
                    f"(fit.rotation), G = K V G_rot")
    notes += pnotes
    wv = np.ones((w.size, p), dtype=complex)
    for i, W in enumerate(Ws):
        if W is not None:
            wv[:, i] = ss_response(W, 1j * w)
    Pt = Pk / (wv[:, :, None] * np.conj(wv[:, None, :]))
    autos = np.real(np.diagonal(Pt, axis1=1, axis2=2))
    live = autos > 0
    if dead_samples := int(np.sum(~np.all(live, axis=1))):
        notes.append(f"{dead_samples} sample(s) with an auto-spectrum <= 0: "
                     "the entries of that channel there carry no weight")
    Wd = (ct.append(*[ct.ss([], [], [], 1.0) if W is None else W for W in Ws])
          if any(W is not None for W in Ws) else None)
    return dict(k=k, rot=rot, Pk=Pk, Ws=Ws, Wd=Wd, r_auto=r_auto, Pt=Pt,
                autos=autos, live=live, notes=notes,
                ref=np.stack([_positive_envelope(autos[:, i])
                              for i in range(p)], axis=1))


class _MatrixSearch:
    """Stages 2-6 of the p x p fit on the scaled, prior-divided samples:
    basis, the least-squares (or DFT) problem, the strictly positive-real
    summand, the factor and its balanced stochastic truncation, the order
    and the relocation steps; ``best(order)`` is the best over the starting
    bases, built once per order."""

    def __init__(self, w, lam, ch, basis, opts, n_grid, interpolation):
        Pt, ref, live = ch["Pt"], ch["ref"], ch["live"]
        self.w, self.lam, self.Pt = w, lam, Pt
        self.p = p = Pt.shape[1]
        self.opts = opts
        self.theta = theta = omega_to_theta(w, lam)
        self.own_basis = basis is None
        if self.own_basis:
            basis = _matrix_basis(w, lam, ch["autos"], per_decade=4)
        order = opts["order"]
        if order is not None and order > p * len(basis):
            raise ValueError(
                f"order must not exceed p * M = {p * len(basis)} for this "
                f"basis, got {order=}")
        if opts["method"] == "lstsq":
            if w.size < len(basis) + 1:
                raise ValueError(
                    f"least squares needs at least M+1={len(basis) + 1} "
                    f"samples for this basis, got {w.size}; use a smaller "
                    "basis")
            self.th_ls, self.P_ls = theta, Pt
            wt = (1.0 / np.sqrt(ref[:, :, None] * ref[:, None, :])
                  if opts["weighting"] == "relative" else np.ones(Pt.shape))
            # entries of a channel without power at a sample carry no
            # weight (the scalar fit's S <= 0 samples)
            if not np.all(live):
                wt = wt * (live[:, :, None] & live[:, None, :])
            elif opts["weighting"] != "relative":
                wt = None
        else:
            K = dft_grid_size(len(basis)) if n_grid is None else int(n_grid)
            if K < len(basis) + 1:
                raise ValueError(f"n_grid must be at least M + 1 = "
                                 f"{len(basis) + 1}, got n_grid={K}")
            self.th_ls = np.pi * np.arange(K + 1) / K
            P_ls = np.empty((K + 1, p, p), dtype=complex)
            for i in range(p):
                for j in range(p):
                    ok = live[:, i] & live[:, j]
                    re = uniform_grid_samples(theta[ok], Pt[ok, i, j].real, K,
                                              kind=interpolation, s_pi=None)
                    im = uniform_grid_samples(theta[ok], Pt[ok, i, j].imag, K,
                                              kind=interpolation, s_pi=0.0)
                    P_ls[:, i, j] = re + 1j * im
            self.P_ls = (P_ls + np.conj(np.swapaxes(P_ls, 1, 2))) / 2
            wt = np.broadcast_to(dft_weights(K)[:, None, None],
                                 self.P_ls.shape)
        self.wt = wt
        # the floor interpolates the samples where every channel has power
        full = np.all(live, axis=1)
        if not np.any(full):
            raise ValueError(
                "Phi has no sample at which every auto-spectrum is positive: "
                "the coherency of the channels is not defined anywhere")
        Kref = _coherency(Pt[full])
        evK = np.linalg.eigvalsh(Kref)
        self.floor = _interpolated_floor(theta[full], ref[full], Kref)
        self.margin = 1e-3 * _FLOOR * max(
            float(np.min(evK[:, 0] * ref[full].min(axis=1))),
            1e-9 * float(ref.max()))
        # the default basis at two densities (4 and 8 real poles per
        # decade): the one whose reduced model scores best is kept
        self.starts = ([basis] if not self.own_basis else
                       [_matrix_basis(w, lam, ch["autos"], per_decade=k)
                        for k in (4, 8)])
        self._best = {}
        self._attempts = {}       # (start index, order) -> attempt
        self._candidates = {}     # (kind, degree, id(attempt)) -> candidate
        self._start_stages = {}   # id(start basis) -> stage(start basis)

    def positive_summand(self, b, notes, enforce=True):
        """Least squares on basis b, made strictly positive real (None if
        it is not and `enforce` is false)."""
        prob = MatrixLstsq(b, self.th_ls, self.P_ls, self.wt)
        c0 = prob.solve()
        Hc = spectral_summand(b, c0)
        if is_positive_real(Hc, floor=self.margin, expansion=(b, c0)):
            return PositiveRealFit(c0, Hc, None, 0, "none"), Hc
        if not enforce:
            return None
        positivity = self.opts["positivity"]
        # the note's minimum on a grid: the exact search (level sets and a
        # bounded polish) cost up to 0.2 s a summand, 4 times its factor
        m = (spectrum_minimum(Hc) if positivity == "raise"
             else _sampled_minimum(Hc))
        where = float(theta_to_omega(m.theta, self.lam))
        if positivity == "raise":
            raise NotPositiveRealError.at_minimum(
                m, "the p x p spectral summand is not strictly positive real:"
                " the smallest eigenvalue of its spectrum reaches {value:.4g} "
                "at theta={theta:.6g} rad (omega={omega:.6g}); use "
                "positivity='constrained' or 'lift' to enforce it",
                omega=where)
        fix = enforce_positive_real(b, self.th_ls, self.P_ls, self.floor,
                                    weights=self.wt, problem=prob,
                                    scheme=positivity, coefficients=c0,
                                    margin=self.margin)
        how = (f"{fix.scheme!r} in {fix.rounds} round(s)" if fix.scheme !=
               "lift" else f"'lift' (Phi_hat + {fix.lift:.3g} I)")
        notes.append(
            f"summand not strictly positive real (min eigenvalue on a grid "
            f"{m.value:.3g} at omega={where:.4g}); fixed by {how}")
        return fix, Hc

    def stage(self, b, enforce=True):
        """Fit on basis b to the full-order factor; its notes kept apart
        (None if the summand is not positive real and `enforce` is
        false)."""
        notes = []
        out = self.positive_summand(b, notes, enforce)
        if out is None:
            return None
        pr_, Hraw = out
        G_full = d2c_bilinear(spectral_factor(pr_.H, check=False), self.lam)
        try:
            bal = _stochastic_balance(G_full)
        except (np.linalg.LinAlgError, ValueError):
            bal = _ct_balance(G_full)
            notes.append("stochastic balancing failed (spectrum nearly "
                         "singular somewhere): ordinary balanced truncation "
                         "of the factor used")
        nmax = int(np.sum(bal[1] > 1e3 * np.finfo(float).eps * len(bal[1])))
        return pr_, Hraw, G_full, bal, nmax, notes

    def start_stage(self, b0):
        """``stage(b0)`` of a starting basis, computed once for every order
        (a failure too: it is raised again)."""
        key = id(b0)
        if key not in self._start_stages:
            try:
                self._start_stages[key] = self.stage(b0)
            except (ValueError, np.linalg.LinAlgError) as err:
                self._start_stages[key] = err
        out = self._start_stages[key]
        if isinstance(out, Exception):
            raise out
        return out

    @staticmethod
    def truncate(G_full, bal, n):
        abcd, sv, Lc, Lo, U, Vt = bal
        return G_full if n >= len(sv) else _project(abcd, Lc, Lo, U, sv, Vt, n)

    def score(self, G, Pref):
        """The one measure: <= 1 within tol_db and tol_coherence."""
        return _score(matrix_filter_spectrum(G, self.w), Pref,
                      self.opts["tol_db"], self.opts["tol_coherence"])

    def attempt(self, b0, order):
        """Stages 3-6 from basis b0: (score, order, fields, notes)."""
        tol_db, tol_coh = self.opts["tol_db"], self.opts["tol_coherence"]
        notes = []
        pr, H_raw, G_full, bal, nmax, snotes = self.start_stage(b0)
        notes += snotes
        if order is None:
            Pf = matrix_filter_spectrum(G_full, self.w)
            for n in range(1, nmax + 1):
                if self.score(self.truncate(G_full, bal, n), Pf) <= 1.0:
                    break
            order = n
            notes.append(f"order {order}: the smallest truncation within "
                         f"tol_db={tol_db} dB and tol_coherence={tol_coh}"
                         " of the full-order fit")
        if order > nmax:
            notes.append(f"order {order} lowered to {nmax}, the numerical "
                         "rank of the factor")
            order = nmax
        G_hat = self.truncate(G_full, bal, order)
        e_best = e_first = self.score(G_hat, self.Pt)
        basis = b0
        # 6. GOBF steps: the reduced model's poles join the basis, twice (a
        # repeated pole absorbs its own error to first order), with the
        # previous step's, while each step gets closer to the data and the
        # model is not yet exact (a score of _EXACT: 1e-6 dB; exact fits
        # level off at 1e-7 - 1e-6).  On the benchmark no step gained after
        # one that did not.  Only the first starting basis is relocated:
        # where the denser one won (22 of the benchmark's orders), it won
        # unrelocated, and its steps (80-90 states) cost the most.
        if (self.own_basis and self.opts["method"] == "lstsq"
                and b0 is self.starts[0] and order < self.p * len(b0)):
            prev, G_cur = np.zeros(0, dtype=complex), G_hat
            for step in range(self.opts["relocate"]):
                if e_best <= _EXACT:
                    break
                pz = poles_to_discrete(np.linalg.eigvals(G_cur.A), self.lam)
                if not np.all(np.abs(pz) < 1):
                    break
                if _same_poles(pz, prev):
                    # a fixed point: the model fitted on a basis holding
                    # its poles returned them; the next basis would only
                    # repeat them once more
                    break
                b2 = takenaka_malmquist(np.r_[b0.poles, prev, pz, pz])
                if self.w.size < len(b2) + 1:
                    break
                # a relocated summand that is not positive real ends the
                # steps: enforced, it has never scored better than the
                # model it came from on the benchmark, and the enforcement
                # costs up to 20 times the stage (benchmarks/README.md)
                try:
                    out = self.stage(b2, enforce=False)
                except (ValueError, np.linalg.LinAlgError):
                    break
                if out is None:
                    break
                pr2, H2, G2, bal2, nmax2, notes2 = out
                if nmax2 < order:
                    break
                G_cur = self.truncate(G2, bal2, order)
                prev = pz
                e2 = self.score(G_cur, self.Pt)
                if e2 < e_best * (1 - 1e-3):
                    notes = [x for x in notes if "relocated" not in x] + notes2
                    notes.append(f"basis relocated {step + 1} time(s) with "
                                 f"the poles of the order-{order} model "
                                 f"(score {e_first:.3g} -> {e2:.3g})")
                    basis, pr, H_raw, G_hat, bal, e_best = (b2, pr2, H2, G_cur,
                                                            bal2, e2)
                else:
                    break
        return e_best, order, (basis, pr, H_raw, G_hat, bal), notes

    def best(self, order, starts=None):
        """The best attempt over the starting bases, or over the first
        `starts` of them (None below order 1, or when those fail)."""
        if order is not None and order < 1:
            return None
        k = len(self.starts) if starts is None else min(starts,
                                                         len(self.starts))
        # small dense problems: one BLAS thread (as fit_spectrum, see _blas)
        with single_blas_thread():
            return self._best_of_starts(order, k)

    def candidate(self, key, res, build, *args):
        """``build(self, *args, res)``, once per `key` and attempt `res`
        (the rows or the cascade of a degree, met again when the other
        basis loses)."""
        k = key + (id(res),)
        if k not in self._candidates:
            self._candidates[k] = build(self, *args, res)
        return self._candidates[k]

    def _attempt(self, i, order):
        """``attempt(starts[i], order)``, computed once (a failure too: it
        is raised again)."""
        key = (i, order)
        if key not in self._attempts:
            try:
                self._attempts[key] = self.attempt(self.starts[i], order)
            except (ValueError, np.linalg.LinAlgError) as err:
                self._attempts[key] = err
            else:
                if order is None:   # the order it chose: the same attempt
                    self._attempts.setdefault((i, self._attempts[key][1]),
                                              self._attempts[key])
        out = self._attempts[key]
        if isinstance(out, Exception):
            raise out
        return out

    def _best_of_starts(self, order, k):
        full = k == len(self.starts)
        if order in self._best:    # over all the bases already: no worse
            return self._best[order]
        best = None
        for i in range(k):
            try:
                res = self._attempt(i, order)
            except (ValueError, np.linalg.LinAlgError):
                if full and i == k - 1 and best is None:
                    raise
                continue
            if best is None or res[0] < best[0]:
                best = res
            if best[0] <= _ENOUGH:
                break
        if full:
            self._best[order] = best
            if order is None:
                self._best[best[1]] = best
        return best


def _same_poles(a, b, rtol=1e-8):
    """True if two sets of discrete poles agree to `rtol` (matched by
    sorting; all inside the unit circle)."""
    if len(a) != len(b) or len(a) == 0:
        return False
    return bool(np.max(np.abs(np.sort_complex(a) - np.sort_complex(b)))
                <= rtol)


def _with_relative_degree(search, order, ch):
    """Stage 7 with a detected relative degree R: the McMillan degree n is
    kept, as in SISO, by either the rows ``W_i G_hat_i`` refitted on the
    states of the order-n model or the priors cascaded with an order-(n -
    R) model, whichever is closer to the data; with ``order=None`` the
    smallest n within the tolerances.  Returns (G, best attempt, note)."""
    R = int(ch["r_auto"].sum())
    if order is None:
        first = search.best(None)
        targets = list(range(first[1], first[1] + R + 1))
    else:
        # the degree asked; R more only if it is not within tolerance
        targets = [order, order + R]
    tried, chosen = [], None
    for n in targets:
        top = _degree_candidates(search, n, ch, tried)
        if top is not None:
            if chosen is None or top[0] < chosen[0]:
                chosen = top
            if chosen[0] <= 1.0:
                break
    if order is None and chosen is not None and chosen[0] <= 1.0:
        # the automatic order counts truncations of the full-order fit; a
        # smaller degree can meet the tolerances once relocated (an exact
        # factor does): fewer states while one stays within them
        n = chosen[1] - 1
        while n >= 1:
            top = _degree_candidates(search, n, ch, tried)
            if top is None or top[0] > 1.0:
                break
            chosen, n = top, n - 1
    if chosen is None:   # neither at this degree: cascade, more states
        res = search.best(targets[0])
        Gc = ch["Wd"] * res[2][3]
        return (Gc, res, f"relative degree ({'; '.join(tried)}): the priors "
                f"are cascaded, adding {R} states")
    return (chosen[3], chosen[4],
            f"relative degree {ch['r_auto'].tolist()} at McMillan degree "
            f"{chosen[1]}: {chosen[2]} kept ({'; '.join(tried)}; score "
            "units, <= 1 within tol_db and tol_coherence)")


def _degree_candidates(search, n, ch, tried):
    """The better of the rows and the cascade at McMillan degree n:
    ``(score, n, how, G, attempt)`` or None; `tried` gets what each
    scored.  Both are built from the first starting basis first; the other
    basis is tried only if the better of them is neither within _ENOUGH
    nor beyond _FAR."""
    for starts in (1, None):
        cands, notes = _rows_and_cascade(search, n, ch, starts)
        e = min((c[0] for c in cands), default=np.inf)
        if (starts is None or len(search.starts) == 1 or e <= _ENOUGH
                or e > _FAR):
            break
    tried.extend(notes)
    return min(cands, key=lambda c: c[0]) if cands else None


def _rows_and_cascade(search, n, ch, starts):
    """The rows at n states and the cascade of the order-(n - R) model, the
    cascade not tried when the rows are within _ENOUGH: the finite-scored
    candidates and the notes of what each scored."""
    R = int(ch["r_auto"].sum())
    cands, notes = [], []
    res = search.best(n, starts)
    if res is not None:
        cand, note = search.candidate(("rows", n), res, _rows, n, ch)
        notes.append(note)
        cands.append(cand)
    res = (None if cands and cands[0][0] <= _ENOUGH
           else search.best(n - R, starts))
    if res is not None:
        cand, note = search.candidate(("cascade", n), res, _cascade, n, ch)
        notes.append(note)
        cands.append(cand)
    return [c for c in cands if np.isfinite(c[0])], notes


def _cascade(search, n, ch, res):
    """The priors cascaded with the model of attempt `res` (n states in
    all) and its note."""
    Gc = ch["Wd"] * res[2][3]
    e = search.score(Gc, ch["Pk"])
    return ((e, n, "cascade", Gc, res), f"cascade of the order-"
            f"{n - int(ch['r_auto'].sum())} model: {e:.3g}")


def _rows(search, n, ch, res):
    """The rows candidate on the states of attempt `res` and its note."""
    Gh = res[2][3]
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float))
                  for m in (Gh.A, Gh.B, Gh.C, Gh.D))
    Gr = ct.ss(*_rows_with_prior(A, B, C, D, ch["Ws"], ch["r_auto"],
                                 search.w))
    ok = (np.all(np.linalg.eigvals(Gr.A).real < 0)
          and np.all(_transmission_zeros(Gr).real < 0))
    e = search.score(Gr, ch["Pk"]) if ok else np.inf
    return ((e, n, "rows", Gr, res),
            f"rows at {n} states: " + (f"{e:.3g}" if ok
                                       else "not minimum phase"))


def _matrix_fit(G_rot, best, search, ch, P, notes, opts, *, cycles,
                onesided, samples):
    """The filter in the data's units (``G = K V G_rot``), checked stable and
    minimum phase, as a :class:`MatrixSpectrumFit` with its band notes
    (:func:`band_check`, on the trace `samples`) and final note; the band
    warning is issued here."""
    _, order, (basis, pr, H_raw, G_hat, bal), anotes = best
    notes = notes + anotes
    names = opts["names"]
    k, rot, Ws = ch["k"], ch["rot"], ch["Ws"]
    T = k[:, None] * rot
    G_ss = ct.ss(G_rot.A, G_rot.B, T @ np.asarray(G_rot.C),
                 T @ np.asarray(G_rot.D), **names)
    poles = np.linalg.eigvals(G_ss.A)
    zeros = _transmission_zeros(G_ss)
    if np.any(poles.real >= 0) or np.any(zeros.real >= 0):
        raise RuntimeError(  # never silent
            "internal error: the p x p filter is not stable and minimum "
            f"phase (max Re pole {poles.real.max():.3g}, max Re zero "
            f"{zeros.real.max(initial=-np.inf):.3g})")
    fit = MatrixSpectrumFit(
        G=_normalized_tf(G_rot, rot, k, search.lam, names), G_ss=G_ss,
        order=G_ss.nstates, lam=search.lam,
        basis=basis, omega=search.w[samples.data], S=P,
        theta=search.theta[samples.data],
        coefficients=pr.coefficients,
        H=pr.H, H_raw=H_raw, H_reduced=pr.H, positivity=pr, ssv=bal[1],
        prior=None if all(W is None for W in Ws) else Ws,
        relative_degree=ch["r_auto"], scale=k, rotation=rot, notes=notes,
        cycles=bool(cycles), onesided=bool(onesided),
        method=opts["method"], weighting=opts["weighting"],
        reduction="stochastic", refined=None,
        extrapolation="flat" if samples.n_below else "free", floor=None)
    band_notes, outside = band_check(fit, samples)
    notes += band_notes
    if outside:     # to the caller of fit_matrix_spectrum
        warnings.warn(outside, FitWarning, stacklevel=3)
    err = fit.error_db()
    notes.append(
        f"final: max |auto-spectrum error| {np.nanmax(np.abs(err)):.3g} dB, "
        f"max coherence error {np.nanmax(fit.coherence_error()):.3g}, "
        f"max relative Frobenius error {fit.relative_error():.3g}")
    return fit
