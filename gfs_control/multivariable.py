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

Stage 1 and the finish are here; stages 2-7, the search, are in
``gfs_control.matrix_search``.

Convention: ``Phi_ij = sum_k G_ik conj(G_jk)``; from time series,
``Phi[:, i, j] = scipy.signal.csd(x[j], x[i])`` (scipy conjugates its first
argument).
"""

import warnings
from dataclasses import replace

import numpy as np
import control as ct
from scipy.ndimage import median_filter

from .exceptions import FitWarning
from .matrix_search import _MatrixSearch, _with_relative_degree
from .pipeline.band import band_check
from .pipeline.basis import OrthonormalBasis
from .pipeline.bilinear import omega_to_theta, _check_lam
from .pipeline.prior import check_prior, decay_prior, relative_degree
from .pipeline.response import (band_power, coherence_of,
                                matrix_filter_spectrum, ss_response,
                                summand_spectrum, _transmission_zeros)
from .pipeline.samples import extend_below, prepare_samples
from .pipeline.stages import _integer, _one_of, _real
from .result import PLOTTERS, SpectrumFit, _band_edges

__all__ = ["MatrixSpectrumFit", "fit_matrix_spectrum"]

_POSITIVITY = ("auto", "constrained", "lift", "raise")
_METHODS = ("auto", "lstsq", "dft")
_WEIGHTING = ("auto", "relative", "absolute")
_EXTRAPOLATION = ("auto", "flat", "free")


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
        from .noise import _output_covariance

        return _output_covariance(self.G_ss, self.noise_intensity)[0]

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
