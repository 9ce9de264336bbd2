"""Shaping filters from power spectra by generalized Fourier series.

Akcay & Turkay's Algorithm 3 on top of python-control: samples of a power
spectrum in, a stable minimum-phase ``control.TransferFunction`` out.

Main functions
--------------
fit_spectrum
    Fit a shaping filter G(s) with ``|G(j omega)|^2 ~ S(omega)`` to samples of
    a power spectrum; returns a ``SpectrumFit``.
SpectrumFit
    The result: ``fit.G`` (the filter), ``fit.error_db()``, ``fit.plot()``,
    ``fit.notes`` (what the fit did beyond the plain algorithm).
fit_signal
    The same from a time series: its Welch estimate, with the degrees of
    freedom of the window and the overlap, fitted by its likelihood.
fit_spectra
    Many spectra at once, serially or on an executor (a process pool, a
    dask cluster); a list of fits in input order, failures in place.
fit_matrix_spectrum
    The same for a p x p spectral density matrix; returns a
    ``MatrixSpectrumFit``.
shaping_filter
    The filter alone, ``fit_spectrum(...).G``.
paper_recipe
    Options that reproduce the paper's Section V recipe.
filter_spectrum
    ``|G(j omega)|^2`` of a filter at given frequencies.
simulate_profile, ride_study
    Road profiles through a fitted filter; a quarter car driven by it.
plot_fit, bode_filter, save_filter, load_filter, read_spectrum
    Plots, filter files and spectrum tables.

fir, laguerre, kautz, takenaka_malmquist
    The orthonormal bases, for ``basis=``.

Namespaces
----------
algorithm
    The building blocks of the pipeline, by step (bilinear map, bases,
    coefficients, summand, reduction, positivity, spectral factor, priors,
    refinement, likelihood, decisions): ``gfs.algorithm.prepare_samples``.
vehicles
    The quarter car and the half car.
road, wind, waves
    Road, wind and wave spectra.
"""

from ._face import FACE as _FACE
from .exceptions import FitWarning, NotPositiveRealError
from .pipeline.basis import fir, kautz, laguerre, takenaka_malmquist
from .pipeline.response import filter_spectrum
from .result import SpectrumFit
from .fitting import fit_spectrum, paper_recipe, shaping_filter
from .batch import fit_spectra
from .records import fit_signal, welch_estimate
from .plotting import bode_filter, plot_fit, plot_hsv
from .filter_io import FilterInfo, load_filter, read_spectrum, save_filter
from .simulate import RoadProfile, discretize_noise, simulate_profile
from .vehicles.quartercar import RideStudy, ride_study
from .multivariable import MatrixSpectrumFit, fit_matrix_spectrum
from . import algorithm, vehicles  # noqa: F401
from .families import road, wind, waves  # noqa: F401

# gfs_control.road, .wind and .waves keep their import paths
import sys as _sys
for _m in (road, wind, waves):
    _sys.modules.setdefault(f"{__name__}.{_m.__name__.rsplit('.', 1)[1]}", _m)
del _sys, _m

__version__ = "0.1.0"

#: Namespaces on the face: ``gfs.algorithm.prepare_samples``, ``gfs.road...``.
_NAMESPACES = ("algorithm", "vehicles", "road", "wind", "waves")

__all__ = list(_FACE) + list(_NAMESPACES)
