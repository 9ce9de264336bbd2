"""The result of a fit: :class:`SpectrumFit`."""

import io
import pickle

import numpy as np
import scipy.linalg as sla
import control as ct

from .pipeline.bilinear import c2d_bilinear, omega_to_theta
from .pipeline.reduction import hankel_singular_values
from .pipeline.response import band_power, filter_spectrum, summand_spectrum
from .pipeline.refine import _section_arrays
from .pipeline.score import log_spectrum

_DB = 10.0 / np.log(10.0)

__all__ = ["SpectrumFit"]

#: The plot functions of the results, ``{"fit": ..., "matrix": ...}``, set
#: by :mod:`gfs_control.plotting` when it is imported (the package imports
#: it): plots stand above the results, and nothing here imports them.
PLOTTERS = {}


class SpectrumFit:
    """Result of :func:`fit_spectrum`.

    Attributes
    ----------
    G : control.TransferFunction
        Continuous-time shaping filter, stable and minimum phase;
        ``|G(j omega)|^2`` approximates the data.
    G_ss : control.StateSpace
        The same filter in state-space form (a series of first- and
        second-order sections, better conditioned than `G` at high order).
    Gd : control.StateSpace
        Its discrete-time image under the bilinear map (10).
    H : control.StateSpace
        Full spectral summand (25), ``len(basis)`` states, strictly positive
        real (after the positivity fix, if one was needed).
    H_raw : control.StateSpace
        The summand straight from the coefficient estimator.
    H_reduced : control.StateSpace
        The summand factored: `H` itself with ``reduction='stochastic'``,
        its balanced truncation with ``reduction='summand'``.
    hsv : ndarray
        Hankel singular values of `H`, descending.
    ssv : ndarray or None
        Stochastic singular values of the full-order factor
        (``reduction='stochastic'``).
    coefficients : ndarray
        ``[c_0, ..., c_M]`` of `H`.
    lam : float
        Scaling of the bilinear map.
    basis : OrthonormalBasis
    order : int
        Order of the fitted factor (of `G` unless an explicit prior adds its
        own states).
    method, weighting, reduction : str
        The options used.
    positivity : PositiveRealFit
        Whether and how the factored summand (`H_reduced`) was made strictly
        positive real (``positivity.scheme == 'none'``: it already was),
        and the exact minimum of its spectrum.
    refined : RefinedFilter or None
        The refinement step, with its objective before and after.
    prior : control.StateSpace or None
        The prior factor W divided out of the data (explicit, or
        ``(a/(s+a))^r`` for a detected relative degree r).
    relative_degree : int
        The relative degree detected with ``prior='auto'`` (0 otherwise).
    omega, S : ndarray
        The samples used (sorted; real part of S; masked samples dropped).
    theta : ndarray
        ``2 arctan(omega / lam)``.
    score : Score
        The returned filter measured against the samples
        (:class:`Scorer`): ``score.max_db``, ``score.rms_db``.
    cycles, onesided : bool
        The density conventions of the data (:func:`fit_spectrum`).
    extrapolation : {'flat', 'free'}
        What was done below the band (``'auto'`` resolved).
    floor : float or None
        The level, in the units of `S`, to which samples below it were
        raised (``floor=`` of :func:`fit_spectrum`); `score` and the final
        note are measured above it.  None: no floor.
    dof : ndarray or None
        On an estimate (``fit_spectrum(dof=)``, :func:`fit_signal`, or
        noisy samples whose degrees of freedom were read off their scatter):
        ``nu`` per sample, in the order of `omega`.  None on samples of a
        spectrum.
    p_value : float or None
        On an estimate, the goodness of fit of the returned filter
        (``gfs.algorithm.goodness_of_fit``).
    lines : ndarray
        Frequencies (rad per unit) of the spectral lines left out of the
        fit to an estimate; empty if none.
    w_scale, s_scale : float
        The powers of two the fit was normalized by (:mod:`.samples`): the
        fit itself ran on ``omega / w_scale`` and ``S / s_scale``.
    notes : list of str
        What the fit did beyond the plain algorithm, in words, and what the
        returned filter measures against the data.

    Examples
    --------
    >>> w, S = gfs.road.road_example()
    >>> fit = gfs.fit_spectrum(w, S, order=4, extrapolation="flat")
    >>> isinstance(fit, gfs.SpectrumFit), fit.G_ss.nstates, fit.relative_degree
    (True, 4, 1)
    """

    # what a fit to samples of a spectrum (or a p x p fit) has of these
    dof = None
    p_value = None
    lines = np.zeros(0)
    _likelihood = None

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __reduce__(self):
        # python-control 0.10 StateSpace objects hold lambdas and do not
        # pickle (python-control issue 1162); the fields go as one blob in
        # which each StateSpace is its matrices and signal names.
        return _restore, (type(self), _dumps(self.__dict__))

    @property
    def Gd(self):
        """Discrete-time image of `G` under the bilinear map (10).

        Not a sampled filter: its ``dt`` is True (unspecified) and its
        frequency axis is ``theta = 2 arctan(omega / lam)``, the form in
        which the algorithm computes the factor.  For a sampled noise model
        use :meth:`sample`; for a sampled filter,
        ``ct.sample_system(fit.G, dt, 'tustin')``.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> fit.Gd.dt, bool(np.all(np.abs(fit.Gd.poles()) < 1))
        (True, True)
        """
        if "_Gd" not in self.__dict__:
            self._Gd = c2d_bilinear(self.G_ss, self.lam)
        return self._Gd

    def sample(self, dt):
        """The filter sampled for simulation: a discrete system driven by
        unit white noise whose samples, every `dt`, have exactly the
        statistics of `G` driven by :attr:`noise_intensity`.

        This is :func:`discretize_noise` of `G_ss` (the innovations model,
        SISO); ``G`` must be strictly proper.

        Examples
        --------
        >>> w = np.logspace(-2, 2, 60)
        >>> fit = gfs.fit_spectrum(w, 1 / (1 + w**2), order=1)
        >>> Gd = fit.sample(0.01)
        >>> Gd.dt, Gd.ninputs
        (0.01, 1)
        >>> bool(np.isclose(ct.norm(Gd, 2) ** 2, fit.variance(), rtol=1e-6))
        True
        """
        from .noise import discretize_noise

        return discretize_noise(self.G_ss, dt, intensity=self.noise_intensity)

    def _summand(self, name):
        """`H`, `H_raw` or `H_reduced` in the units of S, built on first use
        from the normalized summand :func:`finish` left (or given as is)."""
        d = self.__dict__
        if name not in d:
            part = d["_summands"][name]
            if isinstance(part, tuple):     # (basis, coefficients)
                from .pipeline.summand import spectral_summand

                part = spectral_summand(*part)
            ss = self.s_scale
            d[name] = ct.ss(part.A, part.B, np.asarray(part.C) * ss,
                            np.asarray(part.D) * ss, dt=part.dt)
        return d[name]

    @property
    def H(self):
        """Full spectral summand (25) in the units of S (see the class)."""
        return self._summand("H")

    @property
    def H_raw(self):
        """The summand straight from the coefficient estimator."""
        return self._summand("H_raw")

    @property
    def H_reduced(self):
        """The summand that was factored."""
        return self._summand("H_reduced")

    @property
    def hsv(self):
        """Hankel singular values of the full summand `H`, descending.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> bool(np.all(np.diff(fit.hsv) <= 0)), fit.hsv.size == len(fit.basis)
        (True, True)
        """
        if self.__dict__.get("_hsv") is None:
            self._hsv = hankel_singular_values(self.H, input_normal=True)
        return self._hsv


    @property
    def noise_intensity(self):
        """White-noise intensity q that reproduces the data's spectrum.

        ``ct.white_noise(T, Q=q)`` through `G` has, in the data's own units,
        the spectrum that was fitted: ``q = pi`` for a one-sided density per
        rad/unit, ``1/2`` per cycle/unit (``cycles=True``), twice those for
        a two-sided one (``onesided=False``).  The output variance is then
        ``q * ||G||_2^2`` (:meth:`variance`).

        Examples
        --------
        >>> f = np.logspace(-2, 1, 40)                    # Hz
        >>> fit = gfs.fit_spectrum(f, 1 / (1 + (2 * np.pi * f) ** 2),
        ...                        cycles=True, order=1)
        >>> fit.noise_intensity
        0.5
        """
        q = 0.5 if self.cycles else np.pi
        return q if self.onesided else 2.0 * q

    def variance(self, band=None):
        """Output variance of the filter driven by :attr:`noise_intensity`.

        Parameters
        ----------
        band : (lo, hi), optional
            Only the power in ``lo <= |frequency| <= hi``, in the data's
            frequency unit (cycles/unit with ``cycles=True``).  Default: the
            whole axis, ``q ||G||_2^2`` (infinite for a biproper `G`, whose
            white-noise output has no finite variance).

        Returns
        -------
        float

        Examples
        --------
        >>> w = np.logspace(-3, 3, 60)
        >>> fit = gfs.fit_spectrum(w, 1 / (1 + w**2), order=1)
        >>> round(fit.variance(), 6)                 # integral_0^inf S = pi/2
        1.570796
        >>> round(fit.variance((0, 1)), 6)           # arctan(1)
        0.785398
        """
        q = self.noise_intensity
        if band is None:
            G = self.G_ss
            if np.any(np.asarray(G.D) != 0):
                return float("inf")
            if G.nstates == 0:
                return 0.0
            A, B, C = (np.asarray(m, dtype=float) for m in (G.A, G.B, G.C))
            P = sla.solve_continuous_lyapunov(A, -B @ B.T)
            return float(q * (C @ P @ C.T).item())
        lo, hi = _band_edges(band)
        return float(self._powers([lo, hi])[0])

    def _powers(self, edges):
        """:meth:`variance` in each band between consecutive `edges` (the
        data's frequency unit), from one Gramian (:func:`band_power`)."""
        c = 2.0 * np.pi if self.cycles else 1.0
        ws = self.w_scale
        if self.__dict__.get("_sections") is None:   # bare arrays, once
            self._sections = _section_arrays(self._roots.zeros,
                                             self._roots.poles,
                                             self._roots.gain)
        # exactly, on the normalized filter: (q / pi) integral |G|^2 d omega
        p = band_power(*self._sections, c * np.asarray(edges, float) / ws)
        return self.noise_intensity / np.pi * p * ws * self.s_scale

    def __repr__(self):
        err = self.error_db()
        floor = self.__dict__.get("floor")
        if floor is not None:
            err = err[self.S > floor]
        return (f"<SpectrumFit order={self.order} lam={self.lam:.4g} "
                f"basis={self.basis!r} method={self.method!r} "
                f"max|err|={np.nanmax(np.abs(err)):.3g} dB over "
                f"{err.size} samples"
                + (" above the floor>" if floor is not None else ">"))

    def spectrum(self, omega=None):
        """Fitted spectrum ``|G(j omega)|^2`` (default: at the samples).

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> bool(abs(fit.spectrum([0.0])[0] - 4.0) < 1e-3)
        True
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        # from the normalized roots, in logs: no cancellation or underflow
        # far above the band
        with np.errstate(over="ignore", under="ignore"):
            return np.exp(np.log(self.s_scale)
                          + log_spectrum(self._roots, w / self.w_scale))

    def summand_spectrum(self, omega=None, *, reduced=False):
        """Spectrum ``2 Re H(e^{j theta})`` of the (full or reduced) summand.

        This is the estimate before factorization and reduction, eq. (24),
        times ``|W|^2`` when a prior W was divided out, so that it compares
        with the data.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> S = (4 + w**2) / (1 + w**2)
        >>> fit = gfs.fit_spectrum(w, S, order=1)
        >>> err_db = 10 * np.log10(fit.summand_spectrum() / S)
        >>> bool(np.max(np.abs(err_db)) < 0.1)
        True
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        H = self.H_reduced if reduced else self.H
        out = summand_spectrum(H, omega_to_theta(w, self.lam))
        return out if self.prior is None else out * filter_spectrum(self.prior, w)

    def spectrum_band(self, omega=None, level=0.95):
        """Noise band of ``|G(j omega)|^2`` for a fit to an estimate.

        From the Fisher information of the Whittle likelihood at the
        returned filter (``gfs.algorithm.log_spectrum_sd``): the
        standard deviation ``sd`` of ``ln |G|^2``, the band
        ``|G|^2 exp(+-z sd)`` with ``z`` the normal quantile of `level`.
        It covers the estimation noise of the filter, not the bias of the
        model: where no filter of the order can follow the spectrum, the
        truth may lie outside.

        Parameters
        ----------
        omega : array_like, optional
            Frequencies, rad per unit (default: the samples).
        level : float
            Two-sided coverage, in (0, 1).

        Returns
        -------
        lower, upper : ndarray

        Raises
        ------
        ValueError
            If the fit was not made on an estimate (``dof``), or for a
            bad `level`.

        Examples
        --------
        >>> rng = np.random.default_rng(0)
        >>> w = np.arange(1, 257) * 0.05
        >>> S = gfs.filter_spectrum(ct.tf([1], [1, 1]), w)
        >>> P = S * rng.chisquare(20, w.size) / 20
        >>> fit = gfs.fit_spectrum(w, P, dof=20, order=1)
        >>> lo, hi = fit.spectrum_band()
        >>> float(np.mean((lo <= S) & (S <= hi))) > 0.8
        True
        """
        from scipy.stats import norm
        from .pipeline.objective import log_spectrum_band

        if self._likelihood is None:
            raise ValueError(
                "spectrum_band needs a fit to an estimate (fit_spectrum "
                "with dof=, or fit_signal); this fit was made on samples "
                "of a spectrum")
        if isinstance(level, (bool, np.bool_)) or not (
                isinstance(level, (int, float, np.floating))
                and 0 < level < 1):
            raise ValueError(f"level must be a number in (0, 1), got {level=!r}")
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        sd = log_spectrum_band(self._roots, self._likelihood,
                               w / self.w_scale)
        z = float(norm.ppf(0.5 + level / 2.0))
        S = self.spectrum(w)
        return S * np.exp(-z * sd), S * np.exp(z * sd)

    def plot(self, **kwargs):
        """Data and fitted spectrum, error in dB beneath; see :func:`plot_fit`.

        Returns the array of the two Axes.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> axs = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1).plot()
        >>> len(axs)
        2
        """
        return PLOTTERS["fit"](self, **kwargs)

    def error_db(self, omega=None, S=None):
        """Error ``10 log10(|G|^2 / S)`` in dB (default: at the samples).

        Samples with ``S <= 0`` (noise) give NaN.

        Examples
        --------
        >>> w = np.logspace(-1, 1, 30)
        >>> fit = gfs.fit_spectrum(w, (4 + w**2) / (1 + w**2), order=1)
        >>> bool(np.max(np.abs(fit.error_db())) < 1e-6)
        True
        """
        w = self.omega if omega is None else np.asarray(omega, dtype=float)
        s = self.S if S is None else np.asarray(S, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            ls = np.log(np.where(s > 0, s, np.nan)) - np.log(self.s_scale)
        return _DB * (log_spectrum(self._roots, w / self.w_scale) - ls)


def _band_edges(band):
    """``(lo, hi)`` of a `band` argument, checked: two real numbers (not
    bools), ``0 <= lo <= hi``, `lo` finite (`hi` may be ``inf``)."""
    expected = "band must be a pair (lo, hi) of numbers with 0 <= lo <= hi"
    if not isinstance(band, (tuple, list, np.ndarray)) or len(band) != 2:
        raise ValueError(f"{expected}, got {band=!r}")
    edges = []
    for x in band:
        if isinstance(x, (bool, np.bool_)) or not isinstance(
                x, (int, float, np.integer, np.floating)):
            raise ValueError(f"{expected}, got {band=!r}")
        edges.append(float(x))
    lo, hi = edges
    if not (0 <= lo <= hi and np.isfinite(lo)):
        raise ValueError(f"{expected} and lo finite, got {band=!r}")
    return lo, hi


class _SystemPickler(pickle.Pickler):
    """A pickler that stores ``control.StateSpace`` by its data."""

    def reducer_override(self, obj):
        import control as ct

        if type(obj) is not ct.StateSpace:
            return NotImplemented
        labels = (obj.input_labels, obj.output_labels, obj.state_labels)
        return _state_space, (obj.A, obj.B, obj.C, obj.D, obj.dt, obj.name,
                              *labels)


def _dumps(obj):
    buf = io.BytesIO()
    _SystemPickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return buf.getvalue()


def _state_space(A, B, C, D, dt, name, inputs, outputs, states):
    import control as ct

    return ct.ss(A, B, C, D, dt, name=name, inputs=inputs, outputs=outputs,
                 states=states)


def _restore(cls, blob):
    obj = cls.__new__(cls)
    obj.__dict__.update(pickle.loads(blob))
    return obj
