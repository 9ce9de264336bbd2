"""The building blocks of a fit, one namespace away: ``gfs.algorithm``.

The steps of Algorithm 3 live in the ``gfs_control.pipeline`` wing; the
decisions around them (the order search, the likelihood search), the fit
and the Welch estimate stand beside the result at the top.  This namespace
holds the public names of both.

Every step of Algorithm 3 and of the decisions around it, by module, in the
order a fit runs them: the bilinear map (:mod:`~gfs_control.pipeline.bilinear`),
orthonormal bases, frequency responses, coefficient estimators, the spectral
summand, reductions, the positive-real test and its enforcement, the
Riccati factor, basis placement, priors, window leakage, the refinement's
objective and its solvers, samples, the one measure of a candidate, the
stages, the band checks, the order search, the likelihood of an estimate
and its decisions, the Welch estimate of a record, and the p x p pieces.
The package face (``gfs.fit_spectrum``, ``gfs.SpectrumFit``, ...) is what a
user calls; these are for building another pipeline or looking inside one.

Examples
--------
>>> smp = gfs.algorithm.prepare_samples([1.0, 2.0, 4.0], [1.0, 0.5, 0.2])
>>> smp.w_scale
2.0
"""

from ._face import FACE as _FACE
from .pipeline.bilinear import *  # noqa: F401,F403
from .pipeline.basis import *  # noqa: F401,F403
from .pipeline.response import *  # noqa: F401,F403
from .pipeline.coefficients import *  # noqa: F401,F403
from .pipeline.summand import *  # noqa: F401,F403
from .pipeline.reduction import *  # noqa: F401,F403
from .pipeline.positivity import *  # noqa: F401,F403
from .pipeline.factor import *  # noqa: F401,F403
from .pipeline.placement import *  # noqa: F401,F403
from .pipeline.prior import *  # noqa: F401,F403
from .pipeline.leakage import *  # noqa: F401,F403
from .pipeline.objective import *  # noqa: F401,F403
from .pipeline.vectfit import *  # noqa: F401,F403
from .pipeline.polish import *  # noqa: F401,F403
from .pipeline.refine import *  # noqa: F401,F403
from .pipeline.samples import *  # noqa: F401,F403
from .pipeline.score import *  # noqa: F401,F403
from .pipeline.stages import *  # noqa: F401,F403
from .pipeline.band import *  # noqa: F401,F403
from .selection import *  # noqa: F401,F403
from .pipeline.likelihood import *  # noqa: F401,F403
from .evidence import *  # noqa: F401,F403
from .fitting import *  # noqa: F401,F403
from .records import *  # noqa: F401,F403
from .pipeline import (bilinear, basis, response, coefficients, summand,
                       reduction, positivity, factor, placement, prior,
                       leakage, objective, vectfit, polish, refine, samples,
                       score, stages, band, likelihood)
from . import selection, evidence, fitting, records

#: The modules whose public names this namespace holds, in pipeline order.
MODULES = (bilinear, basis, response, coefficients, summand, reduction,
           positivity, factor, placement, prior, leakage, objective, vectfit,
           polish, refine, samples, score, stages, band, selection, likelihood,
           evidence, fitting, records)

__all__ = list(dict.fromkeys(
    [n for m in MODULES for n in m.__all__ if n not in _FACE]))
