"""Exact sampled simulation of white-noise-driven filters: road profiles.

A continuous system ``dx = A x dt + B dW`` with white noise of intensity q
(``E[w(t) w(t')] = q delta(t - t')``) sampled every h is, *exactly*,

::

    x[k+1] = Ad x[k] + v[k],   Ad = e^{A h},
    v[k] ~ N(0, Qd),           Qd = int_0^h e^{A t} q B B^T e^{A^T t} dt,

and ``y[k] = C x[k]``.  ``Qd`` comes from Van Loan's matrix exponential
(C. F. Van Loan, "Computing integrals involving the matrix exponential",
IEEE Trans. Autom. Control 23(3):395-404, 1978), evaluated on a step
``h / 2^k`` short enough to be well conditioned and then doubled,
``Qd(2h) = Qd(h) + Ad(h) Qd(h) Ad(h)^T``.  A zero-order hold
(``control.sample_system``) is not exact for white noise.  The simulation
starts from the stationary state covariance, the solution of
``A P + P A^T + q B B^T = 0``, so the samples are stationary from the first.

The recursion runs in the complex Schur basis of ``Ad`` (the same
triangular form as :func:`gfs_control.algorithm.ss_response`), one first-order
``scipy.signal.lfilter`` per state, in blocks: O(n^2 N) time, O(n N) memory
only if the states are kept.

For road profiles (:func:`simulate_profile`) the spatial filter G is fitted
as in :mod:`gfs_control.families.road` (``|G(j 2 pi n)|^2 = S(n)``, one-sided, per
cycle/m) and the white noise has the intensity
:func:`gfs_control.families.road.white_noise_intensity` gives, 1/2 for a one-sided S.
"""

import operator

import numpy as np
import scipy.linalg as sla
import scipy.signal
import control as ct

from .noise import (_check_strictly_proper, _sqrt_psd, _stable_ss, _van_loan,
                    discretize_noise, stationary_covariance)
from .pipeline.response import filter_spectrum, ss_response
from .families.road import white_noise_intensity, _positive

__all__ = ["discretize_noise", "stationary_covariance", "white_noise_response",
           "RoadProfile", "simulate_profile"]

_BLOCK = 1 << 15

#: Default bound on the samples of one simulated record (8 bytes a value).
MAX_SAMPLES = 10**8



def _filter_and_intensity(G, psd, name, siso=True):
    """``(state space, intensity q, psd)`` of a filter or a SpectrumFit.

    A :class:`SpectrumFit` brings its own intensity
    (:attr:`SpectrumFit.noise_intensity`, from the `cycles` and `onesided`
    it was fitted with) and convention; a bare filter gets
    :func:`gfs_control.families.road.white_noise_intensity` of `psd` (per cycle).
    With ``siso=False`` p x m filters (and p x p fits) are accepted.
    """
    from .result import SpectrumFit

    if isinstance(G, SpectrumFit):
        own = "one-sided" if G.onesided else "two-sided"
        if psd is not None and psd != own:
            raise ValueError(
                f"psd={psd!r} contradicts the fit, which was made with "
                f"onesided={G.onesided}; leave psd=None for a SpectrumFit")
        return _stable_ss(G.G_ss, name, siso=siso), G.noise_intensity, own
    psd = "one-sided" if psd is None else psd
    return _stable_ss(G, name, siso=siso), white_noise_intensity(psd), psd


def _rng(seed):
    try:
        return np.random.default_rng(seed)
    except (TypeError, ValueError):
        raise ValueError(
            "seed must be None, a non-negative integer or a "
            f"numpy.random.Generator, got {seed=!r}") from None


def _n_samples(span, step, span_name, step_name, max_samples):
    """Samples of ``0, step, ..., span`` (at least 2), refused beyond a bound."""
    with np.errstate(over="ignore"):
        n = np.floor(span / step * (1 + 1e-12)) + 1
    if n < 2:
        raise ValueError(
            f"{span_name} must be at least one {step_name}, got "
            f"{span_name}={span!r} and {step_name}={step!r}")
    if not n <= max_samples:
        size = (f"{n:.3g} samples (about {8 * n / 1e9:.3g} GB for each array "
                "of them)" if np.isfinite(n) else "more than 1e308 samples")
        raise ValueError(
            f"{span_name}={span:g} with {step_name}={step:g} would give "
            f"{size}, more than max_samples={max_samples:.3g}; increase "
            f"{step_name}, shorten {span_name} or raise max_samples")
    return int(n)


def _check_max_samples(max_samples):
    try:
        m = operator.index(max_samples)
    except TypeError:
        m = None
    if m is None or m < 2:
        raise ValueError(
            f"max_samples must be an integer >= 2, got {max_samples=!r}")
    return m


def _run(Ad, L, C, x0, n_steps, rng, keep_states):
    """Outputs C x[k] (and states) of x[k+1] = Ad x[k] + L e[k]."""
    n = Ad.shape[0]
    y_out = np.empty((C.shape[0], n_steps))
    x_out = np.empty((n, n_steps)) if keep_states else None
    T, Z = sla.schur(Ad, output="complex")
    U = Z.conj().T @ L
    Cz = C @ Z
    y = Z.conj().T @ x0
    y_out[:, 0] = (Cz @ y).real
    if keep_states:
        x_out[:, 0] = x0
    diag = np.diag(T)
    pos = 1
    while pos < n_steps:
        m = min(_BLOCK, n_steps - pos)
        # sample-major draws: the stream does not depend on the block size
        f = U @ rng.standard_normal((m, L.shape[1])).T
        Y = np.empty((n, m + 1), dtype=complex)  # column 0: the previous state
        Y[:, 0] = y
        for i in range(n - 1, -1, -1):
            g = f[i] + T[i, i + 1:] @ Y[i + 1:, :-1] if i < n - 1 else f[i]
            Y[i, 1:] = scipy.signal.lfilter(
                [1.0], [1.0, -diag[i]], g, zi=[diag[i] * y[i]])[0]
        y = Y[:, -1].copy()
        y_out[:, pos:pos + m] = (Cz @ Y[:, 1:]).real
        if keep_states:
            x_out[:, pos:pos + m] = (Z @ Y[:, 1:]).real
        pos += m
    return y_out, x_out


def white_noise_response(sys, T, *, intensity=1.0, seed=None, return_states=False):
    """Sampled response of a stable system to continuous white noise.

    The samples at the times `T` are exact (see :func:`discretize_noise`) and
    stationary: the initial state is drawn from the stationary covariance
    (:func:`stationary_covariance`).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable, continuous time, strictly proper (``D = 0``).
    T : array_like
        Uniformly spaced, increasing times (at least two).
    intensity : float or array_like
        White-noise intensity q (scalar or (ninputs, ninputs) matrix).
    seed : None, int or numpy.random.Generator
        Passed to ``numpy.random.default_rng``.
    return_states : bool
        Keep the state trajectory (``n_states * len(T)`` floats).

    Returns
    -------
    resp : control.TimeResponseData
        ``resp.time``, ``resp.outputs`` (shape ``(noutputs, len(T))``), and
        ``resp.states`` if `return_states`.  ``inputs`` is None: the white
        noise has no samples.

    Raises
    ------
    ValueError
        If `sys` is unstable (see :func:`stationary_covariance`), not
        continuous time or not strictly proper, has non-finite coefficients,
        or `T` is not uniform.

    Examples
    --------
    >>> G = ct.ss(-1.0, 1.0, 1.0, 0.0)
    >>> resp = gfs.vehicles.white_noise_response(G, np.arange(0, 2000, 0.5), seed=1)
    >>> bool(abs(resp.outputs[0].var() / 0.5 - 1) < 0.1)   # q / (2 a) = 0.5
    True
    """
    sys = _stable_ss(sys)
    _check_strictly_proper(sys, "sys")
    try:
        t = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"T must be an array of times, got {T!r}") from None
    if t.ndim != 1 or t.size < 2:
        raise ValueError(
            f"T must be a 1-D array of at least 2 times, got shape {t.shape}")
    steps = np.diff(t)
    dt = float(steps.mean())
    if not dt > 0 or np.max(np.abs(steps - dt)) > 1e-9 * max(dt, abs(t).max()):
        raise ValueError("T must be increasing and uniformly spaced, got steps "
                         f"from {steps.min():.6g} to {steps.max():.6g}")
    rng = _rng(seed)
    Ad, Qd = _van_loan(sys, dt, intensity)
    L = _sqrt_psd(Qd)
    P = stationary_covariance(sys, intensity)
    LP = _sqrt_psd(P)
    x0 = LP @ rng.standard_normal(LP.shape[1])
    C = np.atleast_2d(np.asarray(sys.C, dtype=float))
    y, x = _run(Ad, L, C, x0, t.size, rng, return_states)
    return ct.TimeResponseData(
        t, y, x, None, issiso=False, output_labels=sys.output_labels,
        state_labels=sys.state_labels if return_states else None,
        sysname=sys.name, title=f"White-noise response of {sys.name}")


class RoadProfile:
    """A simulated road profile, result of :func:`simulate_profile`.

    Unpacks as ``x, z = profile``.  From a p-output filter (a p x p fit
    of a density matrix, e.g. both wheel tracks of
    :func:`gfs_control.families.road.two_track_spectrum`) `z` has one row per
    output and the spectra are p x p.

    Attributes
    ----------
    x : ndarray
        Positions, m, ``0, spacing, 2 spacing, ...``.
    z : ndarray, shape (N,) or (p, N)
        Profile heights at `x`, m (one row per output of a p-output G).
    spacing : float
        Sample spacing, m.
    G : control.StateSpace
        The spatial shaping filter (s in rad/m).
    psd : str
        ``'one-sided'`` or ``'two-sided'``: the convention of the spectrum
        ``|G(j 2 pi n)|^2`` the profile reproduces.
    intensity : float
        Intensity q of the driving white noise (1/2 for one-sided).
    variance : float or ndarray, shape (p,)
        Variance of the profile in theory, ``C P C^T`` (= ``int_0^inf S dn``
        for a one-sided S); ``z.var()`` estimates it.  Per output for p
        outputs.
    covariance : ndarray, shape (p, p)
        Covariance of the outputs in theory, ``C P C^T`` ((1, 1) for one).
    sysd : control.StateSpace
        The exact sampled model (:func:`discretize_noise`), driven by unit
        discrete white noise, that generated `z`.

    Examples
    --------
    >>> G = ct.tf([0.01], [1, 0.3])
    >>> x, z = gfs.simulate_profile(G, length=100.0, spacing=0.5, seed=1)
    >>> x.shape == z.shape
    True
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __iter__(self):
        return iter((self.x, self.z))

    def __repr__(self):
        std = ", ".join(f"{x:.4g}" for x in np.sqrt(np.atleast_1d(self.variance)))
        tracks = "" if np.ndim(self.z) == 1 else f" x {self.z.shape[0]} outputs"
        return (f"<RoadProfile {self.x.size} samples{tracks}, spacing="
                f"{self.spacing:g} m, psd={self.psd!r}, std={std} m>")

    def spectrum(self, n):
        """Target PSD at n (cycles/m), per cycle/m in the `psd` convention:
        ``|G(j 2 pi n)|^2`` for a filter fitted per cycle/m (``q / q_c``
        times that, with ``q_c`` the per-cycle intensity, for a fit per
        rad/m).

        Examples
        --------
        >>> prof = gfs.simulate_profile(ct.tf([0.01], [1, 0.3]), 100.0, 0.5,
        ...                             seed=0)
        >>> round(float(prof.spectrum([0.0])[0]), 8)
        0.00111111
        """
        w = 2.0 * np.pi * np.asarray(n, dtype=float)
        if self.G.noutputs == 1:
            S = filter_spectrum(self.G, w)
        else:                          # (N, p, p): G G^H
            from .multivariable import matrix_filter_spectrum

            S = matrix_filter_spectrum(self.G, w.ravel())
        return self.intensity / white_noise_intensity(self.psd) * S

    def sampled_spectrum(self, n):
        """Exact PSD of the samples `z` at n (cycles/m), aliasing included.

        ``(h / q_c) sum_i |H_i(e^{j 2 pi n h})|^2`` for the columns of
        `sysd` (``q_c`` 1/2 one-sided, 1 two-sided),
        in the `psd` convention; equal to ``sum_k S(|n + k/h|)`` (one-sided
        S), S folded about the Nyquist frequency ``1 / (2 h)``.  This is
        what ``scipy.signal.welch(z, fs=1/spacing)`` estimates.

        Examples
        --------
        >>> prof = gfs.simulate_profile(ct.tf([0.01], [1, 0.3]), 100.0, 0.01,
        ...                             seed=0)
        >>> n = [0.1, 10.0]
        >>> np.round(prof.sampled_spectrum(n) / prof.spectrum(n), 3)
        array([1.   , 1.034])
        """
        n = np.asarray(n, dtype=float)
        z = np.exp(2j * np.pi * n * self.spacing)
        if self.sysd.noutputs > 1:     # (N, p, p): sum of H_i H_i^H
            F = ss_response(self.sysd, z.ravel(), squeeze=False)
            out = F @ np.conj(np.swapaxes(F, 1, 2))
            return self.spacing / white_noise_intensity(self.psd) * out
        out = np.zeros(n.shape)
        for i in range(self.sysd.ninputs):
            col = ct.ss(self.sysd.A, self.sysd.B[:, [i]], self.sysd.C, 0.0,
                        dt=self.sysd.dt)
            out += np.abs(ss_response(col, z)) ** 2
        return self.spacing / white_noise_intensity(self.psd) * out


def simulate_profile(G, length, spacing, *, psd=None, seed=None,
                     max_samples=MAX_SAMPLES):
    """Simulate a road profile from a spatial shaping filter or a fit.

    The profile is the output of G driven by white noise in x of the
    intensity that reproduces the fitted spectrum, sampled exactly at
    spacing h (:func:`white_noise_response`).  Pass the fit itself,
    ``gfs.simulate_profile(fit, ...)``: the intensity is then
    ``fit.noise_intensity``, right for the units the fit was given
    (``cycles=``, ``onesided=``), and the profile's variance is
    ``fit.variance()``.  A bare filter G is taken as fitted per cycle/m,
    ``S(n) = |G(j 2 pi n)|^2`` in the convention `psd` (q = 1/2 for
    one-sided, 1 for two-sided,
    :func:`gfs_control.families.road.white_noise_intensity`).

    A fit of a road spectrum with ``extrapolation='flat'`` is held level
    below its band, so that the profile's variance is set by the band's
    level and not by a slow drift the data never saw; the default
    ``'auto'`` holds it there only where that costs no in-band accuracy,
    and otherwise says how much of the variance lies below the band
    (:func:`fit_spectrum`).

    The PSD of the *samples* (e.g. ``scipy.signal.welch(z, fs=1/spacing)``)
    is S folded about the Nyquist frequency ``1 / (2 h)`` (aliasing); it
    matches S where S beyond the Nyquist frequency is negligible.

    Parameters
    ----------
    G : SpectrumFit, control.StateSpace or control.TransferFunction
        A fit, or a continuous, stable, strictly proper filter, s in
        rad/m.  A p x p fit of a density matrix (or a filter with p
        outputs) gives p profiles at once, with the fitted cross-spectra.  A default fit of a road spectrum (falling at the top of the
        band) is strictly proper; a biproper one (``D != 0``, a spectrum
        flat at the top) has no finite-variance profile: multiply it by
        ``road.convergence_factor()`` first, as the paper does.
    length : float
        Length of the profile, m; the samples cover ``[0, length]``.
    spacing : float
        Sample spacing h, m.
    psd : {None, "one-sided", "two-sided"}
        Convention of the spectrum a bare G was fitted to (per cycle/m);
        default one-sided.  None for a fit, which knows its own.
    seed : None, int or numpy.random.Generator
    max_samples : int
        Refuse, before allocating anything, a profile of more samples than
        this (default ``10**8``, about 0.8 GB per array of them).

    Returns
    -------
    RoadProfile
        With ``x``, ``z`` (unpack ``x, z = profile``), ``variance``,
        ``spectrum(n)`` (the target) and ``sampled_spectrum(n)`` (the exact
        PSD of the samples, aliasing included).

    Raises
    ------
    ValueError
        If G is not stable, continuous and strictly proper with finite
        coefficients, `length`/`spacing` are not positive with ``length >=
        spacing``, or they would give more than `max_samples` samples.

    See Also
    --------
    gfs_control.vehicles.white_noise_response, gfs_control.families.road.white_noise_intensity

    Examples
    --------
    >>> G = ct.tf([0.01], [1, 0.3])
    >>> x, z = gfs.simulate_profile(G, length=1000.0, spacing=0.25, seed=0)
    >>> x[:3], z.shape
    (array([0.  , 0.25, 0.5 ]), (4001,))

    From a fit of a road PSD given per cycle/m:

    >>> n = np.logspace(-2, 0.5, 40)                  # cycles/m
    >>> fit = gfs.fit_spectrum(n, gfs.road.iso8608_psd(n, "C"), cycles=True,
    ...                        extrapolation="flat")
    >>> prof = gfs.simulate_profile(fit, length=500.0, spacing=0.1, seed=0)
    >>> bool(np.isclose(prof.variance, fit.variance()))
    True

    Two tracks from one 2 x 2 filter:

    >>> G2 = ct.ss(-0.3 * np.eye(2), [[1.0, 0.0], [0.9, 0.4]],
    ...            0.01 * np.eye(2), np.zeros((2, 2)))
    >>> x, z = gfs.simulate_profile(G2, length=100.0, spacing=0.5, seed=0)
    >>> z.shape
    (2, 201)
    """
    sys, q, psd = _filter_and_intensity(G, psd, "G", siso=False)
    _check_strictly_proper(sys, "G")
    length = _positive("length", length)
    spacing = _positive("spacing", spacing)
    n_pts = _n_samples(length, spacing, "length", "spacing",
                       _check_max_samples(max_samples))
    rng = _rng(seed)
    x = spacing * np.arange(n_pts)
    resp = white_noise_response(sys, x, intensity=q, seed=rng)
    C = np.atleast_2d(np.asarray(sys.C, dtype=float))
    cov = C @ stationary_covariance(sys, q) @ C.T
    one = sys.noutputs == 1
    z = np.asarray(resp.outputs)
    return RoadProfile(x=x, z=z.reshape(-1) if one else z, spacing=spacing,
                       G=sys, psd=psd, intensity=q,
                       variance=float(cov[0, 0]) if one else np.diag(cov).copy(),
                       covariance=cov,
                       sysd=discretize_noise(sys, spacing, intensity=q,
                                             form="states"))
