"""Vehicle studies driven by fitted filters, one namespace away:
``gfs.vehicles``.

The quarter car (:func:`quarter_car`, the Golden Car
of ISO 8608 studies) and the half car on two correlated tracks
(:func:`half_car_study`), with the covariance
helpers they are built on.  ``gfs.ride_study`` and ``gfs.RideStudy`` are on
the package face.

Examples
--------
>>> car = gfs.vehicles.quarter_car()
>>> car.nstates
4
"""

from .quartercar import *  # noqa: F401,F403
from .halfcar import *  # noqa: F401,F403
from ..noise import stationary_covariance  # noqa: F401
from ..simulate import white_noise_response  # noqa: F401
from . import quartercar as _qc, halfcar as _hc
from .. import simulate as _sim

#: The modules whose public names this namespace holds.
MODULES = (_qc, _hc, _sim)

__all__ = [n for n in _qc.__all__ + _hc.__all__ if n not in
           ("ride_study", "RideStudy")] + ["stationary_covariance",
                                            "white_noise_response"]
