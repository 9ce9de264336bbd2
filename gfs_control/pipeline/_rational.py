"""A rational fit of clean samples in ``x = omega^2``: a start for the search.

A spectrum ``S = |G(j omega)|^2`` of a rational filter with n poles and
relative degree r is a rational function of ``x = omega^2``, and vector
fitting of it (:func:`vector_fit`, the Sanathanan-Koerner iteration in
partial fractions) recovers it exactly whatever the sampling, so a
resonance narrower than the sample spacing, which the orthonormal-basis
estimate of a fixed basis resolves only slowly, is recovered exactly.
:func:`rational_start` runs it from poles and zeros interlaced over the
band, without a previous estimate.  The candidate it returns is scored like
every other start (:class:`Scorer`); it is used only where it scores better.
"""

import numpy as np

from .score import Roots
from .vectfit import vector_fit

__all__ = ["rational_start"]

#: Pole relocations of the vector fit: 5, as the refinement's
#: (``refine.VF_ITERATIONS``).  At 8 the 200 Kaimal spectra of
#: ``benchmarks/batch.py`` took 1.17 times as long with the same errors; over
#: the 24 cases of ``benchmarks/cases.py`` at orders 1-6, 8 and None, 16 of
#: 192 errors moved, by at most 0.006 dB.
SK_ITERATIONS = 5


def rational_start(omega, S, n, r):
    """A stable, minimum-phase filter with n poles and n - r zeros whose
    ``|G|^2`` fits the samples as a rational function of ``omega^2``.

    Parameters
    ----------
    omega, S : array_like
        Samples (those with ``omega > 0`` and ``S > 0`` are used).
    n, r : int
        Number of poles and relative degree, ``0 <= r <= n``.

    Returns
    -------
    Roots or None
        Unit gain (the caller's measure sets it, :meth:`Scorer.fit_gain`);
        None if the vector fit fails (no iterate positive at every sample),
        puts a zero more than a thousand times above the band (the data
        then have a higher relative degree), or there are too few samples.

    Examples
    --------
    A resonance of damping 7.5e-4 between samples spaced 2e-3 apart:

    >>> w = np.logspace(-0.5, 1, 1500)
    >>> S = gfs.filter_spectrum(ct.tf([2], [1, 3e-3, 4]), w)
    >>> from gfs_control.pipeline._rational import rational_start
    >>> r = rational_start(w, S, 2, 2)
    >>> bool(np.allclose(np.sort_complex(r.poles),
    ...                  np.sort_complex(np.roots([1, 3e-3, 4])), rtol=1e-9))
    True
    """
    from .refine import _interlaced
    w = np.asarray(omega, dtype=float)
    s = np.asarray(S, dtype=float)
    ok = (s > 0) & np.isfinite(s) & (w > 0)
    w, s = w[ok], s[ok]
    m = n - r
    if n < 1 or m < 0 or w.size < n + m + 2:
        return None
    z0, p0 = _interlaced(n, m, w)
    with np.errstate(all="ignore"):
        vf = vector_fit(w, np.log(s), np.ones(w.size), z0, p0,
                        iterations=SK_ITERATIONS)
    if vf is None or vf.zeros.size != m or not (
            np.all(vf.poles.real < 0) and np.all(vf.zeros.real < 0)):
        return None
    if np.any(np.abs(vf.zeros) > 1e3 * w.max()):
        return None   # a zero far above the band: the data ask for r + 1
    return Roots(vf.zeros, vf.poles, 1.0)
