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

Building blocks of the pipeline (bilinear map, orthonormal bases,
coefficients, summand, reduction, positivity, spectral factor, priors,
refinement, leakage) follow in ``__all__``; road, wind and wave spectra are in
the namespaces ``gfs_control.road``, ``gfs_control.wind`` and
``gfs_control.waves``.
"""

from types import ModuleType as _ModuleType

from .exceptions import *  # noqa: F401,F403
from .bilinear import *  # noqa: F401,F403
from .basis import *  # noqa: F401,F403
from .response import *  # noqa: F401,F403
from .coefficients import *  # noqa: F401,F403
from .summand import *  # noqa: F401,F403
from .reduction import *  # noqa: F401,F403
from .positivity import *  # noqa: F401,F403
from .factor import *  # noqa: F401,F403
from .placement import *  # noqa: F401,F403
from .prior import *  # noqa: F401,F403
from .leakage import *  # noqa: F401,F403
from .objective import *  # noqa: F401,F403
from .vectfit import *  # noqa: F401,F403
from .polish import *  # noqa: F401,F403
from .refine import *  # noqa: F401,F403
from .samples import *  # noqa: F401,F403
from .score import *  # noqa: F401,F403
from .stages import *  # noqa: F401,F403
from .result import *  # noqa: F401,F403
from .band import *  # noqa: F401,F403
from .selection import *  # noqa: F401,F403
from .likelihood import *  # noqa: F401,F403
from .evidence import *  # noqa: F401,F403
from .fitting import *  # noqa: F401,F403
from .batch import *  # noqa: F401,F403

__version__ = "0.1.0"
from .plotting import *  # noqa: F401,F403
from .filter_io import *  # noqa: F401,F403
from . import road  # noqa: F401
from .simulate import *  # noqa: F401,F403
from .quartercar import *  # noqa: F401,F403
from . import wind, waves  # noqa: F401
from .multivariable import *  # noqa: F401,F403
from .records import *  # noqa: F401,F403

# The head of __all__, in this order: the entry point, its result, then the
# other main functions.  Names that are not defined (yet) are skipped.
_MAIN = (
    "fit_spectrum", "SpectrumFit", "fit_signal", "fit_spectra",
    "fit_matrix_spectrum",
    "MatrixSpectrumFit", "shaping_filter",
    "paper_recipe", "FitWarning", "NotPositiveRealError", "filter_spectrum",
    "simulate_profile", "RoadProfile", "ride_study", "RideStudy", "quarter_car",
    "plot_fit", "bode_filter", "save_filter", "load_filter", "read_spectrum",
)
# Submodules used as namespaces (``gfs.road.iso8608_psd``), not star-imported.
_NAMESPACES = ("road", "wind", "waves")


def _public_names(namespace):
    """``__all__``: the curated head, then the ``__all__`` of every submodule
    star-imported above (so new names flow in), then the namespaces."""
    head = [n for n in _MAIN if n in namespace]
    rest = []
    for value in list(namespace.values()):
        if (isinstance(value, _ModuleType)
                and value.__name__.startswith(__name__ + ".")
                and value.__name__.rpartition(".")[2] not in _NAMESPACES
                and hasattr(value, "__all__")
                # star-imported: all of its public names are bound here
                and all(n in namespace for n in value.__all__)):
            rest += [n for n in value.__all__ if n not in head and n not in rest]
    return head + rest + [n for n in _NAMESPACES if n in namespace]


__all__ = _public_names(globals())
